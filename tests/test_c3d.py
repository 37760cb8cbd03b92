"""C3D files (optional extra, in the test extra): written with the library's writer, read
back, and damaged."""


import numpy as np
import pytest
from shared_data import data_file

from bnptree.data import load, load_bvh, load_c3d, read_bvh, write_c3d
from bnptree.data.c3d_io import read_c3d_points

WALK = data_file("cmu", "35_01.bvh")


def walker_3d():
    """3-D virtual markers of the CMU walker (a real recording, as an optical system sees it)."""
    bvh = read_bvh(WALK)
    pos = bvh.positions(np.arange(1, 60, 4))  # (F, J, 3), Y up
    joints = [j for j in range(len(bvh.names)) if bvh.parents[j] >= 0][:20]
    xyz = np.transpose(pos[:, joints], (1, 0, 2))[:, :, [0, 2, 1]]  # lab frame: Z up
    return xyz, [bvh.names[j] for j in joints]


def test_round_trip_keeps_labels_positions_and_gaps(tmp_path):
    xyz, names = walker_3d()
    xyz[3, 2:5] = np.nan  # a gap
    path = tmp_path / "walk.c3d"
    write_c3d(path, xyz, names, rate=30.0)
    back, labels, rate = read_c3d_points(path)
    assert labels == names and rate == 30.0
    np.testing.assert_array_equal(np.isnan(back[..., 0]), np.isnan(xyz[..., 0]))
    ok = ~np.isnan(xyz)
    np.testing.assert_allclose(back[ok], xyz[ok], rtol=1e-6, atol=1e-4)  # float32 on disk
    data = load(str(path))  # dispatch on the extension, default plane x-z
    assert data.names == names and data.frame_rate == 30.0
    assert data.positions.shape == (20, 15, 2)
    assert not data.mask[3, 2:5].any() and data.mask[3, 5:].all()
    raw = load_c3d(path, plane="xz", normalize=False).positions
    np.testing.assert_allclose(raw[~np.isnan(raw)], xyz[..., [0, 2]][~np.isnan(raw)],
                               atol=1e-4)
    side = load_c3d(path, plane="yz", normalize=False).positions
    np.testing.assert_allclose(side[0, 0], xyz[0, 0, [1, 2]], atol=1e-4)


def test_never_observed_markers_are_dropped_or_an_error(tmp_path):
    xyz, names = walker_3d()
    xyz[0] = np.nan
    path = tmp_path / "gap.c3d"
    write_c3d(path, xyz, names)
    with pytest.warns(UserWarning, match=f"dropped 1 marker.*: {names[0]}"):
        data = load_c3d(path)
    assert data.n_markers == 19 and names[0] not in data.names
    with pytest.raises(ValueError, match="marker"):
        load_c3d(path, drop_empty=False)


def test_bad_c3d_files_and_options(tmp_path):
    xyz, names = walker_3d()
    good = tmp_path / "good.c3d"
    write_c3d(good, xyz, names)
    with pytest.raises(ValueError, match="plane"):
        load_c3d(good, plane="xx")
    bad = tmp_path / "junk.c3d"
    bad.write_bytes(b"\x00" * 100)
    with pytest.raises(ValueError, match="C3D"):
        load(str(bad))
    truncated = tmp_path / "cut.c3d"
    truncated.write_bytes(good.read_bytes()[:600])
    with pytest.raises(ValueError):
        load(str(truncated))
    with pytest.raises(ValueError, match="shape"):
        write_c3d(tmp_path / "x.c3d", np.zeros((3, 4, 2)))
    # the BVH reader's markers are 2-D; a 3-D array is what C3D holds
    assert load_bvh(WALK, normalize=False).positions.shape[-1] == 2


REAL = data_file("walks", "cmu_07_01.c3d")


def test_ezc3d_and_the_c3d_package_read_the_real_recording_alike():
    a = read_c3d_points(REAL, backend="ezc3d")
    b = read_c3d_points(REAL, backend="c3d")
    assert a[0].shape == b[0].shape == (41, 316, 3)
    np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-3, equal_nan=True)
    assert a[1] == b[1] and a[2] == b[2] == 120.0
    assert load_c3d(REAL).units == "mm"
    with pytest.raises(ValueError, match="backend"):
        load_c3d(REAL, backend="vicon")


def _plug_in_gait_like(path):
    """A C3D file whose points are 3 markers and 3 model outputs, as Plug-in Gait writes
    them: the outputs' labels listed under POINT:ANGLES, POINT:FORCES and POINT:POWERS."""
    import ezc3d

    c = ezc3d.c3d()
    labels = ["LASI", "LKneeAngles", "RASI", "LHipForce", "LTOE", "LAnklePower"]
    c["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c.add_parameter("POINT", "ANGLES", ["LKneeAngles"])
    c.add_parameter("POINT", "FORCES", ["LHipForce"])
    c.add_parameter("POINT", "POWERS", ["LAnklePower"])
    rng = np.random.default_rng(0)
    pts = np.ones((4, 6, 8))
    pts[:3] = rng.normal(size=(3, 6, 8)) * 100 + 500
    c["data"]["points"] = pts
    c.write(str(path))
    return labels


@pytest.mark.parametrize("backend", ["ezc3d", "c3d"])
def test_model_outputs_stored_as_points_are_left_out(tmp_path, backend):
    path = tmp_path / "pig.c3d"
    labels = _plug_in_gait_like(path)
    data = load_c3d(path, plane="xz", n_frames=None, backend=backend)
    assert data.names == ["LASI", "RASI", "LTOE"]
    kept = load_c3d(path, plane="xz", n_frames=None, backend=backend, outputs=True)
    assert kept.names == labels
    # the markers kept are the file's markers, not shifted rows
    raw = load_c3d(path, plane="xz", n_frames=None, backend=backend, normalize=False)
    full = load_c3d(path, plane="xz", n_frames=None, backend=backend, normalize=False,
                    outputs=True)
    np.testing.assert_allclose(raw.positions, full.positions[[0, 2, 4]], rtol=1e-6)
