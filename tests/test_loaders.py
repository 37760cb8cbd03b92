"""Readers: the real Hopkins 155 file from ../shared/data, CSV and NPZ, and bad files."""


import numpy as np
import pytest
from shared_data import data_file

from bnptree.data import load, load_csv, load_hopkins, load_npz

HOPKINS = data_file("hopkins155", "arm_truth.mat")


def test_hopkins_arm_reads_tracks_and_groups():
    data = load(HOPKINS)
    assert data.positions.shape == (77, 30, 2)
    assert not data.has_missing
    np.testing.assert_array_equal(np.bincount(data.labels)[1:], [45, 32])
    # model units: centred per frame, unit RMS radius; the units map back to pixels
    assert np.allclose(data.positions.mean(axis=0), 0, atol=1e-9)
    pix = data.to_original(data.positions)
    from scipy.io import loadmat

    mat = loadmat(HOPKINS)
    np.testing.assert_allclose(pix[..., 0], mat["y"][0] / mat["y"][2], atol=1e-9)
    np.testing.assert_allclose(pix[..., 1], -mat["y"][1] / mat["y"][2], atol=1e-9)
    raw = load_hopkins(HOPKINS, coordinates="normalized", flip_y=False, normalize=False)
    np.testing.assert_allclose(raw.positions[..., 0], mat["x"][0] / mat["x"][2])


def test_bad_hopkins_files(tmp_path):
    bad = tmp_path / "broken_truth.mat"
    bad.write_bytes(open(HOPKINS, "rb").read()[:200])
    with pytest.raises(ValueError, match="MATLAB"):
        load(str(bad))
    from scipy.io import savemat

    other = tmp_path / "other.mat"
    savemat(str(other), {"z": np.zeros(3)})
    with pytest.raises(ValueError, match="'y'"):
        load(str(other))
    with pytest.raises(ValueError, match="coordinates"):
        load_hopkins(HOPKINS, coordinates="metres")


def test_csv_round_trip_with_gaps(tmp_path):
    path = tmp_path / "m.csv"
    rng = np.random.default_rng(0)
    x = rng.normal(size=(3, 4, 2))
    lines = ["marker,frame,x,y"]
    for i, name in enumerate(["hip", "knee", "toe"]):
        for f in range(4):
            if (i, f) == (2, 1):
                continue  # unobserved
            lines.append(f"{name},{f},{float(x[i, f, 0])!r},{float(x[i, f, 1])!r}")
    path.write_text("\n".join(lines) + "\n")
    data = load(str(path), normalize=False)
    assert data.names == ["hip", "knee", "toe"]
    assert np.isnan(data.positions[2, 1]).all() and data.mask.sum() == 11
    np.testing.assert_allclose(data.positions[data.mask], x[data.mask])


@pytest.mark.parametrize("text, message", [
    ("a,b,c\n1,2,3\n", "columns"),
    ("marker,frame,x,y\n", "no rows"),
    ("marker,frame,x,y\nm,zero,1,2\n", "line 2"),
    ("marker,frame,x,y\nm,0,1,2\nm,0,3,4\n", "appears twice"),
    ("marker,frame,x,y\nm,0,1,2\n", "at least 2 frames"),
])
def test_bad_csv(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_csv(str(path))


def test_npz_round_trip_and_errors(tmp_path):
    x = np.random.default_rng(1).normal(size=(4, 5, 2))
    path = tmp_path / "m.npz"
    np.savez(path, positions=x, labels=np.array([1, 1, 2, 2]), frame_rate=30.0)
    data = load_npz(str(path))
    np.testing.assert_allclose(data.to_original(data.positions), x)
    assert data.frame_rate == 30.0 and list(data.labels) == [1, 1, 2, 2]
    np.savez(tmp_path / "two.npz", a=x, b=x)
    with pytest.raises(ValueError, match="positions"):
        load(str(tmp_path / "two.npz"))
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="npz"):
        load(str(tmp_path / "junk.npz"))


def test_dispatch_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load(str(tmp_path / "missing.csv"))
    q = tmp_path / "data.txt"
    q.write_text("1 2 3")
    with pytest.raises(ValueError, match="extension"):
        load(str(q))
    with pytest.raises(ValueError, match="unknown format"):
        load(str(q), format="xlsx")


def test_the_format_registry_lists_every_reader_and_checks_options(tmp_path):
    from bnptree.data import format_of, formats

    assert set(formats()) == {"bvh", "c3d", "csv", "hopkins", "npz", "trc"}
    assert format_of("walk.BVH").name == "bvh" and format_of("x.mat").name == "hopkins"
    assert "normalize" in formats()["csv"].options()
    path = tmp_path / "arm.csv"
    path.write_text("marker,frame,x,y\na,0,0,0\na,1,1,1\nb,0,2,2\nb,1,3,3\n")
    # an option the reader does not take: the message lists the format's options
    with pytest.raises(ValueError, match="format 'csv' has no option 'plane'; its options: "
                                         "normalize, frame_rate, centre, scale"):
        load(str(path), plane="xz")
    # every reader takes the normalisation's options (a number or "auto" for the scale)
    assert load(str(path), scale=2.0, centre="global").scale == 2.0
    assert load(str(path), scale="auto").scale > 0
    with pytest.raises(ValueError, match="centre must be 'global', 'frame' or 'none'"):
        load(str(path), centre="middle")
    # an option of the wrong type
    with pytest.raises(ValueError, match="option .normalize. takes true or false"):
        load(str(path), normalize="no")
    with pytest.raises(ValueError, match="is a folder"):
        load(str(tmp_path))
    with pytest.raises(ValueError, match="unknown format 'tsv'"):
        load(str(path), format="tsv")
    with pytest.raises(ValueError, match="cannot tell the format"):
        format_of(tmp_path / "walk.xyz")


def test_a_new_format_is_one_decorated_function(tmp_path):
    from bnptree.data import formats, reader
    from bnptree.data.loaders import finish
    from bnptree.data.registry import _FORMATS

    @reader("test-tsv", (".tsv",), "tab-separated test data")
    def load_tsv(path, normalize: bool = True):
        raw = np.loadtxt(path).reshape(2, 2, 2)
        return finish(raw, normalize)

    try:
        path = tmp_path / "walk.tsv"
        path.write_text("0 0 1 1\n2 2 3 3\n")
        assert formats()["test-tsv"].summary == "tab-separated test data"
        data = load(str(path), normalize=False)
        np.testing.assert_array_equal(data.positions[1, 1], [3, 3])
        with pytest.raises(ValueError, match="already read by format 'test-tsv'"):
            reader("other", (".tsv",))(load_tsv)
    finally:
        _FORMATS.pop("test-tsv")
