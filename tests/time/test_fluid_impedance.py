"""The fluid in the frequency response: its impedance in the device's own mode (mesh
convergence, the thin-layer form against full Stokes solves, the states of a time
integration), named fluids and viscosities, an overdamped response, the source."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcde.actuator import Actuator
from hcde.design import table1_design
from hcde.io.config import loads_design
from hcde.time.impedance import fluid_impedance
from hcde.time.lens import (
    Lens,
    cap_height_rate,
    spherical_cap_lens,
    tangential_from_material,
    vertical_tangential,
)
from hcde.time.oscillator import build_model, frequency_response
from hcde.time.stokes import lens_impedance

BIAS = 2100.0
GREASE = """
based_on = "table1"
[membrane]
material = "vhb4910-hossain2012"
[fluid]
fluid = "silicone-grease"
"""


@pytest.fixture(scope="module")
def grease_model():
    act = Actuator(loads_design(GREASE))
    model, messages = build_model(act, BIAS)
    return act, model, messages


def _mode_data(model):
    top, bottom = model.signal.modes(*model.mode_factors)
    lens = Lens(top.r, top.z, bottom.r, bottom.z)
    tv = tangential_from_material(top.r, top.z, top.v_r, top.v_z)
    bv = tangential_from_material(bottom.r, bottom.z, bottom.v_r, bottom.v_z)
    return lens, top.eulerian_rate(), bottom.eulerian_rate(), tv, bv


def test_grease_damping_in_the_device_mode_converges_with_the_mesh(grease_model):
    """The creeping damping of the Table 1 lens in its own mode (the membranes' material
    sliding as the mode says), on (16, 4) refined twice: the last step changes it by far
    less than 1 %, at an observed order above 2, and the default mesh is within 1 %."""
    _, model, _ = grease_model
    lens, wt, wb, tv, bv = _mode_data(model)
    c = []
    for refine in (0, 1, 2):
        fi = fluid_impedance(lens, wt, wb, density=1000.0, viscosity=100.0, omega_max=2e3,
                             top_tangential=tv, bottom_tangential=bv, mesh=(16, 4), refine=refine)
        c.append(fi.creeping_damping)
    d = np.abs(np.diff(c))
    assert d[1] / c[2] < 1e-3 and math.log2(d[0] / d[1]) > 2.0, c
    assert model.fluid.a.creeping_damping == pytest.approx(c[2], rel=0.01)
    # the membranes' sliding matters: material moving vertically (v_r = 0) would be damped
    # several times more; the mode of a held voltage moves nearly along the normal (within
    # a few per cent of v_t = 0)
    tv0, bv0 = vertical_tangential(lens, wt, wb)
    vertical = fluid_impedance(lens, wt, wb, density=1000.0, viscosity=100.0, omega_max=2e3,
                               top_tangential=tv0, bottom_tangential=bv0)
    normal = fluid_impedance(lens, wt, wb, density=1000.0, viscosity=100.0, omega_max=2e3)
    print("creeping damping: mode", c[2], "normal", normal.creeping_damping, "vertical",
          vertical.creeping_damping)
    assert vertical.creeping_damping > 3.0 * model.fluid.a.creeping_damping
    assert model.fluid.a.creeping_damping == pytest.approx(normal.creeping_damping, rel=0.05)


def test_grease_needs_no_thin_layer_and_warns_of_nothing(grease_model):
    act, model, messages = grease_model
    assert not math.isfinite(model.fluid.a.switch)  # creeping to unsteady Stokes throughout
    assert not any("range" in m for m in messages)
    s = model.summary()
    assert s["damping"] == pytest.approx(s["creeping_damping"], rel=1e-3)
    assert act.design.fluid == "silicone-grease" and model.fluid.viscosity == 100.0


def test_thin_layer_form_matches_full_stokes_solves_for_water():
    """Water in the Table 1 lens: above delta/H = 0.1 the potential flow, its Stokes layers
    and the matched constant give the damping and the added mass of full solves on a mesh
    graded for the thin layers (30 Hz and 300 Hz, delta/H = 0.03 and 0.009)."""
    lens = spherical_cap_lens(0.01, 1.78e-3, 0.01, 1.78e-3)
    w = cap_height_rate(0.01, 1.78e-3)

    def rate(r):
        return -w(r)

    fi = fluid_impedance(lens, rate, rate, density=998.2, viscosity=1.002e-3, omega_max=1e4)
    assert math.isfinite(fi.switch) and fi.switch < 2 * math.pi * 3
    om = 2 * math.pi * np.array([30.0, 300.0])
    full = lens_impedance(lens, rate, rate, om, density=998.2, viscosity=1.002e-3,
                          mesh=(48, 8), growth=1.5, cells_per_delta=1.0, sweep="exact")
    np.testing.assert_allclose(fi.damping(om), full["damping"], rtol=0.01)
    np.testing.assert_allclose(fi.added_mass(om), full["added_mass"], rtol=1e-3)


def test_realization_holds_the_impedance_over_its_band(grease_model):
    _, model, _ = grease_model
    r = model.fluid.a.realization(2 * math.pi * 1.0, 2 * math.pi * 1e3)
    w = 2 * math.pi * np.logspace(0, 3, 37)
    assert r.error < 1e-3
    np.testing.assert_allclose(r(w), model.fluid.a(w), rtol=1e-3)
    assert all(a > 0 for a in r.masses) and r.damping == model.fluid.a.creeping_damping
    # the two coordinates' matrix: positive semi-definite states, close to the matrix
    mr = model.fluid.realization(2 * math.pi * 1.0, 2 * math.pi * 1e3)
    assert mr.error < 1e-2
    for A in mr.masses:
        assert np.all(np.linalg.eigvalsh(A) >= -1e-12 * np.max(np.abs(A)))


def test_an_overdamped_response_has_no_resonance():
    """A thick fluid (2000 Pa s) on the viscoelastic Table 1 design: no peak where inertia
    amplifies the gain, so no resonance and no Q (a shoulder of the branches' stiffness at
    millihertz is not one); 100 Pa s leaves a resonance with Q near 1."""
    act = Actuator(loads_design(GREASE))
    f = np.logspace(-3, 3, 61)
    thick = frequency_response(act, BIAS, f, fluid_viscosity=2000.0, finite_differences=False)
    s = thick.summary()
    assert s["resonance_frequency"] is None and s["quality_factor"] is None
    assert s["bandwidth_3db"] is not None and s["bandwidth_3db"] < 30.0
    grease = frequency_response(act, BIAS, f, finite_differences=False).summary()
    assert grease["resonance_frequency"] is not None and 0.6 < grease["quality_factor"] < 2.0


def test_source_resistance_sets_an_electrical_pole():
    """With a source resistance far above the mechanics' scale, the gain falls as a first
    order low pass of time constant R (C_phi + B^2 / k): -3 dB at its corner."""
    act = Actuator(table1_design())
    R = 1e9
    f = np.logspace(-2, 1, 31)
    resp = frequency_response(act, BIAS, f, membrane_density=0.0, fluid_density=0.0,
                              source_resistance=R, finite_differences=False)
    model = resp.oscillator
    c = model.signal.characteristics([0.0])
    k = (c["k_top"] + c["k_bottom"])[0].real
    C_eff = model.signal.charge_per_volt([0.0])[0].real + c["drive"][0].real ** 2 / k
    corner = 1.0 / (2 * math.pi * R * C_eff)
    assert resp.summary()["bandwidth_3db"] == pytest.approx(corner, rel=1e-3)
    assert resp.summary()["electrical_time_constant"] == pytest.approx(
        R * model.signal.capacitance, rel=1e-12)
    # the membrane's shape adds to its capacitance at a held volume: C_phi > C
    assert model.signal.charge_per_volt([0.0])[0].real > model.signal.capacitance
