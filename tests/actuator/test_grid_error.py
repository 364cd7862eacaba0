"""The grid's error control (issue 19, item 4): every state knows its discretisation error,
the grid refines per membrane until it is below the tolerance, or the state says so."""

import json
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from hcde import Actuator, ActuatorDesign, MooneyRivlin, table1_design
from hcde.actuator.grid import estimate
from hcde.actuator.pair import build_pair
from hcde.actuator.problems import free_problem
from hcde.actuator.states import solve_point
from hcde.errors import ConfigError
from hcde.io.config import dump_design, loads_design
from hcde.membrane import kernel as K

#: the worst of the issue's bulging Mooney-Rivlin pairs: top prestretch 4.76, bottom
#: prestretch 1.68, 150 um and 5.6 kPa, rest apex height 1.34 A. Its bottom membrane
#: bulges to an apex stretch of 37: at 120 steps its clamp is off by 2.7 %
WORST_REST = (4.995542801514859, 0.7387466012516049, 37.30658388794837)
#: its fluid volume / A^3 (top units) at 120 steps
WORST_TOTAL = 600314.6006165119


def worst_design() -> ActuatorDesign:
    base = table1_design()
    top = replace(base.top, prestretch=4.76, material=MooneyRivlin())
    bottom = replace(base.bottom, prestretch=1.68, material=MooneyRivlin(), thickness=150e-6,
                     shear_modulus=5.6e3)
    return ActuatorDesign(top=top, bottom=bottom, apex_height=1.34 * top.ring_radius / 4.76)


def worst_actuator(**options) -> Actuator:
    """The worst design at its rest fluid volume, from its known rest: the design's own
    rest solve from a spherical cap can fail in a process that has solved a neo-Hookean
    membrane before (the compiled free-membrane Newton then gives up on Mooney-Rivlin
    shots and the damped one does not reach this far), which is not what is tested here."""
    guess = SimpleNamespace(top_stretch=WORST_REST[0], pressure_n=WORST_REST[1],
                            bottom_stretch=WORST_REST[2])
    return Actuator(worst_design(), total_volume=WORST_TOTAL, rest_guess=guess, **options)


def true_errors(design, x, total, steps, reference=7680):
    """(top, bottom) errors of the state x = (st, p, sb) solved at ``steps``: its shots
    against a shot of ``reference`` steps, in the estimate's measure (clamps and apex
    heights over the ring radius, volumes over the fluid's)."""
    pair, ref = build_pair(design, steps), build_pair(design, reference)
    pt = solve_point(free_problem(pair, total), x, "state")
    st, p, sb = pt.x
    out = []
    vref = abs(pt.top_out[K.V_END]) + pair.kv * abs(pt.bottom_out[K.V_END])
    for m, o, args, share in ((ref.top, pt.top_out, (st, p, 0.0), 1.0),
                              (ref.bottom, pt.bottom_out, (sb, pair.kp * p, 0.0), pair.kv)):
        c = m.shot(K.APEX, *args).out
        lam = m.prestretch
        out.append(max(abs(c[K.R_END] - o[K.R_END]) / lam, abs(c[K.Z_END] - o[K.Z_END]) / lam,
                       share * abs(c[K.V_END] - o[K.V_END]) / vref))
    est = estimate(pair, free_problem(pair, total), pt, 1e-8, cover=False)
    return out, (est.top_error, est.bottom_error)


def test_a_table1_state_is_not_refined_and_its_estimate_is_tiny():
    act = Actuator()
    for state in (act.rest(), act.solve(voltage=2500.0), act.max_voltage().state,
                  act.solve(punch_displacement=0.5e-3)):
        assert state.membrane_steps == (120, 120)
        assert 0.0 < state.grid_error < 5e-9
        assert not state.grid_flagged and "inaccurate" not in state.message
    assert act.solve(voltage=2500.0).verdict == "ok"


def test_the_estimate_follows_the_true_error_on_table1():
    d = table1_design()
    act = Actuator(d)
    rest = act.rest()
    x = [rest.top_stretch, rest.pressure_n, rest.bottom_stretch]
    true, est = true_errors(d, x, act.total_volume, 120)
    for t, e in zip(true, est):
        assert t / 2 < e < 2 * t


def test_the_estimate_follows_the_true_error_on_the_worst_bulging_design():
    # the true error: the state's shots against 7680 steps (1920 steps are off by 1.6e-7,
    # too close to the errors at 960 steps)
    ratios = {}
    for steps in (120, 240, 480, 960):
        true, est = true_errors(worst_design(), list(WORST_REST), WORST_TOTAL, steps)
        ratios[steps] = [e / t for t, e in zip(true, est)]
    # at 120 steps (a 2.7 % clamp error) the grid is short of its asymptotic range and the
    # estimate falls short by about three: six orders above the tolerance, it refines all
    # the same; from 240 steps on it is within a factor of two
    assert 1 / 4 < ratios[120][1] < 2
    for steps in (240, 480, 960):
        assert all(1 / 2 < r < 2 for r in ratios[steps]), (steps, ratios[steps])


def test_refinement_brings_the_worst_design_within_its_tolerance():
    act = worst_actuator()
    rest = act.rest()
    top_steps, bottom_steps = rest.membrane_steps
    assert top_steps == 120 and bottom_steps > 120  # per membrane: only the bottom refines
    assert rest.grid_error <= 1e-8 and not rest.grid_flagged
    # re-integrated on a finer grid, the clamps and the volume hold to 1e-8
    fine = build_pair(act.design, 2 * bottom_steps)
    bot = fine.bottom.shot(K.APEX, rest.bottom_stretch, fine.kp * rest.pressure_n, 0.0)
    top = fine.top.shot(K.APEX, rest.top_stretch, rest.pressure_n, 0.0)
    assert abs(bot.r_end - fine.bottom.prestretch) / fine.bottom.prestretch < 1e-8
    assert abs(top.volume + fine.kv * bot.volume - act.total_volume) < 1e-8 * act.total_volume
    # a state under voltage refines too, and its profiles come from its own grid
    state = act.solve(voltage=0.3 * act.max_voltage().state.voltage)
    assert state.grid_error <= 1e-8 and state.membrane_steps[1] > 120
    _, bottom = act.raw_profiles(state)
    assert abs(bottom.r[-1] - fine.bottom.prestretch) < 1e-8 * fine.bottom.prestretch


def test_a_state_that_cannot_reach_its_tolerance_is_flagged():
    act = worst_actuator(grid_tolerance=1e-13)
    rest = act.rest()
    assert rest.grid_flagged and rest.grid_error > 1e-13
    assert rest.verdict == "inaccurate" and rest.status == "inaccurate"
    assert "inaccurate: the grid's discretisation error estimate" in rest.message
    d = rest.to_dict()
    assert d["grid_flagged"] is True and d["verdict"] == "inaccurate"
    assert d["grid_error"] == rest.grid_error and len(d["grid_steps"]) == 2
    json.dumps(d)


def test_the_grid_tolerance_is_an_option_of_the_actuator_and_the_design_file():
    assert Actuator().grid_tolerance == 1e-8
    assert Actuator(grid_tolerance=1e-6).grid_tolerance == 1e-6
    d = replace(table1_design(), grid_tolerance=1e-7)
    assert Actuator(d).grid_tolerance == 1e-7
    assert Actuator(d, grid_tolerance=1e-9).grid_tolerance == 1e-9
    assert d == table1_design()  # a numerical setting: no part in ==
    again = loads_design(dump_design(d))
    assert again.grid_tolerance == 1e-7
    assert "grid_tolerance = 1e-07" in dump_design(d)
    for bad in (0.0, -1e-8, 1.0, math.nan, "1e-8", True):
        with pytest.raises(ConfigError, match="grid_tolerance must be a number in"):
            Actuator(grid_tolerance=bad)
    with pytest.raises(ConfigError, match="grid_tolerance"):
        loads_design(dump_design(table1_design()).replace(
            'name = "table1"', 'name = "table1"\ngrid_tolerance = 0.5'))


def test_a_covered_state_makes_its_estimate_when_read():
    act = Actuator(table1_design().with_membranes(prestretch=4.0003))
    states = [act.solve(voltage=v) for v in np.linspace(1000.0, 1010.0, 4)]
    # states this close share the cover of the first one estimated ...
    assert any(s.grid_estimate is None for s in states)
    # ... and each makes its own estimate when read
    for s in states:
        assert 0.0 < s.grid_error < 5e-9
