"""Every example runs in its fast mode."""

import os
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")


@pytest.mark.parametrize("script", sorted(f for f in os.listdir(EXAMPLES) if f.endswith(".py")))
def test_example_runs(script):
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), "--fast"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip()


def test_benchmark_quick_mode_runs():
    bench = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "run.py")
    r = subprocess.run([sys.executable, bench, "--quick"], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "full sweep" in r.stdout and "cores:" in r.stdout
    for section in ("per move", "against I x F", "fitted exponent", "single-node start",
                    "ESS/s", "peak resident memory"):
        assert section in r.stdout, section


def test_bench_subcommand_is_the_same_benchmark():
    r = subprocess.run([sys.executable, "-m", "bnptree", "bench", "--help"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "--quick" in r.stdout
