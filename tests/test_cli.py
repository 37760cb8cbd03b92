"""The command line, end to end: ``python -m bnptree`` in a subprocess for the entry point
and the demo, ``bnptree.cli.main`` in the test process for the rest (tests/in_process.py)."""

import re
import subprocess
import sys

import pytest
from in_process import bnptree as run


def shell(*args):
    """``python -m bnptree ARGS`` in a new interpreter."""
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
    r = shell("--help")
    assert r.returncode == 0 and "prior" in r.stdout
    r = shell("prior", "--help")
    assert r.returncode == 0 and "--growth" in r.stdout
    for cmd, flag in (("demo", "--fast"), ("fit", "--occlude"), ("summary", "trace"),
                      ("plot", "--kind"), ("export", "--units")):
        r = shell(cmd, "--help")
        assert r.returncode == 0 and flag in r.stdout, cmd


def test_demo_fast_writes_trace_summary_and_figures(tmp_path):
    out = tmp_path / "demo"
    r = shell("demo", "--out", str(out), "--fast", "--no-progress")
    assert r.returncode == 0, r.stderr
    for f in ("summary.txt", "trace.nc", "trace/run.pkl", "figures/map_stick_figure.png",
              "figures/truth.png", "figures/diagnostics.png", "figures/predictive_density.png",
              "figures/posterior_samples.png", "figures/map.gif", "figures/map_over_truth.png"):
        assert (out / f).exists(), f
    text = (out / "summary.txt").read_text()
    assert "posterior of the number of sticks" in text and "R-hat" in text
    # one line per move part, rates in one column, counts beside them, without the picks a
    # move cannot propose; the Gibbs indicators as markers that changed node; a note on
    # the structure moves' low rates
    block = text.split("accepted of proposed\n")[1].split("\n\n")[0].splitlines()
    moves = [line for line in block if "%" in line and not line.startswith(("  (", "   "))]
    assert "split-merge-neighbour." in text and "invalid" not in text
    assert len({line.index("%") for line in moves}) == 1, block
    assert any("indicators" in m and "markers that changed node" in m for m in moves), block
    assert any(" of " in m and m.split()[0] == "rotations" for m in moves), block
    assert any(line.startswith("  (structure moves are rarely accepted") for line in block)
    import bnptree

    trace = bnptree.load_trace(str(out / "trace"))
    assert trace.n_chains == 2 and trace.n_draws == 30
    # a second demo into the same directory is refused in one line
    r2 = run("demo", "--out", str(out), "--fast", "--no-progress")
    assert r2.returncode != 0 and "Traceback" not in r2.stderr
    assert len(r2.stderr.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def arm_file(tmp_path_factory):
    import numpy as np

    from bnptree.data import articulated_arm

    data, _ = articulated_arm(seed=0, n_frames=8)
    path = tmp_path_factory.mktemp("data") / "arm.npz"
    np.savez(path, positions=data.positions)
    return path


@pytest.mark.slow
def test_fit_summary_and_plot_end_to_end(arm_file, tmp_path):
    out = tmp_path / "fit"
    r = run("fit", str(arm_file), "--draws", "6", "--tune", "2", "--chains", "2",
            "--occlude", "0.2", "--missing", "impute", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "missing data: impute" in r.stdout
    for f in ("summary.txt", "trace.nc", "trace/run.pkl", "figures/map_stick_figure.png",
              "figures/diagnostics.png", "figures/imputed.png", "occlusion.npz"):
        assert (out / f).exists(), f
    # what the bar hid is kept: the file's positions where the fit's data have gaps
    import numpy as np

    import bnptree

    kept = np.load(out / "occlusion.npz")
    fitted = bnptree.load_trace(str(out / "trace")).data
    hidden = ~fitted.mask
    assert hidden.any() and float(kept["width"]) == 0.2
    assert np.allclose(fitted.to_original(kept["positions"])[hidden],
                       np.load(arm_file)["positions"][hidden])
    r = run("summary", str(out))
    assert r.returncode == 0, r.stderr
    assert "maximum a posteriori tree" in r.stdout and "R-hat" in r.stdout
    assert "2 chains x 6 draws" in r.stdout
    # the store folder itself works too, and plot writes where it is told
    r = run("plot", str(out / "trace"), "--kind", "stick", "--out", str(tmp_path / "figs"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "figs" / "map_stick_figure.png").exists()
    assert not (tmp_path / "figs" / "diagnostics.png").exists()
    # the imputed markers against the hidden ones (the paper's Figs. 9 and 11)
    r = run("plot", str(out / "trace"), "--kind", "imputed", "--out", str(tmp_path / "imp"))
    assert r.returncode == 0, r.stderr
    assert [p.name for p in (tmp_path / "imp").iterdir()] == ["imputed.png"]
    # the MAP stick figure out as BVH: one joint per stick of the MAP tree
    r = run("export", str(out), str(tmp_path / "map.bvh"))
    assert r.returncode == 0, r.stderr
    bvh = bnptree.data.read_bvh(tmp_path / "map.bvh")
    best = bnptree.load_trace(str(out / "trace")).map_state()
    assert sum(not n.endswith("_end") for n in bvh.names) == best.parents.size
    r = run("export", str(out), str(tmp_path / "x.bvh"), "--chain", "0")
    assert r.returncode == 2 and "both chain and draw" in r.stderr and "Traceback" not in r.stderr


def test_fit_with_the_default_model_in_the_files_units(tmp_path):
    # the arm in millimetres, as recorded (no centring, no rescale): learned scales
    import numpy as np

    from bnptree.data import articulated_arm

    data, _ = articulated_arm(seed=0)
    path = tmp_path / "arm_mm.npz"
    np.savez(path, positions=1000 * data.positions)
    out = tmp_path / "free"
    r = run("fit", str(path), "--option", "centre=none",
            "--option", "scale=1", "--draws", "4", "--tune", "4", "--chains", "1",
            "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "scales" in r.stdout and "anchor" in r.stdout  # their moves ran
    # the run holds the scales for the first half of the warm-up, as bnptree.sample does
    from bnptree.sampling.store import read_run

    run_ = read_run(str(out / "trace"))
    assert run_["warmup"] is not None
    assert "Scales" in repr(run_["kernel"]) and "Scales" not in repr(run_["warmup"])
    # stick lengths come out in the file's units (the arm's sticks are about 600 mm)
    lengths = [float(v) for v in re.findall(r"length ([\d.]+)", r.stdout) if float(v) > 0]
    assert lengths and all(100 < v < 3000 for v in lengths), r.stdout
    # nothing was hidden, so there is no imputed figure to draw: one line, status 2
    r = run("plot", str(out), "--kind", "imputed")
    assert r.returncode == 2 and "--occlude" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("args, words", [
    (("fit", "no-such-file.npz"), "no such file"),
    (("fit", "README.md"), "format"),
    (("fit", "README.md", "--format", "bvh2"), "invalid choice"),
    (("fit", "README.md", "--option", "novalue"), "KEY=VALUE"),
    (("fit", "README.md", "--occlude", "-1"), "positive"),
    (("summary", "no-such-dir"), "no such trace"),
    (("summary", "docs"), "not a bnptree trace store"),
    (("plot", "docs", "--kind", "pie"), "invalid choice"),
    (("fit", "README.md", "--model", "stick9d"), "invalid choice"),
    (("fit", "docs"), "is a folder"),
])
def test_user_errors_print_one_line_and_exit_non_zero(args, words):
    r = run(*args)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert words in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_rhat_text_for_stuck_chains():
    from bnptree.cli.summary import _rhat_text

    assert _rhat_text(1.0123) == " 1.012"
    assert _rhat_text(6.5e15) == " >1000" and _rhat_text(float("inf")) == " >1000"
    assert _rhat_text(float("nan")).strip() == "nan"


@pytest.mark.slow
def test_fit_of_a_csv_with_no_options_gives_the_true_figure(tmp_path):
    # the arm as a user's file (centimetres, away from the origin) and every default: the
    # reader centres each frame, the model learns its scales (docs/model.md section 8)
    import bnptree
    from bnptree.core.tree import joint_form
    from bnptree.data import articulated_arm
    from bnptree.diagnostics import adjusted_rand_index

    data, truth = articulated_arm(seed=0)
    path = tmp_path / "arm.csv"
    x = 100 * data.positions + [250.0, 40.0]
    with open(path, "w") as fh:
        fh.write("marker,frame,x,y\n")
        for i in range(data.n_markers):
            for f in range(data.n_frames):
                fh.write(f"m{i},{f},{x[i, f, 0]:.6f},{x[i, f, 1]:.6f}\n")
    out = tmp_path / "fit"
    r = run("fit", str(path), "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    best = bnptree.load_trace(str(out / "trace")).map_state()
    assert joint_form(best.parents, best.indicators) == joint_form(truth.parents,
                                                                   truth.indicators)
    assert adjusted_rand_index(truth.indicators, best.indicators) >= 0.95
    # the summary gives the sticks' lengths in the file's units (true: 55-65 cm)
    lengths = [float(v) for v in re.findall(r"length ([\d.]+)", r.stdout) if float(v) > 0]
    assert lengths and all(30 < v < 90 for v in lengths), r.stdout


def test_fit_lists_models_and_formats_from_their_registries(arm_file):
    r = run("fit", "--help")
    assert r.returncode == 0
    assert "--model {stick2d,stick2d-paper,stick3d,stick3d-paper}" in r.stdout
    for name in ("bvh", "c3d", "csv", "hopkins", "npz", "trc"):
        assert f"{name} (." in r.stdout, name
    # a reader option the format does not take names the format's options
    r = run("fit", str(arm_file), "--option", "plane=xz")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "format 'npz' has no option 'plane'; its options: normalize, centre, scale" in r.stderr


def test_parser_validates_numbers_and_shows_defaults_and_version():
    for args, words in ((("demo", "--tune", "-1"), "non-negative integer"),
                        (("demo", "--seed", "-3"), "non-negative integer"),
                        (("demo", "--chains", "0"), "positive integer")):
        r = run(*args)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr
    r = run("demo", "--help")
    assert "(default: 300)" in r.stdout and "(default: bnptree-demo)" in r.stdout
    r = run("--version")
    assert r.returncode == 0 and r.stdout.startswith("bnptree ")


def test_help_does_not_load_the_numerical_stack():
    # --help builds the parser only: bnptree, its data readers' registry and the model
    # names import scipy, matplotlib and arviz only when a command needs them
    code = ("import sys, bnptree.cli; bnptree.cli.build_parser(); "
            "print(sorted(m for m in ('scipy', 'matplotlib', 'arviz', 'xarray') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout


def test_a_failed_fit_leaves_no_output_folder(tmp_path):
    import numpy as np

    path = tmp_path / "walk3d.npz"
    np.savez(path, positions=np.random.default_rng(0).normal(size=(6, 4, 3)))
    out = tmp_path / "out"
    r = run("fit", str(path), "--out", str(out), "--no-progress")
    assert r.returncode == 2 and "needs 2-D marker data" in r.stderr
    assert not out.exists()


def test_summary_counts_read_as_english():
    from bnptree.cli.summary import plural

    assert plural(1, "marker") == "1 marker" and plural(3, "marker") == "3 markers"
    assert plural(0, "stick") == "0 sticks"
