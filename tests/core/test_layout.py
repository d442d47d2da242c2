"""The project's shape: a pure core, mapped packages, and a clean lint."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CORE_MODULES = sorted(
    ".".join(p.relative_to(ROOT / "mi20").with_suffix("").parts)
    for p in (ROOT / "mi20").rglob("*.py") if p.stem != "__init__"
)


FORBIDDEN = {"asyncio", "socket", "serial", "zmq", "selectors", "mi20.services", "mi20.protocol"}


def test_the_core_imports_no_io():
    for path in (ROOT / "mi20").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            for name in names:
                assert not any(name == f or name.startswith(f + ".") for f in FORBIDDEN), (
                    f"{path.name} imports {name}"
                )


def test_importing_the_core_loads_no_io_package():
    # socket itself may come in through the standard library's email package (via numpy's
    # test helpers); asyncio, serial, zmq and the shells must not
    code = (
        "import sys\n"
        f"for m in {CORE_MODULES!r}: __import__('mi20.' + m)\n"
        "bad = sorted({'asyncio', 'serial', 'zmq', 'mi20.services', 'mi20.protocol'}"
        " & set(sys.modules))\n"
        "print(','.join(bad))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == ""


def test_services_and_protocol_live_under_mi20():
    import mi20.protocol
    import mi20.services

    assert Path(mi20.services.__file__).parent.name == "services"
    assert Path(mi20.protocol.__file__).parent.name == "protocol"


def test_services_refuses_a_top_level_import():
    done = subprocess.run([sys.executable, "-c", "import services"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode != 0
    assert "mi20.services" in done.stderr


def test_ruff_is_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is part of the test extra; install with pip install -e '.[test]'")
    done = subprocess.run([ruff, "check", str(ROOT)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_no_function_in_the_core_is_over_80_lines():
    long = []
    for path in (ROOT / "mi20").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > 80:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines})")
    assert not long, "functions a reader cannot take in at once: " + ", ".join(long)
