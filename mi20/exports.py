"""Lazy public names for the core's subpackages: ``from mi20.estimator import Estimator``
works, but importing ``mi20.estimator.settings`` does not load the compiled filter kernels."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: each public name imported on first use
    (PEP 562).

    Parameters
    ----------
    package : str
        The package's dotted name, ``__name__`` in its ``__init__``.
    exports : mapping of str to str
        Each public name and the submodule (relative to ``package``) that defines it.

    Returns
    -------
    tuple of callable
        The package's ``__getattr__`` and ``__dir__``.
    """

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
