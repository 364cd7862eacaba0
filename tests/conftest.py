"""Fixtures shared by the test modules."""

from dataclasses import replace

import pytest

from hcde import Actuator, table1_design

#: total fluid volume [A^3] of the over-filled (bistable) Table 1 actuator
OVERFILLED = 300.0


@pytest.fixture(scope="module")
def act():
    """The Table 1 actuator, rest state solved."""
    a = Actuator()
    a.rest()
    return a


@pytest.fixture(scope="module")
def bistable():
    """The Table 1 membranes over-filled past the pitchfork: the symmetric rest is unstable."""
    d = table1_design()
    return Actuator(replace(d, apex_height=None, volume=OVERFILLED * d.top.volume_unit))
