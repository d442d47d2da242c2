"""numba's ``njit`` for mi20's compiled modules, with one cache folder named after a digest of
all their sources: numba checks a cached function against its own file only
(``docs/notes/simulation.md``, "The compiled kernels' cache").

A cache is *complete* once a full compile has filled it and left its marker
(``docs/notes/runtime.md``, "The first start"). Until then ``njit`` hands back a
:class:`Kernel` that runs the function as plain Python, so a first start after an install
need not wait about two minutes for numba; :func:`use_compiled` later puts the cached compiled
functions in place, in the running process, between two calls.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: The subpackages whose modules may hold compiled functions (each imports ``njit`` from here).
COMPILED_IN = ("collision", "estimator")
#: The file a full compile writes last, into the cache folder: the signatures it compiled.
MARKER = "complete"
#: The file the one process that compiles holds locked (``mi20.services.kernels``).
LOCK = "compile.lock"
#: ``MI20_JIT=compile`` (the compiling process): compile now, whatever the marker says;
#: ``MI20_JIT=interpreted``: run as Python until told otherwise, whatever the marker says.
COMPILE_NOW, INTERPRETED = "compile", "interpreted"


def compiled_sources(here: Path) -> list[Path]:
    """Every module under ``here`` (the ``mi20`` package's folder) that compiles with
    ``njit``, in a fixed order: the sources the cache's digest follows."""
    return [path for folder in COMPILED_IN for path in sorted((here / folder).glob("*.py"))
            if "from mi20.jit import njit" in path.read_text(encoding="utf-8")]


def _digest_tag(here: Path) -> str:
    """The cache folder's name: a digest of every compiled source."""
    digest = hashlib.sha256()
    for path in compiled_sources(here):
        digest.update(path.relative_to(here).as_posix().encode())
        digest.update(path.read_bytes())
    return f"numba-{digest.hexdigest()[:16]}"


def _cache_bases(here: Path) -> tuple[Path, ...]:
    """Where the cache folder may go: ``MI20_CACHE_DIR`` alone if set, else beside the
    package, else in the user's cache."""
    if os.environ.get("MI20_CACHE_DIR"):
        return (Path(os.environ["MI20_CACHE_DIR"]),)
    home = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return here / "__pycache__", home / "mi20"


def _cache_dir() -> Path | None:
    """The cache folder for these sources, in the first base that can be written; None if
    none can."""
    here = Path(__file__).parent
    tag = _digest_tag(here)
    for base in _cache_bases(here):
        folder = base / tag
        try:
            folder.mkdir(parents=True, exist_ok=True)
            probe = folder / f".probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError:
            continue
        return folder
    return None


CACHE_DIR = _cache_dir()


def cache_complete(folder: Path | None = CACHE_DIR) -> bool:
    """Whether a full compile has filled ``folder`` (its marker is there)."""
    return folder is not None and (folder / MARKER).is_file()


#: Whether ``njit`` compiles (numba dispatchers) or hands back :class:`Kernel` s run as Python:
#: it compiles when the cache is complete, in the compiling process, and when there is no
#: cache to fill in the background.
COMPILES = os.environ.get("MI20_JIT") != INTERPRETED and (
    CACHE_DIR is None or cache_complete() or os.environ.get("MI20_JIT") == COMPILE_NOW)


def _libm_hypot(x: float, y: float) -> float:
    """``math.hypot`` as numba computes it, by the C library (Python's own rounds otherwise
    in about 1 pair of 200)."""
    import numpy as np

    return float(np.hypot(x, y))


#: ``math`` as the interpreted kernels see it: numba's results to the bit.
LIBM_MATH = types.ModuleType("math", "math, with hypot by the C library as numba has it")
LIBM_MATH.__dict__.update({k: v for k, v in vars(math).items() if not k.startswith("__")})
LIBM_MATH.hypot = _libm_hypot  # type: ignore[attr-defined]


def as_numba_computes(py_func: Callable[..., Any]) -> Callable[..., Any]:
    """``py_func`` run as Python but computing as its compiled self does: its ``math`` is
    :data:`LIBM_MATH` (its module's globals as they are on its first call)."""
    namespace = dict(py_func.__globals__)  # type: ignore[attr-defined]
    if namespace.get("math") is math:
        namespace["math"] = LIBM_MATH
    code = py_func.__code__  # type: ignore[attr-defined]
    func = types.FunctionType(code, namespace, py_func.__name__,
                              py_func.__defaults__,  # type: ignore[attr-defined]
                              py_func.__closure__)  # type: ignore[attr-defined]
    func.__kwdefaults__ = py_func.__kwdefaults__  # type: ignore[attr-defined]
    return func


class Kernel:
    """A function meant to be compiled, run as plain Python until :func:`use_compiled` gives
    it the compiled one: whoever holds it then calls the compiled function through it."""

    def __init__(self, py_func: Callable[..., Any], options: dict[str, Any]) -> None:
        self.py_func = py_func
        self.options = options
        self.dispatcher: Any = None
        self.impl: Callable[..., Any] = self._first_call
        self.__wrapped__ = py_func
        self.__name__ = py_func.__name__
        self.__qualname__ = py_func.__qualname__
        self.__module__ = py_func.__module__
        self.__doc__ = py_func.__doc__

    @property
    def key(self) -> tuple[str, str]:
        """The function's module and qualified name: how the marker names it."""
        return self.py_func.__module__, self.py_func.__qualname__

    def _first_call(self, *args: Any, **kwargs: Any) -> Any:
        """The first call: from now on the function as numba computes it, as Python."""
        self.impl = as_numba_computes(self.py_func)
        return self.impl(*args, **kwargs)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.impl(*args, **kwargs)

    def __repr__(self) -> str:
        state = "interpreted" if self.dispatcher is None else "compiled"
        return f"<Kernel {self.__module__}.{self.__qualname__} ({state})>"


#: Every kernel made so far, in the order their modules defined them.
KERNELS: list[Kernel] = []
#: Every numba dispatcher made so far (compiled kernels), by :attr:`Kernel.key`.
DISPATCHERS: dict[tuple[str, str], Any] = {}


def _dispatcher(py_func: Callable[..., Any], options: dict[str, Any]) -> Any:
    """numba's dispatcher of ``py_func``, cached in ``CACHE_DIR``, and noted in DISPATCHERS."""
    import numba

    if CACHE_DIR is not None:
        numba.config.CACHE_DIR = str(CACHE_DIR)
    dispatcher = numba.njit(py_func, **{**options, "cache": CACHE_DIR is not None})
    DISPATCHERS[py_func.__module__, py_func.__qualname__] = dispatcher
    return dispatcher


def njit(func: Callable[..., Any] | None = None, **options: Any) -> Any:
    """numba's ``njit`` (bare or with options), cached: a dispatcher when :data:`COMPILES`,
    else a :class:`Kernel` run as Python until :func:`use_compiled`."""
    options.pop("cache", None)  # the cache is this module's to choose

    def decorate(py_func: Callable[..., Any]) -> Any:
        if COMPILES:
            return _dispatcher(py_func, options)
        kernel = Kernel(py_func, options)
        KERNELS.append(kernel)
        return kernel

    return decorate if func is None else decorate(func)


def interpreted() -> list[Kernel]:
    """The kernels that still run as Python."""
    return [kernel for kernel in KERNELS if kernel.dispatcher is None]


def signatures() -> dict[tuple[str, str], list[tuple[Any, ...]]]:
    """Every compiled kernel's signatures so far, by :attr:`Kernel.key`."""
    return {key: list(dispatcher.signatures) for key, dispatcher in DISPATCHERS.items()}


def mark_complete(compiled: dict[tuple[str, str], list[tuple[Any, ...]]]) -> Path:
    """Write the marker of a full compile (the signatures it compiled) into the cache folder,
    whole or not at all; its path."""
    if CACHE_DIR is None:
        raise RuntimeError("mi20 has no cache folder it can write")
    partial = CACHE_DIR / f".{MARKER}-{os.getpid()}"
    partial.write_bytes(pickle.dumps(compiled))
    partial.replace(CACHE_DIR / MARKER)
    return CACHE_DIR / MARKER


def _load_marker() -> dict[tuple[str, str], list[tuple[Any, ...]]]:
    """The signatures the full compile wrote into the marker (none if it cannot be read)."""
    try:
        return pickle.loads((CACHE_DIR / MARKER).read_bytes())  # type: ignore[operator]
    except (OSError, TypeError, pickle.UnpicklingError, AttributeError, EOFError):
        return {}


def load_compiled() -> dict[tuple[str, str], Any]:
    """A dispatcher for every kernel, each loaded from the complete cache for the signatures
    the full compile met: the slow part of the switch, which may run in another thread while
    the kernels still run as Python (a cached function is loaded whole: its callees' code is
    inside it)."""
    compiled = _load_marker()
    loaded = {}
    for kernel in KERNELS:
        dispatcher = DISPATCHERS.get(kernel.key) or _dispatcher(kernel.py_func, kernel.options)
        for signature in compiled.get(kernel.key, ()):
            try:
                dispatcher.compile(signature)
            except Exception:  # not in the cache after all: it compiles on its first call
                continue
        loaded[kernel.key] = dispatcher
    return loaded


def use_compiled(loaded: dict[tuple[str, str], Any]) -> int:
    """Put the dispatchers of :func:`load_compiled` in place: in every ``mi20`` module's
    globals (where compiled callers look their callees up) and behind every :class:`Kernel`
    (whoever holds one). Returns how many kernels switched."""
    by_kernel = {id(kernel): loaded[kernel.key] for kernel in KERNELS if kernel.key in loaded}
    for module in list(sys.modules.values()):
        if not getattr(module, "__name__", "").startswith("mi20"):
            continue
        for name, value in list(vars(module).items()):
            if isinstance(value, Kernel) and id(value) in by_kernel:
                setattr(module, name, by_kernel[id(value)])
    for kernel in KERNELS:
        if id(kernel) in by_kernel:
            kernel.impl = kernel.dispatcher = by_kernel[id(kernel)]
    global COMPILES
    COMPILES = not interpreted()  # the modules imported from now on compile
    return len(by_kernel)


#: Dispatchers loaded by another thread, waiting for :func:`switch_if_offered`, and what to
#: call once they are in place.
_offered: list[tuple[dict[tuple[str, str], Any], Callable[[int], None]]] = []


def offer(loaded: dict[tuple[str, str], Any], then: Callable[[int], None]) -> None:
    """Hand over the dispatchers of :func:`load_compiled` (from any thread); the estimator
    puts them in place before its next frame, then calls ``then`` with how many switched."""
    _offered.append((loaded, then))


def switch_if_offered() -> None:
    """Put offered dispatchers in place: called between frames, where no kernel runs as
    Python half-way (one that did would call its callees' dispatchers, not yet compiled for
    its arguments, and compile them there)."""
    while _offered:
        loaded, then = _offered.pop(0)
        then(use_compiled(loaded))
