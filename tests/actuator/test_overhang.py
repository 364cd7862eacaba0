"""Overhang: a state says whether a membrane's profile reaches outside its ring, in its
JSON, its CSV row and its message (the tutorial's 1.0 mm dot on a 0.72 mm ring does; Table 1
does not), and the rule agrees with the profiles' largest radius."""

from __future__ import annotations

import numpy as np
import pytest

from hcde import Actuator
from hcde.analysis.paths import voltage_path
from hcde.io.config import loads_design
from tests.designs import braille_dot

DOT = braille_dot("1.17 mm", "60 um", "{h0}")


def test_a_1_mm_dot_on_a_072_mm_ring_overhangs():
    act = Actuator(loads_design(DOT.format(h0="1.0 mm")))
    rest = act.rest()
    assert rest.overhang is True and rest.overhang_membranes == ("top",)
    assert rest.to_dict()["overhang"] is True
    assert "overhang: the top membrane bulges outside its ring" in rest.message
    assert rest.verdict == "ok"  # a geometry fact, not a verdict of its own
    top, _ = act.profiles(rest)
    # the profile's widest radius lies outside the 0.72 mm ring (the 0.759 mm)
    assert top.r.max() == pytest.approx(0.759e-3, abs=1e-6)


def test_the_table1_actuator_does_not_overhang(act):
    rest = act.rest()
    assert rest.overhang is False and rest.to_dict()["overhang"] is False
    assert "overhang" not in rest.message
    frame = voltage_path(act, points=5, to=2000.0).to_frame()
    assert "overhang" in frame.columns and not frame["overhang"].any()


@pytest.mark.parametrize("h0, load", [("0.5 mm", None), ("0.7 mm", 0.1e-3), ("0.75 mm", None),
                                      ("0.75 mm", 500.0), ("1.0 mm", 0.3e-3)])
def test_the_rule_agrees_with_the_largest_radius_of_the_profiles(h0, load):
    act = Actuator(loads_design(DOT.format(h0=h0)))
    if load is None:
        state = act.rest()
    elif load > 1.0:
        state = act.solve(voltage=load)
    else:
        state = act.solve(punch_displacement=load)
    top, bottom = act.profiles(state)
    rings = (act.design.top.ring_radius, act.design.bottom.ring_radius)
    beyond = [float(np.max(p.r)) / a - 1 for p, a in zip((top, bottom), rings)]
    # where the rule says so the profile lies outside by more than round-off, else not
    for name, excess in zip(("top", "bottom"), beyond):
        if name in state.overhang_membranes:
            assert excess > 1e-6
        else:
            assert excess < 1e-9
