"""Each subpackage of the core lists its public names, and each resolves (lazily: reading
the settings loads no compiled kernel)."""

import importlib
import subprocess
import sys

import pytest

SUBPACKAGES = ("collision", "estimator", "runtime", "team", "sim", "evaluation")


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_every_public_name_resolves(name):
    package = importlib.import_module(f"mi20.{name}")
    assert package.__doc__ and package.__all__
    assert sorted(package.__all__) == dir(package)
    for public in package.__all__:
        assert getattr(package, public) is not None, public


def test_an_unknown_name_is_an_attribute_error():
    import mi20.estimator

    with pytest.raises(AttributeError, match=r"mi20\.estimator.*Estimatr"):
        _ = mi20.estimator.Estimatr


def test_reading_the_settings_loads_no_compiled_kernel():
    code = ("import sys, mi20.estimator.settings, mi20.collision, mi20.estimator\n"
            "print('numba' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == "False"
