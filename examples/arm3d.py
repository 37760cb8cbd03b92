"""The 3-D arm (docs/model.md section 10): a chain of four sticks bending out of any one
plane, fitted in 3-D from one stick; the posterior of the tree, the MAP segmentation, the
log joint of the true tree beside the chains', the figures in 3-D with side and front
views, and the MAP stick figure out as BVH.

    python examples/arm3d.py [--fast] [--b-sx B] [--paper] [--seed S] [--init single|rigid]
                             [--no-hold]

``--b-sx`` sets the noise prior's rate (the paper's 1 by default; 0.01 sharpens it);
the model learns its scales and anchor (docs/model.md section 8); ``--paper`` fixes them as
the paper does (``StickFigure3DModel.paper()``). ``--init rigid`` starts from rigid groups
of markers (the 3-D model's default start) instead of one stick; ``--no-hold`` runs the
default kernel from the first sweep instead of holding the learned scales for the first half
of the warm-up (docs/sampling.md).
"""

import argparse

import numpy as np

import bnptree
from bnptree.core import tree as T
from bnptree.data import articulated_arm_3d
from bnptree.diagnostics import adjusted_rand_index
from bnptree.models.stick2d.simulate import initial_anchor, initial_scales
from bnptree.models.stick3d.fits import fit_sticks


def true_tree_log_joint(model, data, truth, sweeps, rng) -> float:
    """The log joint on the true tree after parameter sweeps from a rigid fit of it (the
    scales and anchor, when learned, starting where a chain's do)."""
    omega, nu = initial_scales(model, data)
    state = fit_sticks(model, data, truth.parents, truth.indicators, omega=omega, nu=nu,
                       anchor=initial_anchor(model, data))
    kernel = bnptree.parameter_kernel(model)
    for _ in range(sweeps):
        state, _ = kernel.step(state, model, data, rng)
    return model.log_joint(state, data)


def main(fast: bool, b_sx: float, seed: int, paper: bool = False, init: str = "single",
         hold: bool = True) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from bnptree import plot

    data, truth = articulated_arm_3d(seed=0, n_frames=8 if fast else 33)
    model = (bnptree.StickFigure3DModel.paper(b_sx=b_sx) if paper
             else bnptree.StickFigure3DModel(b_sx=b_sx))
    draws, tune, chains = (3, 2, 2) if fast else (150, 150, 4)
    kernel = None if hold else model.default_kernel()
    trace = bnptree.sample(model, data, kernel, draws=draws, tune=tune, chains=chains,
                           seed=seed, init=init, progress=not fast)
    K = np.asarray(trace.posterior["n_sticks"])
    values, counts = np.unique(K, return_counts=True)
    print(f"3-D arm: {data!r}; {chains} chains x ({tune} + {draws}) sweeps from "
          f"{'one stick' if init == 'single' else 'rigid groups'}, b_sx = {b_sx:g}"
          + (", the paper's fixed scales" if paper else ", learned scales and anchor"))
    print("posterior of the number of sticks: " + ", ".join(
        f"K = {v}: {c / K.size:.2f}" for v, c in zip(values, counts, strict=True)))
    true = T.canonical_form(truth.parents, truth.indicators)
    hits = np.mean([T.canonical_form(s.parents, s.indicators) == true
                    for c in range(chains) for s in trace.states(c)])
    best = trace.map_state()
    print(f"draws with the true tree: {hits:.2f}; MAP tree with {best.n_nodes} sticks, "
          f"adjusted Rand index {adjusted_rand_index(data.labels, best.indicators):.3f}")
    lp = np.asarray(trace.sample_stats["lp"])
    rng = np.random.default_rng(seed)
    sweeps = 6 if fast else 60
    print(f"log joint: chains' highest {np.nanmax(lp):.1f}; the true tree after {sweeps} "
          f"parameter sweeps {true_tree_log_joint(model, data, truth, sweeps, rng):.1f}")
    frames = np.linspace(0, data.n_frames - 1, 4).astype(int)
    plot.plot_stick_figure(best, data, frames, overlay=truth,
                           title="MAP (colour) over the truth (dashed)").savefig(
        "arm3d_map.png", dpi=80)
    plot.plot_predictive_density(trace, n_draws=5 if fast else 30).savefig(
        "arm3d_density.png", dpi=80)
    print(f"wrote arm3d_map.png, arm3d_density.png and {bnptree.export_bvh(trace, 'arm3d.bvh')}")


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fast", action="store_true", help="a few draws only (a smoke test)")
    p.add_argument("--b-sx", type=float, default=1.0, help="rate of the noise prior")
    p.add_argument("--paper", action="store_true", help="the paper's fixed scales and root")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--init", choices=("single", "rigid"), default="single",
                   help="the chains' start (default: one stick)")
    p.add_argument("--no-hold", action="store_true",
                   help="learn the scales from the first sweep")
    args = p.parse_args()
    main(args.fast, args.b_sx, args.seed, args.paper, args.init, not args.no_hold)
