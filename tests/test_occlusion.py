"""The occluding bar (paper section 4, Figs. 5 and 9)."""

import numpy as np
import pytest

from bnptree import StickFigureModel, default_kernel
from bnptree.data import articulated_arm, bar_edges, bar_mask, occlude


def test_bar_hides_exactly_the_markers_behind_it_and_moves_left_to_right():
    data, _ = articulated_arm(seed=0)
    edges = bar_edges(data, width=0.2)
    assert np.all(np.diff(edges[:, 0]) > 0)  # left to right
    np.testing.assert_allclose(edges[:, 1] - edges[:, 0], edges[0, 1] - edges[0, 0])
    mask = bar_mask(data, width=0.2)
    x = data.to_original(data.positions)[..., 0]
    inside = (x >= edges[:, 0]) & (x <= edges[:, 1])
    np.testing.assert_array_equal(mask, ~inside)
    assert mask[:, 0].all() and mask[:, -1].all()  # enters and leaves outside the data
    assert 0.02 < (~mask).mean() < 0.4
    occluded = occlude(data, width=0.2)
    np.testing.assert_array_equal(occluded.mask, mask)
    np.testing.assert_array_equal(occluded.positions[mask], data.positions[mask])
    # a faster bar hides fewer entries
    assert (~bar_mask(data, width=0.2, speed=0.1)).sum() < (~mask).sum()


def test_bad_bar_options_are_rejected():
    data, _ = articulated_arm(seed=0)
    for width in (0.0, 1.0, -0.5):
        with pytest.raises(ValueError, match="width"):
            bar_edges(data, width=width)
    with pytest.raises(ValueError, match="speed"):
        bar_edges(data, speed=0.0)


@pytest.mark.parametrize("missing", ["marginalize", "impute"])
def test_both_missing_modes_run_on_the_occluded_arm(missing):
    data, truth = articulated_arm(seed=0)
    occluded = occlude(data, width=0.2)
    model = StickFigureModel.paper(missing=missing)
    rng = np.random.default_rng(0)
    state = model.init_state(occluded, rng, "single")
    kernel = default_kernel(model)
    for _ in range(5):
        state, _ = kernel.step(state, model, occluded, rng)
    assert np.isfinite(model.log_joint(state, occluded))
    if missing == "impute":
        assert state.x_missing is not None
        assert state.x_missing.shape == occluded.positions.shape
        assert np.isfinite(state.x_missing[~occluded.mask]).all()
