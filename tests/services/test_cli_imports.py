"""The command's start: ``mi20 --help``, ``--version``, ``status`` and ``assign`` load only
what they use (numba, scipy, pymunk and the estimator cost 1.5-3 s to import); the speed
itself is in docs/notes/runtime.md ("The command's start")."""

import argparse
import json
import subprocess
import sys

import pytest

from mi20.services.cli import COMMANDS, build_parser
from mi20.services.system.config import MODULES

#: What a command that estimates nothing must not import.
HEAVY = ("numba", "scipy", "pymunk", "matplotlib", "filterpy", "mi20.estimator.loop",
         "mi20.sim", "mi20.runtime.warmup", "mi20.services.system.all_in_one")

PROBE = """
import json, sys
from mi20.services.cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print(json.dumps(sorted(sys.modules)), file=sys.stderr)
"""


def imported_by(*argv: str) -> set[str]:
    """Every module a fresh interpreter has imported once ``mi20 argv`` has run."""
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True,
                          text=True, timeout=60)
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


@pytest.mark.parametrize("argv", [
    ("--help",), ("--version",), ("status", "--help"), ("assign", "--help"),
    ("status", "--config", "configs/system.toml", "--wait", "0.1"),
    ("assign", "--swap", "1", "2"),
])
def test_a_command_that_estimates_nothing_loads_no_estimator(argv):
    modules = imported_by(*argv)
    loaded = sorted(m for m in modules if any(m == h or m.startswith(h + ".") for h in HEAVY))
    assert loaded == []


def test_help_and_version_import_no_subcommand_module():
    for argv in (("--help",), ("--version",)):
        modules = imported_by(*argv)
        assert not [m for m in modules if m.startswith("mi20.services.cli.")
                    and m != "mi20.services.cli.argtypes"]


def test_the_table_of_commands_is_the_parsers_own():
    """The help ``mi20 --help`` lists (from COMMANDS, no module imported) is each module's."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(sub.choices) == list(COMMANDS)
    assert {c.dest: c.help for c in sub._choices_actions} == {
        name: line for name, (_, line) in COMMANDS.items()}
    assert [n for n, (module, _) in COMMANDS.items() if module == "modules"] == list(MODULES)


def test_a_chosen_command_parses_as_in_the_full_parser():
    for argv in (["status", "--wait", "3"], ["run", "--duration", "2"], ["sim", "-v"]):
        full = build_parser().parse_args(argv)
        chosen = build_parser(argv[0]).parse_args(argv)
        assert vars(chosen) == vars(full)
