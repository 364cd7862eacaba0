"""The compiled ramp of a sweep (hcde.actuator.fastpair.free_pair_ramp) gives the states,
verdicts and stops of the state-by-state ramp it stands in for, on designs of every kind,
and hands a level it cannot solve to the damped Newton."""

from dataclasses import replace

import numpy as np
import pytest

from hcde import Actuator, ActuatorDesign, Gent, MembraneDesign, MooneyRivlin, NeoHookean, table1_design
from hcde.actuator import pair as P
from hcde.actuator.fastpair import RAMP_DONE, RAMP_HANDOVER, RAMP_STOP
from hcde.actuator.ramps import field_slope
from hcde.analysis.paths import voltage_path


def _mixed():
    top = MembraneDesign(ring_radius=5e-3, prestretch=4.0, thickness=60e-6,
                         material=NeoHookean(), shear_modulus=20e3)
    bottom = MembraneDesign(ring_radius=5.5e-3, prestretch=3.5, thickness=45e-6,
                            material=Gent(jm=60.0), shear_modulus=30e3)
    return ActuatorDesign(top=top, bottom=bottom, apex_height=0.6e-3)


def _large_volume():
    # a small top ring over a wide, thick bottom: 6e3 top A^3 of fluid (its equation scaled)
    t1 = table1_design()
    return replace(t1, top=replace(t1.top, ring_radius=1e-3),
                   bottom=replace(t1.bottom, ring_radius=6e-3, thickness=400e-6),
                   apex_height=0.3e-3)


def _mooney():
    t1 = table1_design()
    law = MooneyRivlin(c2_fraction=0.1)
    return replace(t1, top=replace(t1.top, material=law), bottom=replace(t1.bottom, material=law))


DESIGNS = {"table1": table1_design, "mixed": _mixed, "large-volume": _large_volume, "mooney": _mooney}


def _sweep(design, fraction, points, monkeypatch, *, compiled):
    if not compiled:
        monkeypatch.setattr(P.PairProblem, "quick_ramp", lambda self, *a, **k: None)
    vmax = Actuator(design).max_voltage().si
    try:
        return voltage_path(Actuator(design), points=points, to=fraction * vmax)
    finally:
        monkeypatch.undo()


def _same_states(a, b, rtol):
    assert len(a.states) == len(b.states)
    for s, t in zip(a.states, b.states):
        assert (s.verdict, s.status, s.stable, s.control) == (t.verdict, t.status, t.stable,
                                                               t.control)
        for name in ("top_stretch", "pressure_n", "bottom_stretch"):
            assert getattr(s, name) == pytest.approx(getattr(t, name), rel=rtol, abs=1e-12)
        assert s.stability == pytest.approx(t.stability, rel=1e-6, abs=1e-12)
        assert s.residual == t.residual  # the same sums: the same residual to the bit


# the tall dome costs a second a sweep: the fast tier keeps the other designs
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "large-volume"
                                  else n for n in DESIGNS])
@pytest.mark.parametrize("fraction", [0.9, 1.0, 1.3])
def test_a_sweep_has_the_states_of_the_state_by_state_ramp(name, fraction, monkeypatch):
    # below the maximum voltage, at it (the ramp stops next to the fold, the branch decides)
    # and beyond it (the ramp stops, the traced branch takes over)
    design = DESIGNS[name]()
    compiled = _sweep(design, fraction, 60, monkeypatch, compiled=True)
    plain = _sweep(design, fraction, 60, monkeypatch, compiled=False)
    assert compiled.status == plain.status
    _same_states(compiled, plain, 1e-9)


def test_a_level_the_compiled_newton_gives_up_is_solved_by_the_damped_one(monkeypatch):
    # no iteration allowed: the compiled ramp hands over every level whose prediction is not
    # already converged, and the damped Newton (QUICK_ITERATIONS = 0 there too) solves it
    design = table1_design()
    reference = _sweep(design, 0.9, 40, monkeypatch, compiled=True)
    endings = []
    original = P.PairProblem.quick_ramp

    def recording(self, *args, **kwargs):
        out = original(self, *args, **kwargs)
        endings.append(out[1])
        return out

    monkeypatch.setattr(P, "QUICK_ITERATIONS", 0)
    monkeypatch.setattr(P.PairProblem, "quick_ramp", recording)
    act = Actuator(design)
    act.rest()
    handed = voltage_path(act, points=40, to=0.9 * Actuator(design).max_voltage().si)
    monkeypatch.undo()
    assert RAMP_HANDOVER in endings
    _same_states(handed, reference, 1e-9)


def test_the_compiled_ramp_reports_its_levels_and_how_it_ended():
    act = Actuator()
    rest = act.rest()
    e2_max = act.max_voltage().state.e2
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    h0 = rest.normalized("top_apex_height")
    levels = list(np.linspace(0.02, 0.9, 12) * e2_max)
    prob = act.voltage_problem(levels[0])
    count, ended, rows = prob.quick_ramp(levels, [(0.0, x_rest)], h0, 0.0)
    assert (count, ended) == (12, RAMP_DONE)
    for k, e2 in enumerate(levels):
        state = act.solve_voltage(e2)
        assert rows["x"][k] == pytest.approx([state.top_stretch, state.pressure_n,
                                              state.bottom_stretch], rel=1e-9)
        assert rows["info"][k, 2] < 1e-10  # the residual at x, below the tolerance
    # the stroke must grow: a ramp told its last stroke is already beyond stops at once
    count, ended, _ = prob.quick_ramp(levels, [(0.0, x_rest)], h0, 10.0)
    assert (count, ended) == (0, RAMP_STOP)
    # past the maximum voltage the iteration gives up: the level is handed over
    beyond = [0.5 * e2_max, 1.5 * e2_max]
    count, ended, _ = prob.quick_ramp(beyond, [(0.0, x_rest)], h0, 0.0)
    assert (count, ended) in ((1, RAMP_HANDOVER), (1, RAMP_STOP))


def test_the_ramp_predicts_with_the_polynomial_through_its_solutions():
    from hcde.actuator.fastpair import ramp_prediction
    from hcde.actuator.pair import ramp_arrays

    def exact(e):  # a quadratic in e2 per unknown: the three-point polynomial is exact
        return np.array([1.0 + 2.0 * e - 3.0 * e * e, 0.5 - e + e * e, 4.0 + 0.1 * e * e])

    done = [(e, exact(e)) for e in (0.0, 0.01, 0.025, 0.04)]  # the last three are used
    guess = np.empty(3)
    ramp_prediction(*ramp_arrays(done), 0.07, guess)
    assert guess == pytest.approx(exact(0.07), rel=1e-12)
    ramp_prediction(*ramp_arrays(done[:1]), 0.07, guess)  # from rest alone: the rest state
    assert guess.tolist() == exact(0.0).tolist()


def test_a_ramp_goes_on_while_the_stroke_grows_near_its_prediction():
    from hcde.actuator.fastpair import ramp_goes_on

    last, guess = np.array([4.0, 0.5, 4.0]), np.array([4.1, 0.52, 4.1])
    near, far = guess + 1e-6, guess + 0.3  # off its prediction by more than half its step
    assert ramp_goes_on(near, guess, last, 2, 0.2, 0.1)
    assert not ramp_goes_on(far, guess, last, 2, 0.2, 0.1)  # another branch
    assert ramp_goes_on(far, guess, last, 1, 0.2, 0.1)  # one solution: no prediction to trust
    assert not ramp_goes_on(near, guess, last, 2, 0.1, 0.1)  # the stroke stopped growing
    assert not ramp_goes_on(near, guess, last, 2, float("nan"), 0.1)


def test_the_slope_at_a_state_of_the_compiled_ramp_is_evaluated_anew():
    # a ramp's problem carries the Jacobian's columns for the verdict, not F or J
    act = Actuator()
    rest = act.rest()
    e2 = 0.5 * act.max_voltage().state.e2
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    prob = act.voltage_problem(e2)
    count, _, rows = prob.quick_ramp([e2], [(0.0, x_rest)], rest.normalized("top_apex_height"), 0.0)
    assert count == 1
    prob.adopt_jacobian(rows["info"][0, 3:6], rows["top_jac"][0], rows["bottom_jac"][0])
    slope = field_slope(prob, rows["x"][0])
    reference = field_slope(act.voltage_problem(e2), rows["x"][0])
    assert slope == pytest.approx(reference, rel=1e-9)


@pytest.mark.parametrize("fraction", [0.9, 1.3])
def test_a_sweeps_progress_counts_up_once_to_its_points(fraction):
    calls = []
    vmax = Actuator().max_voltage().si
    path = voltage_path(Actuator(), points=30, to=fraction * vmax,
                        progress=lambda done, total: calls.append((done, total)))
    done = [d for d, _ in calls]
    assert done == sorted(set(done)) and done[-1] == 30 and {t for _, t in calls} == {30}
    assert len(path.states) == 30 + (fraction > 1.0)  # past the maximum: the fold inserted
