"""The manual: it builds strictly, the README stays a front door, and what the pages cite
exists (repository paths, ``mi20.`` names, every settings key, every module)."""

from __future__ import annotations

import dataclasses
import enum
import os
import re
import subprocess
import sys
import tomllib
import typing
from functools import cache
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SHARED = ROOT.parent / "shared"
README = ROOT / "README.md"
MAX_README_LINES = 200
RUN_COMMAND = "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/mi20 run"
TEST_COMMAND = ("python3 -m venv .venv && .venv/bin/pip install -e '.[test,peers]' && "
                ".venv/bin/python tests/lint_imports.py && .venv/bin/pytest")
#: The repository's top-level folders and files a page may cite by path.
TOP_FOLDERS = ("mi20", "services", "protocol", "configs", "docker", "docs", "tests", ".ci")
TOP_FILES = ("README.md", "pyproject.toml", "mkdocs.yml", ".gitignore", ".dockerignore")
#: Where each mapped package lives (pyproject.toml's package-dir).
MAPPED = {"mi20.protocol": ROOT / "protocol", "mi20.services": ROOT / "services"}
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")


def pages() -> list[Path]:
    """Every Markdown page of the manual, the README and the specs the manual includes."""
    return [README, *sorted(DOCS.rglob("*.md")), ROOT / "protocol" / "PROTOCOL.md",
            ROOT / "protocol" / "RADIO.md"]


def inline_code(text: str) -> list[str]:
    """The text of every inline code span (which may wrap within its paragraph), outside
    fenced and indented code blocks."""
    prose = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    spans = []
    for paragraph in re.split(r"\n\s*\n", prose):
        if all(line.startswith("    ") for line in paragraph.splitlines()):
            continue  # an indented code block
        spans += [" ".join(span.split()) for span in re.findall(r"`([^`]+)`", paragraph)]
    return spans


def cited_paths(text: str) -> list[str]:
    """The repository paths a page names in code spans: a top-level folder or file first."""
    found = []
    for span in inline_code(text):
        span = span.rstrip(".,:;")
        if " " in span or "<" in span or "://" in span:
            continue
        first = span.split("/", 1)[0]
        if (first in TOP_FOLDERS and "/" in span) or span in TOP_FILES:
            found.append(span)
        elif first == "shared" and "/" in span:
            found.append("../" + span)
    return found


def exists(path: str) -> bool:
    """Whether a cited path (a glob, where it has ``*``) names something in the clone."""
    if "*" in path:
        return any(ROOT.glob(path))
    return (ROOT / path).exists()


@pytest.mark.timeout(300)
def test_the_manual_builds_strictly(tmp_path):
    # --strict: a broken link or anchor, a page missing from the nav's files, or a `:::`
    # or cross-reference to a name that no longer exists is an error
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet",
                           "-f", str(ROOT / "mkdocs.yml"), "-d", str(site)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, (
        "mkdocs build --strict failed (pip install -e '.[test]' installs MkDocs):\n"
        + done.stdout + done.stderr)
    reference = (site / "reference" / "collision" / "index.html").read_text(encoding="utf-8")
    assert 'id="mi20.collision.islands.solve_frame"' in reference  # rendered from docstrings
    protocol = (site / "protocol" / "messages" / "index.html").read_text(encoding="utf-8")
    assert "golden" in protocol and "Connection sequence" in protocol  # PROTOCOL.md included


def test_the_readme_is_a_front_door_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_README_LINES
    lines = [line.strip() for line in text.splitlines()]
    assert RUN_COMMAND in lines
    assert TEST_COMMAND in lines


def test_ci_runs_the_readme_s_test_command():
    script = (ROOT / ".ci" / "run").read_text(encoding="utf-8").replace("\\\n", " ")
    commands = [" ".join(line.split()) for line in script.splitlines()]
    assert TEST_COMMAND in commands


def test_every_path_the_pages_cite_exists():
    missing = []
    for page in pages():
        text = page.read_text(encoding="utf-8")
        for path in cited_paths(text):
            if path.startswith("../shared/") and not SHARED.exists():
                continue
            if not exists(path):
                missing.append(f"{page.relative_to(ROOT)}: {path}")
    assert not missing, "paths that do not exist:\n" + "\n".join(missing)


def test_every_link_of_the_readme_exists():
    text = README.read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    local = [link for link in links if "://" not in link and not link.startswith("mailto:")]
    assert local  # the README points into the manual
    assert [link for link in local if not (ROOT / link).exists()] == []


def test_the_path_check_sees_moved_files():
    # the check itself: a test file that moved, a glob, a folder, and what is not a path
    text = ("`tests/test_trust.py` `tests/core/estimator/test_trust.py` `protocol/pb/*.proto` "
            "`protocol/golden/` `DIR/results.json` `mi20 keys docker/keys` `/dev/ttyUSB0`")
    paths = cited_paths(text)
    assert paths == ["tests/test_trust.py", "tests/core/estimator/test_trust.py",
                     "protocol/pb/*.proto", "protocol/golden/"]
    assert [exists(p) for p in paths] == [False, True, True, True]


@cache
def api() -> Any:
    """griffe's view of mi20, as the API reference sees it (``docs/griffe_package_dirs.py``
    attaches the mapped packages); nothing is imported."""
    import griffe

    extension = f"{DOCS / 'griffe_package_dirs.py'}:PackageDirs"
    loader = griffe.GriffeLoader(extensions=griffe.load_extensions(extension),
                                 search_paths=[str(ROOT)])
    loader.load("mi20")
    loader.resolve_aliases(implicit=False, external=False)
    return loader.modules_collection


def resolves(name: str) -> bool:
    """Whether ``mi20.a.b.C.d`` names a module, class, function or attribute of mi20."""
    try:
        api()[name]
    except KeyError:
        return False
    return True


def test_every_mi20_name_the_pages_cite_exists():
    names = re.compile(r"mi20(\.[A-Za-z_]\w*)+")
    missing = []
    for page in pages():
        for span in inline_code(page.read_text(encoding="utf-8")):
            if names.fullmatch(span) and not resolves(span):
                missing.append(f"{page.relative_to(ROOT)}: {span}")
    assert not missing, "names that do not exist:\n" + "\n".join(missing)
    assert not resolves("mi20.estimator.loop.NoSuchThing")  # the check can fail


def test_every_docs_page_the_code_cites_exists():
    # docstrings cite docs/design/estimator.md and docs/notes/<area>.md: each must be there
    missing = []
    for folder in ("mi20", "services", "protocol"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for cited in re.findall(r"docs/[\w./-]*\w\.md", path.read_text(encoding="utf-8")):
                if not (ROOT / cited).exists():
                    missing.append(f"{path.relative_to(ROOT)}: {cited}")
    assert not missing, "cited pages that do not exist:\n" + "\n".join(missing)


def module_names() -> list[str]:
    """Every module and package of the core, mi20.protocol and mi20.services, dotted."""
    names = []
    for package, folder in (("mi20", ROOT / "mi20"), *MAPPED.items()):
        for path in sorted(folder.rglob("*.py")):
            parts = path.relative_to(folder).with_suffix("").parts
            if path.stem.endswith("_pb2") or path.stem == "__main__":
                continue  # protoc's modules; `python -m` entry points
            if parts[-1] == "__init__":
                parts = parts[:-1]
            names.append(".".join((package, *parts)))
    return names


def test_every_module_has_its_place_in_the_api_reference():
    shown = set()
    for page in (DOCS / "reference").glob("*.md"):
        shown.update(re.findall(r"^::: ([\w.]+)", page.read_text(encoding="utf-8"), re.M))
    assert "mi20.collision.islands" in module_names()
    missing = [name for name in module_names() if name not in shown and name != "mi20"]
    assert not missing, "modules the API reference does not show: " + ", ".join(missing)


# The configuration page: every key of every section, both ways, with its default.

CONFIG_PAGE = DOCS / "configuration.md"
REQUIRED = object()  # a key without a default
NO_DEFAULT = {"required": REQUIRED, "the size's": None}


def settings_keys(cls: type, prefix: str = "") -> dict[str, Any]:
    """Every key a settings dataclass reads, dotted (``[]`` for an array of tables), with
    its default as TOML would write it."""
    keys: dict[str, Any] = {}
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        kind = hints[f.name]
        item = typing.get_args(kind)[0] if typing.get_origin(kind) is tuple else None
        if dataclasses.is_dataclass(kind):
            keys.update(settings_keys(kind, f"{prefix}{f.name}."))
        elif item is not None and dataclasses.is_dataclass(item):
            keys.update(settings_keys(item, f"{prefix}{f.name}[]."))
        elif f.default is not dataclasses.MISSING:
            keys[prefix + f.name] = f.default.value if isinstance(f.default, enum.Enum) \
                else f.default
        else:
            keys[prefix + f.name] = REQUIRED
    return keys


def documented_keys(text: str) -> dict[str, dict[str, Any]]:
    """The page's keys by file kind (``estimator``, ``system``), each with its default."""
    kinds: dict[str, dict[str, Any]] = {}
    kind = table = None
    for line in text.splitlines():
        if line.startswith("## "):
            kind = ("estimator" if "estimator file" in line
                    else "system" if "system file" in line else None)
            kinds.setdefault(kind, {})
        elif line.startswith("### "):
            name = line[4:].strip().strip("`")
            table = ("" if name == "Top level"
                     else name[2:-2] + "[]." if name.startswith("[[")
                     else name[1:-1] + ".")
        elif kind and table is not None and (row := re.match(r"\| `(\w+)` \| (.+?) \|", line)):
            key, cell = row.groups()
            default = (NO_DEFAULT[cell] if cell in NO_DEFAULT
                       else tomllib.loads(f"v = {cell.strip('`')}")["v"])
            kinds[kind][table + key] = default
    return kinds


def file_keys(data: dict[str, Any], prefix: str = "") -> set[str]:
    """Every key a TOML file sets, dotted as ``settings_keys`` has them."""
    keys = set()
    for key, value in data.items():
        if isinstance(value, dict):
            keys |= file_keys(value, f"{prefix}{key}.")
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            for entry in value:
                keys |= file_keys(entry, f"{prefix}{key}[].")
        else:
            keys.add(prefix + key)
    return keys


def expected_keys() -> dict[str, dict[str, Any]]:
    from mi20.estimator.settings import EstimatorConfig
    from mi20.services.system.config import SystemConfig

    return {"estimator": settings_keys(EstimatorConfig), "system": settings_keys(SystemConfig)}


def test_the_configuration_page_lists_every_key_with_its_default():
    documented = documented_keys(CONFIG_PAGE.read_text(encoding="utf-8"))
    for kind, keys in expected_keys().items():
        page = documented.get(kind, {})
        assert sorted(set(keys) - set(page)) == [], f"{kind} keys the page does not list"
        assert sorted(set(page) - set(keys)) == [], f"{kind} keys the page lists that do not exist"
        wrong = {key: (page[key], default) for key, default in keys.items()
                 if page[key] is not default and page[key] != default}
        assert wrong == {}, f"{kind} defaults the page gives wrongly (page, code)"


def test_every_key_of_the_shipped_files_is_on_the_configuration_page():
    documented = documented_keys(CONFIG_PAGE.read_text(encoding="utf-8"))
    files = sorted([*(ROOT / "configs").rglob("*.toml"), *(ROOT / "docker").glob("*.toml")])
    assert len(files) >= 8
    for path in files:
        keys = file_keys(tomllib.loads(path.read_text(encoding="utf-8")))
        kind = "estimator" if keys <= set(documented["estimator"]) else "system"
        unlisted = sorted(keys - set(documented[kind]))
        assert unlisted == [], f"{path.relative_to(ROOT)} sets keys the page does not list"


def test_the_configuration_check_sees_a_missing_key():
    text = CONFIG_PAGE.read_text(encoding="utf-8")
    assert "| `wiggle_rest` |" in text
    documented = documented_keys(text.replace("| `wiggle_rest` |", "| `wiggle_rst` |"))
    system = expected_keys()["system"]
    assert "decision.wiggle_rest" in set(system) - set(documented["system"])
    assert "decision.wiggle_rst" in set(documented["system"]) - set(system)


def sections(text: str) -> list[str]:
    """A page cut at its headings."""
    return re.split(r"^#{1,6} ", text, flags=re.M)


#: How a rerunnable command starts: a mi20 subcommand, or the CI script timed.
RERUNNING = ("mi20 ", "time .ci/run")


def test_every_dated_measurement_names_the_command_that_reruns_it():
    undated = []
    for page in sorted(DOCS.rglob("*.md")):
        for section in sections(page.read_text(encoding="utf-8")):
            commands = [s for s in inline_code(section)
                        if s.startswith(RERUNNING)]
            if DATE.search(section) and not commands:
                undated.append(f"{page.relative_to(ROOT)}: {section.splitlines()[0]}")
    assert not undated, "dated figures without the command that reruns them:\n" + \
        "\n".join(undated)


@pytest.mark.skipif(not (SHARED / "design" / "estimator.md").exists(),
                    reason="no shared/ beside this clone")
def test_the_paper_s_restated_method_is_the_design_s():
    copy = DOCS / "design" / "estimator.md"
    assert copy.read_bytes() == (SHARED / "design" / "estimator.md").read_bytes()
