"""Rigid groups of markers and the chains' rigid starts (bnptree/core/rigidity.py,
docs/sampling.md)."""


import numpy as np
import pytest
from in_process import bnptree as cli

import bnptree
from bnptree.core.markers import MarkerData
from bnptree.core.rigidity import distance_spread, rigid_groups, rigid_start
from bnptree.data import articulated_arm, articulated_arm_3d
from bnptree.diagnostics.scores import adjusted_rand_index


def test_the_arms_sticks_are_its_rigid_groups():
    for data, truth in (articulated_arm(0), articulated_arm_3d(0)):
        groups = rigid_groups(data, 4)
        assert adjusted_rand_index(groups, truth.indicators) == pytest.approx(1.0)
        assert sorted(np.unique(groups)) == [1, 2, 3, 4]


def test_distance_spread_with_gaps_and_bad_group_counts():
    data, _ = articulated_arm(0)
    x = np.array(data.positions)
    x[3, 1:] = np.nan  # seen in one frame only: no distance spread can be measured
    s = distance_spread(MarkerData(x))
    assert np.allclose(s, s.T) and np.all(np.diag(s) == 0)
    off = s[3][np.arange(s.shape[0]) != 3]
    assert np.all(off == s.max())
    s_full = distance_spread(data)
    sticks = articulated_arm(0)[1].indicators
    same, other = np.flatnonzero(sticks == 1), np.flatnonzero(sticks != 1)
    assert s_full[same[0], same[1:]].max() < s_full[same[0], other].min()
    for bad in (0, data.n_markers + 1):
        with pytest.raises(ValueError, match="n_groups"):
            rigid_groups(data, bad)


@pytest.mark.parametrize("three_d", [False, True])
def test_rigid_starts_are_fitted_states_that_differ_by_chain(three_d):
    data, _ = articulated_arm_3d(0) if three_d else articulated_arm(0)
    model = bnptree.StickFigure3DModel.paper() if three_d else bnptree.StickFigureModel.paper()
    sizes = set()
    for seed in range(8):
        rng = np.random.default_rng(seed)
        parents, labels = rigid_start(data, np.random.default_rng(seed))
        state = model.init_state(data, rng, "rigid")
        K = state.parents.size - 1
        assert data.n_markers / 4 <= K <= data.n_markers / 2
        assert np.all(state.parents[1:] == 0) and np.array_equal(state.parents, parents)
        assert np.array_equal(state.indicators, labels)
        assert np.isfinite(model.log_joint(state, data))
        sizes.add(K)
    assert len(sizes) > 1


def test_the_arm_from_rigid_starts_finds_the_true_chain():
    data, truth = articulated_arm(0)
    trace = bnptree.sample(bnptree.StickFigureModel.paper(), data, draws=60, tune=120, chains=2,
                           seed=4, init="rigid", progress=False)
    from bnptree.core.tree import canonical_form

    best = trace.map_state()
    assert canonical_form(best.parents, best.indicators) == canonical_form(truth.parents,
                                                                           truth.indicators)


def test_fit_starts_from_rigid_groups_on_the_command_line(tmp_path):
    data, _ = articulated_arm(seed=0)
    path = tmp_path / "arm.npz"
    np.savez(path, positions=data.positions)
    r = cli("fit", path, "--init", "rigid", "--draws", "3", "--tune", "3", "--chains", "1",
            "--out", tmp_path / "out", "--no-progress")
    assert r.returncode == 0, r.stderr
    r = cli("fit", path, "--init", "nosuch")
    assert r.returncode != 0 and "Traceback" not in r.stderr and "--init" in r.stderr


def test_a_model_without_rigid_starts_says_so():
    from bnptree.models import GaussianTreeModel

    model = GaussianTreeModel()
    _, data = model.sample_prior(12, 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown init 'rigid'"):
        bnptree.sample(model, data, draws=2, tune=1, chains=1, init="rigid", progress=False)
    with pytest.raises(ValueError, match="init must be one of"):
        bnptree.sample(model, data, draws=2, tune=1, chains=1, init="rigidly", progress=False)


def test_distance_spread_kernel_is_its_oracle():
    """The compiled pair-distance spread against its numpy body, with gaps (pairs sharing
    fewer than two frames: NaN in both) and 3-D trajectories."""
    from bnptree.core import backend
    from bnptree.core.rigidity import _pair_distance_spread_numpy, pair_distance_spread

    rng = np.random.default_rng(4)
    x = rng.normal(size=(9, 12, 3))
    m = rng.random((9, 12)) > 0.3
    m[0] = False
    m[0, 3] = True  # marker 0 seen once: no spread with anyone
    x = np.where(m[..., None], x, 0.0)
    a, b = pair_distance_spread(x, m), _pair_distance_spread_numpy(x, m)
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    assert np.isnan(a[0, 1:]).all() and np.isfinite(a[1:, 1:]).all()
    data, _ = articulated_arm(seed=0)
    with backend.use("numpy"):
        slow = distance_spread(data)
    np.testing.assert_allclose(distance_spread(data), slow, rtol=1e-10, atol=1e-12)
