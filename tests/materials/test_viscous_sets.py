"""Built-in VHB 4910 parameter sets: values and units as published, lookup by name."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hcde.errors import ConfigError
from hcde.time import PARAMETER_SETS, Viscoelastic, parameter_set


def test_known_names_and_one_line_error_for_an_unknown_one():
    assert set(PARAMETER_SETS) == {"hossain2012", "wang2016"}
    assert parameter_set(" Wang2016 ") is PARAMETER_SETS["wang2016"]
    with pytest.raises(ConfigError) as info:
        parameter_set("vhb")
    msg = str(info.value)
    assert "hossain2012" in msg and "wang2016" in msg and "'vhb'" in msg and "\n" not in msg


@pytest.mark.parametrize("name,mu,branches", [
    ("hossain2012", 13.7e3, [(56.4e3, 0.82), (31.5e3, 10.7), (19.8e3, 500.0)]),
    ("wang2016", 15.36e3, [(26.06e3, 0.6074), (26.53e3, 6.56), (10.83e3, 61.25)]),
])
def test_values_in_pascal_and_seconds(name, mu, branches):
    ps = parameter_set(name)
    assert ps.shear_modulus == mu
    assert [(b.shear_modulus, b.relaxation_time) for b in ps.branches] == branches
    assert isinstance(ps.viscoelastic(), Viscoelastic)
    g, tau = ps.viscoelastic().arrays(ps.shear_modulus)
    assert np.all(np.diff(tau) > 0)
    # VHB's glassy/relaxed stiffness ratio is a few, not a few thousand: moduli share a unit
    assert 3.0 < 1.0 + g.sum() < 10.0
    assert ps.source and ps.conditions and "not" in ps.verification


def test_wang2016_equilibrium_constants():
    eq = parameter_set("wang2016").equilibrium
    lam_l = eq["locking_stretch"]
    assert eq["hcde_constants"]["jm"] == pytest.approx(3 * (lam_l**2 - 1))
    # the Arruda-Boyce factor at rest, (lambda_L / 3) L^-1(1 / lambda_L), quoted in the module
    b = brentq(lambda b: 1 / math.tanh(b) - 1 / b - 1 / lam_l, 1e-6, 50.0, xtol=1e-15)
    assert lam_l / 3 * b == pytest.approx(1.0172, abs=5e-5)
    assert lam_l / 3 * b == pytest.approx(1 + 3 / (5 * lam_l**2) + 99 / (175 * lam_l**4), abs=2e-5)
