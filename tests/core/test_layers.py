"""The layers of the core, checked by import-linter: the tree keeps them, and a forbidden
import breaks the check (so the check can fail)."""

import shutil
from pathlib import Path

import pytest
from lint_imports import ROOT, lint

COPIED = ("mi20", "services", "protocol")


def test_the_tree_keeps_every_contract():
    done = lint()
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """A copy of the project's packages and contracts, for breaking one."""
    for name in COPIED:
        shutil.copytree(ROOT / name, tmp_path / name,
                        ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def _add_import(tree: Path, module: str, statement: str) -> None:
    path = tree / module
    path.write_text(path.read_text() + f"\n{statement}\n")


@pytest.mark.parametrize(("path", "imported", "contract"), [
    ("mi20/collision/islands.py", "mi20.estimator.loop", "The core is layered"),
    ("mi20/estimator/tracks.py", "mi20.runtime.session", "The core is layered"),
    ("mi20/estimator/tracks.py", "mi20.sim.physics", "The core is layered"),
    ("mi20/geometry.py", "mi20.collision.sat", "The core is layered"),
    ("mi20/runtime/start.py", "mi20.team.control", "The core is layered"),
    ("mi20/sim/camera.py", "mi20.evaluation.swaps", "The core is layered"),
    ("mi20/team/decision.py", "mi20.services.links", "The core is pure"),
    ("mi20/world.py", "mi20.protocol.messages", "The core is pure"),
    ("mi20/estimator/loop.py", "asyncio", "The core is pure"),
    ("protocol/radio.py", "mi20.services.links", "Wire formats know no shell"),
])
def test_a_forbidden_import_breaks_its_contract(tree, path, imported, contract):
    _add_import(tree, path, f"import {imported}")
    done = lint(tree)
    assert done.returncode == 1, done.stdout + done.stderr
    assert f"{contract} BROKEN" in done.stdout
    importer = "mi20." + path.removesuffix(".py").replace("/", ".").removeprefix("mi20.")
    assert f"{importer} -> {imported}" in done.stdout, done.stdout
    assert done.stdout.count("BROKEN") == 1, done.stdout  # the one it broke, no other
