"""The rising part of a free membrane's characteristic and its largest pressure
(:func:`hcde.membrane.characteristics.rising_inflation`): the same maximum as the traced
characteristic's (:func:`pressure_maximum`, found by another route), monotone nodes, a
stretch limit named, and one computation per membrane."""

from __future__ import annotations

import numpy as np
import pytest

from hcde.errors import NoEquilibrium
from hcde.materials import Gent, MooneyRivlin, NeoHookean
from hcde.membrane import characteristics as C
from hcde.membrane.model import Membrane


@pytest.mark.parametrize("material, lam", [(NeoHookean(), 1.5), (NeoHookean(), 4.0),
                                           (Gent(jm=100.0), 1.2), (NeoHookean(), 2.5)])
def test_the_largest_pressure_is_the_pressure_maximum(material, lam):
    m = Membrane(material, lam)
    rising = C._rising_inflation(m, 0.0)
    pm = C.pressure_maximum(m)
    assert rising.end == "pressure_maximum"
    assert rising.largest == pytest.approx(pm.pressure, rel=1e-9)
    assert rising.apex_stretch == pytest.approx(pm.apex_stretch, rel=1e-7)
    assert rising.apex_height == pytest.approx(pm.apex_height, rel=1e-6)
    assert rising.volume == pytest.approx(pm.volume, rel=1e-6)
    # the nodes rise from the flat membrane to the maximum
    assert rising.stretch[0] == lam and rising.pressure[0] == 0.0
    assert np.all(np.diff(rising.pressure) > 0) and np.all(np.diff(rising.stretch) > 0)
    # a pressure below the maximum is met on the rising part: a free state there
    p = 0.6 * rising.largest
    s = rising.stretch_at(p)
    assert lam < s < rising.apex_stretch
    assert rising.stretch_at(1.01 * rising.largest) is None


def test_the_neo_hookean_maximum_of_a_thin_spherical_balloon_limit():
    # a prestretched neo-Hookean membrane: the pressure maximum falls like 2 / lambda as the
    # prestretch grows (p ~ 2 s / (l rho), and the maximum sits near the hemisphere)
    ps = [C._rising_inflation(Membrane(NeoHookean(), lam), 0.0).largest for lam in (4.0, 6.0)]
    assert ps[0] * 4.0 == pytest.approx(2.0, rel=1e-4)
    assert ps[1] * 6.0 == pytest.approx(2.0, rel=1e-4)


def test_a_law_whose_pressure_rises_to_its_stretch_limit_says_so():
    m = Membrane(Gent(jm=100.0), 4.0)
    rising = C._rising_inflation(m, 0.0)
    assert rising.end == "stretch_limit"
    with pytest.raises(NoEquilibrium, match="no maximum"):
        C.pressure_maximum(m, v_max=float(2.0 * rising.volume))
    # the largest pressure lies at the last node, where the apex nears the limit
    assert rising.largest == rising.pressure[-1]
    assert float(m.material.stretch_margin(rising.apex_stretch, rising.apex_stretch)) \
        < 10 * C.STRETCH_MARGIN


def test_a_mooney_rivlin_inflation_without_a_maximum_is_not_called_closed():
    rising = C._rising_inflation(Membrane(MooneyRivlin(c2_fraction=0.1), 2.5), 0.0)
    assert rising.end == "no_maximum"


def test_each_membrane_is_followed_once(monkeypatch):
    calls = []
    real = C._rising_inflation
    monkeypatch.setattr(C, "_rising_inflation", lambda m, e2: calls.append(m) or real(m, e2))
    m = Membrane(NeoHookean(), 3.3)
    first = C.rising_inflation(m)
    again = C.rising_inflation(Membrane(NeoHookean(), 3.3))  # an equal membrane
    assert again is first and len(calls) == 1
