"""The command line, end to end in a subprocess."""

import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "bnptree", *args], capture_output=True,
                          text=True, timeout=300)


def test_prior_command_prints_the_distributions():
    r = run("prior", "--markers", "20", "--growth", "1.5", "--draws", "3000", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "number of nodes K" in r.stdout and "tree depth" in r.stdout
    # the printed sample mean of K is near the exact expectation printed beside it
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("number of nodes"))
    mean = float(line.split("mean ")[1].split()[0])
    exact = float(line.split("E[K] = ")[1].split(")")[0])
    assert abs(mean - exact) < 0.15
    assert sum(float(ln.split(":")[1].split()[0]) for ln in r.stdout.splitlines()
               if ln.strip().startswith("K =")) == pytest.approx(1.0, abs=1e-3)


def test_prior_command_rejects_bad_options_in_one_line():
    r = run("prior", "--markers", "0")
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    r = run("prior", "--growth", "-1")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    r = run("nosuchcommand")
    assert r.returncode != 0 and "Traceback" not in r.stderr


def test_help_for_every_subcommand():
    r = run("--help")
    assert r.returncode == 0 and "prior" in r.stdout
    r = run("prior", "--help")
    assert r.returncode == 0 and "--growth" in r.stdout


def test_demo_fast_writes_trace_summary_and_figures(tmp_path):
    out = tmp_path / "demo"
    r = run("demo", "--out", str(out), "--fast", "--no-progress")
    assert r.returncode == 0, r.stderr
    for f in ("summary.txt", "trace.nc", "trace/run.pkl", "figures/map_stick_figure.png",
              "figures/truth.png", "figures/diagnostics.png"):
        assert (out / f).exists(), f
    text = (out / "summary.txt").read_text()
    assert "posterior of the number of sticks" in text and "R-hat" in text
    import bnptree

    trace = bnptree.load_trace(str(out / "trace"))
    assert trace.n_chains == 2 and trace.n_draws == 30
    # a second demo into the same directory is refused in one line
    r2 = run("demo", "--out", str(out), "--fast", "--no-progress")
    assert r2.returncode != 0 and "Traceback" not in r2.stderr
    assert len(r2.stderr.strip().splitlines()) == 1
