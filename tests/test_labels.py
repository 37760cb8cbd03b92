"""Scores against groups of markers: body parts from marker names, and the posterior of
ARI, purity and own sticks, on the arm and on Hopkins."""

import re

import numpy as np
import pytest
from in_process import bnptree as cli
from shared_data import data_file

import bnptree
from bnptree.data import articulated_arm, load
from bnptree.diagnostics import BODY_PARTS, body_parts, label_scores, read_groups


def test_body_parts_of_the_cmu_and_opensim_marker_sets():
    cmu = ["liu:LUPA", "RELB", "LSHO", "C7", "RKNE", "LMT5", "RBWT", "LFHD", "STRN", "RFIN"]
    parts = [BODY_PARTS[i - 1] for i in body_parts(cmu)]
    assert parts == ["left arm", "right arm", "torso", "torso", "right leg", "left leg",
                     "pelvis", "head", "torso", "right arm"]
    opensim = ["R.Shoulder", "L.Biceps", "R.Wrist", "L.TH3", "R.Knee", "S2", "L.Clavicle",
               "widget"]
    assert list(body_parts(opensim)) == [5, 1, 2, 3, 4, 6, 5, 0]
    # the shared walks: every marker is known, and each limb has its markers
    for path, n_limb in ((data_file("walks", "cmu_07_01.c3d"), 6),
                         (data_file("walks", "opensim_markers_walk.trc"), 4)):
        b = body_parts(load(path).names)
        assert b.all() and np.sum(b == 1) == n_limb


def _trace(data, seed=0):
    model = bnptree.StickFigureModel.paper()
    return bnptree.sample(model, data, draws=20, tune=60, chains=2, seed=seed,
                          progress=False)


def test_scores_on_the_arm_and_on_hopkins():
    data, truth = articulated_arm()
    trace = _trace(data)
    # the chains' own segmentations scored exactly, draw by draw
    res = label_scores(trace, data.labels, ["s1", "s2", "s3", "s4"], exclusive=["s1", "s2"])
    ind = trace.posterior["indicators"]
    from bnptree.diagnostics import adjusted_rand_index

    assert res.ari[1, 3] == pytest.approx(adjusted_rand_index(data.labels, ind[1, 3]))
    assert res.ari.shape == (2, 20) and np.all(res.purity <= 1)
    fours = np.asarray(trace.posterior["n_sticks"]) == 4
    assert np.all(res.ari[fours & (res.purity == 1)] == pytest.approx(1.0))
    assert set(res.own_stick) == {"s1", "s2", "s3", "s4"} and set(res.shared) == {"s1", "s2"}
    assert all(0 <= v <= 1 for v in res.own_stick.values())
    # per chain: the fractions of each chain's draws, whose mean is the overall fraction
    for g in res.own_stick:
        own_c = res.own_by_chain[g]
        assert own_c.shape == (2,) and np.all((0 <= own_c) & (own_c <= 1))
        assert own_c.mean() == pytest.approx(res.own_stick[g])
        seg = ind[1]
        members = np.flatnonzero(data.labels == int(g[1]))
        assert own_c[1] == pytest.approx(np.mean([any(
            set(data.labels[s == k]) == {int(g[1])} for k in np.unique(s[members]))
            for s in seg]))
    assert res.shared_by_chain["s1"].mean() == pytest.approx(res.shared["s1"])
    lines = res.chain_summary(np.zeros((2, 20)) - 5.0).splitlines()
    assert len(lines) == 2 and lines[1].startswith("chain 1 (mean log joint -5.0): own/shared s1 ")
    assert f"s2 {res.own_by_chain['s2'][1]:.0%}/{res.shared_by_chain['s2'][1]:.0%}" in lines[1]
    assert "a stick of its own" in res.summary()
    # one stick holding everything: no group has a stick of its own, and s1 shares with s2
    single = data.labels * 0 + 1
    fake = type("T", (), {"data": data, "posterior": {"indicators": np.tile(single, (1, 2, 1))}})
    res1 = label_scores(fake, data.labels, ["s1", "s2", "s3", "s4"], exclusive=["s1", "s2"])
    assert res1.own_stick == dict.fromkeys(["s1", "s2", "s3", "s4"], 0.0)
    assert res1.shared == {"s1": 1.0, "s2": 1.0}
    hop = load(data_file("hopkins155", "arm_truth.mat"))
    res_h = label_scores(_trace(hop, seed=1), hop.labels)
    assert res_h.ari.shape == (2, 20) and set(res_h.own_stick) == {"1", "2"}
    with pytest.raises(ValueError, match="one entry per marker"):
        label_scores(trace, data.labels[:5])


@pytest.mark.slow
def test_groups_from_a_file_and_the_summary_option(tmp_path):
    data, _ = articulated_arm(n_frames=8)
    path = tmp_path / "groups.csv"
    path.write_text("name,group\n" + "".join(f"{n},{'upper' if i < 16 else 'lower'}\n"
                                            for i, n in enumerate(data.names)))
    labels, groups = read_groups(str(path), data.names)
    assert groups == ["upper", "lower"] and list(np.bincount(labels)) == [0, 16, 16]
    bad = tmp_path / "bad.csv"
    bad.write_text("nobody,upper\n")
    with pytest.raises(ValueError, match="no marker named nobody"):
        read_groups(str(bad), data.names)
    arm = tmp_path / "arm.npz"
    np.savez(arm, positions=data.to_original(data.positions), labels=data.labels,
             names=np.array(data.names))
    out = tmp_path / "fit"
    r = cli("fit", arm, "--draws", "4", "--tune", "2", "--chains", "2", "--out", out,
            "--no-progress")
    assert r.returncode == 0, r.stderr
    for source, group in ((str(path), "upper"), ("auto", "1")):
        r = cli("summary", out, "--labels", source)
        assert r.returncode == 0, r.stderr
        assert "scores against the groups" in r.stdout and f"  {group} " in r.stdout
        assert re.search(rf"chain 1 \(mean log joint -?[\d.]+\): own/shared {group} \d+%",
                         r.stdout), r.stdout
