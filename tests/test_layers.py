"""The layering contract of pyproject.toml (import-linter): it holds for the package, and it
fails on a planted upward import."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def lint(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the package under ``root`` with ``root``'s pyproject.toml."""
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run([str(LINT), "--no-cache"], cwd=root, env=env, capture_output=True,
                          text=True, timeout=120)


def test_the_package_keeps_every_contract():
    r = lint(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "7 kept, 0 broken" in r.stdout


def test_a_planted_upward_import_breaks_the_layers(tmp_path):
    shutil.copytree(ROOT / "bnptree", tmp_path / "bnptree",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    # a function-local import from the bottom layer up to the engine
    tree = tmp_path / "bnptree" / "core" / "tree.py"
    tree.write_text(tree.read_text() + "\n\ndef _planted():\n"
                    "    from ..engine import registry\n\n    return registry\n")
    r = lint(tmp_path)
    assert r.returncode != 0
    assert "Dependencies point one way" in r.stdout and "BROKEN" in r.stdout
    assert "bnptree.core.tree -> bnptree.engine.registry" in r.stdout
