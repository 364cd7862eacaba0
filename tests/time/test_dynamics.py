"""The drive with inertia (hcde.time.dynamics): energy balance, the quasi-static limit, the
small-signal limit, steps that overshoot, snap through dynamically, or settle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcde.design import table1_design
from hcde.errors import ConfigError
from hcde.materials.branches import ViscousBranch
from hcde.time import frequency_response, stepper
from hcde.time.coefficients import (
    CoefficientTable,
    DynamicModel,
    dynamic_model,
    kinetic_energy,
    motion_force,
)
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import drive
from hcde.time.dynamics import SETTLING_BAND, dynamic_drive
from hcde.time.loads import Ramp, Sine, Step

STEPS = 60
WATER = {"fluid_density": 1000.0, "fluid_viscosity": 1e-3}
BRANCHES = (ViscousBranch(20e3, 0.1), ViscousBranch(10e3, 1.0))


def viscous(eta):
    return {"fluid_density": 1000.0, "fluid_viscosity": eta}


@pytest.fixture(scope="module")
def elastic():
    """Table 1 without branches, and its maximum voltage [V] (3047 V)."""
    va = ViscoelasticActuator(table1_design(), steps=STEPS)
    return va, va.elastic.max_voltage().state.voltage


@pytest.fixture(scope="module")
def water_half(elastic):
    va, vmax = elastic
    return dynamic_drive(va, Step(0.5 * vmax, 0.1), points=100, **WATER)


# --- bad input, at once -------------------------------------------------------------------------

def test_bad_options_fail_before_any_solve(elastic):
    va, _ = elastic
    with pytest.raises(ConfigError, match="rtol"):
        dynamic_drive(va, Step(1000.0, 0.01), rtol=2.0)
    with pytest.raises(ConfigError, match="resistance"):
        dynamic_drive(va, Step(1000.0, 0.01), source_resistance=-1.0)
    with pytest.raises(ConfigError, match="times"):
        dynamic_drive(va, Step(1000.0, 0.01), times=[0.02])


def test_every_accepted_step_is_reported_to_the_watchers(elastic):
    va, _ = elastic
    seen = []
    with stepper.watching(lambda t0, t, t_end: seen.append((t0, t, t_end))):
        r = dynamic_drive(va, Step(1500.0, 0.005), points=5, **viscous(1000.0))
    assert seen[0] == (0.0, 0.0, 0.005)  # the start, then one call per accepted step
    assert len(seen) == r.steps + 1
    assert [s[1] for s in seen[1:]] == pytest.approx(list(r.step_time[1:]), rel=1e-12)
    assert seen[-1][1] == pytest.approx(0.005, rel=1e-12)
    assert stepper.WATCHERS == []


# --- water: little damping ----------------------------------------------------------------------

@pytest.mark.slow
def test_water_step_to_half_the_maximum_overshoots_about_twice(water_half):
    r = water_half
    assert r.snap_through_time is None and r.end_cause is None
    # a lightly damped oscillator under a step swings to about twice its static stroke
    # (1.0048 seen): far above the 1.3 x of the issue
    assert r.static_stroke == pytest.approx(1.4176e-4, rel=1e-3)  # [m], the elastic state
    assert 0.9 < r.overshoot < 1.05
    assert r.peak_stroke > 1.3 * r.static_stroke
    assert r.settling_time is None  # Q ~ 1e3: still ringing at 0.1 s


@pytest.mark.slow
def test_energy_balance_of_a_water_step(water_half):
    e = water_half.energy
    # the ideal source's jump costs C V^2 / 2 of its work C V^2 (the charge jumps, the shape
    # cannot): about half the work
    assert e["source_jump_loss"] == pytest.approx(0.5 * e["source_work"], rel=0.05)
    for key in ("kinetic", "stored_change", "dissipated_fluid"):
        assert e[key] > 0.0
    parts = (e["kinetic"] + e["stored_change"] + e["dissipated_fluid"] + e["dissipated_branches"]
             + e["dissipated_resistor"] + e["source_jump_loss"])
    assert abs(e["source_work"] - parts) < 1e-4 * e["source_work"]  # 6e-6 seen
    assert abs(e["balance_error"]) < 1e-4


@pytest.mark.slow
def test_water_step_to_099_of_the_maximum_snaps_dynamically(elastic):
    va, vmax = elastic
    r = dynamic_drive(va, Step(0.99 * vmax, 0.1), points=100, **WATER)
    # statically stable (0.791 mm), the swing carries the active membrane past the volume it
    # can hold at this voltage: it snaps at 16.3 ms (17.5 ms with the reference state's
    # coefficients throughout)
    assert r.snap_through_time is not None
    assert 0.010 < r.snap_through_time < 0.025
    assert r.snap_through_voltage == pytest.approx(0.99 * vmax)
    assert r.static_stroke is None and r.overshoot is None
    assert r.status[-1] == "snapped"
    assert r.peak_stroke > 1.5 * va.elastic.solve(voltage=0.99 * vmax).apical_displacement


# --- a thick fluid ------------------------------------------------------------------------------

@pytest.mark.slow
def test_overdamped_step_settles_on_the_static_stroke_without_overshoot(elastic):
    va, vmax = elastic
    r = dynamic_drive(va, Step(0.5 * vmax, 10.0), points=60, **viscous(1000.0))
    assert r.snap_through_time is None and r.end_cause is None
    assert r.overshoot == 0.0
    assert r.peak_stroke <= r.static_stroke * (1 + 1e-6)
    # within 2 % in 43 ms (the volume); the shape's redistribution takes ~1 s more
    assert r.settling_time is not None and 0.02 < r.settling_time < 0.1
    assert r.apical_displacement[-1] == pytest.approx(r.static_stroke, rel=1e-4)
    assert r.model.reference["natural_frequency"] == pytest.approx(103.3, rel=0.01)


@pytest.mark.slow
def test_100_pas_at_half_the_maximum_rings_once_as_its_frequency_response_says(elastic):
    """100 Pa s is not overdamped in this lens at 1.5 kV: the frequency response peaks at
    1.39 x its static gain (Q = 1.03); the step overshoots by 0.33 (0.31 with the reference
    state's coefficients throughout: a step from rest starts where the fluid damps least), then
    settles."""
    va, vmax = elastic
    r = dynamic_drive(va, Step(0.5 * vmax, 2.0), points=200, **viscous(100.0))
    assert r.snap_through_time is None
    assert 0.25 < r.overshoot < 0.37
    assert r.settling_time is not None and r.settling_time < 0.05  # 0.017 s seen
    # then the shape's slow redistribution (~0.1 s) closes the last 0.5 %
    assert r.apical_displacement[-1] == pytest.approx(r.static_stroke, rel=SETTLING_BAND / 20)


@pytest.mark.slow
def test_100_pas_at_099_of_the_maximum_settles_on_the_static_stroke_no_snap(elastic):
    va, vmax = elastic
    r = dynamic_drive(va, Step(0.99 * vmax, 300.0), points=20, **viscous(100.0))
    assert r.snap_through_time is None and r.end_cause is None
    # the volume follows in ms; the active membrane's shape, at a held volume, redistributes
    # the fluid through a strongly sheared film: ~70 s to its static shape
    assert r.settling_time is not None and 10.0 < r.settling_time < 100.0  # 32 s seen
    assert r.apical_displacement[-1] == pytest.approx(r.static_stroke, rel=1e-4)
    assert r.static_stroke == pytest.approx(7.9128e-4, rel=1e-3)
    assert abs(r.energy["balance_error"]) < 1e-3


# --- limits -------------------------------------------------------------------------------------

@pytest.mark.slow
def test_slow_damped_drive_tends_to_the_quasi_static_drive():
    """A 2 s ramp of a viscoelastic design: the dynamic stroke lags the quasi-static one by
    an amount proportional to the fluid's damping (inertia is (omega / omega_n)^2 ~ 1e-6)."""
    va = ViscoelasticActuator(table1_design().with_membranes(branches=BRANCHES), steps=STEPS)
    wf = Ramp(1000.0, 2000.0)
    q = drive(va, wf, points=20)
    scale = float(np.max(np.abs(q.apical_displacement)))
    diffs = []
    for eta in (10.0, 100.0):
        r = dynamic_drive(va, wf, times=q.time, **viscous(eta))
        assert r.snap_through_time is None and r.end_cause is None
        assert r.energy["dissipated_branches"] > 0.0
        assert abs(r.energy["balance_error"]) < 1e-4
        diffs.append(float(np.max(np.abs(r.apical_displacement - q.apical_displacement))) / scale)
    assert diffs[0] < 1e-3  # 4.4e-4 seen
    assert 6.0 < diffs[1] / diffs[0] < 14.0  # 9.8 seen: linear in the viscosity


@pytest.mark.slow
def test_small_sine_matches_the_frequency_response(elastic):
    va, _ = elastic
    bias, amp, f, cycles = 1500.0, 15.0, 50.0, 10
    r = dynamic_drive(va, Sine(amp, f, bias, cycles, 0.0), points=40 * cycles, rtol=1e-5,
                      **viscous(100.0))
    sel = r.time >= (cycles - 3) / f  # the last three periods: the start's transient gone
    t, x = r.time[sel], r.apical_displacement[sel]
    w = 2 * math.pi * f
    basis = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t), np.sin(2 * w * t),
                             np.cos(2 * w * t)])
    c = np.linalg.lstsq(basis, x, rcond=None)[0]
    gain = complex(c[1], c[2]) / amp
    resp = frequency_response(va.elastic, bias, [f], **viscous(100.0))
    # 0.6 % and 0.28 deg seen (the amplitude's nonlinearity, 1 % of the bias, and the steps)
    assert abs(gain) == pytest.approx(resp.stroke_gain[0], rel=0.02)
    assert math.degrees(np.angle(gain)) == pytest.approx(resp.phase[0], abs=1.0)


@pytest.mark.slow
def test_source_resistance_charges_with_its_rc_time_and_balances(elastic):
    va, _ = elastic
    R = 4e6
    r = dynamic_drive(va, Step(1500.0, 0.01), source_resistance=R,
                      times=np.linspace(1e-4, 0.01, 100), **viscous(100.0))
    C = r.energy["source_work"] / 1500.0 ** 2  # Q_end / V: the capacitance at the end [F]
    tau = R * C
    assert 0.8e-3 < tau < 1.2e-3
    early = r.time < 3 * tau
    expected = 1500.0 * (1 - np.exp(-r.time[early] / tau))
    # the capacitance rises 8 % along the stroke: within 5 % of the RC charging
    assert np.max(np.abs(r.membrane_voltage[early] - expected)) < 0.05 * 1500.0
    e = r.energy
    assert e["source_jump_loss"] == 0.0  # no jump behind a resistance
    assert e["dissipated_resistor"] == pytest.approx(0.5 * e["source_work"], rel=0.05)
    assert abs(e["balance_error"]) < 1e-4  # 8e-6 seen


# --- coefficients that follow the state ---------------------------------------------------------

def _psd(rng, scale):
    a = rng.normal(size=(2, 2))
    return scale * (a @ a.T + 0.1 * np.eye(2))


def test_the_inertia_and_fluid_force_of_moving_coefficients_conserve_energy_exactly():
    """v . motion_force = d/dt kinetic_energy + the fluid's dissipation, with the mass and
    the fluid's masses changing by factors of several along q: Lagrange's terms in dM/dq
    and the states' z.dA/dq z / 2 make it exact (without them it misses by far)."""
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(7)
    nu = np.array([3.0, 40.0])
    qs = np.array([0.0, 0.4, 1.0, 1.6])
    reference = np.array([_psd(rng, 1.0), _psd(rng, 0.5), _psd(rng, 2.0), _psd(rng, 1.0)])
    # the q-q entries of M, C0, A_1, A_2 change four- to tenfold along the table
    qq = reference[:, 0, 0] * np.array([[1.0, 1.0, 1.0, 1.0], [2.0, 3.0, 0.5, 1.5],
                                        [4.0, 10.0, 0.3, 2.0], [6.0, 40.0, 0.2, 5.0]])
    table = CoefficientTable(qs, qq, reference, (0.0, 1.0, 2.0, 3.0))
    model = DynamicModel(np.eye(2), np.zeros((2, 2)), (np.eye(2), np.eye(2)), tuple(nu), 0.0,
                         1.0, (1.0, 1.0), table=table)

    def x_of(t):  # a path through every interval of the table and beyond its end
        return np.array([0.9 - 0.85 * math.cos(1.3 * t), 0.3 * math.sin(2.1 * t)])

    def v_of(t):
        return np.array([0.85 * 1.3 * math.sin(1.3 * t), 0.3 * 2.1 * math.cos(2.1 * t)])

    def a_of(t):
        return np.array([0.85 * 1.3 ** 2 * math.cos(1.3 * t), -0.3 * 2.1 ** 2 * math.sin(2.1 * t)])

    sol = solve_ivp(lambda t, z: (nu[:, None] * (v_of(t)[None] - z.reshape(2, 2))).ravel(),
                    (0.0, 3.0), np.zeros(4), rtol=1e-12, atol=1e-14, dense_output=True)

    def energy(t):
        return kinetic_energy(model.coefficients(x_of(t)[0]), v_of(t), sol.sol(t).reshape(2, 2))

    worst = worst_without = 0.0
    for t in np.linspace(0.2, 2.8, 27):
        c = model.coefficients(x_of(t)[0])
        v, z = v_of(t), sol.sol(t).reshape(2, 2)
        d = v[None] - z
        loss = float(v @ c[2] @ v) + float(np.einsum("k,ki,kij,kj->", nu, d, c[3], d))
        dt = 1e-5
        rate = (energy(t + dt) - energy(t - dt)) / (2 * dt)
        power = float(v @ motion_force(c, nu, v, a_of(t), z))
        scale = abs(rate) + loss
        worst = max(worst, abs(power - loss - rate) / scale)
        frozen = (c[0], 0 * c[1], c[2], c[3], 0 * c[4])  # the slopes' terms left out
        worst_without = max(worst_without,
                            abs(float(v @ motion_force(frozen, nu, v, a_of(t), z)) - loss - rate)
                            / scale)
    assert worst < 1e-6  # the finite difference's own error, ~1e-9 seen
    assert worst_without > 0.05


def test_the_table_holds_the_small_signal_coefficients_at_its_states(elastic):
    va, vmax = elastic
    m = dynamic_model(va, 0.5 * vmax, states=3, **WATER)
    t = m.table
    assert t.voltages[0] == 0.0 and 0.5 * vmax in t.voltages and len(t.voltages) == 3
    assert np.all(np.diff(t.q) > 0)
    # the reference state's coefficients are the reference model's
    at_ref = m.coefficients(float(t.q[t.voltages.index(0.5 * vmax)]))
    np.testing.assert_allclose(at_ref[0], m.mass, rtol=1e-14)
    np.testing.assert_allclose(at_ref[2], m.damping, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(at_ref[3], np.array(m.masses), rtol=1e-14)
    # at every state: the q coordinate's entries the state's own, the eps coordinate's the
    # reference's, and each matrix positive semi-definite
    for q, row in zip(t.q, t.qq):
        M, _, C0, A, _ = m.coefficients(float(q))
        assert M[0, 0] == pytest.approx(row[0], rel=1e-12)
        assert C0[0, 0] == pytest.approx(row[1], rel=1e-12)
        assert M[1, 1] == m.mass[1, 1] and C0[1, 1] == m.damping[1, 1]
        for X in (M, C0, *A):
            assert np.linalg.eigvalsh(X).min() >= -1e-12 * abs(X).max()
    states = m.reference["coefficient_states"]
    assert states[0]["voltage"] == 0.0
    # the damping of q grows with the stroke along the branch (the gap narrows)
    assert states[0]["damping"] < states[1]["damping"] < states[2]["damping"]
