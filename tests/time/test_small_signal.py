"""Small-signal dynamics: static gain, stiffness, Ritz vibration, fluid inertia, the response."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hcde.actuator import Actuator
from hcde.design import table1_design
from hcde.errors import ConfigError
from hcde.time import (
    J01,
    Oscillator,
    bessel_frequency,
    build_oscillator,
    complex_stiffness,
    frequency_response,
    quasi_static_mode,
    static_gain_fd,
)
from hcde.time.fluid import Lens, potential_flow, uniform_rate
from hcde.time.smallsignal import potential_energy

BIAS = 3000.0  # [V], well below the maximum voltage of Table 1


@pytest.fixture(scope="module")
def table1():
    act = Actuator()
    return act, act.solve(voltage=BIAS)


@pytest.fixture(scope="module")
def table1_mode(table1):
    act, state = table1
    return quasi_static_mode(act, state)


def test_static_gain_tangent_equals_finite_differences(table1, table1_mode):
    act, _ = table1
    fd = static_gain_fd(act, BIAS)
    assert table1_mode.static_gain == pytest.approx(fd, rel=1e-6)
    assert 0.9e-6 < fd < 1.1e-6  # [m/V] at 3 kV


def test_mode_moves_the_top_apex_by_the_stroke_and_holds_the_rings(table1_mode):
    top, bottom = table1_mode.top, table1_mode.bottom
    assert top.v_z[0] == pytest.approx(-1.0, abs=1e-8)
    assert bottom.v_z[0] < -1.0  # the active membrane bulges further down than the top comes
    for m in (top, bottom):
        assert abs(m.v_z[-1]) < 1e-7 and abs(m.v_r[-1]) < 1e-7
    # incompressible: the volume rates of the two surfaces balance
    rates = []
    for m in (top, bottom):
        w = m.eulerian_rate()
        r = np.linspace(0.0, m.r[-1], 4001)
        rates.append(np.trapezoid(w(r) * 2 * np.pi * r, r))
    assert rates[0] == pytest.approx(rates[1], rel=1e-5)


def test_stiffness_is_the_second_derivative_of_the_potential_along_the_branch(table1, table1_mode):
    act, _ = table1
    xs, pis = [], []
    for dv in (-8.0, -4.0, 0.0, 4.0, 8.0):
        s = act.solve(voltage=BIAS + dv)
        xs.append(s.apical_displacement)
        pis.append(potential_energy(act, s, BIAS))
    c = np.polyfit(np.array(xs) - xs[2], np.array(pis) - pis[2], 4)
    assert 2 * c[2] == pytest.approx(table1_mode.stiffness, rel=2e-5)
    # and the bias is stationary: the slope is ~0 against k times the strokes sampled
    assert abs(c[3]) < 1e-6 * table1_mode.stiffness * abs(xs[-1] - xs[0])


def test_response_tends_to_the_static_gain_at_low_frequency(table1):
    act, _ = table1
    resp = frequency_response(act, BIAS, [1e-4, 1e-2])
    fd = resp.static_gain_fd
    assert resp.stroke_gain[0] == pytest.approx(fd, rel=1e-6)
    assert resp.stroke_gain[1] == pytest.approx(fd, rel=1e-5)
    assert -1e-3 < resp.phase[0] <= 0.0


def test_densities_zero_turn_inertia_off(table1):
    act, _ = table1
    f = np.logspace(-1, 4, 30)
    resp = frequency_response(act, BIAS, f, membrane_density=0.0, fluid_density=0.0,
                              finite_differences=False)
    static = resp.oscillator.static_gain
    assert resp.oscillator.total_mass == 0.0
    np.testing.assert_allclose(resp.stroke_gain, static, rtol=1e-14)
    np.testing.assert_allclose(resp.phase, 0.0, atol=1e-12)
    s = resp.summary()
    assert s["resonance_frequency"] is None and s["bandwidth_3db"] is None
    assert s["quality_factor"] is None


def test_flat_membrane_without_fluid_vibrates_as_bessel_within_the_ritz_error():
    # a nearly flat actuator (apex 0.1 mm on a 10 mm ring), no fluid, no bias: both
    # membranes move in the quasi-static mode, a parabola; the one-term Ritz model gives
    # sqrt(6) / a sqrt(sigma / rho) against the exact (j01 / a) sqrt(sigma / rho)
    design = dataclasses.replace(table1_design(), apex_height=1e-4)
    act = Actuator(design)
    osc, _, messages, _ = build_oscillator(act, 0.0, fluid_density=0.0)
    m = design.top
    sigma = m.shear_modulus * (m.prestretch ** 2 - m.prestretch ** -4)  # true prestress
    exact = bessel_frequency(m.ring_radius, sigma, 960.0)
    ritz_error = osc.natural_frequency() / exact - 1.0
    print(f"Ritz error of the quasi-static mode against Bessel: {100 * ritz_error:.3f} %")
    assert ritz_error == pytest.approx(math.sqrt(6.0) / J01 - 1.0, abs=3e-4)
    assert 0.0180 < ritz_error < 0.0190
    assert any("zero bias" in text for text in messages)


def _parabolic_lens(a=0.01, h=0.002, n=200):
    r = np.linspace(0.0, a, n)
    z = h * (1 - (r / a) ** 2)
    return Lens(r, z, r, -z), a, h


def test_rigid_translation_of_the_lens_carries_its_whole_mass():
    lens, a, h = _parabolic_lens()
    volume = math.pi * a * a * h  # two paraboloids of height h
    errs, sizes = [], []
    for n in (8, 16, 32):
        fl = potential_flow(lens, uniform_rate(1.0), uniform_rate(1.0), density=1000.0,
                            columns=n, layers=n // 4)
        errs.append(abs(fl.added_mass / (1000.0 * volume) - 1.0))
        sizes.append(fl.mesh_size)
        assert fl.dissipation_integral < 1e-12 * volume / a ** 2  # uniform flow: no strain
    order = np.polyfit(np.log(sizes), np.log(errs), 1)[0]
    assert 1.8 < order < 2.3  # straight edges on a curved boundary: O(h^2)
    assert errs[-1] < 5e-4


def test_quadratic_potential_energy_and_dissipation_match_the_closed_form():
    # phi = z^2 - r^2/2 is harmonic; its Neumann data on the parabolic lens give
    # int |grad phi|^2 dV = 2 pi (h a^4 / 6 + h^3 a^2 / 3) and |grad grad phi|^2 = 6
    lens, a, h = _parabolic_lens()

    def rate(r):
        z, dz = h * (1 - (r / a) ** 2), -2 * h * r / a ** 2
        return 2 * z + r * dz  # phi_z - phi_r Z'

    fl = potential_flow(lens, rate, lambda r: -rate(r), viscosity=1e-3, columns=32, layers=8)
    exact = 2 * math.pi * (h * a ** 4 / 6 + h ** 3 * a ** 2 / 3)
    assert fl.kinetic_integral == pytest.approx(exact, rel=5e-4)
    assert fl.dissipation_integral == pytest.approx(6.0 * math.pi * a * a * h, rel=5e-4)
    assert fl.bulk_damping == pytest.approx(2e-3 * fl.dissipation_integral)


def test_added_mass_converges_with_the_mesh_at_second_order(table1_mode):
    mode = table1_mode
    lens = Lens(mode.top.r, mode.top.z, mode.bottom.r, mode.bottom.z)
    masses, sizes = [], []
    for n in (8, 16, 32, 64):
        fl = potential_flow(lens, mode.top.eulerian_rate(), mode.bottom.eulerian_rate(),
                            columns=n, layers=n // 4)
        masses.append(fl.added_mass)
        sizes.append(fl.mesh_size)
    diffs = np.abs(np.diff(masses))
    order = np.polyfit(np.log(sizes[1:]), np.log(diffs), 1)[0]
    print(f"added mass {masses} kg, observed order {order:.2f}")
    assert 1.8 < order < 2.3
    assert diffs[-1] / masses[-1] < 5e-4
    # the fluid carries most of its own mass (0.565 g in the lens)
    assert 0.4e-3 < masses[-1] < 0.565e-3


def test_viscoelastic_interface_with_a_synthetic_branch():
    k, kg, tau, b = 100.0, 300.0, 0.5, 1e-4
    w = np.array([0.0, 1.0 / tau, 1e9])
    kw = complex_stiffness(w, k, [(kg, tau)])
    assert kw[0] == k and kw[1] == pytest.approx(k + kg * 1j / (1 + 1j))
    assert kw[2] == pytest.approx(k + kg, rel=1e-8)
    np.testing.assert_array_equal(complex_stiffness(w, k, []), k)
    osc = Oscillator(mass=0.0, stiffness=k, drive=b, branches=[(kg, tau)])
    assert osc.static_gain == b / k and osc.glassy_gain == b / (k + kg)
    assert abs(osc.gain(1e12)) == pytest.approx(b / (k + kg), rel=1e-9)
    # |G| = G0 / sqrt(2) where (k + kg)^2 (w tau)^2 - 2 k^2 (w tau)^2 = k^2
    wb = k / math.sqrt((k + kg) ** 2 - 2 * k * k) / tau
    assert osc.bandwidth() == pytest.approx(wb, rel=1e-9)
    assert osc.resonance() is None  # no inertia, no peak


def test_undamped_and_lightly_damped_oscillators():
    m, k, b = 1e-3, 100.0, 1e-4
    osc = Oscillator(mass=m, stiffness=k, drive=b)
    wn = math.sqrt(k / m)
    assert osc.resonance() == wn and osc.quality_factor() is None
    # undamped: |G| = G0 / |1 - W^2| falls to G0/sqrt(2) at W^2 = 1 + sqrt(2)
    assert osc.bandwidth() == pytest.approx(wn * math.sqrt(1 + math.sqrt(2)), rel=1e-9)
    zeta = 1e-3
    c = 2 * zeta * math.sqrt(k * m)
    damped = Oscillator(mass=m, stiffness=k, drive=b, damping=c)
    assert damped.resonance() == pytest.approx(wn * math.sqrt(1 - 2 * zeta ** 2), rel=1e-8)
    assert damped.quality_factor() == pytest.approx(1 / (2 * zeta), rel=1e-5)


def test_table1_model_is_damped_by_the_fluid(table1):
    # water, no viscous branches: a light damping. The volume's mode alone would have the
    # quality factor w m / c of its own damping (94 at 3 kV); the active membrane's
    # redistribution at a held volume, coupled to it through the fluid, damps it further
    act, _ = table1
    resp = frequency_response(act, BIAS, [10.0, 100.0], finite_differences=False)
    s = resp.summary()
    wr = 2 * math.pi * s["resonance_frequency"]
    q_volume = wr * s["effective_mass"] / s["damping"]
    assert 10 < s["quality_factor"] < q_volume
    # the redistribution, coupled through the fluid's mass, lowers the volume mode's own
    # natural frequency (79.4 Hz at 3 kV) to the peak (72.4 Hz)
    assert 0.85 * s["natural_frequency"] < s["resonance_frequency"] < s["natural_frequency"]
    assert s["bandwidth_3db"] > s["resonance_frequency"]
    assert s["glassy_gain"] == s["static_gain"]  # elastic: no branches
    assert resp.phase[1] < -90.0  # past the resonance the stroke lags


def test_bad_inputs_are_config_errors(table1):
    act, _ = table1
    with pytest.raises(ConfigError):
        frequency_response(act, BIAS, [-1.0])
    with pytest.raises(ConfigError):
        frequency_response(act, BIAS, [1.0], fluid_density=-1.0)
    with pytest.raises(ConfigError):
        Oscillator(mass=1.0, stiffness=1.0, drive=1.0, branches=[(1.0, 0.0)])


def test_quadratic_potential_on_a_lens_with_rings_of_different_radii():
    # phi = z^2 - r^2/2 has d phi / dn = -phi_z = 0 on the plane z = 0, so it also
    # satisfies the rigid annulus between a 10 mm top ring and an 8 mm bottom ring
    at, ab, ht, hb = 0.010, 0.008, 0.002, 0.0015
    rt, rb = np.linspace(0.0, at, 200), np.linspace(0.0, ab, 200)
    lens = Lens(rt, ht * (1 - (rt / at) ** 2), rb, -hb * (1 - (rb / ab) ** 2))

    def rate(h, a, sign):
        def w(r):
            z, dz = sign * h * (1 - (r / a) ** 2), -sign * 2 * h * r / a ** 2
            return 2 * z + r * dz
        return w

    x, wq = np.polynomial.legendre.leggauss(40)
    exact = volume = 0.0
    for a, h, sign in ((at, ht, 1.0), (ab, hb, -1.0)):
        r = 0.5 * a * (x + 1)
        z = sign * h * (1 - (r / a) ** 2)
        exact += float(np.sum(0.5 * a * wq * 2 * np.pi * r * (r * r * abs(z) + 4 / 3 * abs(z) ** 3)))
        volume += float(np.sum(0.5 * a * wq * 2 * np.pi * r * abs(z)))
    errors = []
    for n in (24, 48):
        fl = potential_flow(lens, rate(ht, at, 1.0), rate(hb, ab, -1.0), columns=n, layers=n // 6)
        errors.append([abs(fl.kinetic_integral / exact - 1), abs(fl.volume / volume - 1),
                       abs(fl.dissipation_integral / (6.0 * volume) - 1)])
    orders = np.log2(np.array(errors[0]) / np.array(errors[1]))
    assert np.all((1.8 < orders) & (orders < 2.3)), orders  # straight edges: O(h^2)
    assert max(errors[1]) < 1e-3


def test_slip_of_a_rigid_translation():
    # u = (0, 1) everywhere: no slip on walls that move with it; on walls at rest the slip
    # is the tangential part n_r, S = 2 int 2 pi r Z'^2 / sqrt(1 + Z'^2) dr
    lens, a, h = _parabolic_lens()
    kw = {"columns": 32, "layers": 8}
    moving = potential_flow(lens, uniform_rate(1.0), uniform_rate(1.0),
                            top_velocity=lambda r: (0.0 * r, 1.0 + 0.0 * r),
                            bottom_velocity=lambda r: (0.0 * r, 1.0 + 0.0 * r), **kw)
    still = potential_flow(lens, uniform_rate(1.0), uniform_rate(1.0),
                           top_velocity=lambda r: (0.0 * r, 0.0 * r),
                           bottom_velocity=lambda r: (0.0 * r, 0.0 * r), **kw)
    x, wq = np.polynomial.legendre.leggauss(40)
    r = 0.5 * a * (x + 1)
    dz = -2 * h * r / a ** 2
    exact = 2 * float(np.sum(0.5 * a * wq * 2 * np.pi * r * dz ** 2 / np.sqrt(1 + dz ** 2)))
    assert moving.slip_integral < 1e-20
    assert still.slip_integral == pytest.approx(exact, rel=1e-3)


def test_rings_of_different_radii_end_to_end():
    # a bottom ring of 8 mm under the 10 mm top: the lens is closed by a flat annulus
    d = table1_design()
    design = dataclasses.replace(d, bottom=dataclasses.replace(d.bottom, ring_radius=8e-3))
    act = Actuator(design)
    resp = frequency_response(act, 1500.0, [1e-3, 100.0])
    volume = act.total_volume * design.top.volume_unit
    mode = quasi_static_mode(act, act.solve(voltage=1500.0))
    lens = Lens(mode.top.r, mode.top.z, mode.bottom.r, mode.bottom.z)
    assert lens.volume() == pytest.approx(volume, rel=1e-7)  # the lens holds the design's fluid
    assert abs(resp.details["fluid"]["flux_imbalance"]) < 1e-6
    assert resp.oscillator.static_gain == pytest.approx(resp.static_gain_fd, rel=1e-6)
    assert resp.stroke_gain[0] == pytest.approx(resp.static_gain_fd, rel=1e-6)
    # per unit stroke the smaller bottom membrane moves further than the top apex, so the
    # added mass may exceed the fluid's own (0.397 g here)
    assert resp.fluid_mass > 0.5 * 1000.0 * volume
