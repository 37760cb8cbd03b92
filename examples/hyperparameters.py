"""Fit one data set with the default model, or with some of its hyperparameters changed, and
print the figures docs/model.md section 8 ("Shapes under learned scales") compares.

    python examples/hyperparameters.py --data arm|centred-arm|occluded-arm|cmu-walk|
        opensim-walk|arm-3d|cmu-walk-3d [--set KEY=VALUE ...] [--seed S] [--fast]
        [--rungs R [--beta-min B]]

``--set a_syh=100 --set b_syh=1`` gives the paper's length prior with everything else the
default; ``--rungs R`` runs each chain with replica exchange over R tempered rungs down to
likelihood power B (default 0.5; docs/sampling.md). Four chains; (300 + 200) sweeps,
(400 + 200) for the occluded arm, (200 + 400) for the centred arm, (150 + 150) in 3-D.
Prints the chains' share of draws on the true tree (the arms), the imputation error (the
occluded arm) or how often each limb has a stick of its own and shares one with another
limb (the walks; pooled, then chain by chain with each chain's mean log joint), and R-hat
of the log joint.
"""

import argparse
import os

import arviz as az
import numpy as np

import bnptree
from bnptree.core.tree import canonical_form, joint_form
from bnptree.data import articulated_arm, articulated_arm_3d, load, occlude
from bnptree.diagnostics import BODY_PARTS, LIMBS, adjusted_rand_index, body_parts, label_scores
from bnptree.engine.exchange import geometric_ladder

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("BNPTREE_SHARED", os.path.join(HERE, "..", "..", "shared"))
WALKS = os.path.join(SHARED, "data", "walks")
DATA = ("arm", "centred-arm", "occluded-arm", "cmu-walk", "opensim-walk", "arm-3d",
        "cmu-walk-3d")
SWEEPS = {"occluded-arm": (400, 200), "centred-arm": (200, 400), "arm-3d": (150, 150),
          "cmu-walk-3d": (150, 150)}


def _data(name):
    """(data, truth or None, the data without the bar or None)."""
    if name in ("arm", "occluded-arm"):
        data, truth = articulated_arm(seed=0)
        return (occlude(data, width=0.1), truth, data) if name == "occluded-arm" else (
            data, truth, None)
    if name == "centred-arm":  # turned by 30 degrees, moved, each frame centred
        data, truth = articulated_arm(seed=0)
        th = np.pi / 6
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        raw = np.einsum("ab,ifb->ifa", R, data.positions) + np.array([3.0, -7.0])
        return bnptree.MarkerData.from_raw(raw, centre="frame", scale=1.0), truth, None
    if name == "arm-3d":
        data, truth = articulated_arm_3d(seed=0)
        return data, truth, None
    file = "opensim_markers_walk.trc" if name == "opensim-walk" else "cmu_07_01.c3d"
    view = {"view": "3d"} if name.endswith("3d") else {}
    return load(os.path.join(WALKS, file), n_frames=35, **view), None, None


def _value(text):
    key, _, value = text.partition("=")
    if not key or not value:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    return key, float(value)


def main(name: str, overrides: dict, seed: int = 0, fast: bool = False, rungs: int = 1,
         beta_min: float = 0.5) -> None:
    data, truth, full = _data(name)
    cls = bnptree.StickFigure3DModel if name.endswith("3d") else bnptree.StickFigureModel
    missing = {"missing": "impute"} if name == "occluded-arm" else {}
    model = cls(**overrides, **missing)
    tune, draws = (2, 4) if fast else SWEEPS.get(name, (300, 200))
    ladder = geometric_ladder(model, rungs, beta_min) if rungs > 1 else None
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=2 if fast else 4,
                           seed=seed, progress=not fast, ladder=ladder)
    lp = np.asarray(trace.sample_stats["lp"])
    best = trace.map_state()
    print(f"{name}, {overrides or 'the default hyperparameters'}, seed {seed}: R-hat(lp) "
          f"{float(az.rhat(lp)):.2f}, MAP {best.n_nodes} sticks")
    if ladder is not None:
        rates = trace.acceptance_rates()
        print("swap acceptance: " + ", ".join(f"{rates[f'exchange.{r}-{r + 1}']:.2f}"
                                              for r in range(rungs - 1)))
    if truth is not None:
        form = joint_form if name == "centred-arm" else canonical_form
        true = form(truth.parents, truth.indicators)
        on = [np.mean([form(s.parents, s.indicators) == true for s in trace.states(c)])
              for c in range(trace.n_chains)]
        print("draws on the true tree, per chain: " + " ".join(f"{v:.2f}" for v in on))
        ari = adjusted_rand_index(truth.indicators, best.indicators)
        print(f"MAP adjusted Rand index {ari:.3f}, lengths "
              + ", ".join(f"{v:.2f}" for v in best.lengths[1:]))
    if full is not None:
        pred = np.asarray(trace.posterior["missing_predictive"])
        gone = ~data.mask
        mean = pred.reshape((-1,) + pred.shape[2:]).mean(axis=0)
        err = np.linalg.norm(mean[gone] - full.positions[gone], axis=-1)
        print(f"imputed positions: RMSE {np.sqrt(np.mean(err ** 2)):.4f}")
    if truth is None:
        scores = label_scores(trace, body_parts(data.names), BODY_PARTS, exclusive=LIMBS)
        for limb in LIMBS:
            print(f"{limb}: a stick of its own in {scores.own_stick[limb]:.0%} of draws, a "
                  f"stick shared with another limb in {scores.shared[limb]:.0%}")
        print(scores.chain_summary(lp))


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", choices=DATA, default="arm")
    p.add_argument("--set", type=_value, action="append", default=[], metavar="KEY=VALUE",
                   help="a hyperparameter of StickHyperparameters (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="the chains' seed")
    p.add_argument("--fast", action="store_true", help="a few draws only")
    p.add_argument("--rungs", type=int, default=1, help="replica exchange over R rungs")
    p.add_argument("--beta-min", type=float, default=0.5, help="the hottest rung's power")
    a = p.parse_args()
    main(a.data, dict(a.set), a.seed, a.fast, a.rungs, a.beta_min)
