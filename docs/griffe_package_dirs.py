"""A griffe extension for the API reference: ``mi20.protocol`` and ``mi20.services`` live in
``protocol/`` and ``services/`` (setuptools ``package-dir`` in ``pyproject.toml``), where
griffe, which walks the ``mi20/`` folder, would not find them. Read by mkdocstrings
(``mkdocs.yml``); not part of the package and not copied into the site."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import griffe

ROOT = Path(__file__).resolve().parents[1]


def mapped_packages(root: Path = ROOT) -> dict[str, Path]:
    """``pyproject.toml``'s ``package-dir``: each dotted package name and its folder."""
    project = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    mapping = project["tool"]["setuptools"].get("package-dir", {})
    return {name: root / folder for name, folder in mapping.items() if name}


class PackageDirs(griffe.Extension):
    """Attach each mapped folder to its parent package once griffe has loaded the parent."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader,
                   **kwargs: Any) -> None:
        for name, folder in mapped_packages().items():
            parent, _, child = name.rpartition(".")
            if parent != pkg.path or child in pkg.members:
                continue
            module = loader.load(folder, find_stubs_package=False)
            loader.modules_collection.members.pop(module.name, None)  # only under its parent
            pkg.set_member(child, module)
