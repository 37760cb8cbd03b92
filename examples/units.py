"""The same fit in any units: the arm (turned, moved, in units ``--units C``, each frame
centred) or the Hopkins arm (pixels or normalised coordinates), fitted with every default
of ``bnptree.sample`` (``--draws`` sets the kept draws per chain); ``--paper`` fits the
paper's model to the data rescaled to radius 1 instead (docs/model.md section 8).

    python examples/units.py [--fast] [--data arm|hopkins-pixel|hopkins-normalized]
                             [--units C] [--paper] [--seed S] [--draws N]

Prints the share of each chain's draws on the true stick figure (the arm; compared by
``joint_form``, which does not ask which joint is the root) or the MAP's purity and
adjusted Rand index (Hopkins), the MAP's number of sticks and its lengths in the file's
units, and beside the MAP sticks' marker noise (sd, file's units) how far each labelled
group is from moving rigidly (``group_rigidity``: a group whose rigid misfit is well above
the noise cannot sit on one stick). Reads ../shared/data/hopkins155/arm_truth.mat
($BNPTREE_SHARED replaces ../shared).
"""

import argparse
import os

import numpy as np

import bnptree
from bnptree.core.tree import joint_form
from bnptree.data import articulated_arm, load_hopkins
from bnptree.diagnostics import adjusted_rand_index, group_rigidity, purity

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("BNPTREE_SHARED", os.path.join(HERE, "..", "..", "shared"))
HOPKINS = os.path.join(SHARED, "data", "hopkins155", "arm_truth.mat")


def arm(units: float, scale):
    """The arm x ``units``, turned by 30 degrees and moved, each frame centred."""
    data, truth = articulated_arm(seed=0)
    th = np.pi / 6
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    raw = units * (np.einsum("ab,ifb->ifa", R, data.positions) + np.array([3.0, -7.0]))
    return bnptree.MarkerData.from_raw(raw, scale=scale, labels=data.labels), truth


def main(data_name: str, units: float, paper: bool, seed: int, fast: bool,
         draws: int | None = None) -> None:
    model = bnptree.StickFigureModel.paper() if paper else bnptree.StickFigureModel()
    scale = "auto" if paper else 1.0  # the paper's model needs the rescale; ours does not
    if data_name == "arm":
        data, truth = arm(units, scale)
    else:
        data = load_hopkins(HOPKINS, coordinates=data_name.split("-")[1], scale=scale)
    settings = (dict(draws=4, tune=2, chains=2) if fast
                else {} if draws is None else dict(draws=draws))
    trace = bnptree.sample(model, data, seed=seed, progress=not fast, **settings)
    best = trace.map_state()
    name = "the paper's model" if paper else "the default model"
    print(f"{data_name}: {data!r}, {name}, seed {seed}")
    if data_name == "arm":
        true = joint_form(truth.parents, truth.indicators)
        on = [np.mean([joint_form(s.parents, s.indicators) == true for s in trace.states(c)])
              for c in range(trace.n_chains)]
        print("draws on the true figure, per chain: " + " ".join(f"{v:.2f}" for v in on))
        ari = adjusted_rand_index(truth.indicators, best.indicators)
        print(f"MAP adjusted Rand index: {ari:.3f}")
    else:
        print(f"MAP purity {purity(best.indicators, data.labels):.3f}, adjusted Rand index "
              f"{adjusted_rand_index(data.labels, best.indicators):.3f}")
    lengths = best.lengths[1:] * data.scale
    print(f"MAP: {best.n_nodes} sticks, lengths in the file's units: "
          + ", ".join(f"{v:.3g}" for v in lengths))
    noise = data.scale / np.sqrt(best.s_x[1:])
    print("MAP sticks' marker noise sd: " + ", ".join(f"{v:.3g}" for v in noise))
    for g in group_rigidity(data):
        print(f"group {g.label} ({g.n_markers} markers) misfit: rigid {g.rigid:.3g}, "
              f"similarity {g.similarity:.3g}, affine {g.affine:.3g}")


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fast", action="store_true", help="a few draws only")
    p.add_argument("--data", default="arm", choices=("arm", "hopkins-pixel", "hopkins-normalized"))
    p.add_argument("--units", type=float, default=1.0, help="the arm's units (a factor)")
    p.add_argument("--paper", action="store_true", help="the paper's model, rescaled data")
    p.add_argument("--seed", type=int, default=0, help="the chains' seed")
    p.add_argument("--draws", type=int, default=None, help="kept draws per chain")
    a = p.parse_args()
    main(a.data, a.units, a.paper, a.seed, a.fast, a.draws)
