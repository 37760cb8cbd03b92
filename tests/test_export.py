"""The skeleton out: stick figures written as BVH and read back by the project's own BVH
reader and forward kinematics (docs/data.md, "The skeleton out")."""

import numpy as np
import pytest

import bnptree
from bnptree.core.matrix_fisher import matrix_fisher_sample
from bnptree.core.skeleton import Skeleton
from bnptree.data import read_bvh, write_bvh
from bnptree.data.bvh_write import euler_zxy


def read_back(path, sk):
    """Positions and rotations of ``sk``'s joints and its sticks' ends, from the file."""
    bvh = read_bvh(path)
    pos, rot = bvh.transforms()
    names = list(bvh.names)
    idx = [names.index(n) for n in sk.names]
    return bvh, pos[:, idx], rot[:, idx], {n: pos[:, names.index(n + "_end")]
                                            for n in sk.names if n + "_end" in names}


def assert_round_trip(path, sk, atol=1e-6):
    bvh, pos, rot, ends = read_back(path, sk)
    scale = 1.0 + np.abs(sk.positions).max()
    assert np.abs(pos - sk.positions).max() < atol * scale
    assert np.abs(rot - sk.rotations).max() < atol
    want = sk.ends()
    leaves = [j for j in range(sk.n_joints) if not np.any(sk.parents == j)]
    assert sorted(ends) == sorted(sk.names[j] for j in leaves)
    for j in leaves:
        assert np.abs(ends[sk.names[j]] - want[:, j]).max() < atol * scale
    return bvh


def test_a_2d_fit_round_trips_in_data_units(tmp_path):
    model = bnptree.StickFigureModel.paper()
    rng = np.random.default_rng(2)
    for seed in range(6):
        state, data = model.sample_prior(10, 6, np.random.default_rng(seed))
        # a recording's units: a scale and per-frame offsets
        data = bnptree.MarkerData.from_raw(data.positions * 250.0 + rng.normal(
            size=(1, 6, 2)) * 100.0, centre="frame", scale=250.0)
        sk = model.skeleton(state, data)
        assert sk.n_joints == state.parents.size
        assert np.allclose(sk.positions[..., 2], 0) and np.allclose(sk.rotations[..., 2, 2], 1)
        bvh = assert_round_trip(write_bvh(tmp_path / f"fit{seed}.bvh", sk, 0.01), sk)
        assert bvh.frame_time == pytest.approx(0.01)
        # the joint positions are the state's translations in the data's units
        for j, name in enumerate(sk.names):
            k = 0 if name == "root" else int(name[5:])
            want = state.T[k] * data.scale + data.offset
            assert np.allclose(sk.positions[:, j, :2], want)
            assert sk.lengths[j] == pytest.approx(state.lengths[k] * data.scale)
        model_units = model.skeleton(state, data, units="model")
        assert np.allclose(model_units.lengths * data.scale, sk.lengths)


def random_skeleton(rng, parents, F):
    J = len(parents)
    rot = matrix_fisher_sample(np.zeros((3, 3)), rng, size=(F, J))
    rot[:, 0] = np.eye(3)
    lengths = rng.uniform(0.2, 2.0, J)
    lengths[0] = 0.0
    pos = np.zeros((F, J, 3))
    pos[:, 0] = rng.normal(size=3) * 5
    for j in range(1, J):
        p = parents[j]
        pos[:, j] = pos[:, p] + lengths[p] * rot[:, p, :, 0] + rng.normal(size=(F, 3)) * 0.05
    return Skeleton(tuple(f"j{j}" for j in range(J)), np.array(parents), lengths, pos, rot)


def test_a_3d_skeleton_round_trips(tmp_path):
    rng = np.random.default_rng(3)
    sk = random_skeleton(rng, [-1, 0, 1, 2, 1, 0, 5], 40)
    assert_round_trip(write_bvh(tmp_path / "s.bvh", sk), sk)


def test_euler_angles_cover_gimbal_lock():
    rng = np.random.default_rng(4)
    R = matrix_fisher_sample(np.zeros((3, 3)), rng, size=500)

    def compose(a):
        c, s = np.cos(a), np.sin(a)
        z = np.array([[c[0], -s[0], 0], [s[0], c[0], 0], [0, 0, 1]])
        x = np.array([[1, 0, 0], [0, c[1], -s[1]], [0, s[1], c[1]]])
        y = np.array([[c[2], 0, s[2]], [0, 1, 0], [-s[2], 0, c[2]]])
        return z @ x @ y

    for r, a in zip(R, euler_zxy(R), strict=True):
        assert np.allclose(compose(a), r, atol=1e-12)
    for b in (np.pi / 2, -np.pi / 2):
        r = compose(np.array([0.7, b, 0.3]))
        assert np.allclose(compose(euler_zxy(r)), r, atol=1e-7)


def test_angles_are_continuous_over_frames(tmp_path):
    """A stick turning steadily through several full turns: no jumps of 360 degrees."""
    F = 60
    theta = np.linspace(0, 6 * np.pi, F)
    rot = np.zeros((F, 2, 3, 3))
    rot[:, 0] = np.eye(3)
    rot[:, 1] = [[[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]]
                 for t in theta]
    sk = Skeleton(("root", "arm"), np.array([-1, 0]), np.array([0.0, 1.0]), np.zeros((F, 2, 3)),
                  rot)
    path = write_bvh(tmp_path / "turn.bvh", sk)
    bvh = read_bvh(path)
    z = bvh.motion[:, bvh.channels[0].__len__() + bvh.channels[1].index("Zrotation")]
    assert np.all(np.abs(np.diff(z)) < 90) and z[-1] - z[0] == pytest.approx(1080)
    assert_round_trip(path, sk)


def test_position_channels_only_where_joints_move_off(tmp_path):
    rng = np.random.default_rng(5)
    sk = random_skeleton(rng, [-1, 0, 1, 1], 5)
    pos = sk.positions.copy()
    pos[:, 2] = pos[:, 1] + sk.lengths[1] * sk.rotations[:, 1, :, 0]  # joint 2 on its end
    sk = sk._replace(positions=pos)
    bvh = assert_round_trip(write_bvh(tmp_path / "p.bvh", sk, tol=1e-9), sk)
    chans = dict(zip(bvh.names, bvh.channels, strict=True))
    assert len(chans["j0"]) == 6 and len(chans["j1"]) == 6 and len(chans["j3"]) == 6
    assert chans["j2"] == ("Zrotation", "Xrotation", "Yrotation")


def test_bad_skeletons_are_refused(tmp_path):
    sk = random_skeleton(np.random.default_rng(6), [-1, 0, 1], 3)
    bad = {
        "parent comes before": sk._replace(parents=np.array([-1, 2, 0])),
        "unique name": sk._replace(names=("a", "a", "b")),
        "without spaces": sk._replace(names=("a", "b c", "d")),
        "non-negative": sk._replace(lengths=np.array([0.0, -1.0, 1.0])),
        r"positions must be \(F, 3, 3\)": sk._replace(positions=sk.positions[..., :2]),
        "finite": sk._replace(positions=np.full_like(sk.positions, np.nan)),
        "rotation matrices": sk._replace(rotations=2 * sk.rotations),
    }
    for message, s in bad.items():
        with pytest.raises(ValueError, match=message):
            write_bvh(tmp_path / "bad.bvh", s)
    with pytest.raises(ValueError, match="frame_time"):
        write_bvh(tmp_path / "bad.bvh", sk, frame_time=0)
    with pytest.raises(ValueError, match="units"):
        bnptree.StickFigureModel().skeleton(None, None, units="inches")


def test_export_from_a_trace(tmp_path):
    data, _ = bnptree.data.articulated_arm(seed=0, n_frames=6)
    trace = bnptree.sample(bnptree.StickFigureModel.paper(), data, draws=3, tune=2, chains=1,
                           seed=1, progress=False)
    path = bnptree.export_bvh(trace, tmp_path / "map.bvh")
    best = trace.map_state()
    sk = trace.model.skeleton(best, trace.data)
    assert_round_trip(path, sk)
    other = bnptree.export_bvh(trace, tmp_path / "d.bvh", chain=0, draw=1, units="model")
    assert_round_trip(other, trace.model.skeleton(trace.state(0, 1), trace.data, "model"))
    with pytest.raises(ValueError, match="both chain and draw"):
        bnptree.export_bvh(trace, tmp_path / "x.bvh", chain=0)
    with pytest.raises(ValueError, match="draw in"):
        bnptree.export_bvh(trace, tmp_path / "x.bvh", chain=0, draw=99)
