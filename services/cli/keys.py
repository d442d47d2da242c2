"""``mi20 keys FOLDER``: a CURVE key pair per module (and one for the observers), for links
across a LAN."""

from __future__ import annotations

import argparse
from pathlib import Path

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import output
from mi20.services.security import KEY_OWNERS, create_keys


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "keys", parents=[common],
        help="make the CURVE key pairs that links across a LAN need",
        description=(
            "Writes a ZeroMQ CURVE key pair for each module (sim, vision, estimator, "
            "decision, rf) and one for the observers (mi20 launch's and mi20 status's watch) "
            "into FOLDER: NAME.key (public) and NAME.key_secret (owner-readable only). Point "
            "the system file at it with [security] keys = \"FOLDER\" (relative to the system "
            "file) and copy it to every PC of the system: a module then accepts only peers "
            "whose public key is in the folder, and all traffic is encrypted. Links on "
            "non-loopback addresses are refused without keys."
        ),
    )
    p.add_argument("folder", type=Path, help="where to write the keys (made if missing)")
    p.add_argument("--force", action="store_true",
                   help="replace keys already there (every PC then needs the new folder)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    there = [name for name in KEY_OWNERS if (args.folder / f"{name}.key_secret").exists()]
    if there and not args.force:
        console.print(f"mi20 keys: {args.folder} already holds keys for {', '.join(there)}; "
                      "--force replaces them")
        return 2
    try:
        written = create_keys(args.folder)
    except OSError as exc:
        console.print(f"mi20 keys: cannot write {args.folder}: {exc}")
        return 2
    console.print(written_line(args.folder, len(written)), markup=False, soft_wrap=True)
    return 0


def written_line(folder: Path, files: int) -> str:
    """What was written and what to set: the folder's absolute path works from any system
    file, whereas a relative one is read relative to the system file, not to where
    ``mi20 keys`` ran."""
    absolute = folder.resolve()
    where = str(folder) if folder.is_absolute() else f"{folder} ({absolute})"
    return (f"Wrote {files} files to {where}: a pair for each of {', '.join(KEY_OWNERS)}. "
            f"Set [security] keys = \"{absolute}\" in the system file, or the folder's path "
            "relative to the system file's folder.")
