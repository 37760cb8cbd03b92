"""MarkerData: validation with messages naming the marker or frame, units round trip."""

import numpy as np
import pytest

from bnptree import MarkerData


def test_round_trip_to_original_units():
    rng = np.random.default_rng(0)
    raw = rng.normal(size=(6, 4, 2)) * 50 + 300
    raw[2, 1] = np.nan
    data = MarkerData.from_raw(raw)
    assert np.allclose(data.to_original(data.positions), raw, equal_nan=True)
    assert np.allclose(data.to_model(raw), data.positions, equal_nan=True)
    # centred per frame, unit RMS radius
    assert np.allclose(np.nanmean(data.positions, axis=0), 0, atol=1e-12)
    assert np.sqrt(np.nanmean(np.sum(data.positions**2, -1))) == pytest.approx(1.0)
    assert data.mask.sum() == 23 and data.has_missing
    assert data.n_observed[2] == 3
    d2 = MarkerData.from_raw(raw, centre=False, scale=10.0)
    assert np.allclose(d2.positions * 10, raw, equal_nan=True)


def test_metadata_is_kept():
    x = np.zeros((3, 2, 2))
    d = MarkerData(x, names=["a", "b", "c"], frame_rate=30, labels=[1, 1, 2])
    assert d.names == ["a", "b", "c"] and d.frame_rate == 30.0
    np.testing.assert_array_equal(d.labels, [1, 1, 2])
    d2 = d.with_positions(np.ones((3, 2, 2)))
    assert d2.names == d.names and np.all(d2.positions == 1)
    d3 = d.with_mask(np.array([[True, False], [True, True], [True, True]]))
    assert np.isnan(d3.positions[0, 1]).all() and d3.has_missing


def test_new_positions_keep_the_mask_and_match_fresh_data():
    x = np.arange(24.0).reshape(3, 4, 2)
    x[1, 2] = np.nan
    d = MarkerData(x, names=["a", "b", "c"], labels=[1, 1, 2])
    y = np.random.default_rng(0).normal(size=(3, 4, 2))
    new, fresh = d.with_positions(y), MarkerData(np.where(d.mask[..., None], y, np.nan))
    for f in ("positions", "mask", "filled", "n_observed", "mask_float", "n_observed_float"):
        np.testing.assert_array_equal(getattr(new, f), getattr(fresh, f))
        assert not getattr(new, f).flags.writeable
    assert new.names == d.names and np.all(np.isnan(new.positions[1, 2]))
    with pytest.raises(ValueError, match="finite where the data are observed"):
        d.with_positions(np.where(np.arange(4)[None, :, None] == 0, np.nan, y))
    with pytest.raises(ValueError, match="shape"):
        d.with_positions(y[:2])


@pytest.mark.parametrize("positions, message", [
    (np.zeros((3, 4)), "shape"),
    (np.zeros((3, 4, 4)), "shape"),
    (np.zeros((0, 4, 2)), "no markers"),
    (np.zeros((3, 1, 2)), "at least 2 frames"),
])
def test_bad_shapes_raise(positions, message):
    with pytest.raises(ValueError, match=message):
        MarkerData(positions)


def test_bad_values_name_the_marker_and_frame():
    x = np.zeros((4, 5, 2))
    x[2, 3, 1] = np.inf
    with pytest.raises(ValueError, match="marker 2, frame 3: position is infinite"):
        MarkerData(x)
    x = np.zeros((4, 5, 2))
    x[1, 4, 0] = np.nan
    with pytest.raises(ValueError, match="marker 1, frame 4: only some coordinates"):
        MarkerData(x)
    x = np.zeros((4, 5, 2))
    x[3] = np.nan
    with pytest.raises(ValueError, match="marker 3 is never observed"):
        MarkerData(x)
    x = np.zeros((4, 5, 2))
    x[:, 2] = np.nan
    with pytest.raises(ValueError, match="frame 2 has no observed marker"):
        MarkerData.from_raw(x)


def test_bad_metadata_raises():
    x = np.zeros((3, 2, 2))
    with pytest.raises(ValueError, match="names"):
        MarkerData(x, names=["a"])
    with pytest.raises(ValueError, match="labels"):
        MarkerData(x, labels=[1, 2])
    with pytest.raises(ValueError, match="frame_rate"):
        MarkerData(x, frame_rate=-1)
    with pytest.raises(ValueError, match="scale"):
        MarkerData(x, scale=0)
    with pytest.raises(ValueError, match="scale"):
        MarkerData.from_raw(x, scale="big")


def test_three_dimensional_data_are_kept_and_the_2d_model_rejects_them():
    from bnptree import StickFigureModel

    raw = np.random.default_rng(0).normal(size=(4, 5, 3)) * 10
    data = MarkerData.from_raw(raw)
    assert data.n_dims == 3 and data.coordinate_dim == "xyz"
    assert data.offset.shape == (5, 3)
    np.testing.assert_allclose(data.to_original(data.positions), raw)
    assert MarkerData(np.zeros((3, 2, 2))).coordinate_dim == "xy"
    with pytest.raises(ValueError, match="2-D stick-figure model needs 2-D marker data"):
        StickFigureModel().init_state(data, np.random.default_rng(0))


def test_global_centring_keeps_fixed_points_fixed():
    rng = np.random.default_rng(1)
    raw = rng.normal(size=(5, 6, 2)) + np.array([100.0, -50.0])
    raw[0] = [100.0, -50.0]  # a marker that never moves
    g = MarkerData.from_raw(raw, centre="global", scale=1.0)
    np.testing.assert_allclose(g.positions[0], g.positions[0, :1].repeat(6, axis=0))
    np.testing.assert_allclose(g.offset, np.broadcast_to(raw.mean(axis=(0, 1)), (6, 2)))
    np.testing.assert_allclose(g.to_original(g.positions), raw)
    f = MarkerData.from_raw(raw)  # per frame, scaled to radius 1 (the default)
    np.testing.assert_allclose(f.positions.mean(axis=0), 0.0, atol=1e-12)
    none = MarkerData.from_raw(raw, centre="none", scale=1.0)
    np.testing.assert_allclose(none.positions, raw)


def test_errors_name_the_marker_by_its_name():
    x = np.zeros((3, 4, 2))
    x[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"marker 1 \('elbow'\), frame 2: only some"):
        MarkerData(x, names=["hip", "elbow", "hand"])
    x = np.zeros((3, 4, 2))
    x[2] = np.nan
    with pytest.raises(ValueError, match=r"marker 2 \('hand'\) is never observed"):
        MarkerData.from_raw(x, names=["hip", "elbow", "hand"])


def test_csv_errors_give_the_line_and_the_marker(tmp_path):
    from bnptree.data import load_csv

    path = tmp_path / "bad.csv"
    path.write_text("marker,frame,x,y\nhip,0,0,0\nhip,1,1,\nknee,0,2,2\nknee,1,3,3\n")
    with pytest.raises(ValueError, match=r"line 3: marker 'hip', frame 1: x and y must"):
        load_csv(str(path))
