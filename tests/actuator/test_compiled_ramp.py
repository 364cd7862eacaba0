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
    from hcde.actuator.fastpair import RAMP_HISTORY, ramp_prediction
    from hcde.actuator.pair import ramp_arrays

    def exact(e):  # of degree RAMP_HISTORY - 1: the polynomial through the window is exact
        return np.array([1.0 + 2.0 * e - 3.0 * e * e, 0.5 - e + e ** (RAMP_HISTORY - 1),
                         4.0 + 0.1 * e * e])

    es = [0.01 * (k + 1) for k in range(RAMP_HISTORY + 2)]
    # the two oldest are garbage: only the last RAMP_HISTORY solutions enter the polynomial
    done = [(e, exact(e) + (1e3 if k < 2 else 0.0)) for k, e in enumerate(es)]
    guess = np.empty(3)
    e_next = es[-1] + 0.01
    ramp_prediction(*ramp_arrays(done), e_next, guess)
    assert guess == pytest.approx(exact(e_next), rel=1e-9)
    ramp_prediction(*ramp_arrays(done[-1:]), e_next, guess)  # one solution: itself
    assert guess.tolist() == done[-1][1].tolist()


def test_the_prediction_drops_old_solutions_that_would_amplify_their_errors():
    from hcde.actuator.fastpair import ramp_prediction
    from hcde.actuator.pair import ramp_arrays

    def line(e):
        return np.array([1.0 + e, 2.0 - e, 3.0 + 2.0 * e])

    es = [0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2]  # a dense start, then a jump to 0.05
    errors = [1e-10 * (-1) ** k for k in range(len(es))]  # a solver's tolerance, alternating
    done = [(e, line(e) + d) for e, d in zip(es, errors)]
    guess = np.empty(3)
    ramp_prediction(*ramp_arrays(done), 0.05, guess)
    # through all six the errors would grow ~5e13-fold (to 5.5e3): the window keeps the
    # growth below fastpair.PREDICTION_GROWTH (1e4), and the line is predicted to 1e4 x 1e-10
    assert np.abs(guess - line(0.05)).max() < 1e-6
    # equal steps keep every solution: the same prediction as the full polynomial's
    even = [(0.01 * k, line(0.01 * k) + d) for k, d in enumerate(errors)]
    ramp_prediction(*ramp_arrays(even), 0.06, guess)
    assert np.abs(guess - line(0.06)).max() < 1e-7


def test_a_ramp_on_uneven_levels_goes_as_far_as_on_even_ones():
    # geometric levels to 0.95 of the maximum: the ramp vouches for every one (it stopped
    # at 0.01 when its polynomial went through all six solutions; at 0.95 the answer lies
    # within 0.6 of the ramp's bound on its distance from the prediction, at 0.99 within
    # 0.99 of it: the test stops short of that edge)
    from hcde.actuator.ramps import ramp_states

    act = Actuator()
    e2_max = act.max_voltage().state.e2
    fractions = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.05, 0.2, 0.5, 0.8, 0.95]
    states = ramp_states(Actuator(), [f * e2_max for f in fractions])
    assert len(states) == len(fractions)
    assert states[-1].e2 == pytest.approx(0.95 * e2_max, rel=1e-12)
    assert all(s.verdict == "ok" and s.residual < 1e-10 for s in states)


def test_the_point_a_converged_level_keeps_is_one_newton_step_on():
    from hcde.actuator.fastpair import KEPT_STEP

    act = Actuator()
    rest = act.rest()
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    levels = list(np.linspace(0.01, 0.5, 60) * act.max_voltage().state.e2)
    count, _, rows = act.voltage_problem(levels[0]).quick_ramp(
        levels, [(0.0, x_rest)], rest.normalized("top_apex_height"), 0.0)
    assert count == 60
    iterations = rows["info"][:count, 1]
    at_prediction = iterations == 0
    assert at_prediction.any() and (~at_prediction).any()
    moved = np.abs(rows["kept"][:count] - rows["x"][:count]).max(axis=1)
    assert (moved[~at_prediction] == 0.0).all()  # after a step: x itself
    assert (moved[at_prediction] <= KEPT_STEP * (1.0 + np.abs(rows["x"][:count]).max(axis=1))[
        at_prediction]).all()
    # the kept point is closer to the answer than x: at the level whose residual is the
    # largest among those converged at their prediction (~1e-10), its own is round-off
    residuals = np.where(at_prediction, rows["info"][:count, 2], -1.0)
    k = int(np.argmax(residuals))
    prob = act.voltage_problem(levels[k])
    at_x = np.abs(prob.evaluate(rows["x"][k]).F).max()
    at_kept = np.abs(prob.evaluate(rows["kept"][k]).F).max()
    assert at_kept < max(0.01 * at_x, 1e-12)
    # a damped solve (no compiled iteration) keeps no point
    prob.solve(rows["x"][k] + 1e-4, quick=False)
    assert prob.kept_point is None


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
