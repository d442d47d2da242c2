"""Which signal asked this process to stop, for the exit code of a command it cut short:
128 + the signal's number, as a shell reports a process the signal killed (130 for SIGINT,
Ctrl-C; 143 for SIGTERM, ``kill`` or ``docker stop``)."""

from __future__ import annotations

import asyncio
import contextlib
import signal

#: The signals that ask for a clean stop.
STOPS = (signal.SIGINT, signal.SIGTERM)

_received: list[int] = []  # every stopping signal this process took, in order


def note(signum: int) -> None:
    """Remember that ``signum`` asked this process to stop."""
    _received.append(signum)


def asked_to_stop() -> bool:
    """Whether a stopping signal came since the last ``forget`` (a run it cut short
    returned normally)."""
    return bool(_received)


def forget() -> None:
    """Forget the signals noted so far: a new stop is being watched for."""
    _received.clear()


def stop_on_signals(stop: asyncio.Event) -> None:
    """SIGINT and SIGTERM set ``stop`` (a clean shutdown) instead of killing the process,
    each noted for ``interrupted_exit_code`` (those noted before are forgotten)."""
    forget()
    loop = asyncio.get_running_loop()

    def asked(signum: int) -> None:
        note(signum)
        stop.set()

    for signum in STOPS:
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(signum, asked, signum)


def interrupted_exit_code() -> int:
    """128 + the first signal that asked this process to stop (SIGINT when none was noted:
    a KeyboardInterrupt is Ctrl-C)."""
    return 128 + (_received[0] if _received else signal.SIGINT)


def raise_keyboard_interrupt(signum: int, _frame: object) -> None:
    """A handler (``signal.signal``) that notes the signal and stops the main thread as
    Ctrl-C does, so that SIGTERM ends a blocking loop the same way."""
    note(signum)
    raise KeyboardInterrupt
