"""Turning sticks end for end (flip_node), the chain reversal it enables, and the move
variants built on it (docs/moves.md): deterministic properties that the Geweke tests in
test_structure_moves.py rely on."""

import numpy as np

from bnptree import StickFigureModel, moves
from bnptree.data import articulated_arm
from bnptree.engine.moves.reversal import reverse_chain, reverse_path
from bnptree.models.stick2d import rotate

MODEL = StickFigureModel.paper()


def fitted_positions(state):
    c = state.indicators
    return rotate(state.theta[c], state.y[:, None, :]) + state.T[c]


def test_flip_is_an_involution_that_keeps_every_marker_in_place():
    data, truth = articulated_arm(seed=0)
    flipped = MODEL.flip_node(truth, 2)
    np.testing.assert_allclose(fitted_positions(flipped), fitted_positions(truth), atol=1e-12)
    # the joint moved to the old distal end, the angle turned by pi
    np.testing.assert_allclose(flipped.T[2], MODEL.joint_means(truth)[2], atol=1e-12)
    np.testing.assert_allclose(np.cos(flipped.theta[2]), -np.cos(truth.theta[2]), atol=1e-12)
    back = MODEL.flip_node(flipped, 2)
    for f in ("T", "y"):
        np.testing.assert_allclose(getattr(back, f), getattr(truth, f), atol=1e-12)
    np.testing.assert_allclose(np.exp(1j * back.theta), np.exp(1j * truth.theta), atol=1e-12)
    # local positions keep their prior density (mirrored about l/2), so only the tree terms
    # (the joint and the angles relative to parent and child) change the log joint
    assert np.isfinite(MODEL.log_joint(flipped, data))
    assert MODEL.log_joint(flipped, data) < MODEL.log_joint(truth, data) - 100


def test_reverse_path_reverses_and_is_its_own_inverse():
    p = np.array([-1, 0, 1, 2, 2, 0])  # 1 -> 2 -> {3, 4}; 5 a second root child
    q = reverse_path(p, [1, 2, 3])
    np.testing.assert_array_equal(q, [-1, 2, 3, 0, 2, 0])  # 3 under the root, 4 stays on 2
    np.testing.assert_array_equal(reverse_path(q, [3, 2, 1]), p)


def test_chain_reversal_turns_an_upside_down_arm_the_right_way_up():
    data, truth = articulated_arm(seed=0)
    # the arm grown from its free end: every stick flipped and the chain re-hung
    upside = reverse_chain(MODEL, truth, [1, 2, 3, 4])
    np.testing.assert_array_equal(upside.parents, [-1, 2, 3, 4, 0])
    np.testing.assert_allclose(fitted_positions(upside), fitted_positions(truth), atol=1e-12)
    assert MODEL.log_joint(upside, data) < MODEL.log_joint(truth, data) - 1000
    # the move's map, applied to the reversed path, is the way back (an involution)
    back = reverse_chain(MODEL, upside, [4, 3, 2, 1])
    np.testing.assert_array_equal(back.parents, truth.parents)
    for f in ("T", "y"):
        np.testing.assert_allclose(getattr(back, f), getattr(truth, f), atol=1e-12)
    np.testing.assert_allclose(np.exp(1j * back.theta), np.exp(1j * truth.theta), atol=1e-12)
    # and the move proposes it (r = 4 is the only root child, v = 1 one of four choices)
    # and accepts it: from the upside-down arm, every accepted proposal raises the joint
    rng = np.random.default_rng(0)
    move = moves.ChainReversal()
    state, lp, accepted = upside, MODEL.log_joint(upside, data), 0
    for _ in range(40):
        state, info = move.step(state, MODEL, data, rng)
        accepted += info.counts["reversal"][1]
        assert MODEL.log_joint(state, data) >= lp - 50
        lp = MODEL.log_joint(state, data)
    assert accepted >= 1
    assert lp > MODEL.log_joint(upside, data) + 1000


def test_launch_variants_hold_both_orientations():
    data, truth = articulated_arm(seed=0)
    assert truth.parents[1] == 0 and np.all(truth.parents[[2, 3, 4]] > 0)
    # a root child (here with its child in the same launch): both orientations
    variants = MODEL.launch_variants(truth, data, [1, 2])
    assert len(variants) == 2 and variants[0] is truth
    other = variants[1]
    np.testing.assert_allclose(np.cos(other.theta[[1, 2]]), -np.cos(truth.theta[[1, 2]]),
                               atol=1e-12)
    np.testing.assert_allclose(other.T[1], MODEL.joint_means(truth)[1], atol=1e-12)
    np.testing.assert_array_equal(other.theta[[3, 4]], truth.theta[[3, 4]])
    # deeper sticks have their joint pinned at the parent's end: the fit alone
    variants = MODEL.launch_variants(truth, data, [3, 4])
    assert len(variants) == 1 and variants[0] is truth


def test_shift_and_refit_proposals_are_counted():
    rng = np.random.default_rng(2)
    data, truth = articulated_arm(seed=0)
    sm = moves.SplitMerge(n_proposals=40, shift_probability=0.9)
    _, info = sm.step(truth, MODEL, data, rng)
    assert info.counts["split-merge.shift"][0] > 0
    st = moves.SubtreeMove(n_proposals=10, refit_probability=1.0)
    _, info = st.step(truth, MODEL, data, rng)
    # (proposals for the root child of a chain have no candidate parent and are skipped)
    assert info.counts["subtree.refit"][0] > 0 and info.counts["subtree"][0] == 0


def test_rerooting_hangs_the_same_figure_from_another_joint_and_back():
    from bnptree.core.tree import joint_form
    from bnptree.engine.moves.reroot import reroot, single_child_chain

    data, truth = articulated_arm(seed=0)
    model = StickFigureModel()  # the anchor learned, carried to the new root joint
    truth = truth.replace(omega=1.0, nu=1.0)
    # the arm hung from its middle joint: two branches, the same sticks and joints
    middle = reroot(model, truth, [1, 2], carry=True)
    np.testing.assert_array_equal(middle.parents, [-1, 2, 0, 0, 3])
    assert joint_form(middle.parents, middle.indicators) == joint_form(truth.parents,
                                                                       truth.indicators)
    np.testing.assert_allclose(fitted_positions(middle), fitted_positions(truth), atol=1e-12)
    # (the anchor shifted by the new root child's mean joint less the old one's)
    shift = model.joint_means(truth)[2].mean(axis=0) - truth.T[1].mean(axis=0)
    np.testing.assert_allclose(middle.T[0], truth.T[0] + shift, atol=1e-12)
    # the reversed path is a choice of the reverse move, and the map takes it back
    assert single_child_chain(middle.parents, 2)[:2] == [2, 1]
    back = reroot(model, middle, [2, 1], carry=True)
    for f in ("parents", "T", "y"):
        np.testing.assert_allclose(getattr(back, f), getattr(truth, f), atol=1e-12)
    # an involution on prior draws of every shape, with the reverse choice available
    rng = np.random.default_rng(1)
    anchored = StickFigureModel.paper(growth=3.0, anchor_sd=1.5)
    for _ in range(100):
        s, _ = anchored.sample_prior(6, 2, rng)
        chain = single_child_chain(s.parents, int(rng.choice(np.flatnonzero(s.parents == 0))))
        path = chain[: int(rng.integers(len(chain))) + 1]
        a = reroot(anchored, s, path, carry=True)
        assert single_child_chain(a.parents, path[-1])[: len(path)] == path[::-1]
        b = reroot(anchored, a, path[::-1], carry=True)
        for f in ("parents", "indicators", "T", "y", "s_T"):
            np.testing.assert_allclose(getattr(b, f), getattr(s, f), atol=1e-12)
        np.testing.assert_allclose(np.exp(1j * b.theta), np.exp(1j * s.theta), atol=1e-12)


def test_half_turn_keeps_every_marker_and_the_move_turns_a_backward_stick_back():
    data, truth = articulated_arm(seed=0)
    backward = MODEL.half_turn(truth, 2)  # stick 2 points back from its joint
    np.testing.assert_allclose(fitted_positions(backward), fitted_positions(truth), atol=1e-12)
    np.testing.assert_array_equal(backward.T, truth.T)  # the joint stays
    members = truth.indicators == 2
    np.testing.assert_array_equal(backward.y[members], -truth.y[members])
    back = MODEL.half_turn(backward, 2)  # an involution
    np.testing.assert_allclose(back.y, truth.y, atol=1e-12)
    np.testing.assert_allclose(np.exp(1j * back.theta), np.exp(1j * truth.theta), atol=1e-12)
    # the data term is unchanged; the local positions' prior and stick 3's joint, now far
    # from stick 2's end, are not
    x_term = MODEL.log_lik_data(backward, data) - MODEL.log_lik_data(truth, data)
    assert np.all(x_term[~members] == 0)
    assert MODEL.log_joint(backward, data) < MODEL.log_joint(truth, data) - 1000
    # the move proposes the way back (one node in four per proposal) and accepts it
    state, info = moves.HalfTurn(n_proposals=40).step(backward, MODEL, data,
                                                       np.random.default_rng(0))
    assert info.counts["half-turn"][1] >= 1
    np.testing.assert_allclose(fitted_positions(state), fitted_positions(truth), atol=1e-12)
    np.testing.assert_allclose(state.y, truth.y, atol=1e-12)


def test_3d_half_turn_keeps_every_marker_and_is_an_involution():
    from bnptree import StickFigure3DModel
    from bnptree.data import articulated_arm_3d

    model = StickFigure3DModel.paper()
    data, truth = articulated_arm_3d(seed=0)
    turned = model.half_turn(truth, 3)
    fitted = np.einsum("ifab,ib->ifa", turned.R[turned.indicators], turned.y) + turned.T[
        turned.indicators]
    want = np.einsum("ifab,ib->ifa", truth.R[truth.indicators], truth.y) + truth.T[
        truth.indicators]
    np.testing.assert_allclose(fitted, want, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(turned.R[3]), 1.0)
    np.testing.assert_allclose(turned.R[3][..., :, 0], -truth.R[3][..., :, 0])  # points back
    back = model.half_turn(turned, 3)
    for f in ("R", "y", "T"):
        np.testing.assert_allclose(getattr(back, f), getattr(truth, f), atol=1e-12)
    assert model.log_joint(turned, data) < model.log_joint(truth, data) - 100
