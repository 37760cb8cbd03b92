"""Geweke joint-distribution tests of every move of the 3-D stick model (docs/model.md
sections 9-10), and the rotation update without its correction g, which must fail."""

import numpy as np
import pytest

from bnptree import moves
from bnptree.diagnostics import geweke_test
from bnptree.models.stick3d import Rotations3D, StickFigure3DModel

TREE = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 3, 3]))  # a chain and a fork
COUPLED = StickFigure3DModel(kappa_rho=3.0, kappa_nd=3.0)  # rotations strongly tied
RUN = dict(n_forward=4000, n_chains=400, n_steps=20)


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
    "indicators": (moves.GibbsIndicators(), dict(tree=None)),
    "default-kernel": (COUPLED.default_kernel(), dict(tree=None)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_3d_move_leaves_the_joint_invariant(name):
    move, kw = CASES[name]
    res = geweke_test(COUPLED, move, seed=2, **RUN, **{"tree": TREE, **kw})
    assert res.passed(4.0), res.summary()


@pytest.mark.slow
def test_3d_rotations_without_the_correction_fail():
    res = geweke_test(COUPLED, RotationsWithoutCorrection(), seed=2, tree=TREE, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith(("mean_cos", "cos_"))
