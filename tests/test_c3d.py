"""C3D files (optional extra, in the test extra): written with the library's writer, read
back, and damaged."""

import os

import numpy as np
import pytest

from bnptree.data import load, load_bvh, load_c3d, read_bvh, write_c3d
from bnptree.data.c3d_io import read_c3d_points

SHARED = os.path.join(os.path.dirname(__file__), "..", "..", "shared")
WALK = os.path.join(SHARED, "data", "cmu", "35_01.bvh")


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
