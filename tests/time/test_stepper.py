"""The adaptive time driver on scalar problems with closed forms: creep, two-step loads, events, folds."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from hcde.errors import ConfigError, NoEquilibrium
from hcde.time import integrate

# --- standard linear solid: spring k0 in parallel with a Maxwell branch (k1, tau) -------------------
# internal variable v (viscous strain): dv/dt = (x - v)/tau; load P = k0 x + k1 (x - v)
K0, K1, TAU = 1.0, 3.0, 2.0
TAU_C = TAU * (K0 + K1) / K0  # creep time


def sls(load):
    """equilibrium(t, dt, frozen) for the load history ``load(t, left)``: v_new = A + c x."""

    def equilibrium(t, dt, fr):
        A, c = fr.offset[0, 0], fr.weight[0]
        return (load(t, fr.left) + K1 * A) / (K0 + K1 * (1.0 - c))

    return equilibrium


def target(x):
    return np.array([x])


def observe(x):
    return np.array([x])


def creep(P, t, v0=0.0):
    """x(t) and v(t) under a load P held from t = 0, from v(0) = v0."""
    v = P / K0 + (v0 - P / K0) * np.exp(-t / TAU_C)
    return (P + K1 * v) / (K0 + K1), v


STEP = sls(lambda t, left: 1.0)


def test_creep_tends_from_the_glassy_to_the_relaxed_state():
    te = np.logspace(-3, 3, 200)  # six decades
    r = integrate(STEP, target, np.zeros((1, 1)), [TAU], te, rtol=1e-4, atol=1e-12, observe=observe)
    x = r.observed[:, 0]
    exact, _ = creep(1.0, te)
    assert r.status == "finished" and r.success
    assert np.max(np.abs(x - exact)) < 1.5 * 1e-4 ** (2 / 3)
    assert x[0] == pytest.approx(1.0 / (K0 + K1), rel=1e-3)  # glassy at 1 ms
    assert abs(x[-1] - 1.0 / K0) < 1e-6  # relaxed after 125 creep times (the gap is 0.75)
    assert r.n_steps < te.size / 2  # outputs are interpolated: few steps over six decades
    # BDF2 may overshoot the relaxed limit by up to its error (its error oscillates in sign
    # for dt > tau/2); backward Euler keeps the creep monotone at any step
    assert np.max(x) - 1.0 / K0 < 1.5 * 1e-4 ** (2 / 3)
    r = integrate(STEP, target, np.zeros((1, 1)), [TAU], te, rtol=1e-4, atol=1e-12, observe=observe,
                  method="be")
    assert np.all(np.diff(r.observed[:, 0]) >= 0)  # the stroke under a held load never decreases
    assert np.max(r.observed[:, 0]) <= 1.0 / K0


@pytest.mark.parametrize("method,order", [("be", 1), ("bdf2", 2)])
def test_fixed_step_order(method, order):
    hs = np.array([0.1, 0.05, 0.025, 0.0125])
    errs = []
    for h in hs:
        r = integrate(STEP, target, np.zeros((1, 1)), [TAU], [1.0, 2.0], fixed_step=h, observe=observe,
                      method=method)
        errs.append(abs(r.observed[-1, 0] - creep(1.0, 2.0)[0]))
    assert np.polyfit(np.log(hs), np.log(errs), 1)[0] == pytest.approx(order, abs=0.05)


@pytest.mark.parametrize("method,order", [("be", 1), ("bdf2", 2)])
def test_adaptive_error_and_cost_scale_with_the_order(method, order):
    te = np.logspace(-2, 2, 50)
    rtols = np.array([1e-4, 1e-5, 1e-6])
    errs, steps = [], []
    for rtol in rtols:
        r = integrate(STEP, target, np.zeros((1, 1)), [TAU], te, rtol=rtol, atol=1e-12, observe=observe,
                      method=method)
        errs.append(np.max(np.abs(r.observed[:, 0] - creep(1.0, te)[0])))
        steps.append(r.n_steps)
    assert np.polyfit(np.log(rtols), np.log(errs), 1)[0] == pytest.approx(order / (order + 1), abs=0.05)
    assert np.polyfit(np.log(rtols), np.log(steps), 1)[0] == pytest.approx(-1 / (order + 1), abs=0.05)


def test_max_norm_on_a_membrane_shaped_history():
    """Two material points, one held still: the max norm controls the moving one alone."""
    from hcde.materials import viscous as L

    l1, l2 = np.array([1.0, 2.0]), np.array([1.0, 2.0])

    def eq(t, dt, fr):
        return l1, l2

    a0 = np.ones((1, 3, 2))
    te = np.logspace(-2, 2, 40)
    exact = np.array([L.relaxed_target(l1, l2)[None] + (a0 - L.relaxed_target(l1, l2)[None]) * np.exp(-t)
                      for t in te])
    for norm in ("rms", "max"):
        r = integrate(eq, lambda s: L.relaxed_target(*s), a0, [1.0], te, rtol=1e-6, atol=1e-12, norm=norm)
        assert np.max(np.abs(r.a - exact) / exact) < 1.5 * 1e-6 ** (2 / 3)


def test_outputs_stepped_to_exactly_match_the_interpolated_ones():
    te = np.logspace(-2, 1, 30)
    dense = integrate(STEP, target, np.zeros((1, 1)), [TAU], te, rtol=1e-6, observe=observe)
    exact = integrate(STEP, target, np.zeros((1, 1)), [TAU], te, rtol=1e-6, observe=observe, dense=False)
    assert set(te) <= set(exact.step_t)
    truth = creep(1.0, te)[0]
    e_dense = np.max(np.abs(dense.observed[:, 0] - truth))
    e_exact = np.max(np.abs(exact.observed[:, 0] - truth))
    assert e_dense < 1.5 * 1e-6 ** (2 / 3) and e_exact < 1.5 * 1e-6 ** (2 / 3)
    np.testing.assert_allclose(exact.observed[:, 0], [s for s, t in zip(exact.step_states, exact.step_t)
                                                      if t in set(te)], rtol=0, atol=0)


def test_two_step_load_restarts_at_the_breakpoint():
    t1, P1, P2 = 3.0, 1.0, 0.4

    def load(t, left):
        return P1 if (t < t1 or (t == t1 and left)) else P2

    te = np.array([1.0, t1, 3.5, 6.0, 30.0])
    r = integrate(sls(load), target, np.zeros((1, 1)), [TAU], te, rtol=1e-7, atol=1e-12, observe=observe,
                  breakpoints=[t1])
    x1, v1 = creep(P1, t1)
    expect = [creep(P1, 1.0)[0], x1] + [creep(P2, t - t1, v1)[0] for t in te[2:]]
    np.testing.assert_allclose(r.observed[:, 0], expect, atol=2 * 1e-7 ** (2 / 3))
    # the instantaneous jump at t1: dx = (P2 - P1) / (k0 + k1), recorded as a second state at t1
    i = list(r.step_t).index(t1)
    assert r.step_t[i + 1] == t1
    assert r.step_states[i + 1] - r.step_states[i] == pytest.approx((P2 - P1) / (K0 + K1), rel=1e-12)


def test_event_is_located_on_the_step_size():
    xc = 0.8  # between the glassy 0.25 and the relaxed 1
    # x(t) = (P + k1 v)/(k0 + k1) with v = (P/k0)(1 - exp(-t/tau_c))
    tc = -TAU_C * math.log(1.0 - ((K0 + K1) * xc - 1.0) / (K1 / K0))

    def event(t, x):
        return x - xc

    event.terminal = True
    errs = []
    rtols = [1e-4, 1e-6, 1e-8]
    for rtol in rtols:
        r = integrate(STEP, target, np.zeros((1, 1)), [TAU], [100.0], rtol=rtol, atol=1e-14, event=event,
                      observe=observe)
        assert r.status == "event" and len(r.event_times) == 1
        assert r.step_states[-1] == pytest.approx(xc, abs=1e-9)  # the run stops on the event
        errs.append(abs(r.event_times[0] - tc) / tc)
    assert errs[0] > errs[1] > errs[2]
    assert errs[-1] < 1e-5


def test_configuration_errors_are_one_line():
    a0 = np.zeros((1, 1))
    for kwargs, word in (({"method": "rk4"}, "method"), ({"max_growth": 3.0}, "max_growth"),
                         ({"rtol": 0.0}, "rtol"), ({"norm": "l1"}, "norm")):
        with pytest.raises(ConfigError, match=word) as info:
            integrate(STEP, target, a0, [TAU], [1.0], **kwargs)
        assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="t_eval"):
        integrate(STEP, target, a0, [TAU], [2.0, 1.0])
    with pytest.raises(ConfigError, match="n_branches"):
        integrate(STEP, target, np.zeros((2, 1)), [TAU], [1.0])


# --- delayed snap-through: a softening spring phi(x) = x exp(-x) with a Maxwell branch (G, tau) ---------
# P = phi(x) + G (x - v), dv/dt = (x - v)/tau. Relaxed limit load max phi = 1/e; glassy limit
# max(phi(x) + G x) at phi'(x) = -G. Under a step P between them, x creeps up the rising branch to
# the fold x_f (phi'(x_f) = -G, whatever v), reached at
#   t* = tau [G int_{x0}^{x_f} dx / (P - phi) + ln((P - phi(x0)) / (P - phi(x_f)))],
# from dt = tau (G + phi'(x)) dx / (P - phi(x)).
G, TAU_F, P_SNAP = 0.1, 1.0, 0.4


def _phi(x):
    return x * math.exp(-x)


def _first_max(k):
    """x of the first maximum of phi(x) + k x (k < exp(-2)), where phi'(x) = -k."""
    return brentq(lambda x: (1.0 - x) * math.exp(-x) + k, 1.0, 2.0, xtol=1e-15)


def softening(P):
    def equilibrium(t, dt, fr):
        A, c = fr.offset[0, 0], fr.weight[0]
        k = G * (1.0 - c)
        xm = _first_max(k)

        def f(x):
            return _phi(x) + k * x - G * A - P

        if f(xm) < 0.0:
            raise NoEquilibrium(f"load {P} above the limit load of the step problem")
        return brentq(f, 0.0, xm, xtol=1e-15, rtol=1e-15)

    return equilibrium


def snap_time(P):
    xf = _first_max(G)
    x0 = brentq(lambda x: _phi(x) + G * x - P, 0.0, xf, xtol=1e-15)
    integral = quad(lambda x: 1.0 / (P - _phi(x)), x0, xf, epsabs=1e-14, epsrel=1e-13)[0]
    return TAU_F * (G * integral + math.log((P - _phi(x0)) / (P - _phi(xf))))


def test_limit_loads_of_the_softening_model():
    xg = _first_max(G)
    glassy = _phi(xg) + G * xg
    assert 1 / math.e < P_SNAP < glassy  # the step lies between the relaxed and glassy limits


@pytest.mark.parametrize("method,order", [("be", 1), ("bdf2", 2)])
def test_delayed_snap_through_time_converges_with_the_design_order(method, order):
    ts = snap_time(P_SNAP)
    rtols = [1e-4, 1e-5, 1e-6, 1e-7] if method == "be" else [1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
    errs, solves = [], []
    for rtol in rtols:
        r = integrate(softening(P_SNAP), target, np.zeros((1, 1)), [TAU_F], [10 * ts], rtol=rtol,
                      atol=1e-14, method=method)
        assert r.status == "fold" and not r.success
        lo, hi = r.snap_bracket
        assert lo < r.snap_time < hi and hi - lo <= rtol / 100 * hi
        errs.append(abs(r.snap_time - ts) / ts)
        solves.append(r.n_solves)
        assert errs[-1] < 2 * rtol ** (order / (order + 1))
    assert all(e1 > e2 for e1, e2 in zip(errs, errs[1:]))
    # with the local error held to rtol, the global error goes as rtol^(p/(p+1))
    assert np.polyfit(np.log(rtols), np.log(errs), 1)[0] == pytest.approx(order / (order + 1), abs=0.05)
    # and as N^-p in the work N, once the fixed cost of closing the fold bracket is small
    slope = math.log(errs[-1] / errs[-2]) / math.log(solves[-1] / solves[-2])
    assert -order - 0.3 < slope < -order + 0.15


def test_steps_above_the_glassy_limit_snap_at_once_and_below_the_relaxed_limit_never():
    r = integrate(softening(0.6), target, np.zeros((1, 1)), [TAU_F], [10.0])
    assert r.status == "fold_at_once" and r.snap_time == 0.0
    r = integrate(softening(0.3), target, np.zeros((1, 1)), [TAU_F], [1e3], rtol=1e-8, atol=1e-14,
                  observe=observe)
    relaxed = brentq(lambda x: _phi(x) - 0.3, 0.0, 1.0, xtol=1e-15)
    assert r.status == "finished" and r.observed[-1, 0] == pytest.approx(relaxed, rel=1e-10)
