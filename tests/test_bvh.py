"""The BVH reader on the CMU walker (subject 35, trial 01) and on damaged files."""


import numpy as np
import pytest
from shared_data import data_file

from bnptree.data import load, load_bvh, read_bvh
from bnptree.data.bvh import virtual_markers

WALK = data_file("cmu", "35_01.bvh")


def test_hierarchy_and_motion_of_the_cmu_walker():
    bvh = read_bvh(WALK)
    assert bvh.names[0] == "Hips" and bvh.parents[0] == -1
    assert sum(n.endswith("_end") for n in bvh.names) == 7  # 31 joints + 7 end sites
    assert len(bvh.names) == 38
    assert bvh.motion.shape == (359, 96)  # 6 root channels + 30 joints x 3
    assert bvh.frame_time == pytest.approx(1 / 120, rel=1e-3)


def test_forward_kinematics_keeps_every_bone_length_over_the_frames():
    bvh = read_bvh(WALK)
    pos = bvh.positions()  # (F, J, 3)
    child = np.flatnonzero(bvh.parents >= 0)
    lengths = np.linalg.norm(pos[:, child] - pos[:, bvh.parents[child]], axis=-1)
    np.testing.assert_allclose(lengths, np.linalg.norm(bvh.offsets[child], axis=1)[None]
                               * np.ones((bvh.n_frames, 1)), atol=1e-9)
    # a walk: the root travels, the head stays above the hips, the feet near the floor
    j = {n: k for k, n in enumerate(bvh.names)}
    assert np.linalg.norm(pos[-1, 0, [0, 2]] - pos[0, 0, [0, 2]]) > 30
    assert np.all(pos[:, j["Head"], 1] > pos[:, j["Hips"], 1])
    feet = pos[:, [j["LeftFoot"], j["RightFoot"]], 1]
    assert np.all(feet < pos[:, [j["Hips"]], 1] - 10)
    # the feet take turns in front (the stride alternates)
    ahead = np.sign(pos[1:, j["LeftFoot"], 2] - pos[1:, j["RightFoot"], 2])
    assert np.count_nonzero(np.diff(ahead)) >= 2


def test_walker_markers_like_the_papers_walking_man():
    data = load(WALK)
    assert data.positions.shape == (40, 35, 2)
    assert data.labels.min() == 1 and np.all(np.bincount(data.labels)[1:] >= 1)
    # per-frame centring and an invertible scale (docs/model.md section 8)
    np.testing.assert_allclose(data.positions.mean(axis=0), 0.0, atol=1e-12)
    raw = load_bvh(WALK, normalize=False)
    np.testing.assert_allclose(data.to_original(data.positions), raw.positions, atol=1e-9)
    # side view: the vertical axis is the file's Y, the horizontal the direction of travel
    x = raw.positions[..., 0]
    assert x.mean(axis=0)[-1] - x.mean(axis=0)[0] > 30
    front = load_bvh(WALK, view="front", normalize=False)
    assert not np.allclose(front.positions, raw.positions)
    few = load_bvh(WALK, n_markers=30, n_frames=10, start=5)
    assert few.positions.shape == (30, 10, 2)


@pytest.mark.parametrize("layout", ["length", "cmu"])
def test_virtual_markers_move_rigidly_with_their_bones(layout):
    # a marker taped to a segment keeps its distances to both ends of the bone and to the
    # other markers on it, in every frame (the loader once re-derived the markers' frame
    # from the bone's direction each frame, so they jumped when the bone passed near
    # vertical)
    bvh = read_bvh(WALK)
    frames = np.arange(1, bvh.n_frames)
    pos = bvh.positions(frames)
    x, labels, names = virtual_markers(bvh, frames, layout=layout)
    assert x.shape == (len(names), frames.size, 3) and labels.shape == (len(names),)
    idx = {n: k for k, n in enumerate(bvh.names)}
    for b in np.unique(labels):
        on = np.flatnonzero(labels == b)
        start, _, end = names[on[0]].rsplit("-", 1)[0].partition(">")
        a = idx[start]
        e = idx[end] if end else int(np.flatnonzero(bvh.parents == a)[0])
        pts = np.concatenate([x[on], pos[None, :, a], pos[None, :, e]])  # (m + 2, F, 3)
        d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)  # (m + 2, m + 2, F)
        np.testing.assert_allclose(d, d[..., :1] * np.ones_like(d), atol=1e-8)
        # and they are near the bone, not on its axis
        assert np.all(d[:-2, -2, 0] < d[-1, -2, 0] * 1.2)
    assert not np.allclose(virtual_markers(bvh, frames[:3], seed=1)[0],
                           virtual_markers(bvh, frames[:3], seed=0)[0])


def test_bad_options_and_damaged_files(tmp_path):
    with pytest.raises(ValueError, match="view"):
        load_bvh(WALK, view="top")
    with pytest.raises(ValueError, match="n_frames"):
        load_bvh(WALK, n_frames=1000)
    with pytest.raises(ValueError, match="n_markers"):
        load_bvh(WALK, n_markers=3)
    text = open(WALK).read()
    cases = {
        "truncated.bvh": (text[: len(text) // 2], "truncated"),
        "nohier.bvh": ("MOTION\nFrames: 1\n", "not a BVH"),
        "hieronly.bvh": (text[: text.index("MOTION")], "no MOTION"),
        "noframes.bvh": (text[: text.index("Frames:")] + "Frames: 0\nFrame Time: .01\n",
                         "no frames"),
    }
    head, _, rows = text.partition("Frame Time: .0083333\n")
    bad_row = rows.splitlines()
    bad_row[3] = " ".join(bad_row[3].split()[:-1])
    cases["channels.bvh"] = (head + "Frame Time: .0083333\n" + "\n".join(bad_row), "channels")
    for name, (content, words) in cases.items():
        p = tmp_path / name
        p.write_text(content)
        with pytest.raises(ValueError, match=words):
            load(str(p))


def test_each_marker_sits_on_the_bone_it_is_named_after():
    bvh = read_bvh(WALK)
    raw = load_bvh(WALK, normalize=False, n_frames=10)
    frames = np.round(np.linspace(1, bvh.n_frames - 1, 10)).astype(int)
    pos = bvh.positions(frames)
    idx = {n: k for k, n in enumerate(bvh.names)}
    x = raw.positions
    # the side view's horizontal axis: the root's direction of travel in the ground plane
    travel = pos[-1, 0, [0, 2]] - pos[0, 0, [0, 2]]
    travel /= np.linalg.norm(travel)
    for i, name in enumerate(raw.names):
        bone = name.rsplit("-", 1)[0]
        start, _, end = bone.partition(">")
        a = idx[start]
        b = idx[end] if end else int(np.flatnonzero(bvh.parents == a)[0])
        seg = np.stack([pos[:, a], pos[:, b]], 1)  # (F, 2, 3)
        seg2 = np.stack([seg[..., [0, 2]] @ travel, seg[..., 1]], -1)  # projected (F, 2, 2)
        d = seg2[:, 1] - seg2[:, 0]
        t = np.clip(np.sum((x[i] - seg2[:, 0]) * d, -1) / np.sum(d * d, -1), 0, 1)
        gap = np.linalg.norm(x[i] - (seg2[:, 0] + t[:, None] * d), axis=-1)
        assert gap.max() < 1.5, (name, gap.max())  # offsets are ~0.2 units, bones 2-8
    # bones are named by the joint they start at: the thigh (LeftUpLeg) carries more
    # markers than the toe
    count = {b: sum(n.startswith(b + "-") for n in raw.names) for b in ("LeftUpLeg",
                                                                        "LeftToeBase")}
    assert count["LeftUpLeg"] > count["LeftToeBase"] >= 1


def test_marker_layouts():
    from collections import Counter

    from bnptree.data.bvh import CMU_LAYOUT

    d = load_bvh(WALK, layout="cmu", n_frames=5)
    assert d.n_markers == sum(CMU_LAYOUT.values()) == 40
    per_bone = Counter(n.rsplit("-", 1)[0] for n in d.names)
    assert per_bone == Counter({k: v for k, v in CMU_LAYOUT.items()})
    arm = ("LeftArm", "LeftForeArm", "LeftFingerBase")
    assert sum(per_bone[b] for b in arm) == 7  # as the CMU optical set's left arm
    # labels follow the bones: one label per bone name
    for bone in per_bone:
        idx = [i for i, n in enumerate(d.names) if n.startswith(bone + "-")]
        assert len(set(d.labels[idx])) == 1
    # the length layout is the default and puts fewer markers on the arms
    d0 = load_bvh(WALK, n_frames=5)
    n0 = Counter(n.rsplit("-", 1)[0] for n in d0.names)
    assert d0.n_markers == 40 and sum(n0[b] for b in arm) < 7
    d2 = load_bvh(WALK, layout={"LeftUpLeg": 3, "Head": 2}, n_frames=5)
    assert d2.n_markers == 5 and d2.labels.max() == 2
    with pytest.raises(ValueError, match="does not have"):
        load_bvh(WALK, layout={"Tail": 3})
    with pytest.raises(ValueError, match="layout must be"):
        load_bvh(WALK, layout="optical")
    with pytest.raises(ValueError, match="non-negative"):
        load_bvh(WALK, layout={"Head": -1})


def test_3d_view_keeps_the_virtual_markers_and_projects_to_the_side_view():
    raw3 = load_bvh(WALK, view="3d", normalize=False)
    raw2 = load_bvh(WALK, normalize=False)
    assert raw3.positions.shape == (40, 35, 3) and raw3.n_dims == 3
    bvh = read_bvh(WALK)
    frames = np.arange(1, bvh.n_frames)  # the reader's default: frames 1.. spread to 35
    frames = frames[np.round(np.linspace(0, frames.size - 1, 35)).astype(int)]
    want, _, _ = virtual_markers(bvh, frames)
    np.testing.assert_allclose(raw3.positions, want, atol=1e-9)
    # the side view is a projection of the same markers
    P = np.linalg.lstsq(raw3.positions.reshape(-1, 3), raw2.positions.reshape(-1, 2),
                        rcond=None)[0]
    np.testing.assert_allclose(raw3.positions.reshape(-1, 3) @ P, raw2.positions.reshape(-1, 2),
                               atol=1e-8)
    assert load_bvh(WALK, view="3d").positions.shape == (40, 35, 3)
