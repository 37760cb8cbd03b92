"""Every example runs in its fast mode, and the recipes' examples show what they claim.

The scripts run in the test process as ``python SCRIPT`` runs them (tests/in_process.py)."""

import os
import re
import subprocess
import sys

import pytest
from in_process import script as run_script

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")


def _custom_move(out, cwd):
    # the user's move passes its Geweke test and the broken copy fails it
    good, bad = (float(v) for v in re.search(r"the move ([\d.]+), the broken copy ([\d.]+)",
                                              out).groups())
    assert good < 4.0 < bad, out
    assert "lambda: posterior mean" in out


def _toy_model(out, cwd):
    # the user's model: its default kernel passes the Geweke test and the fit finds the
    # simulated number of clusters
    assert float(re.search(r"max \|z\| = ([\d.]+)", out).group(1)) < 4.0, out
    true, mean = re.search(r"true number of clusters (\d+); posterior mean ([\d.]+)",
                           out).groups()
    assert abs(float(mean) - int(true)) < 1.0, out


def _custom_schedule(out, cwd):
    # what was learned, and no counts of picks a move cannot propose
    assert "posterior P(K = k)" in out and "adjusted Rand index" in out, out
    assert "invalid" not in out, out


def _tree_clustering(out, cwd):
    # a hierarchy: nodes under nodes, and both levels of the truth recovered
    assert "\n  - node" in out, out
    for level in ("six subgroups", "two groups"):
        ari = float(re.search(rf"against the {level}: ([\d.]+)", out).group(1))
        assert ari > 0.9, out


def _walker(out, cwd):
    # the limbs scored from the marker names, and the paper's Figs. 7 and 11 written
    for limb in ("left arm", "right arm", "left leg", "right leg"):
        assert f"{limb}: a stick of its own in" in out, out
    assert "occluded walker:" in out and "imputed with RMSE" in out, out
    assert "chain 1 (mean log joint " in out and "own/shared left arm " in out, out
    for name in ("fig7_samples.png", "fig7_density.png", "fig11_occluded.png"):
        assert os.path.getsize(os.path.join(cwd, "walker-figures", name)) > 10_000, name


def _arm3d(out, cwd):
    # the tree's posterior, the MAP segmentation, both log joints, figures and the BVH file
    assert "posterior of the number of sticks: K =" in out, out
    assert re.search(r"adjusted Rand index [\d.]+", out), out
    assert re.search(r"highest -?[\d.]+; the true tree after \d+ parameter sweeps -?[\d.]+",
                     out), out
    for name in ("arm3d_map.png", "arm3d_density.png"):
        assert os.path.getsize(os.path.join(cwd, name)) > 10_000, name
    from bnptree.data import read_bvh

    assert "stick1" in read_bvh(os.path.join(cwd, "arm3d.bvh")).names


def _walker3d(out, cwd):
    # both views scored per limb, the upper-arm markers counted, the 3-D figure and skeleton
    for view in ("3d", "side"):
        assert f"{view}: MarkerData(" in out, out
    assert out.count("a stick of its own in") == 8, out
    assert out.count("upper-arm markers off the torso's stick: LUPA") == 2, out
    assert out.count("(mean log joint") == 4 and "own/shared left arm " in out, out
    assert os.path.getsize(os.path.join(cwd, "walker3d-figures", "walk3d_map.png")) > 10_000
    assert os.path.getsize(os.path.join(cwd, "walker3d-figures", "walk3d.bvh")) > 1_000


def _units(out, cwd):
    # the arm's chains scored against the true figure, the MAP's lengths in the file's units
    assert "the default model, seed 0" in out, out
    assert re.search(r"draws on the true figure, per chain: [\d. ]+", out), out
    assert re.search(r"MAP: \d+ sticks, lengths in the file's units: [\d.]+", out), out
    # the sticks' noise beside each labelled group's misfit (the arm's four sticks)
    assert re.search(r"MAP sticks' marker noise sd: [\d.]+", out), out
    assert len(re.findall(r"group \d \(8 markers\) misfit: rigid [\d.]+, similarity", out)) == 4


def _hyperparameters(out, cwd):
    # the arm scored against its true tree under the default hyperparameters
    assert "arm, the default hyperparameters, seed 0: R-hat(lp)" in out, out
    assert re.search(r"draws on the true tree, per chain: [\d. ]+", out), out
    assert re.search(r"MAP adjusted Rand index [\d.]+, lengths [\d.]+", out), out


CHECKS = {"arm3d.py": _arm3d, "hyperparameters.py": _hyperparameters,
          "walker3d.py": _walker3d, "custom_move.py": _custom_move,
          "toy_model.py": _toy_model, "custom_schedule.py": _custom_schedule,
          "tree_clustering.py": _tree_clustering, "walker.py": _walker, "units.py": _units}


@pytest.mark.parametrize("script", sorted(f for f in os.listdir(EXAMPLES) if f.endswith(".py")))
def test_example_runs(script, tmp_path):
    # (in a scratch folder: an example may write figures where it runs)
    r = run_script(os.path.join(EXAMPLES, script), "--fast", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip()
    CHECKS.get(script, lambda out, cwd: None)(r.stdout, str(tmp_path))


@pytest.mark.parametrize("script", ["arm3d.py", "walker3d.py"])
def test_3d_examples_run_with_the_papers_model(script, tmp_path):
    r = run_script(os.path.join(EXAMPLES, script), "--fast", "--paper", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "the paper's fixed scales" in r.stdout and "learned scales" not in r.stdout, r.stdout


@pytest.mark.parametrize("script", ["custom_move.py", "toy_model.py"])
def test_recipe_examples_stay_short(script):
    with open(os.path.join(EXAMPLES, script)) as fh:
        assert len(fh.readlines()) < 100, script


@pytest.mark.slow
def test_benchmark_quick_mode_runs():
    bench = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "run.py")
    r = run_script(bench, "--quick")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "full sweep" in r.stdout and "cores:" in r.stdout and "BLAS threads" in r.stdout
    for section in ("kernels on the arm", "per move", "against I x F", "fitted exponent",
                    "compile cost", "single-node start", "ESS/s", "peak resident memory",
                    "3-D model on", "3-D sweep / 2-D sweep"):
        assert section in r.stdout, section
    # every kernel and move row carries a compiled and a numpy time and their ratio
    rows = re.findall(r" (\d+\.\d+) +(\d+\.\d+) +(\d+\.\d+)x$", r.stdout, re.M)
    assert len(rows) >= 20
    for row in rows:
        fast, slow, ratio = map(float, row)
        # times print to 0.001 ms and the ratio to 0.1: the printed ratio lies within what
        # the printed times allow, each off by up to half its last digit
        h = 0.0005
        assert fast > h and slow > h, row
        low, high = (slow - h) / (fast + h), (slow + h) / (fast - h)
        assert low - 0.05 - 1e-9 <= ratio <= high + 0.05 + 1e-9, row


def test_refresh_benchmark_quick_mode_runs():
    script = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "refresh.py")
    r = run_script(script, "--quick")
    assert r.returncode == 0, r.stderr[-2000:]
    rows = re.findall(r"refresh +(\d+): Gibbs sweep ([\d.]+) ms; sweeps to the true chain: "
                      r"median (\w+)", r.stdout)
    assert [int(v[0]) for v in rows] == [32, 4] and all(float(v[1]) > 0 for v in rows), r.stdout


def test_bench_subcommand_is_the_same_benchmark():
    r = subprocess.run([sys.executable, "-m", "bnptree", "bench", "--help"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "--quick" in r.stdout


def test_walker_limb_check():
    # the walker example's criterion: each limb has a stick of its own, no stick shared
    import importlib.util

    import numpy as np

    spec = importlib.util.spec_from_file_location("cmu_walker",
                                                  os.path.join(EXAMPLES, "cmu_walker.py"))
    walker = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(walker)
    limbs = {"a": [0, 1], "b": [2, 3], "c": [4], "d": [5, 6]}
    assert walker.limbs_separate(np.array([1, 1, 2, 2, 3, 4, 4, 5]), limbs)
    # arm split over its own stick and the torso's stick: still has a stick of its own
    assert walker.limbs_separate(np.array([1, 5, 2, 2, 3, 4, 4, 5]), limbs)
    # limb c only on the torso's stick (with marker 7, no limb): not separate
    assert not walker.limbs_separate(np.array([1, 1, 2, 2, 5, 4, 4, 5]), limbs)
    # two limbs on one stick
    assert not walker.limbs_separate(np.array([1, 1, 1, 2, 3, 4, 4, 5]), limbs)
    # per limb: a and b share stick 1 but b also has stick 2 of its own
    ind = np.array([1, 1, 1, 2, 3, 4, 4, 5])
    assert [walker.own_stick(ind, m) for m in limbs.values()] == [False, True, True, True]


@pytest.mark.parametrize("script, flags, says", [
    ("arm3d.py", ["--init", "rigid", "--no-hold"], "sweeps from rigid groups"),
    ("walker3d.py", ["--no-hold", "--tune", "6", "--draws", "4"], "2 chains x (6 + 4) sweeps")])
def test_3d_examples_take_their_start_and_warm_up_options(script, flags, says, tmp_path):
    r = run_script(os.path.join(EXAMPLES, script), "--fast", *flags, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert says in r.stdout, r.stdout
