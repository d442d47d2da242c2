"""Each subpackage of the core lists its public names, and each resolves (lazily: reading
the settings loads no compiled kernel)."""

import importlib
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

SUBPACKAGES = ("collision", "estimator", "runtime", "team", "sim", "evaluation")


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_every_public_name_is_the_object_its_module_defines(name):
    package = importlib.import_module(f"mi20.{name}")
    assert package.__doc__ and package.__all__
    assert sorted(package.__all__) == dir(package)
    modules = [f"mi20.{name}.{path.stem}" for path in Path(package.__file__).parent.glob("*.py")
               if path.stem != "__init__"]
    for module in modules:  # every submodule loaded: none may shadow a public name
        importlib.import_module(module)
    for public in package.__all__:
        exported = getattr(package, public)
        assert not isinstance(exported, ModuleType), f"{public} is a module"
        homes = [module for module in modules
                 if getattr(sys.modules[module], public, None) is exported]
        assert homes, f"{public} is not what any module of mi20.{name} defines"


def test_an_unknown_name_is_an_attribute_error():
    import mi20.estimator

    with pytest.raises(AttributeError, match=r"mi20\.estimator.*Estimatr"):
        _ = mi20.estimator.Estimatr


def test_reading_the_settings_loads_no_compiled_kernel():
    code = ("import sys, mi20.estimator.settings, mi20.collision, mi20.estimator\n"
            "import mi20.sim.scenarios, mi20.sim.recording, mi20.collision.sat\n"
            "print('numba' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == "False"
