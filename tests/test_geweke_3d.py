"""Geweke joint-distribution tests of every move of the 3-D stick model (docs/model.md
sections 9-10), and the rotation update without its correction g, which must fail."""

import numpy as np
import pytest
from forward_cache import shared_geweke_test
from mutants import AnchorWithoutFrames

from bnptree import Repeat, moves, parameter_kernel
from bnptree.models.stick3d import Rotations3D, StickFigure3DModel

TREE = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 3, 3]))  # a chain and a fork
COUPLED = StickFigure3DModel.paper(kappa_rho=3.0, kappa_nd=3.0)  # rotations strongly tied
RUN = dict(n_forward=4000, n_chains=400, n_steps=20)
# the tree varying: lambda learned; for the chain reversal the root's joint precision wide
# enough (a_0T = b_0T = 1) that turning a root child end for end is accepted (about 10% of
# proposals on prior draws, none under the paper's a_0T = 100)
STICK = StickFigure3DModel.paper(growth_prior=(2.0, 2.0))
WIDE_ROOT = StickFigure3DModel.paper(growth_prior=(2.0, 2.0), a_0T=1.0, b_0T=1.0)
# the learned scales and anchor (docs/model.md section 8), with priors narrow enough for
# forward draws and data near the origin
ANCHORED = StickFigure3DModel.paper(kappa_rho=3.0, kappa_nd=3.0, scale_prior=(20.0, 20.0),
                              anchor_sd=1.5)
# (a_0T = b_0T = 4 for the anchor's cases: the root children's joints about the anchor
# keep finite fourth moments, which the test's squared statistics need); otherwise the
# default model's priors
FREE = StickFigure3DModel(growth_prior=(2.0, 2.0), a_0T=4.0, b_0T=4.0,
                          scale_prior=(20.0, 20.0), anchor_sd=1.5)


class RotationsWithoutCorrection(Rotations3D):
    """Mutant: the matrix Fisher proposal accepted without g (the 3-D analogue of the
    paper's uncorrected angle update)."""

    def log_correction(self, model, R, parents, rows, cols):
        return np.zeros((len(rows), len(cols)))


CASES = {
    "y": (moves.LocalPositions(), dict(redraw_latents=False)),
    "translations": (moves.Translations(), {}),
    "rotations-3d": (Rotations3D(), {}),
    "s_x": (moves.NoisePrecisions(), {}),
    "s_yv": (moves.VerticalPrecisions(), {}),
    "s_T": (moves.JointPrecisions(), {}),
    "s_yh": (moves.LengthPrecisions(), {}),
    "indicators": (moves.GibbsIndicators(), dict(tree=None, seed=3)),
    "scales": (Repeat(moves.Scales(), 3), dict(model=ANCHORED)),
    "anchor": (Repeat(moves.Anchor(), 3), dict(model=ANCHORED)),
    "parameter-kernel-scales-anchor": (parameter_kernel(ANCHORED), dict(model=ANCHORED)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_3d_move_leaves_the_joint_invariant(name):
    move, kw = CASES[name]
    kw = {"tree": TREE, "model": COUPLED, "seed": 2, **kw}
    res = shared_geweke_test(kw.pop("model"), move, **RUN, **kw)
    assert res.passed(4.0), res.summary()
    if "scales" in name:
        assert {"log_omega", "log_nu"} <= set(res.names)
    if "anchor" in name:
        assert any(n.startswith("T_from_anchor") for n in res.names)


STRUCTURE = {
    "split-merge": (STICK, moves.SplitMerge()),
    "split-merge-neighbour": (STICK, moves.NeighbourSplitMerge()),
    "subtree": (STICK, moves.SubtreeMove()),
    "reversal": (WIDE_ROOT, moves.ChainReversal()),
    "reversal-anchor": (FREE, moves.ChainReversal()),
    # re-rooting where a flip costs little and joints are loose (tests/test_structure_moves.py)
    "reroot": (StickFigure3DModel.paper(growth=3.0, kappa_rho=0.0, a_sT=4.0, b_sT=4.0,
                                        a_0T=4.0, b_0T=4.0, anchor_sd=1.5),
               moves.ReRoot(n_proposals=3)),
    "half-turn": (STICK, moves.HalfTurn(n_proposals=3)),
    "default-kernel": (WIDE_ROOT, WIDE_ROOT.default_kernel()),
    "default-kernel-scales-anchor": (FREE, FREE.default_kernel()),
}
# each step of these costs several ms at this size; a Geweke chain is exact at every step,
# and 400 chains keep the power (the default kernel, whose moves are each tested above,
# runs 6 steps)
SHORT = {"split-merge", "split-merge-neighbour", "subtree"}
SEEDS = {"split-merge": 4}  # the others run at seed 3


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(STRUCTURE))
def test_3d_structure_move_leaves_the_joint_invariant(name):
    model, move = STRUCTURE[name]
    run = (dict(RUN, n_steps=6) if name.startswith("default-kernel")
           else dict(RUN, n_steps=10) if name in SHORT else RUN)
    res = shared_geweke_test(model, move, n_markers=5, n_frames=2, seed=SEEDS.get(name, 3),
                             **run)
    assert res.passed(4.0), res.summary()
    assert "K" in res.names and "depth" in res.names


@pytest.mark.slow
def test_3d_rotations_without_the_correction_fail():
    res = shared_geweke_test(COUPLED, RotationsWithoutCorrection(), seed=2, tree=TREE, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith(("mean_cos", "cos_"))


@pytest.mark.slow
def test_3d_anchor_without_the_frame_count_fails():
    res = shared_geweke_test(ANCHORED, Repeat(AnchorWithoutFrames(), 3), seed=2, tree=TREE, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith("T_from_anchor")


def _compiled_scan_without_the_roll_density():
    """The compiled 3-D scan recompiled from its source with the auxiliary roll's h term
    (docs/model.md section 10) left out of the log density, each proposed node's log q(psi)
    kept: the mutant of the numpy oracle's ``_Roll.log_h`` returning 0, at compiled speed."""
    import inspect

    from numba import njit

    from bnptree.models.stick3d import scan_kernels

    src = inspect.getsource(scan_kernels.scan_nodes.py_func)
    term = "logq -= vonmises_logpdf1(psi, _roll_vm(launch, R[node])[0], k_h)"
    assert src.count(term) == 1 and src.startswith("@njit(cache=True)\n")
    namespace = dict(vars(scan_kernels))
    exec(src.replace(term, "pass").replace("@njit(cache=True)\n", "", 1), namespace)
    return njit(namespace["scan_nodes"])


@pytest.mark.slow
def test_3d_split_merge_without_the_auxiliary_rolls_density_fails(monkeypatch):
    """Mutant: the split-merge scan without the auxiliary roll's h term in its log density
    (:func:`_compiled_scan_without_the_roll_density`, in place of the compiled scan that
    tests/test_kernels_3d.py checks draw for draw against the numpy oracle), run through
    the engine's generic restricted scans (the fused ones, which call the compiled scan
    inside one kernel, are checked against those in tests/test_kernels_3d.py)."""
    from bnptree.core import backend
    from bnptree.models.stick3d import StickFigure3DModel, scan

    assert backend.compiled()
    monkeypatch.setattr(scan, "scan_nodes", _compiled_scan_without_the_roll_density())
    monkeypatch.setattr(StickFigure3DModel, "fuses_restricted_scans", False)
    res = shared_geweke_test(STICK, moves.SplitMerge(), n_markers=5, n_frames=2, seed=3,
                             **dict(RUN, n_steps=10))
    assert not res.passed(4.0), res.summary()
