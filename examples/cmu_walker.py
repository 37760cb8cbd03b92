"""Fit the CMU walker (subject 35, trial 01; the paper's walking man, section 4) and count
how often the posterior gives both legs and both arms sticks of their own.

    python examples/cmu_walker.py [--fast]

The BVH file is read from ../shared/data/cmu/35_01.bvh (or $BNPTREE_SHARED/data/...):
forward kinematics, 40 virtual markers on the bones placed like the CMU optical marker set
(7 on each arm), side view, 35 frames.
"""

import os
import sys

import numpy as np

import bnptree
from bnptree.cli import summary_text
from bnptree.data import load_bvh, read_bvh

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("BNPTREE_SHARED", os.path.join(HERE, "..", "..", "shared"))
WALK = os.path.join(SHARED, "data", "cmu", "35_01.bvh")
LIMBS = {  # bones by their start joint
    "left leg": ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"),
    "right leg": ("RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"),
    "left arm": ("LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase"),
    "right arm": ("RightArm", "RightForeArm", "RightHand", "RightFingerBase"),
}


def limb_markers(data):
    """The markers of each limb, from the bone in each marker's name."""
    bone = np.array([n.rsplit("-", 1)[0].split(">")[0] for n in data.names])
    return {limb: np.flatnonzero(np.isin(bone, bones)) for limb, bones in LIMBS.items()}


def own_stick(indicators, markers) -> bool:
    """True when one of the sticks holding ``markers`` holds nothing else."""
    return any(set(np.flatnonzero(indicators == k)) <= set(markers)
               for k in set(indicators[markers]))


def limbs_separate(indicators, limbs) -> bool:
    """True when every limb has a stick of its own (one holding only that limb's markers)
    and no stick holds markers of two different limbs."""
    sets = [set(indicators[m]) for m in limbs.values()]
    if any(sets[a] & sets[b] for a in range(4) for b in range(a + 1, 4)):
        return False
    return all(own_stick(indicators, m) for m in limbs.values())


def main(fast: bool = False) -> None:
    data = load_bvh(WALK, n_frames=8 if fast else 35, layout="cmu")
    bvh = read_bvh(WALK)
    print(f"walker: {data!r}, {len(bvh.names)} joints and end sites, "
          f"{data.labels.max()} bones carry markers")
    model = bnptree.StickFigureModel()
    draws, tune, chains = (4, 2, 1) if fast else (200, 300, 4)
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=chains, seed=3,
                           progress=not fast)
    limbs = limb_markers(data)
    states = [trace.state(c, d).indicators
              for c in range(trace.n_chains) for d in range(trace.n_draws)]
    sep = [limbs_separate(ind, limbs) for ind in states]
    K = np.asarray(trace.posterior["n_sticks"]).ravel()
    print(f"posterior mean number of sticks {K.mean():.2f} (range {K.min()}-{K.max()})")
    print(f"fraction of posterior samples with separate sticks for both legs and both arms: "
          f"{np.mean(sep):.3f}")
    print("fraction with a stick of its own (holding only that limb's markers): " + ", ".join(
        f"{limb} {np.mean([own_stick(ind, m) for ind in states]):.3f}"
        for limb, m in limbs.items()))
    print(summary_text(trace))


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
