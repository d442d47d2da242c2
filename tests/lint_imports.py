"""Run ``lint-imports`` (import-linter) on the package as installed: ``mi20.services`` and
``mi20.protocol`` live in ``services/`` and ``protocol/`` (setuptools ``package-dir``), and
an editable install leaves them there, where import-linter, which walks the ``mi20`` folder,
would not find them. So the check runs on a tree of links laid out as the wheel is, with the
contracts of ``pyproject.toml``. ``python tests/lint_imports.py`` is the README's first step.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAPPED = {"services": "services", "protocol": "protocol"}  # mi20.<key> lives in <value>/


def lint(root: Path = ROOT, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``lint-imports`` on the project at ``root``, laid out as installed; its output and exit."""
    executable = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
    with tempfile.TemporaryDirectory(prefix="mi20-layers-") as folder:
        package = Path(folder) / "mi20"
        package.mkdir()
        for entry in (root / "mi20").iterdir():
            if entry.name != "__pycache__":
                (package / entry.name).symlink_to(entry)
        for name, source in MAPPED.items():
            (package / name).symlink_to(root / source)
        env = {**os.environ, "PYTHONPATH": folder}
        return subprocess.run(
            [executable, str(root / "pyproject.toml"), "--no-cache", "--no-logo"],
            cwd=folder, env=env, capture_output=True, text=True, timeout=timeout)


def main() -> int:
    done = lint()
    sys.stdout.write(done.stdout)
    sys.stderr.write(done.stderr)
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
