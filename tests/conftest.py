"""Fixtures shared by the test modules, the markers' umbrella and Hypothesis's profile.

Markers (registered in pyproject.toml): ``docs`` (the Sphinx build with executed
tutorials), ``browser`` (the explorer in a headless chromium), ``cluster`` (a Dask
cluster), ``cli`` (``hcde`` run in a subprocess) and ``slow``. Each of the first four
also makes a test ``slow``, so that ``python -m pytest -m "not slow"`` is the one fast
command; a plain ``python -m pytest`` runs everything.
"""

from dataclasses import replace

import pytest
from hypothesis import settings

from hcde import Actuator, Gent, table1_design
from hcde.time.creep import ViscoelasticActuator
from tests.designs import FAST_BRANCHES, TIME_STEPS

#: markers of kinds of test that are slow by their kind: each of them is also ``slow``
SLOW_KINDS = ("docs", "browser", "cluster", "cli")

# The same examples on every run and every machine, so that a verdict does not depend on
# the draw; `--hypothesis-profile=explore` draws new examples to look for new failures.
settings.register_profile("hcde", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("hcde")


def pytest_itemcollected(item):
    if item.get_closest_marker("slow") is None and any(
            item.get_closest_marker(kind) for kind in SLOW_KINDS):
        item.add_marker(pytest.mark.slow)


def _json_style_problems(obj, path: str = "") -> list[str]:
    """Keys of a JSON object that break hcde's one style, "name in SI and name_normalized
    beside it": units in a key (``"voltage [V]"``, ``ring_radius_mm``), ``{"value", "unit"}``
    wrappers, and normalised values without their SI twin."""
    problems = []
    if isinstance(obj, dict):
        for key, value in obj.items():
            where = f"{path}.{key}"
            if any(c in key for c in "[]/ ") or key.endswith(("_mm", "_kV", "_mN", "_kPa", "_s")):
                problems.append(where)
            if key.endswith("_normalized") and key[: -len("_normalized")] not in obj:
                problems.append(where + " (no SI twin)")
            if isinstance(value, dict) and set(value) >= {"value", "unit"}:
                problems.append(where + " ({value, unit})")
            problems += _json_style_problems(value, where)
    elif isinstance(obj, list):
        for i, value in enumerate(obj):
            problems += _json_style_problems(value, f"{path}[{i}]")
    return problems


@pytest.fixture(scope="session")
def json_style_problems():
    """The check of hcde's one JSON style: ``json_style_problems(obj)`` lists the keys
    that break it (an empty list when none does)."""
    return _json_style_problems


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


@pytest.fixture(scope="module")
def snapping():
    """A Gent actuator whose voltage response is S-shaped (snap-through and snap-back)."""
    d = table1_design().with_membranes(prestretch=2.0, material=Gent(100.0))
    return Actuator(replace(d, apex_height=1.0 * d.top.length_unit))


@pytest.fixture(scope="module")
def va():
    """Table 1 with the two fast branches (:data:`tests.designs.FAST_BRANCHES`)."""
    return ViscoelasticActuator(table1_design().with_membranes(branches=FAST_BRANCHES),
                                steps=TIME_STEPS)


@pytest.fixture(scope="module")
def maxima(va):
    """The relaxed and the glassy maximum voltage of :func:`va` [V]."""
    return va.relaxed_max_voltage().state.voltage, va.glassy_max_voltage().state.voltage
