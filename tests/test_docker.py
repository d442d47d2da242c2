"""docker/: no engine runs here, so the files are parsed and checked, and the wheel the
image installs is built and looked into."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import yaml

from mi20.services.system_config import MODULES, load_system

ROOT = Path(__file__).resolve().parent.parent
DOCKER = ROOT / "docker"


def test_compose_runs_one_container_per_module_on_one_network():
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    services = compose["services"]
    assert set(services) == set(MODULES)
    for name, service in services.items():
        assert service["image"] == "mi20"
        assert service["command"][:2] == [name, "--config"]
        assert service["networks"] == ["mi20"]
    assert any("/dev/ttyUSB0" in d for d in services["rf"]["devices"])
    assert "mi20" in compose["networks"]


def test_the_compose_system_file_names_the_containers(tmp_path):
    shutil.copy(DOCKER / "compose.toml", tmp_path / "compose.toml")
    shutil.copy(ROOT / "configs" / "estimator.toml", tmp_path / "estimator.toml")
    system, _ = load_system(tmp_path / "compose.toml")
    assert system.links.world == "tcp://estimator:5603"
    assert system.links.camera == "tcp://vision:5601"
    assert system.radio.port == "socket://sim:5610"


def test_the_image_installs_the_wheel_and_runs_mi20():
    lines = [line.split() for line in (DOCKER / "Dockerfile").read_text().splitlines()
             if line and not line.startswith("#")]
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
    assert "mi20/services/cli.py" in names and "mi20/protocol/radio.py" in names
    assert "mi20/sim/physics.py" in names
