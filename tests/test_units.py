"""The default model learns its scales and anchor (docs/model.md section 8), so it is
equivariant: the same motion in other units, turned and moved, gives the same chain,
transformed, and the same stick figure."""

from collections import Counter

import numpy as np
import pytest
from shared_data import data_file

import bnptree
from bnptree.core.tree import canonical_form, joint_form
from bnptree.data import articulated_arm, load_hopkins
from bnptree.diagnostics import adjusted_rand_index, purity

UNIT_FREE = bnptree.StickFigureModel()  # the default: learned scales and anchor


UNITS = (0.01, 1.0, 100.0, 1000.0)


def _arm(scale, centre="none"):
    """The arm in other units, turned by 30 degrees and moved; centred as asked, never
    rescaled (the model must handle the units)."""
    data, _ = articulated_arm(seed=0)
    th = np.pi / 6
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    raw = scale * (np.einsum("ab,ifb->ifa", R, data.positions) + np.array([3.0, -7.0]))
    return bnptree.MarkerData.from_raw(raw, centre=centre, scale=1.0, labels=data.labels)


def _chain(data, n=25, model=UNIT_FREE):
    rng = np.random.default_rng(1)
    kernel = model.default_kernel()
    state = model.init_state(data, rng)
    for _ in range(n):
        state, _ = kernel.step(state, model, data, rng)
    return state


def test_a_chain_in_other_units_is_the_same_chain_rescaled():
    ref = _chain(_arm(1.0))
    assert ref.n_nodes > 1
    for scale in (0.01, 1000.0):
        st = _chain(_arm(scale))
        np.testing.assert_array_equal(st.parents, ref.parents)
        np.testing.assert_array_equal(st.indicators, ref.indicators)
        np.testing.assert_allclose(st.lengths / scale, ref.lengths, rtol=1e-6)
        np.testing.assert_allclose(st.T[0] / scale, ref.T[0], rtol=1e-6)
        assert np.isclose(st.omega / scale**2, ref.omega, rtol=1e-6)


def test_a_3d_chain_in_other_units_is_the_same_chain_rescaled():
    """The 3-D model with learned scales and anchor (docs/model.md section 10): the 3-D arm
    turned, moved and in other units gives the same chain, transformed."""
    from bnptree.data import articulated_arm_3d
    from bnptree.models.stick3d.fits import frame_with_axis

    base, _ = articulated_arm_3d(seed=0, n_frames=11)
    turn = frame_with_axis(np.array([1.0, 2.0, 2.0]) / 3.0)
    model = bnptree.StickFigure3DModel.unit_free()

    def chain(scale):
        x = scale * (np.einsum("ab,ifb->ifa", turn, base.positions) + [3.0, -7.0, 2.0])
        return _chain(bnptree.MarkerData(x), n=8, model=model)

    ref = chain(1.0)
    assert ref.n_nodes > 1
    for scale in (0.01, 1000.0):
        st = chain(scale)
        np.testing.assert_array_equal(st.parents, ref.parents)
        np.testing.assert_array_equal(st.indicators, ref.indicators)
        np.testing.assert_allclose(st.lengths / scale, ref.lengths, rtol=1e-6)
        np.testing.assert_allclose(st.T[0] / scale, ref.T[0], rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(st.R, ref.R, atol=1e-6)
        assert np.isclose(st.omega / scale**2, ref.omega, rtol=1e-6)


def _in_units(state, c):
    """The state with every length multiplied by c (precisions by 1 / c^2, scales by c^2)."""
    return state.replace(T=c * state.T, y=c * state.y, s_x=state.s_x / c**2,
                         s_yh=state.s_yh / c**2, s_yv=state.s_yv / c**2, s_T=state.s_T / c**2,
                         omega=c**2 * state.omega, nu=c**2 * state.nu)


def test_log_joints_of_different_k_shift_apart_with_the_units():
    # what map_state's "modal" default rests on (docs/model.md section 8): a stick adds 2F
    # length coordinates (T) and four precisions (1 / length^2), so a change of units by c
    # moves the log joint of a K-stick state by -(2F - 8) K log c plus terms common to all K
    data = _arm(1.0)
    a = _chain(data)
    b = UNIT_FREE.init_state(data, np.random.default_rng(0))  # one stick
    assert a.n_nodes > b.n_nodes
    F = data.n_frames
    gap = UNIT_FREE.log_joint(a, data) - UNIT_FREE.log_joint(b, data)
    for c in (0.01, 1000.0):
        scaled = bnptree.MarkerData(c * data.positions)
        gap_c = (UNIT_FREE.log_joint(_in_units(a, c), scaled)
                 - UNIT_FREE.log_joint(_in_units(b, c), scaled))
        want = -(2 * F - 8) * (a.n_nodes - b.n_nodes) * np.log(c)
        assert gap_c - gap == pytest.approx(want, abs=1e-4), (c, gap_c - gap, want)


def test_the_anchor_starts_at_the_marker_that_moves_least():
    data = _arm(1.0)
    start = UNIT_FREE.init_state(data, np.random.default_rng(0))
    spread = np.sum(np.var(data.positions, axis=1), axis=-1)
    np.testing.assert_allclose(start.T[0], np.broadcast_to(
        data.positions[np.argmin(spread)].mean(0), start.T[0].shape))
    # the paper's model keeps the root at the origin
    paper = bnptree.StickFigureModel.paper().init_state(data, np.random.default_rng(0))
    assert np.all(paper.T[0] == 0)


@pytest.mark.slow
def test_the_arm_in_any_units_gives_the_true_chain():
    # raw positions in other units, turned and moved, neither centred nor rescaled (the
    # pivot stays fixed, so the chain hangs from it); 4 chains
    _, truth = articulated_arm(seed=0)
    true = canonical_form(truth.parents, truth.indicators)
    lengths = {}
    for scale in UNITS:
        data = _arm(scale)
        trace = bnptree.sample(UNIT_FREE, data, draws=100, tune=150, chains=4, seed=1,
                               progress=False)
        trees = Counter(canonical_form(s.parents, s.indicators)
                        for c in range(4) for s in trace.states(c))
        # the most frequent tree over the kept draws is the true chain, in half of them
        (top, n), = trees.most_common(1)
        assert top == true and n >= 0.5 * trace.n_draws * 4, (scale, trees.most_common(3))
        # the MAP draw (highest log joint at the modal K, the same draw at every scale:
        # docs/model.md section 8) segments the markers as the truth does
        best = trace.map_state()
        assert adjusted_rand_index(data.labels, best.indicators) >= 0.95
        on_true = [np.sort(s.lengths[1:]) / scale for c in range(4) for s in trace.states(c)
                   if canonical_form(s.parents, s.indicators) == true]
        lengths[scale] = (np.mean(on_true, axis=0), np.std(on_true, axis=0))
    _assert_lengths_agree(lengths)


def _assert_lengths_agree(lengths):
    """The lengths in the file's units, ``{scale: (mean, sd)}``, agree across scales within
    their posterior sd (the chains are the same up to rounding, which long runs can amplify
    into other draws)."""
    for scale in UNITS:
        (m, sd), (m1, sd1) = lengths[scale], lengths[1.0]
        assert np.all(np.abs(m - m1) <= np.maximum(sd, sd1)), (scale, m, m1, sd1)


@pytest.mark.slow
def test_the_arm_centred_per_frame_in_any_units_gives_the_true_figure():
    # each frame centred (the readers' default), not rescaled; the default model, kernel,
    # start and warm-up (4 chains x (200 + 400) sweeps). Centring per frame moves the
    # arm's pivot in every frame, so nothing in the data says which joint is the root: the
    # figure is compared as sticks and the joints where they meet (joint_form)
    _, truth = articulated_arm(seed=0)
    true = joint_form(truth.parents, truth.indicators)
    groups = [np.flatnonzero(truth.indicators == k)[0] for k in range(1, 5)]
    lengths = {}
    for scale in UNITS:
        data = _arm(scale, centre="frame")
        trace = bnptree.sample(bnptree.StickFigureModel(), data, draws=400, seed=0,
                               progress=False)
        draws = [s for c in range(4) for s in trace.states(c)]
        forms = [joint_form(s.parents, s.indicators) for s in draws]
        (top, n), = Counter(forms).most_common(1)
        assert top == true, (scale, n)
        best = trace.map_state()
        assert adjusted_rand_index(data.labels, best.indicators) >= 0.95
        # each true stick's length in the file's units, over the draws of the true figure
        on = [s.lengths[s.indicators[groups]] * data.scale / scale
              for s, form in zip(draws, forms, strict=True) if form == true]
        lengths[scale] = (np.mean(on, axis=0), np.std(on, axis=0))
    _assert_lengths_agree(lengths)


@pytest.mark.slow
@pytest.mark.parametrize("coordinates", ["pixel", "normalized"])
def test_the_hopkins_arm_in_pixels_and_normalised_coordinates(coordinates):
    # the benchmark's feature tracks as given (each frame centred, not rescaled); the
    # default model, kernel, start and warm-up, 4 chains x (200 + 400) sweeps
    data = load_hopkins(data_file("hopkins155", "arm_truth.mat"), coordinates=coordinates,
                        scale=1.0)
    trace = bnptree.sample(bnptree.StickFigureModel(), data, draws=400, seed=0,
                           progress=False)
    best = trace.map_state()
    assert purity(best.indicators, data.labels) >= 0.9, coordinates
    # at most six sticks in both coordinates (MAP 4 to 6 sticks at seeds 0-5 of this run
    # in each; the normalised coordinates divide x and y by different numbers, so a
    # turning group is not rigid in them and longer runs can find more: docs/model.md
    # section 8)
    assert best.n_nodes <= 6, (coordinates, best.n_nodes)
