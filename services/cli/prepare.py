"""Getting the estimator's kernels ready before a command starts its system: loaded from
the complete cache (``mi20.runtime.warmup``), or, on a first start after an install, compiled
in the background while they run as Python (``mi20.services.kernels``); Ctrl-C meanwhile stops
the command cleanly."""

from __future__ import annotations

import os

from rich.console import Console

from mi20 import jit
from mi20.estimator.settings import EstimatorConfig
from mi20.runtime.warmup import warm_up
from mi20.services.kernels import compile_in_background, say
from mi20.services.system.single import SUPERVISOR_ENV


def prepared(command: str, config: EstimatorConfig, console: Console,
             runs_kernels: bool = True) -> bool:
    """Whether the kernels are ready (compiled, or interpreted while they compile in the
    background); False (after saying so) if Ctrl-C came first. ``runs_kernels`` False: this
    process only starts the compile (``mi20 launch``, whose estimator runs them)."""
    if not jit.COMPILES:  # a module under mi20 launch: launch has said it for the system
        compile_in_background(switch=runs_kernels,
                              said_already=os.environ.get(SUPERVISOR_ENV) is not None)
        return True
    try:
        if jit.CACHE_DIR is None:  # nowhere to cache: compiled here, every start
            say(f"mi20 {command}: compiling the estimator's kernels (about two minutes: no "
                "cache folder can be written)")
        with console.status("Loading the estimator's compiled kernels..."):
            warm_up(config)
    except KeyboardInterrupt:
        console.print(f"mi20 {command}: interrupted while compiling the estimator's kernels; "
                      "nothing was started", markup=False, soft_wrap=True)
        return False
    return True
