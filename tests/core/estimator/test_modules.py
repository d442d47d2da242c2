"""The estimator's modules: light ones load no compiled code, and functions stay small."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[3] / "mi20" / "estimator"
#: What a process that reads the configuration imports: none may load numba.
LIGHT = ("settings", "filters", "gating", "motion", "trust", "tracks")


@pytest.mark.parametrize("module", LIGHT)
def test_a_light_module_does_not_load_numba(module):
    code = f"import sys, mi20.estimator.{module}; print('numba' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == "False"


def test_the_loop_loads_its_kernels():
    # the check above can fail: the estimator's own modules do load numba
    code = "import sys, mi20.estimator.loop; print('numba' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == "True"


def test_no_function_is_longer_than_80_lines():
    long = []
    for path in sorted(PACKAGE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - min([node.lineno] + [d.lineno for d in
                                                                node.decorator_list]) + 1
                if lines > 80:
                    long.append(f"{path.name}:{node.name} ({lines} lines)")
    assert not long, long
