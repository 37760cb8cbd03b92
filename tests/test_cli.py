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
