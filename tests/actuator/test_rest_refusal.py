"""A rest state that cannot exist is refused after a few shots: the pressure the top
membrane needs against the largest the bottom's inflation reaches (found once per
membrane); a rest state that exists is the same as the traced inflation's."""

from __future__ import annotations

import pytest

from hcde import Actuator
from hcde.errors import Infeasible
from hcde.io.config import loads_design
from hcde.membrane import characteristics as C
from hcde.membrane.model import Membrane
from tests.designs import braille_dot

DOT = braille_dot("1.6 mm", "{bottom}", "{h0}")


def _counting(monkeypatch):
    shots = {"n": 0}
    real = Membrane.shot

    def shot(self, *args, **kwargs):
        shots["n"] += 1
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Membrane, "shot", shot)
    return shots


def test_a_fluid_the_bottom_cannot_hold_is_refused_with_both_pressures(monkeypatch):
    design = loads_design(DOT.format(bottom="30 um", h0="0.6 mm"))
    act = Actuator(design)
    rising = C.rising_inflation(act.pair.bottom)  # the bottom membrane's, kept
    shots = _counting(monkeypatch)
    with pytest.raises(Infeasible) as err:
        act.rest()
    assert shots["n"] <= 10  # the top's state at its height and nothing traced
    text = str(err.value)
    p_max = rising.largest * design.bottom.pressure_unit
    assert f"holds at most {p_max:.6g} Pa" in text and "pressure maximum" in text
    # the top needs more than that: its free state at the apex height says how much
    top = act.pair.top.free_state(apex_height=design.apex_height / design.top.length_unit)
    needed = top.pressure * design.top.pressure_unit
    assert f"fluid pressure of {needed:.6g} Pa" in text and needed > p_max


def test_a_thicker_bottom_holds_it_and_its_rest_is_the_inflation_from_flat():
    design = loads_design(DOT.format(bottom="100 um", h0="0.6 mm"))
    rest = Actuator(design).rest()
    assert rest.verdict == "ok"
    assert rest.top_apex_height == pytest.approx(0.6e-3, rel=1e-10)
    act = Actuator(design)
    # the same bottom state as the inflation traced from flat to the pressure
    reached = C.inflated_to_pressure(act.pair.bottom, act.pair.kp * rest.pressure_n)
    assert reached is not None
    assert rest.bottom_stretch == pytest.approx(reached[0], rel=1e-3)  # the trace's node
    # and on the rising part: below the bottom's pressure maximum
    assert rest.bottom_stretch < C.rising_inflation(act.pair.bottom).apex_stretch
