"""The module names of earlier releases still import, each with a DeprecationWarning that
says where its names are now, and give the very objects of the new modules."""

import importlib
import sys
import warnings

import pytest

from hcde.deprecated import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_name_imports_with_a_warning_naming_the_new_one(old):
    for name in [m for m in sys.modules if m == old or m.startswith(old + ".")]:
        del sys.modules[name]  # a fresh import, so that the warning is raised again
    with pytest.warns(DeprecationWarning, match=MOVED[old][0].replace(".", r"\.")):
        module = importlib.import_module(old)
    assert module is not None


@pytest.mark.parametrize("old, name, new", [
    ("hcde.continuation", "voltage_path", "hcde.analysis.paths"),
    ("hcde.continuation", "trace_voltage_branch", "hcde.actuator.branches"),
    ("hcde.continuation", "VOLTAGE_ENDS", "hcde.actuator.ends"),
    ("hcde.stability", "equilibria", "hcde.analysis.equilibria"),
    ("hcde.stability", "Hermite", "hcde.solvers.curves"),
    ("hcde.bifurcation", "max_voltage", "hcde.analysis.families"),
    ("hcde.bifurcation", "pressure_maximum", "hcde.membrane.characteristics"),
    ("hcde.viscoelastic", "ViscousBranch", "hcde.materials.branches"),
    ("hcde.viscoelastic.creep", "ViscoelasticActuator", "hcde.time.creep"),
    ("hcde.dynamics", "frequency_response", "hcde.time.oscillator"),
    ("hcde.io.units", "parse_quantity", "hcde.units"),
    ("hcde.material_sets", "MATERIAL_SETS", "hcde.materials.sets"),
])
def test_an_old_name_gives_the_new_object(old, name, new):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        module = importlib.import_module(old)
    assert getattr(module, name) is getattr(importlib.import_module(new), name)


def test_an_unknown_name_of_a_split_module_is_an_attribute_error():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        module = importlib.import_module("hcde.continuation")
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018
