"""CURVE keys: making them, and the rule that a link leaving this host needs them."""

import pytest

from mi20.estimator.settings import ConfigError
from mi20.services.cli import main
from mi20.services.security import KEY_OWNERS, is_loopback, missing_keys
from mi20.services.system.config import load_system


@pytest.mark.parametrize(("url", "local"), [
    ("tcp://127.0.0.1:5603", True), ("tcp://127.4.5.6:1", True), ("tcp://localhost:5603", True),
    ("tcp://[::1]:5603", True), ("inproc://world", True), ("ipc:///tmp/world", True),
    ("tcp://0.0.0.0:5603", False), ("tcp://192.168.1.20:5603", False),
    ("tcp://estimator:5603", False), ("tcp://*:5603", False),
])
def test_which_links_stay_on_this_host(url, local):
    assert is_loopback(url) is local


def test_mi20_keys_makes_a_pair_per_module_and_refuses_to_overwrite(tmp_path, capsys):
    folder = tmp_path / "keys"
    assert main(["keys", str(folder)]) == 0
    assert missing_keys(folder) == []
    assert {p.name for p in folder.iterdir()} == {
        f"{name}{suffix}" for name in KEY_OWNERS for suffix in (".key", ".key_secret")}
    assert all((folder / f"{name}.key_secret").stat().st_mode & 0o077 == 0
               for name in KEY_OWNERS)  # secrets readable by their owner only
    before = (folder / "rf.key_secret").read_bytes()
    assert main(["keys", str(folder)]) == 2  # keys already there: not replaced silently
    assert "--force" in capsys.readouterr().out
    assert (folder / "rf.key_secret").read_bytes() == before
    assert main(["keys", str(folder), "--force"]) == 0
    assert (folder / "rf.key_secret").read_bytes() != before


def _system(tmp_path, world="tcp://127.0.0.1:5603", keys=None):
    path = tmp_path / "system.toml"
    path.write_text(f'[links]\nworld = "{world}"\n'
                    + (f'[security]\nkeys = "{keys}"\n' if keys is not None else ""))
    return path


def test_a_link_off_this_host_without_keys_is_refused_naming_it(tmp_path):
    with pytest.raises(ConfigError, match=r"system.toml: links.world: tcp://0.0.0.0:5603 is "
                                          r"not on this host.*mi20 keys"):
        load_system(_system(tmp_path, "tcp://0.0.0.0:5603"))
    load_system(_system(tmp_path))  # loopback: no keys needed


def test_a_keys_folder_that_is_missing_or_incomplete_is_named(tmp_path):
    with pytest.raises(ConfigError, match=r"security.keys: .*nowhere is not a folder"):
        load_system(_system(tmp_path, "tcp://0.0.0.0:5603", keys="nowhere"))
    assert main(["keys", str(tmp_path / "keys")]) == 0
    (tmp_path / "keys" / "rf.key").unlink()
    with pytest.raises(ConfigError, match=r"security.keys: .* lacks rf.key "):
        load_system(_system(tmp_path, "tcp://0.0.0.0:5603", keys="keys"))


def test_a_folder_with_the_public_keys_and_one_secret_is_one_module_s(tmp_path):
    """A container holds every public key and its own secret only (docker/compose.yaml)."""
    from mi20.services.security import Keyring

    keys = tmp_path / "keys"
    assert main(["keys", str(keys)]) == 0
    for name in KEY_OWNERS:
        if name != "rf":
            (keys / f"{name}.key_secret").unlink()
    system, _ = load_system(_system(tmp_path, "tcp://0.0.0.0:5603", keys="keys"))
    links = system.links.by_key()
    assert Keyring.load(keys, "rf", links).public == (keys / "rf.key").read_bytes().split(
        b'public-key = "')[1][:40]
    with pytest.raises(FileNotFoundError, match=r"estimator.key_secret is missing: estimator "
                                                r"needs its own secret key"):
        Keyring.load(keys, "estimator", links)
    for name in KEY_OWNERS:
        (keys / f"{name}.key_secret").unlink(missing_ok=True)
    with pytest.raises(ConfigError, match=r"lacks a NAME.key_secret"):
        load_system(_system(tmp_path, "tcp://0.0.0.0:5603", keys="keys"))


def test_the_cli_refuses_a_lan_link_without_keys_in_one_line(tmp_path, capsys):
    path = _system(tmp_path, "tcp://0.0.0.0:5603")
    assert main(["estimator", "--config", str(path)]) == 2  # refused before binding anything
    out, err = capsys.readouterr()
    assert (out + err).strip().count("\n") == 0 and "links.world" in out + err


def test_mi20_keys_names_the_folder_as_it_is_and_where_it_is(tmp_path, capsys, monkeypatch):
    absolute = tmp_path / "abs"
    assert main(["keys", str(absolute)]) == 0
    [line] = capsys.readouterr().out.splitlines()  # one line, however long
    assert f'Wrote 12 files to {absolute}: ' in line
    assert f'keys = "{absolute}" in the system file' in line and "relative to it)" not in line
    monkeypatch.chdir(tmp_path)
    assert main(["keys", "rel"]) == 0
    [line] = capsys.readouterr().out.splitlines()
    assert f"to rel ({tmp_path / 'rel'})" in line and f'keys = "{tmp_path / "rel"}"' in line
