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
from mi20.services.security import (
    KEY_OWNERS,
    OBSERVER,
    Keyring,
    create_keys,
    is_loopback,
    missing_keys,
)
from mi20.services.system.config import MODULES, load_system

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"


#: Which keys each container signs its links with (status and ui watch as the observer).
IDENTITY = {**{name: name for name in MODULES}, "status": OBSERVER, "ui": OBSERVER}


def test_compose_runs_one_container_per_module_and_one_for_the_status_on_one_network():
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    services = compose["services"]
    assert set(services) == {*MODULES, "status", "ui"}
    for name, service in services.items():
        assert service["image"] == "mi20"
        assert service["command"][:3] == [name, "--config", "configs/compose.toml"]
        assert "networks" not in service  # compose's default network (the override: host's)
        if name in MODULES:  # each module logs its activity, for docker compose logs
            assert service["command"][3:] == ["--report-every", "5"]
    assert services["status"]["tty"] is True
    # the field view: published on the host's loopback only
    assert services["ui"]["command"][3:] == ["--listen", "0.0.0.0:8020"]
    assert services["ui"]["ports"] == ["127.0.0.1:8020:8020"]
    assert not any("devices" in service for service in services.values())  # no dongle needed


def test_each_container_mounts_every_public_key_and_its_own_secret_key_only():
    services = yaml.safe_load((DOCKER / "compose.yaml").read_text())["services"]
    for name, service in services.items():
        keys = {v.split(":")[0] for v in service["volumes"] if v.startswith("./keys")}
        assert "./keys" not in keys  # never the whole folder, every secret in it
        assert keys == {f"./keys/{owner}.key" for owner in KEY_OWNERS} | {
            f"./keys/{IDENTITY[name]}.key_secret"}, name
        for volume in service["volumes"]:
            if volume.startswith("./keys/"):
                source, target, mode = volume.split(":")
                assert target == f"/opt/mi20/configs/keys/{Path(source).name}" and mode == "ro"


def test_each_container_s_keys_alone_start_its_links(tmp_path):
    """The files compose.yaml gives one container are enough for its command's keys."""
    services = yaml.safe_load((DOCKER / "compose.yaml").read_text())["services"]
    made = tmp_path / "made"
    create_keys(made)
    links = {"world": "tcp://estimator:5603", "camera": "tcp://vision:5601"}
    for name, service in services.items():
        mine = tmp_path / name / "keys"
        mine.mkdir(parents=True)
        for volume in service["volumes"]:
            if volume.startswith("./keys/"):
                shutil.copy(made / Path(volume.split(":")[0]).name, mine)
        assert missing_keys(mine) == []
        Keyring.load(mine, IDENTITY[name], links)
        others = set(KEY_OWNERS) - {IDENTITY[name]}
        assert not any((mine / f"{other}.key_secret").exists() for other in others)


def test_the_hardware_override_hears_ssl_vision_on_the_host_s_network(tmp_path):
    base = yaml.safe_load((DOCKER / "compose.yaml").read_text())["services"]
    override = yaml.safe_load((DOCKER / "compose.hardware.yaml").read_text())["services"]
    assert set(override) <= set(base)
    assert any(d.startswith("/dev/ttyUSB0:") for d in override["rf"]["devices"])
    assert override["sim"]["profiles"] == ["simulator"]  # never started without --profile
    for name in set(base) - {"sim"}:  # multicast from the LAN: the host's network, every one
        assert override[name]["network_mode"] == "host", name
        # compose merges volumes by their path in the container: this one replaces the
        # simulated field's system file, the keys stay as compose.yaml mounts them
        assert override[name]["volumes"] == [
            "./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro"]
    assert override["ui"]["command"][3:] == ["--listen", "127.0.0.1:8020"]  # host: loopback
    shutil.copy(DOCKER / "compose.hardware.toml", tmp_path / "compose.toml")
    shutil.copy(ROOT / "configs" / "estimator.toml", tmp_path / "estimator.toml")
    create_keys(tmp_path / "keys")
    system, _ = load_system(tmp_path / "compose.toml")
    assert system.radio.port == "/dev/ttyUSB0" and system.links.truth == ""
    assert system.decision.policy == "hold"
    assert system.vision.source == "ssl-vision"
    assert all(is_loopback(url) for url in system.links.by_key().values() if url)


def _instructions() -> list[list[str]]:
    """The Dockerfile's instructions as words."""
    return [line.split() for line in (DOCKER / "Dockerfile").read_text().splitlines()
            if line and not line.startswith("#")]


def _dockerfile() -> list[list[str]]:
    """The Dockerfile's instructions as words, options such as COPY's --chown left out."""
    return [[word for word in words if not word.startswith("--")] for words in _instructions()]


def _stages() -> list[list[list[str]]]:
    """The Dockerfile's build stages, each its instructions from its FROM."""
    stages: list[list[list[str]]] = []
    for words in _instructions():
        if words[0] == "FROM":
            stages.append([])
        stages[-1].append(words)
    return stages


def test_the_build_context_is_only_what_the_image_copies():
    import fnmatch

    patterns = [line for line in (ROOT / ".dockerignore").read_text().splitlines()
                if line and not line.startswith("#")]
    assert patterns[0] == "*"  # everything else (a .venv is hundreds of MB) stays home
    allowed = [p[1:].rstrip("/") for p in patterns[1:] if p.startswith("!")]
    sources = [source for words in _instructions() if words[0] == "COPY"
               and not any(w.startswith("--from") for w in words)
               for source in [w for w in words[1:] if not w.startswith("--")][:-1]]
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


def test_the_image_builds_its_one_wheel_and_installs_it_and_runs_mi20():
    """A dist/ with two wheels once made the image's install fail: the image builds its own
    wheel from the sources in a first stage, into a folder of its own."""
    build, image = _stages()
    assert build[0][:2] == ["FROM", "python:3.11-slim"] and build[0][2:] == ["AS", "wheel"]
    [wheel_run] = [w for w in build if w[:3] == ["RUN", "pip", "wheel"]]
    assert "--no-deps" in wheel_run and wheel_run[wheel_run.index("-w") + 1] == "/wheel"
    assert image[0] == ["FROM", "python:3.11-slim"]
    assert ["COPY", "--from=wheel", "/wheel/", "/tmp/wheels/"] in image
    assert not any("dist" in word for words in _instructions() for word in words)
    assert any(words[:3] == ["RUN", "pip", "install"] and "/tmp/wheels/mi20-*.whl" in words
               for words in image)
    assert ["ENTRYPOINT", '["mi20"]'] in image


def test_the_image_compiles_the_kernels_when_it_is_built():
    """As the image's user, into the cache folder the containers read (MI20_CACHE_DIR), after
    the install: a container then never waits on numba."""
    image = _stages()[-1]
    user = image.index(["USER", "mi20"])
    [env] = [k for k, w in enumerate(image) if w[:2] == ["ENV", "MI20_CACHE_DIR=/opt/mi20/cache"]]
    [compile_] = [k for k, w in enumerate(image)
                  if w == ["RUN", "MI20_JIT=compile", "python", "-m", "mi20.services.kernels"]]
    install = next(k for k, w in enumerate(image) if w[:3] == ["RUN", "pip", "install"])
    assert install < user < compile_ and env < compile_
    # for any CPU, not the build machine's: numba keys its cache by the CPU (an ENV, so the
    # containers look for the same entries)
    [generic] = [k for k, w in enumerate(image) if w == ["ENV", "NUMBA_CPU_NAME=generic"]]
    assert generic < compile_
    assert any(w[:2] == ["RUN", "useradd"] and "--uid" in w and w[w.index("--uid") + 1] == "1000"
               for w in image)  # the uid the keys are given to (docs/networked.md)
    assert any(w[:2] == ["RUN", "mkdir"] and "/opt/mi20/cache" in w and "chown" in w
               for w in image)


def test_the_keys_ownership_step_is_in_the_manual():
    page = (ROOT / "docs" / "networked.md").read_text()
    section = page[page.index("## In containers"):]
    steps = [line for line in section.splitlines() if line.startswith("    ")]
    assert "    mi20 keys docker/keys" in steps
    assert "    sudo chown -R 1000 docker/keys" in steps  # the image's user, uid 1000


def test_the_wheel_holds_only_the_mi20_package(tmp_path):
    """Built as the image's first stage builds it: from what its COPY lines take."""
    source = tmp_path / "src"
    for words in _stages()[0]:
        if words[0] == "COPY":
            *copied, _ = [w for w in words[1:] if not w.startswith("--")]
            for name in copied:
                if (ROOT / name).is_dir():
                    shutil.copytree(ROOT / name, source / name,
                                    ignore=shutil.ignore_patterns("__pycache__"))
                else:
                    source.mkdir(exist_ok=True)
                    shutil.copy(ROOT / name, source / name)
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(tmp_path / "wheel"), str(source)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    [wheel] = (tmp_path / "wheel").glob("mi20-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    packages = {n.split("/")[0] for n in names if not n.startswith("mi20-")}
    assert packages == {"mi20"}
    assert "mi20/services/cli/__init__.py" in names and "mi20/protocol/radio.py" in names
    for package in ("cli", "nodes", "system", "web"):
        assert f"mi20/services/{package}/__init__.py" in names
    for page in ("index.html", "field.js", "field.css"):  # the field view's static files
        assert f"mi20/services/web/static/{page}" in names
    assert "mi20/sim/physics.py" in names
