"""Compiling the estimator's kernels before a command starts its system (``mi20.runtime.warmup``),
with a spinner saying why a fresh install waits about a minute; Ctrl-C meanwhile stops the
command cleanly."""

from __future__ import annotations

from rich.console import Console

from mi20.estimator.settings import EstimatorConfig
from mi20.runtime.warmup import warm_up


def prepared(command: str, config: EstimatorConfig, console: Console) -> bool:
    """Whether the kernels are ready; False (after saying so) if Ctrl-C came first."""
    try:
        with console.status("Compiling the estimator's kernels (about a minute after an "
                            "install or an upgrade; cached after that)..."):
            warm_up(config)
    except KeyboardInterrupt:
        console.print(f"mi20 {command}: interrupted while compiling the estimator's kernels; "
                      "nothing was started", markup=False, soft_wrap=True)
        return False
    return True
