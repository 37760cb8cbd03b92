"""The articulated arm (paper section 4): the data set, and recovery with the tree held at
the truth by the parameter moves alone."""

import numpy as np
import pytest

from bnptree import MarkerData, StickFigureModel, StickState, moves
from bnptree.data import articulated_arm
from bnptree.models.stick2d.fits import fit_sticks

PARAMETER_SWEEP = [moves.LocalPositions(), moves.Translations(), moves.Rotations(),
                   moves.NoisePrecisions(), moves.VerticalPrecisions(),
                   moves.JointPrecisions(), moves.LengthPrecisions()]


def test_arm_matches_the_papers_set():
    data, truth = articulated_arm(seed=0)
    assert isinstance(data, MarkerData) and isinstance(truth, StickState)
    assert data.positions.shape == (32, 33, 2)
    np.testing.assert_array_equal(truth.parents, [-1, 0, 1, 2, 3])  # a chain of 4 sticks
    np.testing.assert_array_equal(np.bincount(truth.indicators), [0, 8, 8, 8, 8])
    np.testing.assert_array_equal(data.labels, truth.indicators)
    # fixed pivot, joints at the parents' distal ends, arm folds (the bend peaks mid-way)
    assert np.all(truth.T[1] == 0)
    ends = StickFigureModel.joint_means(truth)
    np.testing.assert_allclose(truth.T[2:], ends[1:-1], atol=1e-12)
    rel = np.diff(truth.theta[1:], axis=0)
    assert rel[:, 16].min() > 2.0 and np.abs(rel[:, [0, -1]]).max() < 1e-9
    assert np.all(np.diff(truth.theta[1]) > 0)  # counter-clockwise
    # same seed, same data; other seed, other noise
    again, _ = articulated_arm(seed=0)
    np.testing.assert_array_equal(again.positions, data.positions)
    other, _ = articulated_arm(seed=1)
    assert not np.allclose(other.positions, data.positions)
    assert np.isfinite(StickFigureModel.paper().log_joint(truth, data))


def test_rigid_fit_is_close_to_the_truth():
    data, truth = articulated_arm(seed=0)
    fit = fit_sticks(StickFigureModel.paper(), data, truth.parents, truth.indicators)
    np.testing.assert_allclose(fit.lengths, truth.lengths, atol=0.08)
    err = np.angle(np.exp(1j * (fit.theta - truth.theta)))
    assert np.median(np.abs(err[1:])) < 0.15


@pytest.mark.slow
def test_parameter_moves_recover_lengths_and_angles_with_the_tree_fixed():
    data, truth = articulated_arm(seed=0)
    model = StickFigureModel.paper()
    state = fit_sticks(model, data, truth.parents, truth.indicators)
    rng = np.random.default_rng(0)
    lengths, angles = [], []
    prop = acc = 0
    for sweep in range(1500):
        for mv in PARAMETER_SWEEP:
            state, info = mv.step(state, model, data, rng)
            if mv.name == "rotations":
                p, a = info.counts["rotations"]
                prop, acc = prop + p, acc + a
        if sweep >= 300:
            lengths.append(state.lengths[1:])
            angles.append(state.theta[1:])
    lengths, angles = np.array(lengths), np.array(angles)
    z_len = (lengths.mean(0) - truth.lengths[1:]) / lengths.std(0)
    assert np.all(np.abs(z_len) < 3), z_len
    d = np.angle(np.exp(1j * (angles - truth.theta[1:])))
    z_ang = d.mean(0) / d.std(0)
    assert np.all(np.abs(z_ang) < 4), np.abs(z_ang).max()
    assert acc / prop > 0.9  # the I0 correction rarely rejects on the arm
    np.testing.assert_array_equal(state.parents, truth.parents)


@pytest.mark.slow
def test_default_kernel_recovers_the_arm_from_a_single_stick():
    """Recovery: 4 chains from the single-node start, default kernel."""
    from bnptree import sample
    from bnptree.core.tree import canonical_form
    from bnptree.diagnostics import adjusted_rand_index

    data, truth = articulated_arm(seed=0)
    trace = sample(StickFigureModel.paper(), data, draws=150, tune=300, chains=4, seed=0,
                   progress=False)
    k = np.asarray(trace.posterior["n_sticks"]).ravel()
    assert np.bincount(k).argmax() == 4  # posterior mode of the number of sticks
    best = trace.map_state()
    assert adjusted_rand_index(truth.indicators, best.indicators) >= 0.9
    # the tree is the true chain: pivot -> 1 -> 2 -> 3 -> 4 (labels may differ)
    assert canonical_form(best.parents, best.indicators) == canonical_form(
        truth.parents, truth.indicators)


def _three_stick_trap(data, rng):
    """The arm's local mode: a three-stick chain holding [8 + 2][6 + 7][1 + 8] markers of
    the four true sticks, its parameters settled by 30 parameter sweeps."""
    from bnptree import parameter_kernel

    order = np.argsort(data.labels, kind="stable")
    ind = np.empty(data.labels.size, dtype=np.int64)
    ind[order[:10]], ind[order[10:23]], ind[order[23:]] = 1, 2, 3
    state = fit_sticks(StickFigureModel.paper(), data, np.array([-1, 0, 1, 2]), ind)
    kernel = parameter_kernel(StickFigureModel.paper())
    for _ in range(30):
        state, _ = kernel.step(state, StickFigureModel.paper(), data, rng)
    return state


def test_neighbour_split_merge_proposes_the_way_out_of_the_three_stick_trap():
    # splitting the trap's middle stick helps only if the boundary with its neighbour moves
    # at the same time: split proposals that re-partition three nodes reach four sticks
    # with the log joint (y integrated out) about 200 higher; the two-node split of the
    # same two markers with as many scans gets no better than the trap
    model = StickFigureModel.paper()
    data, _ = articulated_arm(seed=0)
    state = _three_stick_trap(data, np.random.default_rng(1))
    target = model.log_joint_marginal
    lp0 = target(state, data)
    middle = np.flatnonzero(state.indicators == 2)
    i = int(middle[data.labels[middle] == 2][0])  # on true stick 2
    j = int(middle[data.labels[middle] == 3][0])  # on true stick 3
    w = 1  # the middle stick's parent, holding two markers of true stick 2
    l = int(np.flatnonzero(state.indicators == w)[0])
    rng = np.random.default_rng(0)
    three, pair = moves.NeighbourSplitMerge(n_scans=10), moves.SplitMerge(n_scans=10)
    gain3, log_acc = [], []
    for _ in range(20):
        proposal, log_ratio = three._split(state, model, data, rng, i, j, w, l)
        gain3.append(target(proposal, data) - lp0)
        log_acc.append(gain3[-1] + log_ratio)
    gain2 = [target(pair._split(state, model, data, rng, i, j)[0], data) - lp0
             for _ in range(12)]
    assert max(gain3) > 100, (gain3, gain2)
    assert max(gain2) < max(gain3) - 100, (gain3, gain2)
    # and they are accepted: with the launch refinement (sticks turned to their best common
    # rotation) and the length's Laplace proposal, 3 of these 20 have log acceptance > 0
    assert max(log_acc) > 0, log_acc
