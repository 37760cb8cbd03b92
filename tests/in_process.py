"""The command line and the example scripts run inside the test process, with their exit
status and what they printed, as ``subprocess.run`` reports a command's.

The same code runs as from a shell (``python -m bnptree`` only calls ``bnptree.cli.main``;
test_cli.py runs it in a subprocess too), without a new interpreter importing numpy, scipy,
numba's kernels, matplotlib and ArviZ again for every command. Chains still run in forked
processes, as they do from a shell.
"""

import contextlib
import dataclasses
import io
import os
import runpy
import sys


@dataclasses.dataclass
class Completed:
    """What a command left: its exit status and its standard output and error."""

    returncode: int
    stdout: str
    stderr: str


def bnptree(*args) -> Completed:
    """``bnptree ARGS``."""
    from bnptree.cli import main

    return _run(lambda: main([str(a) for a in args]))


def script(path, *args, cwd=None) -> Completed:
    """``python PATH ARGS`` (in the folder ``cwd`` if given); its figures are closed after."""
    import matplotlib.pyplot as plt

    path = os.path.abspath(path)
    argv, here = sys.argv, os.getcwd()
    sys.argv = [path, *map(str, args)]
    try:
        if cwd is not None:
            os.chdir(cwd)
        return _run(lambda: _main(path))
    finally:
        sys.argv = argv
        os.chdir(here)
        plt.close("all")


def _main(path) -> int:
    runpy.run_path(str(path), run_name="__main__")
    return 0


def _run(call) -> Completed:
    """``call()`` with its output captured; its return value or ``SystemExit`` is the
    status. Help is wrapped at 80 columns, as for a command whose output is captured."""
    out, err = io.StringIO(), io.StringIO()
    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "80"
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = call()
            except SystemExit as exc:  # argparse: --help, --version, bad options
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
                if exc.code is not None and not isinstance(exc.code, int):
                    print(exc.code, file=sys.stderr)
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    return Completed(int(code or 0), out.getvalue(), err.getvalue())
