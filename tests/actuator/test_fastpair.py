"""The compiled Newton of the free pair gives the damped Newton's answer, and steps aside
where it should (another problem, a far start, membranes without compiled exact shots)."""

import numpy as np
import pytest

from hcde import Actuator, ActuatorDesign, Gent, MembraneDesign, MooneyRivlin, NeoHookean
from hcde.actuator import pair as P
from hcde.actuator.problems import free_problem, punch_problem


def _damped(problem, x0):
    saved = P.PairProblem._quick_solve
    P.PairProblem._quick_solve = lambda self, *args: None
    try:
        return problem.solve(x0)
    finally:
        P.PairProblem._quick_solve = saved


def _design(top_law, bottom_law, ratio=1.0):
    top = MembraneDesign(ring_radius=5e-3, prestretch=4.0, thickness=60e-6, material=top_law,
                         shear_modulus=20e3)
    bottom = MembraneDesign(ring_radius=5e-3 * ratio, prestretch=3.5, thickness=45e-6,
                            material=bottom_law, shear_modulus=30e3)
    return ActuatorDesign(top=top, bottom=bottom, apex_height=0.6e-3)


@pytest.mark.parametrize("laws", [(NeoHookean(), NeoHookean()), (Gent(jm=90.0), NeoHookean()),
                                  (NeoHookean(), MooneyRivlin(c2_fraction=0.1))],
                         ids=["neo-neo", "gent-neo", "neo-mooney"])
def test_the_compiled_newton_gives_the_damped_newtons_answer(laws):
    act = Actuator(_design(*laws, ratio=1.1))
    rest = act.rest()
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    e2_max = act.max_voltage().state.e2
    for fraction in (0.3, 0.7, 0.95):
        e2 = fraction * e2_max
        state = act.solve_voltage(e2)
        x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch])
        start = x + 1e-5 * np.array([1.0, -1.0, 0.5])
        quick = free_problem(act.pair, act.total_volume, e2)
        res = quick._quick_solve(start, 1e-10)
        assert res is not None and res.converged and res.residual < 1e-10
        ref = _damped(free_problem(act.pair, act.total_volume, e2), start)
        assert np.max(np.abs(res.x - ref.x)) < 1e-11
        # what it leaves behind is what the damped Newton leaves: the answer's own shots
        ev = quick.last[1]
        check = free_problem(act.pair, act.total_volume, e2).evaluate(res.x, jacobian=False)
        assert np.array_equal(ev.top_out, check.top_out)
        assert np.array_equal(ev.bottom_out, check.bottom_out)
        # and a Jacobian within the Newton step of the answer, column for column exact there
        x_j, jev = quick.last_jacobian
        exact = free_problem(act.pair, act.total_volume, e2).evaluate(x_j)
        assert np.allclose(jev.J, exact.J, rtol=1e-12, atol=1e-14)
        for k in (0, 1):
            assert np.array_equal(jev.top_jac[k], exact.top_jac[k])
            assert np.array_equal(jev.bottom_jac[k], exact.bottom_jac[k])
    assert np.all(np.isfinite(x_rest))


def test_the_compiled_newton_steps_aside_from_a_far_start_and_other_problems():
    act = Actuator()
    rest = act.rest()
    x = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    e2 = 0.5 * act.max_voltage().state.e2
    problem = free_problem(act.pair, act.total_volume, e2)
    assert problem._quick_solve(x * np.array([1.6, 3.0, 0.5]), 1e-10) is None  # far: damped
    punched = punch_problem(act.pair, act.total_volume, 0.0, B=0.3)
    assert punched._quick_solve(x, 1e-10) is None
    state = act.solve(voltage=0.5 * act.max_voltage().state.voltage)  # the answer anyway
    assert state.verdict == "ok"


def test_a_state_has_the_same_verdict_by_either_newton():
    act = Actuator()
    e2 = 0.8 * act.max_voltage().state.e2
    state = act.solve_voltage(e2)
    saved = P.PairProblem._quick_solve
    P.PairProblem._quick_solve = lambda self, *args: None
    try:
        damped = Actuator().solve_voltage(e2)
    finally:
        P.PairProblem._quick_solve = saved
    assert state.verdict == damped.verdict == "ok"
    # State.stability is documented to ~1e-4 relative: slopes from the Jacobian of an iterate
    # within the last Newton step, which differs between the two iterations
    assert abs(state.stability - damped.stability) < 1e-4 * abs(damped.stability)
    assert abs(state.top_stretch - damped.top_stretch) < 1e-11
