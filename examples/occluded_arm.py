"""The occluded articulated arm (paper section 4.2, Fig. 9): a vertical bar passes left to
right through the frames; the hidden markers are imputed (or integrated out) while the
structure is learned.

The bar is a tenth of the arm's horizontal extent wide. With a bar twice as wide, whole
sticks vanish in some frames (15 stick-frames); the paper's kappa_nd = 1 then leaves their
angles almost free there, and no model-based imputation of those markers can be good.

    python examples/occluded_arm.py [--fast] [--marginalize] [--paper] [--seed S]

``--paper`` fits the paper's model (fixed scales, the root at the origin) instead of the
default (docs/model.md section 8).
"""

import argparse

import numpy as np

import bnptree
from bnptree.data import articulated_arm, occlude
from bnptree.diagnostics import adjusted_rand_index

WIDTH = 0.1


def main(fast: bool = False, missing: str = "impute", paper: bool = False,
         seed: int = 0) -> None:
    data, truth = articulated_arm(seed=0)
    hidden = occlude(data, width=WIDTH)
    print(f"occluded arm: {(~hidden.mask).sum()} of {hidden.mask.size} marker positions "
          f"hidden by the bar; missing data: {missing}")
    model = (bnptree.StickFigureModel.paper if paper else bnptree.StickFigureModel)(
        missing=missing)
    draws, tune, chains = (4, 2, 1) if fast else (200, 400, 4)
    trace = bnptree.sample(model, hidden, draws=draws, tune=tune, chains=chains, seed=seed,
                           progress=not fast)
    best = trace.map_state()
    ari = adjusted_rand_index(truth.indicators, best.indicators)
    print(f"MAP: {best.n_nodes} sticks, adjusted Rand index against the truth {ari:.3f}")
    pred = np.asarray(trace.posterior["missing_predictive"])  # (chain, draw, I, F, 2)
    gone = ~hidden.mask
    mean = pred.reshape((-1,) + pred.shape[2:]).mean(axis=0)  # NaN only where observed
    err = np.linalg.norm(mean[gone] - data.positions[gone], axis=-1)
    print(f"imputed positions: RMSE {np.sqrt(np.mean(err**2)):.4f} model units "
          f"(marker noise sd 0.03) over {gone.sum()} hidden entries")
    near = bnptree.StickFigureModel(missing="impute").initial_imputation(hidden)  # nearest frame
    base = np.linalg.norm(near[gone] - data.positions[gone], axis=-1)
    print(f"for comparison, the nearest observed frame: RMSE {np.sqrt(np.mean(base**2)):.4f}")


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fast", action="store_true", help="a few draws only")
    p.add_argument("--marginalize", action="store_true", help="integrate the gaps out")
    p.add_argument("--paper", action="store_true", help="the paper's model")
    p.add_argument("--seed", type=int, default=0, help="the chains' seed")
    a = p.parse_args()
    main(a.fast, "marginalize" if a.marginalize else "impute", a.paper, a.seed)
