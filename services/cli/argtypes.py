"""Command-line value types: each refuses a bad value with a reason argparse prints."""

from __future__ import annotations

import argparse


def _number(text: str, kind: type) -> float | int:
    """``text`` as a number of ``kind``, or an error argparse prints as it is."""
    try:
        return kind(text)
    except ValueError:
        noun = "a whole number" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"{text!r} is not {noun}") from None


def seed(text: str) -> int:
    """A random seed: a whole number, zero or more."""
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is zero or more, not {value}")
    return value


def positive_int(text: str) -> int:
    """A count: a whole number, one or more."""
    value = _number(text, int)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {value}")
    return value


def speed(text: str) -> float:
    """A robot speed in m/s, more than 0 and at most 3 (a MiroSoT robot's top speed)."""
    value = _number(text, float)
    if not 0.0 < value <= 3.0:
        raise argparse.ArgumentTypeError(f"speed must be more than 0 and at most 3 m/s, not {text}")
    return value


def positive_float(text: str) -> float:
    """A duration or amount: a finite number above zero."""
    value = _number(text, float)
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a number above 0, not {text}")
    return value


def system_file(command: str, path, console):
    """The system and estimator configurations of ``path``, or None after printing the
    error (naming the file and key) as ``mi20 COMMAND: ...``."""
    from mi20.estimator.settings import ConfigError
    from mi20.services.system.config import load_system

    try:
        return load_system(path)
    except ConfigError as exc:
        console.print(f"mi20 {command}: {exc}", markup=False)
        return None


def listen_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` where a server listens (``--ui``): a host ('' when only the port is
    given: the system file's [ui] host) and a TCP port, 0 for any free one."""
    host, _, port = text.rpartition(":")
    value = _number(port, int)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{port} is not a TCP port (0 to 65535)")
    return host.strip("[]"), value


def add_ui_option(parser: argparse.ArgumentParser, what: str) -> None:
    """The ``--ui [[HOST:]PORT]`` option: serve the field view of ``what``."""
    parser.add_argument("--ui", nargs="?", const=("", -1), type=listen_address,
                        metavar="[HOST:]PORT",
                        help=f"serve the field view of {what} in a browser at "
                             "http://HOST:PORT/ (default: the system file's [ui], "
                             "127.0.0.1:8020; port 0: any free one, printed; beyond "
                             "loopback the page steers only with the token printed in its "
                             "address, or set by [ui] token or MI20_UI_TOKEN)")


def ui_address(option: tuple[str, int] | None, system) -> tuple[str, int] | None:
    """Where ``--ui`` asks the field view to listen, the system file's [ui] filling in what
    it leaves out; None without ``--ui``."""
    if option is None:
        return None
    host, port = option
    return host or system.ui.host, system.ui.port if port < 0 else port


def ui_token_ok(command: str, console) -> bool:
    """Whether ``MI20_UI_TOKEN``, where set, is a token one may give the field view; if not,
    False after one line naming it (never the value)."""
    from mi20.checks import InvalidSetting
    from mi20.services.web.access import env_token

    try:
        env_token()
    except InvalidSetting as exc:
        console.print(f"mi20 {command}: {exc.key}: {exc.message}", markup=False,
                      soft_wrap=True)
        return False
    return True


def links_known(command: str, path, system, keys: tuple[str, ...], console) -> bool:
    """Whether the system file gives a real port for each of these links of a running
    system; if not, False after one line naming the first that is 'any free port'."""
    from mi20.services.system.handshake import any_port

    for key, url in system.links.by_key().items():
        if key in keys and any_port(url):
            console.print(f"mi20 {command}: {path}: links.{key}: {url} is any free port: "
                          "give the port the running system bound (mi20 launch prints it "
                          "on its 'linked' line, mi20 run on its 'status links' line)",
                          soft_wrap=True, markup=False)
            return False
    return True
