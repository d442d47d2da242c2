"""``mi20 ui``: the field of a running system in a browser, from its world-state, truth and
command links; the page swaps ids, sets poses and re-identifies through the control link."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path

from rich.console import Console

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import argtypes, output
from mi20.services.system.single import stop_on_signals
from mi20.services.web.address import ViewAddressError


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "ui", parents=[common],
        help="watch and steer a running system's field in a browser",
        description=(
            "Serves a web page that draws the field of a system already running (mi20 "
            "launch, or modules started by hand) live from its world-state link: own robots "
            "with their ids and state, opponents, the ball, contacts, the truth when the "
            "source is the simulated field, the frame rate, latencies and ID swaps. On the "
            "page, click one robot and then another to swap their ids, drag a robot to set "
            "its pose, or re-identify all by the start rule: the requests go to the "
            "estimator's control link. Listens on the system file's [ui] address "
            "(127.0.0.1:8020) unless --listen says otherwise; runs until Ctrl-C, then exits 0, "
            "or 1 if no world state ever came. Bound beyond loopback (a LAN address, "
            "0.0.0.0), only a page with the token steers: one is made at start and printed "
            "once in the page's address (http://HOST:PORT/?token=...), unless [ui] token or "
            "the MI20_UI_TOKEN environment variable sets it; a page without it sees the field, "
            "read-only ([ui] require_token = true asks for it on loopback too)."
        ),
    )
    p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                   help="system TOML file of the running system (configs/system.toml)")
    p.add_argument("--listen", type=argtypes.listen_address, metavar="[HOST:]PORT",
                   help="where the page is served (default: the system file's [ui]; port "
                        "0: any free one, printed; beyond loopback the page steers only "
                        "with the token printed in its address)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    loaded = argtypes.system_file("ui", args.config, console)
    if loaded is None:
        return 2
    system, estimator = loaded
    if not argtypes.links_known("ui", args.config, system,
                                ("world", "truth", "wheels", "control"), console):
        return 2
    host, port = argtypes.ui_address(args.listen or ("", -1), system)
    if not argtypes.ui_token_ok("ui", console):
        return 2
    try:
        return asyncio.run(_serve(system, estimator, host, port, console))
    except ViewAddressError as exc:
        console.print(f"mi20 ui: {exc}", markup=False, soft_wrap=True)
        return 2


async def _serve(system, estimator, host: str, port: int, console: Console) -> int:
    from mi20.services.web.live import field_view

    stop = asyncio.Event()
    stop_on_signals(stop)
    async with field_view(system, estimator, host, port) as server:
        console.print(f"mi20 ui: the field view is at {server.announced} (world states from "
                      f"{system.links.world}; Ctrl-C to stop)", markup=False, soft_wrap=True)
        await stop.wait()
        frames = server.feed.watch.frames
    console.print(f"mi20 ui: stopped; {frames} world states shown"
                  + ("" if frames else f": none came from {system.links.world} (is the "
                     "system running?)"), markup=False, soft_wrap=True)
    return 0 if frames else 1
