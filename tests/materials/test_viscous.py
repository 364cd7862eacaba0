"""Viscoelastic membrane law: derivatives, the elastic-step identity, closed forms, orders, dissipation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcde.errors import ConfigError
from hcde.materials import viscous as L
from hcde.time import (
    Viscoelastic,
    ViscousBranch,
    flat_tension,
    integrate,
    parameter_set,
    prestretch_history,
    step_relaxation,
)

RNG = np.random.default_rng(7)


def _random_fields(n, nb=2):
    l1 = np.exp(RNG.uniform(-0.5, 1.5, n))
    l2 = np.exp(RNG.uniform(-0.5, 1.5, n))
    A = np.exp(RNG.uniform(-1.0, 1.0, (nb, 3, n)))
    g = RNG.uniform(0.1, 3.0, nb)
    return l1, l2, A, g


# --- dataclasses -----------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs,field", [
    ({"shear_modulus": -1.0, "relaxation_time": 1.0}, "shear_modulus"),
    ({"shear_modulus": math.nan, "relaxation_time": 1.0}, "shear_modulus"),
    ({"shear_modulus": "1 kPa", "relaxation_time": 1.0}, "shear_modulus"),
    ({"shear_modulus": 1.0, "relaxation_time": 0.0}, "relaxation_time"),
    ({"shear_modulus": 1.0, "relaxation_time": math.inf}, "relaxation_time"),
    ({"shear_modulus": True, "relaxation_time": 1.0}, "shear_modulus"),
])
def test_branch_validation_names_the_field_and_range(kwargs, field):
    with pytest.raises(ConfigError) as info:
        ViscousBranch(**kwargs)
    msg = str(info.value)
    assert field in msg and ("> 0" in msg or ">= 0" in msg) and "\n" not in msg


def test_viscoelastic_holds_a_tuple_of_branches():
    v = Viscoelastic(branches=[ViscousBranch(10e3, 1.0), ViscousBranch(0.0, 5.0)])
    assert isinstance(v.branches, tuple) and v.count == 2
    g, tau = v.arrays(20e3)
    np.testing.assert_array_equal(g, [0.5, 0.0])
    np.testing.assert_array_equal(tau, [1.0, 5.0])
    assert v.glassy_ratio(20e3) == 0.5
    with pytest.raises(ConfigError, match="branches"):
        Viscoelastic(branches=ViscousBranch(1.0, 1.0))
    with pytest.raises(ConfigError, match=r"branches\[1\]"):
        Viscoelastic(branches=(ViscousBranch(1.0, 1.0), (1.0, 1.0)))
    with pytest.raises(ConfigError, match="shear_modulus"):
        v.arrays(0.0)


# --- stresses and tangents ---------------------------------------------------------------------


def test_tangents_match_finite_differences_and_are_symmetric():
    l1, l2, A, g = _random_fields(20)
    out = L.branch_stresses(l1, l2, A, g)
    d = 1e-6
    for k, (dl1, dl2) in enumerate(((d, 0.0), (0.0, d))):
        p = L.branch_stresses(l1 + dl1 * l1, l2 + dl2 * l2, A, g)
        m = L.branch_stresses(l1 - dl1 * l1, l2 - dl2 * l2, A, g)
        h = 2 * d * (l1 if k == 0 else l2)
        fd_s1, fd_s2 = (p[0] - m[0]) / h, (p[1] - m[1]) / h
        np.testing.assert_allclose(out[2 + k], fd_s1, rtol=1e-7)  # ds1/dl1, ds1/dl2
        np.testing.assert_allclose(out[4 + k], fd_s2, rtol=1e-7)  # ds2/dl1, ds2/dl2
    np.testing.assert_array_equal(out[3], out[4])


def test_stresses_derive_from_the_branch_energy_at_frozen_internal_variables():
    l1, l2, A, g = _random_fields(20)
    out = L.branch_stresses(l1, l2, A, g)
    d = 1e-6
    s1 = (L.branch_energy(l1 * (1 + d), l2, A, g) - L.branch_energy(l1 * (1 - d), l2, A, g)) / (2 * d * l1)
    s2 = (L.branch_energy(l1, l2 * (1 + d), A, g) - L.branch_energy(l1, l2 * (1 - d), A, g)) / (2 * d * l2)
    np.testing.assert_allclose(out[0], s1, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(out[1], s2, rtol=1e-7, atol=1e-9)


def test_relaxed_branches_carry_no_stress_and_glassy_rest_is_neo_hookean_times_g():
    l1, l2, _, g = _random_fields(15)
    a = L.relaxed_internal(l1, l2, g.size)
    out = L.branch_stresses(l1, l2, a, g)
    np.testing.assert_allclose(out[:2], 0.0, atol=1e-13)
    assert L.branch_energy(l1, l2, a, g) == pytest.approx(0.0, abs=1e-13)
    one = np.ones(1)
    rest = L.branch_stresses(one, one, np.ones((2, 3, 1)), np.array([0.3, 0.2]))[:, 0]
    # small-strain plane stress of an incompressible solid: W11 = 4, W12 = 2 per unit modulus
    np.testing.assert_allclose(rest, [0.0, 0.0, 2.0, 1.0, 1.0, 2.0], atol=1e-15)


def test_zero_modulus_branch_adds_nothing():
    l1, l2, A, _ = _random_fields(10)
    assert np.all(L.branch_stresses(l1, l2, A, np.zeros(2)) == 0.0)


# --- implicit steps are elastic problems ---------------------------------------------------------


def test_step_stress_depends_on_the_frozen_field_only():
    """a(t+dt) = A + c u(l): the c u terms cancel in the stress, for BE, BDF2 and the trapezoidal rule."""
    l1, l2, a_n, g = _random_fields(12)
    a_prev = np.exp(RNG.uniform(-1, 1, a_n.shape))
    tau = np.array([0.7, 30.0])
    u_n = L.relaxed_target(np.exp(RNG.uniform(0, 1, 12)), np.exp(RNG.uniform(0, 1, 12)))
    schemes = [L.backward_euler_frozen(a_n, 2.0, tau), L.bdf2_frozen(a_n, a_prev, 2.0, 1.3, tau),
               L.trapezoidal_frozen(a_n, u_n, 2.0, tau)]
    for A, c in schemes:
        a_new = L.complete_step(A, c, L.relaxed_target(l1, l2))
        frozen = L.branch_stresses(l1, l2, A, g)
        completed = L.branch_stresses(l1, l2, a_new, g)
        np.testing.assert_allclose(completed[:2], frozen[:2], rtol=1e-12, atol=1e-12)
        # the step's tangent is that of s(l; A): differentiate through a_new = A + c u(l)
        d = 1e-6
        s_up, s_dn = (L.branch_stresses(f * l1, l2, L.complete_step(A, c, L.relaxed_target(f * l1, l2)), g)
                      for f in (1 + d, 1 - d))
        np.testing.assert_allclose((s_up[0] - s_dn[0]) / (2 * d * l1), frozen[2], rtol=1e-7)
    # the notes' form of backward Euler: g/(1 + beta) (l_k a_k(t) - l3^2 a_3(t) / l_k)
    beta = 2.0 / tau
    s = L.branch_stresses(l1, l2, L.complete_step(*schemes[0], L.relaxed_target(l1, l2)), g)
    l3s = 1 / (l1 * l2) ** 2
    notes = sum(g[i] / (1 + beta[i]) * (l1 * a_n[i, 0] - l3s * a_n[i, 2] / l1) for i in range(2))
    np.testing.assert_allclose(s[0], notes, rtol=1e-12)


def test_bdf2_lands_on_the_target_in_the_stiff_limit_and_trapezoid_rings():
    a_n = np.full((1, 3, 1), 2.0)
    a_prev = np.full((1, 3, 1), 3.0)
    u = np.full((3, 1), 1.0)
    A, c = L.bdf2_frozen(a_n, a_prev, 1e9, 7e8, np.array([1.0]))
    assert L.complete_step(A, c, u)[0, 0, 0] == pytest.approx(1.0, abs=1e-8)
    A, c = L.trapezoidal_frozen(a_n, u, 1e9, np.array([1.0]))
    assert L.complete_step(A, c, u)[0, 0, 0] == pytest.approx(0.0, abs=1e-8)  # 1 - (a_n - 1): a flip


# --- a material point under a step stretch ---------------------------------------------------------


def _point_problem(l1, l2):
    l1, l2 = np.atleast_1d(float(l1)), np.atleast_1d(float(l2))
    return (lambda t, dt, fr: (l1, l2)), (lambda s: L.relaxed_target(*s))


STEPS = {"uniaxial": (2.5, 2.5**-0.5), "equibiaxial": (1.8, 1.8)}


@pytest.mark.parametrize("kind", STEPS)
@pytest.mark.parametrize("method,order", [("be", 1.0), ("bdf2", 2.0)])
def test_step_stretch_relaxes_as_the_closed_form_with_the_designed_order(kind, method, order):
    l1, l2 = STEPS[kind]
    vis = parameter_set("hossain2012").viscoelastic()
    g, tau = vis.arrays(13.7e3)
    tau = tau[:2]
    g = g[:2]
    eq, tgt = _point_problem(l1, l2)
    a0 = np.ones((2, 3, 1))
    T = 12.0
    exact_a = step_relaxation(a0, [l1], [l2], tau, T)
    exact_s = L.branch_stresses(np.array([l1]), np.array([l2]), exact_a, g)[:2, 0]
    hs = np.array([0.4, 0.2, 0.1, 0.05])
    errs = []
    for h in hs:
        r = integrate(eq, tgt, a0, tau, [T], method=method, fixed_step=h)
        s = L.branch_stresses(np.array([l1]), np.array([l2]), r.a[-1], g)[:2, 0]
        errs.append(np.max(np.abs(s - exact_s)))
    rate = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert rate == pytest.approx(order, abs=0.05)
    # adaptive, 100 log-spaced outputs over 4 decades: with the local error held to rtol, steps of
    # order p make a global error ~ rtol^(p/(p+1)) in ~ rtol^(-1/(p+1)) steps
    te = np.logspace(-2, 2, 100)
    exact = np.array([step_relaxation(a0, [l1], [l2], tau, t) for t in te])
    rtols = np.array([1e-4, 1e-5, 1e-6])
    errs, steps = [], []
    for rtol in rtols:
        r = integrate(eq, tgt, a0, tau, te, method=method, rtol=rtol, atol=1e-12)
        errs.append(np.max(np.abs(r.a - exact) / np.abs(exact)))
        steps.append(r.n_steps)
    assert np.polyfit(np.log(rtols), np.log(errs), 1)[0] == pytest.approx(order / (order + 1), abs=0.03)
    assert np.polyfit(np.log(rtols), np.log(steps), 1)[0] == pytest.approx(-1 / (order + 1), abs=0.03)
    assert max(e / rt ** (order / (order + 1)) for e, rt in zip(errs, rtols)) < 1.5


# --- the flat prestretched membrane ---------------------------------------------------------------


def test_flat_prestretch_closed_form_limits_and_history():
    lam = 4.0
    vis = parameter_set("hossain2012").viscoelastic()
    g, tau = vis.arrays(13.7e3)
    nh = lam - lam**-5
    assert flat_tension(lam, g, tau, 0.0) == pytest.approx(nh * (1 + g.sum()), rel=1e-14)
    assert flat_tension(lam, g, tau, 1e7) == pytest.approx(nh, rel=1e-14)
    a = prestretch_history(lam, tau, 3 * 86400.0)  # "prestretched = 3 days"
    s = nh + L.branch_stresses(np.array([lam]), np.array([lam]), a[:, :, None], g)[0, 0]
    assert s == pytest.approx(flat_tension(lam, g, tau, 3 * 86400.0), rel=1e-13)
    with pytest.raises(ConfigError, match="prestretch"):
        prestretch_history(-1.0, tau, 1.0)


@pytest.mark.parametrize("method,order", [("be", 1.0), ("bdf2", 2.0)])
def test_steppers_reproduce_the_flat_membrane_tension_history(method, order):
    lam = 4.0
    g, tau = parameter_set("wang2016").viscoelastic().arrays(15.36e3)
    eq, tgt = _point_problem(lam, lam)
    a0 = np.ones((3, 3, 1))

    def tension(a):
        return flat_tension(lam, np.zeros(1), np.ones(1), 0.0) + L.branch_stresses(
            np.array([lam]), np.array([lam]), a, g)[0, 0]

    hs = np.array([0.2, 0.1, 0.05, 0.025])
    errs = []
    for h in hs:
        r = integrate(eq, tgt, a0, tau, [10.0], method=method, fixed_step=h)
        errs.append(abs(tension(r.a[-1]) - flat_tension(lam, g, tau, 10.0)))
    assert np.polyfit(np.log(hs), np.log(errs), 1)[0] == pytest.approx(order, abs=0.05)
    # three days held, 200 outputs from 1 ms on
    te = np.logspace(-3, math.log10(3 * 86400.0), 200)
    rtol = 1e-6
    r = integrate(eq, tgt, a0, tau, te, method=method, rtol=rtol, atol=1e-12)
    s = np.array([tension(a) for a in r.a])
    exact = flat_tension(lam, g, tau, te)
    assert np.max(np.abs(s - exact) / exact) < 1.5 * rtol ** (order / (order + 1))  # as for the step


# --- dissipation ------------------------------------------------------------------------------------


histories = st.lists(
    st.tuples(st.floats(-0.7, 1.6), st.floats(-0.7, 1.6), st.floats(-8.0, 8.0)),
    min_size=1, max_size=25)


@settings(max_examples=200, deadline=None)
@given(histories)
def test_backward_euler_dissipates_in_every_step(hist):
    g = np.array([0.5, 2.0, 1.0])
    tau = np.array([0.1, 3.0, 200.0])
    a = np.ones((3, 3, 1))
    for x1, x2, logdt in hist:
        l1, l2, dt = np.array([math.exp(x1)]), np.array([math.exp(x2)]), math.exp(logdt)
        A, c = L.backward_euler_frozen(a, dt, tau)
        a_new = L.complete_step(A, c, L.relaxed_target(l1, l2))
        step = L.step_dissipation(l1, l2, a, a_new, g)[0]
        rate = L.dissipation_rate(l1, l2, a_new, g, tau)[0]
        # round-off of the step's sum of terms, which cancel when dt >> tau
        w = np.array([l1[0] ** 2, l2[0] ** 2, (l1[0] * l2[0]) ** -2])
        scale = 64 * np.finfo(float).eps * (1.0 + np.sum(0.5 * g[:, None] * w * np.abs(a_new - a)[:, :, 0]))
        rate_scale = 64 * np.finfo(float).eps * np.sum(0.5 * g[:, None] / tau[:, None] * w * a_new[:, :, 0])
        assert step >= -scale
        assert rate >= -rate_scale
        assert step == pytest.approx(dt * rate, rel=1e-9, abs=scale + dt * rate_scale)
        assert np.all(L.internal_determinant(a_new) >= 1.0 - 1e-12)
        a = a_new


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.5, 1.2), st.floats(-0.5, 1.2)), min_size=2, max_size=8),
       st.floats(-3.0, 3.0))
def test_adaptive_bdf2_with_the_admissibility_check_dissipates_in_every_step(knots, log_period):
    """A random piecewise-linear stretch history: the dissipation rate is >= 0 at every accepted step."""
    g = np.array([1.0, 0.5])
    tau = np.array([0.3, 20.0])
    period = math.exp(log_period)
    kt = period * np.arange(len(knots))
    k1 = np.exp([k[0] for k in knots])
    k2 = np.exp([k[1] for k in knots])

    def eq(t, dt, fr):
        return np.array([np.interp(t, kt, k1)]), np.array([np.interp(t, kt, k2)])

    def admissible(state, a):
        return L.dissipation_admissible(state[0], state[1], a)

    a0 = np.ones((2, 3, 1))
    r = integrate(eq, lambda s: L.relaxed_target(*s), a0, tau, [kt[-1] + period], rtol=1e-4, atol=1e-10,
                  breakpoints=kt[1:], admissible=admissible)
    assert r.status == "finished"
    rates = [L.dissipation_rate(s[0], s[1], a, g, tau)[0] for s, a in zip(r.step_states, r.step_a)]
    assert len(rates) == len(r.step_t)
    assert min(rates) >= -1e-12
