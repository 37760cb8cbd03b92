"""Optical recordings of people walking, read from ../shared/data/walks: TRC and C3D with
frame selection, label clean-up, sparse markers and the side view found from the data."""

import warnings

import numpy as np
import pytest
from in_process import bnptree as cli
from shared_data import data_file

from bnptree import StickFigureModel, sample
from bnptree.data import load, load_c3d, load_trc, read_trc
from bnptree.data.recording import up_axis, view_matrix
from bnptree.diagnostics import BODY_PARTS, LIMBS, body_parts, label_scores

TRC = data_file("walks", "opensim_markers_walk.trc")
C3D = data_file("walks", "cmu_07_01.c3d")


def test_the_opensim_trc_parses_and_is_seen_from_the_side():
    xyz, names, meta = read_trc(TRC)
    assert xyz.shape == (41, 238, 3) and meta["Units"] == "mm" and meta["DataRate"] == "100.0"
    assert names[:3] == ["R.Shoulder", "L.Shoulder", "R.Clavicle"]
    assert up_axis(xyz) == 1  # Y up, as OpenSim writes it
    P = view_matrix(xyz, "side")
    assert abs(P[0, 0]) > 0.99 and P[1, 1] == 1.0  # across the walk along x, y up
    data = load(TRC)
    assert data.positions.shape == (41, 35, 2) and data.units == "mm"
    assert data.frame_rate == 100.0 and data.names == names
    raw = load_trc(TRC, n_frames=None, normalize=False).positions
    np.testing.assert_allclose(raw[..., 1], xyz[..., 1])  # the vertical is y
    assert load_trc(TRC, view="3d", normalize=False).positions.shape == (41, 35, 3)
    front = view_matrix(xyz, "front")
    assert abs(front[0] @ P[0]) < 1e-12 and abs(front[0, 2]) > 0.99  # along the walk
    np.testing.assert_array_equal(front[1], P[1])


def test_the_cmu_c3d_loads_markers_without_prefixes_from_the_side():
    data = load(C3D)
    assert data.positions.shape == (41, 35, 2) and data.frame_rate == 120.0
    assert "LFIN" in data.names and not any(":" in n for n in data.names)
    raw = load_c3d(C3D, n_frames=None, normalize=False, view="3d").positions  # Z up, along X
    assert up_axis(raw) == 2
    side = load_c3d(C3D, n_frames=None, normalize=False).positions
    np.testing.assert_allclose(side[..., 1], raw[..., 2])
    assert np.corrcoef(side[..., 0].ravel(), raw[..., 0].ravel())[0, 1] ** 2 > 0.99
    few = load_c3d(C3D, start=10, stop=100, n_frames=5, normalize=False, view="3d")
    np.testing.assert_allclose(few.positions[:, 0], raw[:, 10])


def test_a_treadmill_walk_is_seen_across_the_body(tmp_path):
    # the same walk with the travel removed: the side view must still look across the body
    xyz, names, _ = read_trc(TRC)
    centre = np.nanmean(xyz, axis=0, keepdims=True)
    still = xyz - centre * np.array([1, 0, 1])
    P = view_matrix(still, "side")
    assert abs(P[0, 0]) > 0.9, P


def _write_trc(path, xyz, names, rows=None):
    I, F, _ = xyz.shape
    lines = ["PathFileType\t4\t(X/Y/Z)\tx.trc",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
             f"100\t100\t{F}\t{I}\tmm",
             "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
             "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(I) for a in "XYZ"), ""]
    for f in range(F if rows is None else rows):
        cells = ["" if np.isnan(v) else f"{v:.3f}" for v in xyz[:, f].ravel()]
        lines.append(f"{f + 1}\t{f / 100:.3f}\t" + "\t".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_gaps_sparse_markers_and_bad_trc_files(tmp_path):
    rng = np.random.default_rng(0)
    xyz = rng.normal(size=(4, 10, 3)) * [100, 800, 100] + [0, 900, 0]
    xyz[1, 3] = np.nan  # a gap: empty cells
    xyz[2, :8] = np.nan  # observed in 2 of 10 frames
    path = _write_trc(tmp_path / "gaps.trc", xyz, ["a", "b", "c", "d"])
    with pytest.warns(UserWarning, match="dropped 1 marker.*: c"):
        data = load_trc(path, n_frames=None)
    assert data.names == ["a", "b", "d"] and not data.mask[1, 3]
    with pytest.raises(ValueError, match="truncated"):
        load_trc(_write_trc(tmp_path / "cut.trc", xyz, list("abcd"), rows=6))
    (tmp_path / "junk.trc").write_text("hello\n")
    with pytest.raises(ValueError, match="not a TRC file"):
        load(str(tmp_path / "junk.trc"))
    none = xyz.copy()
    none[:] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="no marker is observed"):
            load_trc(_write_trc(tmp_path / "empty.trc", none, list("abcd")))
    with pytest.raises(ValueError, match="at least 2 frames"):
        load_trc(_write_trc(tmp_path / "one.trc", xyz[:, :1], list("abcd")))
    flat = xyz.copy()
    flat[..., 2] = 0.0
    flat[..., 0] = 0.0  # every marker on the vertical line: the side view collapses
    with pytest.raises(ValueError, match="one line"):
        load_trc(_write_trc(tmp_path / "line.trc", flat, list("abcd")), n_frames=None)


@pytest.mark.parametrize("path", [TRC, C3D])
def test_bnptree_fit_reads_each_walk_with_no_options(path, tmp_path):
    out = tmp_path / "fit"
    r = cli("fit", path, "--draws", "2", "--tune", "0", "--chains", "1", "--out", out,
            "--no-progress")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "MarkerData(I=41, F=35, D=2" in r.stdout
    assert (out / "summary.txt").exists()


def test_view_none_keeps_3d_like_view_3d():
    from bnptree.data import load_bvh

    bvh = data_file("cmu", "35_01.bvh")
    a, b = load_bvh(bvh, view=None), load_bvh(bvh, view="3d")
    assert a.n_dims == 3 and np.array_equal(a.positions, b.positions)
    for path in (TRC, C3D):
        assert np.array_equal(load(path, view=None).positions, load(path, view="3d").positions)


@pytest.mark.slow
def test_the_cmu_walk_gives_every_limb_a_stick_of_its_own():
    """The walker (examples/walker.py; docs/data.md): the side view of the positions as
    recorded (each frame centred, not rescaled) under the default model's learned scales
    and anchor, 4 chains x (300 + 200) sweeps from one stick. The chains settle in
    different trees (docs/data.md), each with or without a given limb's own stick, so a
    limb's share of the draws moves in quarters from seed to seed: every limb has a stick
    holding only its markers in at least half of the draws and the four limbs together in
    at least 80% of them, and no limb shares a stick with another in 90% of the draws."""
    data = load(C3D, scale=1)
    trace = sample(StickFigureModel(), data, draws=200, tune=300, chains=4, seed=1,
                   progress=False)
    _assert_limbs(trace, data, own=0.5, together=0.8, shared=0.9)


def _assert_limbs(trace, data, own, together, shared):
    """Every limb has a stick of its own in at least ``own`` of the draws, the four in
    ``together`` on average, and none shares a stick with another in ``shared`` of them."""
    scores = label_scores(trace, body_parts(data.names), BODY_PARTS, exclusive=LIMBS)
    assert np.mean([scores.own_stick[limb] for limb in LIMBS]) >= together, scores.summary()
    for limb in LIMBS:
        assert scores.own_stick[limb] >= own, scores.summary()
        assert scores.shared[limb] < shared, scores.summary()


@pytest.mark.slow
def test_the_cmu_walk_in_3d_gives_every_limb_a_stick_of_its_own():
    """The 3-D walk (examples/walker3d.py; docs/model.md section 10): the default 3-D
    model, start and warm-up, 4 chains x (150 + 150) sweeps at the example's seed. Every
    limb has a stick holding only its own markers in at least 90% of the draws and no limb
    shares a stick with another in 90% of them. (Over seeds 1-8 this holds at six; at the
    other two a chain that merged the right arm with another limb during the warm-up stays
    so, and the right arm has its own stick in 75% of the draws.)"""
    from bnptree import StickFigure3DModel

    data = load(C3D, n_frames=35, view="3d")
    trace = sample(StickFigure3DModel(), data, draws=150, tune=150, chains=4, seed=1,
                   progress=False)
    _assert_limbs(trace, data, own=0.9, together=0.9, shared=0.9)
