"""The multi-process supervisor behind ``mi20 launch``: every module as its own process on
this PC, linked over TCP; it watches the world-state and truth links and stops the modules
in order at the end."""

from __future__ import annotations

import asyncio
import contextlib
import errno
import os
import signal
import socket
import sys
from collections.abc import Callable
from pathlib import Path

from mi20.estimator.settings import EstimatorConfig
from mi20.services.system.config import MODULES, SystemConfig
from mi20.services.system.handshake import (
    HandshakeError,
    addresses_line,
    parse_bound,
    resolve,
    resolved_system,
)
from mi20.services.system.observer import Watch, observe
from mi20.services.system.single import SUPERVISOR_ENV, stop_on_signals

#: How often (s) each module reports its activity to the supervisor, on its standard output.
REPORT_EVERY = 1.0

#: Stop order: the decision module first, so the broadcaster's watchdog and its own
#: shutdown stop the robots, then the rest.
STOP_ORDER = ("decision", "rf", "estimator", "vision", "sim")


def busy_addresses(system, only: tuple[str, ...] | None = None) -> list[tuple[str, str]]:
    """The TCP addresses this PC's modules would bind that something already holds, each
    with the module that binds it: found before starting anything, since a second system's
    status would otherwise read the first one's links. ``only``: these links alone."""
    links, radio = system.links, system.radio
    bound = [("camera", links.camera, "the vision receiver's camera link"),
             ("vision", links.vision, "the vision receiver's vision link"),
             ("world", links.world, "the estimator's world link"),
             ("wheels", links.wheels, "the decision module's wheels link"),
             ("truth", links.truth, "the simulator's truth link"),
             ("control", links.control, "the estimator's control link"),
             ("dongle", f"tcp://{radio.dongle_host}:{radio.dongle_port}",
              "the simulator's mock dongle")]
    busy = []
    for key, url, owner in bound:
        if only is not None and key not in only:
            continue
        if not url.startswith("tcp://"):
            continue
        host, _, port = url.removeprefix("tcp://").rpartition(":")
        if port.isdigit() and in_use(host.strip("[]"), int(port)):  # not "*": any port
            busy.append((url, owner))
    return busy


def in_use(host: str, port: int) -> bool:
    """Whether a listening socket holds host:port (as ZeroMQ binds: SO_REUSEADDR, so a
    port left in TIME_WAIT is free). Other errors (a host not on this PC) are left to the
    module, which names them."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("" if host == "*" else host, port))
        except OSError as exc:
            return exc.errno == errno.EADDRINUSE
    return False


async def launch(config_path: Path, system: SystemConfig, duration: float,
                 show: Callable[[Watch], None] | None = None,
                 startup_timeout: float = 30.0,
                 linked: Callable[[dict[str, str]], None] | None = None,
                 record: Path | None = None, ui: tuple[str, int] | None = None,
                 estimator: EstimatorConfig | None = None,
                 announce: Callable[[str], None] | None = None) -> dict:
    """Start the five processes, tell each its peers' addresses once all have bound (then
    ``linked`` with every address), watch them for ``duration`` seconds from the first
    world state (waiting at most ``startup_timeout`` in all for it), stop them. The
    estimator records its run to ``record`` if given. ``ui``: serve the field view there
    (host, port) once the modules are linked, ``announce`` told its URL (``estimator``: the
    estimator file's field and robots, to draw them)."""
    # each module in its own session: the terminal's Ctrl-C reaches the launcher alone,
    # which stops the modules in STOP_ORDER (the robots first); a module whose launcher
    # is gone stops by itself (SUPERVISOR_ENV)
    environment = {**os.environ, SUPERVISOR_ENV: str(os.getpid())}
    played = estimator or EstimatorConfig()
    watch = Watch().plays_on(played.field.build(), played.ball.radius)
    processes = {
        name: await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.cli", name, "--config", str(config_path),
            "--report-every", str(REPORT_EVERY), "--handshake",
            *(["--record", str(record)] if record is not None and name == "estimator"
              else []),
            start_new_session=True, env=environment, stdin=asyncio.subprocess.PIPE,
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
        for name in MODULES
    }
    bound: dict[str, asyncio.Future] = {
        name: asyncio.get_running_loop().create_future() for name in MODULES}
    said: dict[str, str] = {}  # each module's last line on its standard error
    readers = [asyncio.create_task(_read_reports(name, process.stdout, watch, bound[name]))
               for name, process in processes.items()]
    readers += [asyncio.create_task(_pass_errors(name, process.stderr, said))
                for name, process in processes.items()]
    stop = asyncio.Event()
    stop_on_signals(stop)

    def died() -> list[str]:
        return [name for name, p in processes.items() if p.returncode is not None]

    loop = asyncio.get_running_loop()
    began = loop.time()
    view_error: str | None = None  # why the field view could not listen, if it could not
    addresses = await _handshake(system, processes, bound, stop, startup_timeout, died)
    seconds, failed = 0.0, died()
    if addresses is not None:
        system = resolved_system(system, addresses)
        if linked is not None:
            linked({**system.links.by_key(), "radio": system.radio.port})
        left = max(0.0, startup_timeout - (loop.time() - began))
        async with contextlib.AsyncExitStack() as view:
            if ui is not None:
                from mi20.services.web.live import field_view

                try:
                    server = await view.enter_async_context(
                        field_view(system, estimator or EstimatorConfig(), *ui, watch=watch))
                except OSError as exc:  # the modules are stopped below, as after Ctrl-C
                    view_error = str(exc)
                    stop.set()
                else:
                    if announce is not None:
                        announce(server.announced)
            seconds, failed = await observe(system, watch, stop, duration, left, show, died)
    interrupted = stop.is_set()
    codes = await _stop(processes)
    # each reader ends at its module's exit (bounded, in case anything else holds the pipe)
    _, late = await asyncio.wait(readers, timeout=2.0)
    for task in late:
        task.cancel()
    await asyncio.gather(*readers, return_exceptions=True)
    clean, unclean, endings = _judge(codes, failed, said)
    return {"seconds": seconds, "reports": dict(watch.reports), "view_error": view_error,
            "frames": watch.frames, "corrected": watch.corrected, "swaps": watch.swaps.swaps,
            "checked": watch.checked,
            "clean": clean, "failed": failed, "unclean": unclean, "interrupted": interrupted,
            "endings": endings, "world_latency": watch.latency.percentiles(),
            "links": system.links.by_key()}


async def _stop(processes: dict) -> dict[str, int | None]:
    """Stop every module in ``STOP_ORDER`` (SIGTERM, then SIGKILL after 5 s); each one's exit
    code (negative: the signal that ended it), None for one killed here."""
    codes: dict[str, int | None] = {}
    for name in STOP_ORDER:
        process = processes[name]
        if process.returncode is None:
            process.send_signal(signal.SIGTERM)
        try:
            codes[name] = await asyncio.wait_for(process.wait(), 5.0)
        except TimeoutError:
            process.kill()
            await process.wait()
            codes[name] = None
    return codes


def _judge(codes: dict[str, int | None], failed: list[str],
           said: dict[str, str]) -> tuple[int, list[str], dict[str, str]]:
    """How the modules ended: how many cleanly, the others named with how (the modules
    that died while the system ran are in ``failed``), and how each module that did not
    end cleanly ended, by name (``ending``)."""
    clean, unclean, endings = 0, [], {}
    for name, code in codes.items():
        # 0: it shut down as asked; -SIGTERM: asked while still starting (importing), before
        # it had a link or a port to close
        if code is not None and name in failed:  # how it stopped before the end
            endings[name] = ending(code, said.get(name))
        if code == 0 or (code == -signal.SIGTERM and name not in failed):
            clean += 1
        elif name not in failed:
            endings[name] = ("killed: no stop within 5 s" if code is None
                             else ending(code, said.get(name)))
            unclean.append(f"{name} ({endings[name]})")
    return clean, unclean, endings


def ending(code: int, last: str | None) -> str:
    """How a process ended, in words: the signal that killed it or its exit code, and the
    last line it wrote on its standard error (passed on above), if any: a notice such as
    the compile's is no reason, so its words are quoted, not called its message."""
    if code < 0:
        try:
            how = f"killed by {signal.Signals(-code).name}"
        except ValueError:
            how = f"killed by signal {-code}"
    else:
        how = f"exit code {code}"
    return how + (f"; its last words: {last}" if last else ", with no message")


async def _handshake(system: SystemConfig, processes: dict, bound: dict[str, asyncio.Future],
                     stop: asyncio.Event, timeout: float,
                     died: Callable[[], list[str]]) -> dict[str, str] | None:
    """Wait for every module's bound addresses and send each the whole set; None if one
    died, the wait timed out or ``stop`` was set first (the modules are then stopped)."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not all(future.done() for future in bound.values()):
        if stop.is_set() or died():
            return None
        if loop.time() > deadline:
            silent = [name for name, future in bound.items() if not future.done()]
            pronoun = "it" if len(silent) == 1 else "they"
            print(f"mi20 launch: {', '.join(silent)} never said where {pronoun} bound, "
                  f"within {timeout:g} s", file=sys.stderr, flush=True)
            return None
        pending = [future for future in bound.values() if not future.done()]
        await asyncio.wait(pending, timeout=0.1)
    addresses = resolve(system, {name: future.result() for name, future in bound.items()})
    line = addresses_line(addresses)
    for process in processes.values():
        try:
            process.stdin.write(line)
            await process.stdin.drain()
        except ConnectionError:  # it died meanwhile: the watch names it
            continue
    return addresses


async def _pass_errors(name: str, stream: asyncio.StreamReader, said: dict[str, str]) -> None:
    """Pass a module's standard error on to this process's, line by line, keeping in
    ``said`` its last line (its ending quotes it)."""
    while line := await stream.readline():
        text = line.decode(errors="replace").rstrip("\n")
        if text.strip():
            said[name] = text.strip()
        print(text, file=sys.stderr, flush=True)


async def _read_reports(name: str, stream: asyncio.StreamReader, watch: Watch,
                        bound: asyncio.Future) -> None:
    """Keep a module's latest activity line (``mi20 NAME: ...``) for the status, and hand
    on the addresses it bound (``handshake``); anything else it prints goes on to this
    process's output, so nothing it says is lost."""
    prefix = f"mi20 {name}: "
    while line := await stream.readline():
        text = line.decode(errors="replace").rstrip("\n")
        try:
            endpoints = None if bound.done() else parse_bound(name, text)
        except (HandshakeError, ValueError):
            endpoints = None  # printed as it came: the module's own words
        if endpoints is not None:
            bound.set_result(endpoints)
        elif text.startswith(prefix):
            watch.reports[name] = text.removeprefix(prefix)
        else:
            print(text, flush=True)
