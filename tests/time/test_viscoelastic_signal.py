"""The small signal of the history membranes: the complex tangent against independent
linearisations (the kernel's exact Jacobian, the frozen history's equilibria, a
time-stepped sine), the design's own branches, the override."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hcde.actuator import Actuator
from hcde.design import table1_design
from hcde.io.config import loads_design
from hcde.materials.branches import ViscousBranch
from hcde.materials.viscous import relaxed_target
from hcde.membrane import kernel as K
from hcde.membrane.linear import tangent_shot
from hcde.time import stepper
from hcde.time.creep import FrozenActuator, ViscoelasticActuator
from hcde.time.oscillator import frequency_response
from hcde.time.smallsignal import pair_signal, static_gain_fd

BIAS = 2100.0  # [V], as in the issue: Table 1 with the Hossain branches


def _design(branches, mu=13.7e3):
    d = table1_design()
    m = dataclasses.replace(d.top, shear_modulus=mu, branches=tuple(branches))
    return dataclasses.replace(d, top=m, bottom=m)


HOSSAIN = (ViscousBranch(56.4e3, 0.82), ViscousBranch(31.5e3, 10.7), ViscousBranch(19.8e3, 500.0))
#: fast branches, so that a time-stepped sine reaches its periodic state in a second
FAST = (ViscousBranch(40e3, 0.01), ViscousBranch(20e3, 0.003))


@pytest.fixture(scope="module")
def hossain():
    act = Actuator(_design(HOSSAIN))
    state = act.solve(voltage=BIAS)
    return act, state, pair_signal(act, state)


def test_zero_factor_is_the_kernels_exact_jacobian(hossain):
    act, state, _ = hossain
    mem = act.pair.bottom
    x = (state.bottom_stretch, act.pair.kp * state.pressure_n, state.e2)
    J, end = tangent_shot(mem, *x, [0.0])
    shot = mem.shot(K.APEX, *x, 0.0, (0, 1, 2))
    rows = [K.R_END, K.Z_END, K.V_END]
    # the continuous linearisation against the derivative of the discrete map: both RK4,
    # 120 steps, so they agree to the integration error
    np.testing.assert_allclose(J[0].real[[0, 1, 4]], shot.jac[rows], rtol=2e-6, atol=1e-9)
    assert np.all(J[0].imag == 0.0)
    np.testing.assert_allclose(end[[0, 1, 4]], shot.out[rows], rtol=1e-9)


def test_tangent_converges_at_fourth_order_in_the_steps(hossain):
    act, state, _ = hossain
    C = np.array([3.0 + 2.0j])
    x = (state.bottom_stretch, act.pair.kp * state.pressure_n, state.e2)
    vals = [tangent_shot(dataclasses.replace(act.pair.bottom, steps=n), *x, C)[0][0, 4, 1]
            for n in (30, 60, 120, 240)]
    d = np.abs(np.diff(vals))
    rates = np.log2(d[:-1] / d[1:])
    assert np.all(rates > 3.5), rates


def test_relaxed_gain_is_the_elastic_static_gain(hossain):
    act, _, sig = hossain
    g0 = sig.quasi_static_gain([0.0])[0]
    assert g0.imag == 0.0
    assert g0.real == pytest.approx(static_gain_fd(act, BIAS), rel=1e-7)


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_real_factors_match_the_frozen_history(hossain, scale):
    """A frozen history relaxed at the bias, its moduli scaled, is an elastic membrane whose
    static gain is the small signal at the real factor C = scale sum g_i: the history kernel,
    shooting and Newton of the pair, by finite differences."""
    act, state, sig = hossain
    va = ViscoelasticActuator(act.design)
    A = va.relaxed_history(state)
    frozen = FrozenActuator(va.elastic, va.frozen_pair(scale * A), rest=act.rest())
    fd = static_gain_fd(frozen, BIAS)
    C = scale * sig.top.glassy_factor
    exact = sig.quasi_static_gain_at([C], [C])[0]
    assert exact.real == pytest.approx(fd, rel=1e-7)


def _sine_run(act, state, f, periods=10, per_period=40, dv=1.0):
    """The quasi-static time course of V0 + dv sin(2 pi f t) from the history relaxed at the
    bias (fixed BDF2 steps): the stroke at every step."""
    va = ViscoelasticActuator(act.design)
    A0 = va.relaxed_history(state)
    h = 1.0 / (f * per_period)
    times = h * np.arange(1, periods * per_period + 1)
    vu = act.design.bottom.voltage_unit
    rest = act.rest()
    guess = {"x": np.array([state.top_stretch, state.pressure_n, state.bottom_stretch])}

    def equilibrium(t, dt, frozen):
        V = BIAS + dv * math.sin(2 * math.pi * f * t)
        fa = FrozenActuator(va.elastic, va.frozen_pair(frozen.offset), rest=rest)
        s = fa.step_state((V / vu) ** 2, guess["x"])
        guess["x"] = np.array([s.top_stretch, s.pressure_n, s.bottom_stretch])
        lq = va.stretches(fa.pair, s)
        return s, relaxed_target(lq[0], lq[1])

    run = stepper.integrate(equilibrium, lambda s: s[1], A0, va.tau, times, method="bdf2",
                            fixed_step=h, observe=lambda s: np.array([s[0].apical_displacement]),
                            dense=False)
    assert run.status == stepper.FINISHED
    return times, run.observed[:, 0], h, va


@pytest.mark.parametrize("f", [8.0, 40.0])
def test_complex_factors_match_a_time_stepped_sine(f):
    """The stroke of a quasi-static sine V0 + 1 V sin(w t), stepped by the history kernel
    with fixed BDF2 steps h from the history relaxed at the bias, is (once the start has
    died away) the linear system sampled at the steps, whose branches respond with the
    BDF2 factor s~ tau / (1 + s~ tau), s~ = (3/2 - 2/z + 1/(2 z^2)) / h, z = exp(i w h), in
    place of i w tau / (1 + i w tau): the complex tangent at those complex factors must give
    its gain to 1e-4 and its phase to 0.02 degrees."""
    act = Actuator(_design(FAST))
    state = act.solve(voltage=BIAS)
    t, x, h, va = _sine_run(act, state, f)
    w = 2 * math.pi * f
    last = slice(len(t) - 4 * 40, len(t))  # the last four periods
    coef = 2.0 * np.mean(x[last] * np.exp(-1j * w * t[last]))
    g_time = 1j * coef / 1.0  # x ~ Im(G dv e^{i w t}): the e^{i w t} coefficient is G dv / (2 i)
    z = np.exp(1j * w * h)
    s = (1.5 - 2.0 / z + 0.5 / z ** 2) / h
    sig = pair_signal(act, state)
    C = sum(b.shear_modulus / act.design.top.shear_modulus * s * b.relaxation_time
            / (1 + s * b.relaxation_time) for b in FAST)
    g_model = sig.quasi_static_gain_at([C], [C])[0]
    print(f"f {f} Hz: time-stepped {g_time:.8e}, model {g_model:.8e}")
    assert abs(g_time) == pytest.approx(abs(g_model), rel=1e-4)
    assert abs(math.degrees(np.angle(g_time / g_model))) < 0.02
    # and the branches matter here: the phase lag is far above the tolerance
    assert -np.degrees(np.angle(g_model)) > 0.5
    # the BDF2 factor tends to the exact one as h -> 0: the continuous gain is near
    g_exact = sig.quasi_static_gain([w])[0]
    assert abs(g_exact / g_model - 1) < 0.01


def test_frequency_response_reads_the_designs_branches_from_a_material_set():
    text = """
    based_on = "table1"
    [membrane]
    material = "vhb4910-hossain2012"
    """
    act = Actuator(loads_design(text))
    f = np.array([0.0, 1e-3, 1.0, 1e3])
    resp = frequency_response(act, BIAS, f, membrane_density=0.0, fluid_density=0.0,
                              finite_differences=False)
    sig = resp.oscillator.signal
    assert sig.top.tau.tolist() == [0.82, 10.7, 500.0] == sig.bottom.tau.tolist()
    np.testing.assert_allclose(resp.gain, sig.quasi_static_gain(2 * math.pi * f), rtol=1e-12)
    s = resp.summary()
    assert s["glassy_gain"] < 0.95 * s["static_gain"]
    assert resp.phase[1] < -0.1 and resp.phase[2] < -0.1  # the branches make the stroke lag
    # the same from [[membrane.branches]]
    text2 = """
    based_on = "table1"
    [membrane]
    shear_modulus = "13.7 kPa"
    [[membrane.branches]]
    shear_modulus = "56.4 kPa"
    relaxation_time = "0.82 s"
    [[membrane.branches]]
    shear_modulus = "31.5 kPa"
    relaxation_time = "10.7 s"
    [[membrane.branches]]
    shear_modulus = "19.8 kPa"
    relaxation_time = "500 s"
    """
    resp2 = frequency_response(Actuator(loads_design(text2)), BIAS, f, membrane_density=0.0,
                               fluid_density=0.0, finite_differences=False)
    np.testing.assert_allclose(resp2.gain, resp.gain, rtol=1e-12)


def test_override_replaces_the_branches(hossain):
    act, _, _ = hossain
    wang = (ViscousBranch(26.06e3, 0.6074), ViscousBranch(26.53e3, 6.56),
            ViscousBranch(10.83e3, 61.25))
    f = [0.0, 1.0]
    own = frequency_response(act, BIAS, f, membrane_density=0.0, fluid_density=0.0,
                             finite_differences=False)
    other = frequency_response(act, BIAS, f, membrane_density=0.0, fluid_density=0.0,
                               branches=wang, finite_differences=False)
    assert other.oscillator.signal.bottom.tau.tolist() == [0.6074, 6.56, 61.25]
    assert other.gain[0] == own.gain[0]  # relaxed: the equilibrium branch alone
    assert abs(other.gain[1] - own.gain[1]) > 1e-3 * abs(own.gain[1])
