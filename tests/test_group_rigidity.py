"""group_rigidity (docs/diagnostics.md): each group's misfit under rigid, similarity and
affine maps, on motions whose answer is known, in any units, with gaps, and on the Hopkins
arm."""

import numpy as np
import pytest
from shared_data import data_file

from bnptree import MarkerData
from bnptree.data import articulated_arm, load_hopkins
from bnptree.diagnostics import group_rigidity


def _turn(th):
    return np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])


def _moving(shape, linear):
    """The shape (n, 2) under the linear maps ``linear`` (F, 2, 2), each frame moved."""
    F = len(linear)
    shift = np.stack([np.linspace(0, 5, F), np.linspace(2, -1, F)], axis=1)
    return np.einsum("fab,ib->ifa", linear, shape) + shift[None]


SHAPE = np.random.default_rng(0).normal(size=(7, 2))
F = 12
TURNS = [_turn(t) for t in np.linspace(0, 2, F)]


def _fit(x, labels=None):
    return group_rigidity(MarkerData(x, labels=np.ones(x.shape[0], int) if labels is None
                                     else labels))


def test_a_rigid_group_has_no_misfit_a_scaling_one_only_a_rigid_misfit():
    (rigid,) = _fit(_moving(SHAPE, TURNS))
    assert max(rigid.rigid, rigid.similarity, rigid.affine) < 1e-10
    growing = [s * R for s, R in zip(np.linspace(1, 1.5, F), TURNS, strict=True)]
    (g,) = _fit(_moving(SHAPE, growing))
    assert g.rigid > 0.05 and g.similarity < 1e-10 and g.affine < 1e-10
    shear = [R @ np.array([[1.0, a], [0.0, 1.0]])
             for a, R in zip(np.linspace(0, 0.6, F), TURNS, strict=True)]
    (s,) = _fit(_moving(SHAPE, shear))
    assert s.similarity > 0.02 and s.affine < 1e-10
    assert s.rigid >= s.similarity >= s.affine


def test_the_arms_sticks_misfit_at_the_noise_level():
    # the arm's sticks move rigidly with noise sd 0.03 per coordinate: the misfit is that sd,
    # less what the fitted maps absorb
    data, _ = articulated_arm(seed=0)
    for g in group_rigidity(data):
        assert g.n_markers == 8 and 0.02 < g.rigid < 0.032, g
        assert g.rigid >= g.similarity >= g.affine


def test_misfits_are_in_the_recordings_units_and_survive_gaps():
    x = _moving(SHAPE, [s * R for s, R in zip(np.linspace(1, 1.5, F), TURNS, strict=True)])
    x = np.concatenate([x, _moving(SHAPE[:5] + 3.0, TURNS)])
    labels = np.r_[np.full(7, 2), np.full(5, 5)]
    base = group_rigidity(MarkerData(x, labels=labels))
    for data in (MarkerData.from_raw(100.0 * x, labels=labels),
                 MarkerData.from_raw(100.0 * x, scale=1.0, labels=labels)):
        for a, b in zip(base, group_rigidity(data), strict=True):
            assert (a.label, a.n_markers) == (b.label, b.n_markers)
            np.testing.assert_allclose(b[2:], 100.0 * np.array(a[2:]), rtol=1e-9, atol=1e-9)
    gaps = x.copy()
    gaps[0, 3:6] = np.nan  # a marker missing in three frames
    gaps[7:11, 4] = np.nan  # a frame where group 5 shows one marker: skipped
    g2, g5 = group_rigidity(MarkerData(gaps, labels=labels))
    # (the mean shape of a scaling group with a gap mixes scales slightly)
    assert g2.rigid > 0.05 and g2.similarity < 0.02 * g2.rigid and g5.rigid < 1e-10


def test_three_dimensional_groups():
    rng = np.random.default_rng(1)
    shape = rng.normal(size=(6, 3))
    turns = []
    for t in np.linspace(0, 1, 8):
        c, s = np.cos(t), np.sin(t)
        turns.append(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
                     @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]))
    x = np.einsum("fab,ib->ifa", np.array(turns), shape) + rng.normal(size=(1, 8, 3))
    (g,) = _fit(x)
    assert g.rigid < 1e-10


def test_bad_input_is_named():
    x = _moving(SHAPE, TURNS)
    with pytest.raises(ValueError, match="needs labels"):
        group_rigidity(MarkerData(x))
    with pytest.raises(ValueError, match="labels must have shape"):
        group_rigidity(MarkerData(x), labels=np.ones(3, int))


def test_the_hopkins_arms_larger_group_does_not_move_rigidly_in_the_image():
    # the reason the learned noise splits it (docs/model.md section 8): the 45-track group
    # changes its apparent size, the 32-track group nearly does not
    data = load_hopkins(data_file("hopkins155", "arm_truth.mat"), scale=1.0)
    big, small = group_rigidity(data)
    assert (big.n_markers, small.n_markers) == (45, 32)
    assert big.rigid > 2.5 * big.similarity and small.rigid < 1.5 * small.similarity
