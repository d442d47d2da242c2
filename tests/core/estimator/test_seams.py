"""The seams are checked by the type checker: both banks satisfy ``FilterBank`` and both
gatings ``Gating`` (``tests/typing/seams.py``), and an implementation missing a method fails
the check (so the check can fail)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SEAMS = ROOT / "tests" / "typing" / "seams.py"


@pytest.fixture(scope="module")
def mypy_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One cache for the module's runs: the second run reuses numpy's and scipy's stubs."""
    return tmp_path_factory.mktemp("mypy-cache")


def _mypy(path: Path, cache: Path) -> subprocess.CompletedProcess:
    # from the project's root, whose mi20 mypy finds (an editable install hides it)
    env = {**os.environ, "MYPYPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--follow-imports=silent", "--no-error-summary",
         "--cache-dir", str(cache), str(path)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)


def test_both_banks_and_both_gatings_satisfy_their_protocols(mypy_cache):
    done = _mypy(SEAMS, mypy_cache)
    assert done.returncode == 0, done.stdout + done.stderr


def _without(source: str, cls: str, method: str) -> str:
    """``source`` with ``method`` of class ``cls`` renamed away."""
    start = source.index(f"\nclass {cls}")
    end = source.find("\nclass ", start + 1)
    end = len(source) if end < 0 else end
    body = source[start:end]
    assert body.count(f"    def {method}(") == 1, (cls, method)
    return source[:start] + body.replace(f"    def {method}(", f"    def _gone_{method}(") \
        + source[end:]


@pytest.mark.parametrize(("module", "cls", "method", "protocol"), [
    ("banks", "BatchedBank", "halt", "FilterBank"),
    ("banks", "FilterpyBank", "predict_mixed", "FilterBank"),
    ("gating", "GlobalGating", "__call__", "Gating"),
])
def test_an_implementation_missing_a_method_fails_the_check(tmp_path, mypy_cache, module, cls,
                                                            method, protocol):
    source = (ROOT / "mi20" / "estimator" / f"{module}.py").read_text(encoding="utf-8")
    (tmp_path / f"{module}_broken.py").write_text(_without(source, cls, method),
                                                  encoding="utf-8")
    seams = SEAMS.read_text(encoding="utf-8").replace(
        f"from mi20.estimator.{module} import", f"from {module}_broken import")
    variant = tmp_path / "seams_broken.py"
    variant.write_text(seams, encoding="utf-8")
    done = _mypy(variant, mypy_cache)
    assert done.returncode == 1, done.stdout + done.stderr
    assert re.search(rf'"{cls}" is missing following "{protocol}" protocol member:\s*'
                     rf'.*note:\s+{re.escape(method)}\b', done.stdout), done.stdout
    assert "import-not-found" not in done.stdout, done.stdout  # it failed for that reason
