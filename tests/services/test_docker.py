"""docker/: no engine runs here, so the files are parsed and checked, and the wheel the
image installs is built and looked into."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

from mi20.estimator.settings import ConfigError
from mi20.services.security import create_keys
from mi20.services.system.config import MODULES, load_system

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"


def test_compose_runs_one_container_per_module_and_one_for_the_status_on_one_network():
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    services = compose["services"]
    assert set(services) == {*MODULES, "status", "ui"}
    for name, service in services.items():
        assert service["image"] == "mi20"
        assert service["command"][:3] == [name, "--config", "configs/compose.toml"]
        assert service["networks"] == ["mi20"]
        if name in MODULES:  # each module logs its activity, for docker compose logs
            assert service["command"][3:] == ["--report-every", "5"]
    assert services["status"]["tty"] is True
    # the field view: published on the host's loopback only
    assert services["ui"]["command"][3:] == ["--listen", "0.0.0.0:8020"]
    assert services["ui"]["ports"] == ["127.0.0.1:8020:8020"]
    for service in services.values():  # the links' keys, made with mi20 keys docker/keys
        assert "./keys:/opt/mi20/configs/keys:ro" in service["volumes"]
    assert not any("devices" in service for service in services.values())  # no dongle needed
    assert "mi20" in compose["networks"]


def test_the_hardware_override_gives_rf_the_dongle_and_leaves_the_simulator_out(tmp_path):
    base = yaml.safe_load((DOCKER / "compose.yaml").read_text())["services"]
    override = yaml.safe_load((DOCKER / "compose.hardware.yaml").read_text())["services"]
    assert set(override) <= set(base)
    assert any(d.startswith("/dev/ttyUSB0:") for d in override["rf"]["devices"])
    assert override["sim"]["profiles"] == ["simulator"]  # never started without --profile
    for name in set(base) - {"sim"}:  # every module reads the hardware system file
        assert "./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro" in \
            override[name]["volumes"]
        assert "./keys:/opt/mi20/configs/keys:ro" in override[name]["volumes"]
    shutil.copy(DOCKER / "compose.hardware.toml", tmp_path / "compose.toml")
    shutil.copy(ROOT / "configs" / "estimator.toml", tmp_path / "estimator.toml")
    create_keys(tmp_path / "keys")
    system, _ = load_system(tmp_path / "compose.toml")
    assert system.radio.port == "/dev/ttyUSB0" and system.links.truth == ""
    assert system.decision.policy == "hold"


def _dockerfile() -> list[list[str]]:
    """The Dockerfile's instructions as words, options such as COPY's --chown left out."""
    return [[word for word in line.split() if not word.startswith("--")]
            for line in (DOCKER / "Dockerfile").read_text().splitlines()
            if line and not line.startswith("#")]


def test_the_build_context_is_only_what_the_image_copies():
    import fnmatch

    patterns = [line for line in (ROOT / ".dockerignore").read_text().splitlines()
                if line and not line.startswith("#")]
    assert patterns[0] == "*"  # everything else (a .venv is hundreds of MB) stays home
    allowed = [p[1:].rstrip("/") for p in patterns[1:] if p.startswith("!")]
    sources = [words[1] for words in _dockerfile() if words[0] == "COPY"]
    assert sources and all(any(fnmatch.fnmatch(source.rstrip("/"), pattern)
                               for pattern in allowed) for source in sources)


def test_the_image_s_default_config_path_works_from_its_working_folder(tmp_path):
    # the image's layout rebuilt here: its working folder with configs/ copied in, and the
    # compose files mounted where compose.yaml puts them
    lines = _dockerfile()
    [workdir] = [words[1] for words in lines if words[0] == "WORKDIR"]
    [destination] = [words[2] for words in lines if words[:2] == ["COPY", "configs/"]]
    assert destination.rstrip("/") == f"{workdir}/configs"
    assert any(words[:2] == ["RUN", "mkdir"] and workdir in words and "chown" in words
               for words in lines)  # the user mi20 may write there (a latency log)
    folder = tmp_path / workdir.lstrip("/")
    shutil.copytree(ROOT / "configs", folder / "configs")
    shutil.copy(DOCKER / "compose.toml", folder / "configs" / "compose.toml")
    create_keys(folder / "configs" / "keys")  # where compose.yaml mounts docker/keys
    for command in (["-c", "from mi20.services.system.config import load_system as load; "
                     "load('configs/system.toml'); load('configs/compose.toml')"],
                    ["-m", "mi20.services.cli", "rf", "--help"]):
        done = subprocess.run([sys.executable, *command], cwd=folder, capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0, done.stderr


def test_the_status_container_s_command_runs_here_with_the_same_files(tmp_path):
    """Outside compose's network nothing answers on tcp://estimator:5603: the status command
    must say so in one line and exit 1 (the container then restarts and waits again)."""
    status = yaml.safe_load((DOCKER / "compose.yaml").read_text())["services"]["status"]
    (tmp_path / "configs").mkdir()
    shutil.copy(DOCKER / "compose.toml", tmp_path / "configs" / "compose.toml")
    shutil.copy(ROOT / "configs" / "estimator.toml", tmp_path / "configs" / "estimator.toml")
    create_keys(tmp_path / "configs" / "keys")
    command = [*status["command"][:-1], "1"]  # --wait 1, not 60
    assert status["command"][-2] == "--wait"
    done = subprocess.run([sys.executable, "-m", "mi20.services.cli", *command], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "no world state on tcp://estimator:5603" in done.stdout
    assert "Traceback" not in done.stdout + done.stderr


def test_the_compose_system_file_names_the_containers_and_needs_their_keys(tmp_path):
    shutil.copy(DOCKER / "compose.toml", tmp_path / "compose.toml")
    shutil.copy(ROOT / "configs" / "estimator.toml", tmp_path / "estimator.toml")
    with pytest.raises(ConfigError, match=r"compose.toml: security.keys: .*mi20 keys"):
        load_system(tmp_path / "compose.toml")  # its links leave the host: keys first
    create_keys(tmp_path / "keys")
    system, _ = load_system(tmp_path / "compose.toml")
    assert system.security.keys == str((tmp_path / "keys").resolve())
    assert system.links.world == "tcp://estimator:5603"
    assert system.links.camera == "tcp://vision:5601"
    assert system.radio.port == "socket://sim:5610"


def test_the_image_installs_the_wheel_and_runs_mi20():
    lines = _dockerfile()
    assert lines[0][:2] == ["FROM", "python:3.11-slim"]
    assert any(words[:2] == ["COPY", "dist/*.whl"] for words in lines)
    assert any(words[:2] == ["RUN", "pip"] and any(w.endswith(".whl") for w in words)
               for words in lines)
    assert ["ENTRYPOINT", '["mi20"]'] in lines


def test_the_wheel_holds_only_the_mi20_package(tmp_path):
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(tmp_path), str(ROOT)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    [wheel] = tmp_path.glob("mi20-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    packages = {n.split("/")[0] for n in names if not n.startswith("mi20-")}
    assert packages == {"mi20"}
    assert "mi20/services/cli/__init__.py" in names and "mi20/protocol/radio.py" in names
    for package in ("cli", "nodes", "system", "web"):
        assert f"mi20/services/{package}/__init__.py" in names
    for page in ("index.html", "field.js", "field.css"):  # the field view's static files
        assert f"mi20/services/web/static/{page}" in names
    assert "mi20/sim/physics.py" in names
