"""Drives by voltage waveforms: snap voltage on ramps, energy per cycle, t* maps, checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcde.design import table1_design
from hcde.materials.branches import ViscousBranch
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import (
    drive,
    radial_weights,
    ramp_snap,
    snap_map,
    snap_voltage_by_rate,
)
from hcde.time.loads import Ramp, Sine, Table
from tests.designs import TIME_STEPS as STEPS

# --- waveforms ----------------------------------------------------------------------------------

def test_waveforms_values_breakpoints_and_jumps():
    r = Ramp(100.0, 3000.0)
    assert r.duration == 30.0 and float(r.voltage(10.0)) == 1000.0 and float(r.voltage(40.0)) == 3000.0
    s = Sine(1000.0, 2.0, offset=1000.0, n_cycles=3, phase=-math.pi / 2)
    assert float(s.voltage(0.0)) == pytest.approx(0.0, abs=1e-9)
    assert float(s.voltage(0.25)) == pytest.approx(2000.0)
    assert s.breakpoints == pytest.approx((0.5, 1.0)) and len(s.cycles) == 3
    t = Table((0.0, 1.0, 1.0, 2.0), (0.0, 1000.0, 2000.0, 2000.0))
    assert t.breakpoints == (1.0,)
    assert float(t.voltage(1.0, left=True)) == 1000.0 and float(t.voltage(1.0)) == 2000.0
    assert float(t.voltage(0.5)) == 500.0
    rep = Table((0.0, 1.0, 2.0), (0.0, 1000.0, 0.0), repeat=2)
    assert rep.breakpoints == (1.0, 2.0, 3.0) and rep.cycles == ((0.0, 2.0), (2.0, 4.0))
    assert float(rep.voltage(3.0)) == 1000.0 and float(rep.voltage(2.0, left=True)) == 0.0
    assert Table((0.0, 1.0, 2.0), (0.0, 1.0, 0.0)).cycles == ((0.0, 2.0),)
    assert t.cycles == ()


def test_radial_weights_integrate_exactly_on_the_grid(va):
    w = radial_weights(va.radii)
    # Simpson is exact for R^2 (a cubic integrand with 2 pi R); the disc inside the first
    # point is taken at its value there
    assert np.sum(w) == pytest.approx(math.pi, rel=1e-12)
    assert np.sum(w * va.radii ** 2) == pytest.approx(math.pi / 2, rel=1e-8)


# --- snap-through on a ramp ---------------------------------------------------------------------

@pytest.mark.slow
def test_ramp_snap_voltage_rises_with_rate_and_tends_to_both_maxima(va, maxima):
    vr, vg = maxima
    span = vg - vr
    rates = [0.01, 0.1, 1e2, 1e5, 1e6]
    vs = snap_voltage_by_rate(va, rates)
    assert np.all(np.isfinite(vs))
    assert np.all(np.diff(vs) > 0)  # a faster ramp snaps at a higher voltage
    assert all(vr < v < vg for v in vs)
    # slow: the branches stay relaxed; the gap to the relaxed maximum closes with the rate
    assert (vs[0] - vr) < (vs[1] - vr) < 0.01 * span
    assert (vs[0] - vr) < 0.002 * span
    # fast: the branches stay glassy
    assert (vg - vs[4]) < (vg - vs[3]) < 0.05 * span
    assert (vg - vs[4]) < 0.005 * span


@pytest.mark.slow
def test_ramp_snap_voltage_converges_with_the_tolerance(va):
    v = [ramp_snap(va, 1000.0, rtol=rtol).snap_through_voltage for rtol in (1e-4, 1e-5, 1e-6)]
    assert abs(v[2] - v[1]) < 0.5 * abs(v[1] - v[0])
    assert abs(v[2] / v[1] - 1) < 2e-4
    r = ramp_snap(va, 1000.0)
    lo, hi = r.snap_bracket
    assert lo <= r.snap_through_time <= hi and hi - lo < 1e-6 * hi
    assert r.snap_through_voltage == pytest.approx(1000.0 * r.snap_through_time, rel=1e-12)
    assert r.status[-1] == "snapped" and np.isnan(r.apical_displacement[-1])


def test_table_ramp_is_the_ramp(va):
    a = drive(va, Ramp(500.0, 2500.0), [1.0, 3.0, 5.0], checks_on=False)
    b = drive(va, Table((0.0, 5.0), (0.0, 2500.0)), [1.0, 3.0, 5.0], checks_on=False)
    assert np.allclose(a.apical_displacement, b.apical_displacement, rtol=1e-12)


def test_ramp_then_hold_creeps_to_the_relaxed_state(va):
    # a corner at t = 1 s (a breakpoint): then held, so it tends to the relaxed state
    tab = Table((0.0, 1.0, 40.0), (0.0, 2500.0, 2500.0))
    res = drive(va, tab, [0.5, 1.0, 40.0], checks_on=False)
    relaxed = va.relaxed(2500.0)
    assert res.run.status == "finished"
    assert abs(res.apical_displacement[-1] / relaxed.apical_displacement - 1) < 1e-6
    assert res.voltage[1] == 2500.0


# --- hysteresis and dissipation -----------------------------------------------------------------

@pytest.fixture(scope="module")
def sine_runs(va):
    wf = Sine(1200.0, 1.0, offset=1200.0, n_cycles=3, phase=-math.pi / 2)
    return {n: drive(va, wf, max_step=1.0 / n, checks_on=False) for n in (50, 200)}


@pytest.mark.slow
def test_dissipation_per_cycle_is_the_loop_area_and_positive(sine_runs):
    res = sine_runs[200]
    assert len(res.cycles) == 3
    for c in res.cycles:
        assert c.dissipation > 0 and c.min_step_dissipation > 0.0
        assert c.electrical_work > 0
        # the source's work = change of stored energy + dissipation
        assert abs(c.balance_error) < 2e-3
    # the cycles become periodic: the stored energy returns and the loop area is D
    last = res.cycles[-1]
    assert abs(last.stored_change) < 0.02 * last.dissipation
    assert abs(last.electrical_work / last.dissipation - 1) < 0.03


@pytest.mark.slow
def test_energy_balance_converges_at_second_order(sine_runs):
    e50 = abs(sine_runs[50].cycles[-1].balance_error)
    e200 = abs(sine_runs[200].cycles[-1].balance_error)
    rate = math.log(e50 / e200) / math.log(4.0)
    assert rate > 1.6


def test_zero_modulus_branches_dissipate_nothing():
    design = table1_design().with_membranes(branches=(ViscousBranch(0.0, 0.1),))
    v = ViscoelasticActuator(design, steps=STEPS)
    res = drive(v, Sine(800.0, 2.0, offset=800.0, n_cycles=1, phase=-math.pi / 2),
                max_step=1 / 400, checks_on=False)
    c = res.cycles[0]
    assert c.dissipation == 0.0
    # elastic and back: no loop (its area is the trapezoids' error, ~1e-5 of the work
    # done on the way up)
    up = np.argmax(res.step_voltage)
    work_up = np.sum(0.5 * (res.step_voltage[1:up + 1] + res.step_voltage[:up])
                     * np.diff(res.step_charge[:up + 1]))
    assert abs(c.electrical_work) < 1e-4 * work_up


# --- the map of t* --------------------------------------------------------------------------------

@pytest.mark.slow
def test_snap_map_decreases_with_voltage_and_matches_creep(va, maxima):
    vr, vg = maxima
    m = snap_map(va, points=4)
    assert np.all(np.isfinite(m.snap_time)) and np.all(np.diff(m.snap_time) < 0)
    assert m.voltage[0] > vr and m.voltage[-1] < vg
    c = va.creep(float(m.voltage[1]), [m.duration], limits=False)
    assert c.snap_through_time == pytest.approx(m.snap_time[1], rel=1e-12)
    below = snap_map(va, [0.99 * vr, 1.01 * vg], duration=20.0)
    assert math.isnan(below.snap_time[0]) and below.snap_time[1] == 0.0


@pytest.mark.slow
def test_snap_map_converges_as_the_steps_refine(va, maxima):
    vr, vg = maxima
    V = [vr + 0.1 * (vg - vr)]
    ts = [snap_map(va, V, rtol=rtol).snap_time[0] for rtol in (1e-4, 1e-5, 1e-6)]
    assert abs(ts[2] - ts[1]) < 0.5 * abs(ts[1] - ts[0])
    assert abs(ts[2] / ts[1] - 1) < 5e-3


# --- failure checks at every step ---------------------------------------------------------------

def test_creep_flags_breakdown_from_the_time_the_field_crosses_it(va):
    times = np.geomspace(1e-3, 30.0, 40)
    plain = va.creep(2500.0, times, rtol=1e-5)
    assert set(plain.status) == {"ok"} and plain.first_failure is None
    E = plain.max_true_field
    EB = 0.5 * (E[0] + E[-1])
    res = va.creep(2500.0, times, rtol=1e-5, breakdown_field=EB)
    ff = res.first_failure
    assert ff["kind"] == "breakdown" and 0 < ff["time"] < 30.0
    t_cross = np.interp(EB, E, times)
    assert abs(math.log(ff["time"] / t_cross)) < 0.1
    for e, s in zip(E, res.status):
        if e < 0.999 * EB:
            assert s == "ok"
        elif e > 1.001 * EB:
            assert s == "breakdown"


@pytest.mark.slow
def test_relax_and_drive_carry_a_status(va, maxima):
    res = va.relax(0.2 * va.design.top.length_unit, [1e-3, 1.0], rtol=1e-5)
    assert res.status == ["ok", "ok"] and res.first_failure is None
    r = drive(va, Ramp(1000.0, 1.1 * maxima[1]), points=20)
    k = int(np.searchsorted(r.time, r.snap_through_time))
    assert r.status[:k] == ["ok"] * k and r.status[k:] == ["snapped"] * (20 - k)
    assert np.all(np.isnan(r.apical_displacement[k:]))
    assert r.end_cause == "snap_through"
    assert r.first_failure["kind"] == "snap_through"
    assert r.first_failure["time"] == r.snap_through_time


# --- a punch held at a force ----------------------------------------------------------------------

@pytest.mark.slow
def test_held_force_creeps_between_its_limits_which_match_the_displacement_problems(va):
    from hcde.time.force import held_force

    d = 0.2 * va.design.top.length_unit
    F = va.relax(d, [1.0], limits=True, checks=False).relaxed.force
    res = held_force(va, F, np.geomspace(1e-6, 30.0, 30), method="be", rtol=1e-6)
    g, r = res.instantaneous, res.relaxed
    assert res.run.status == "finished" and set(res.status) == {"ok"}
    # the relaxed state at the relaxed force of displacement d is at displacement d
    assert abs(r.apical_displacement / d - 1) < 1e-6
    assert abs(r.force / F - 1) < 1e-9 and abs(g.force / F - 1) < 1e-8
    # the glassy state carries F at its own displacement: the held punch there starts at F
    start = va.relax(g.apical_displacement, [1e-6], checks=False, limits=False)
    assert abs(start.force[0] / F - 1) < 1e-5
    # the stroke creeps from the glassy to the relaxed one, never back
    s = res.apical_displacement
    assert abs(s[0] / g.apical_displacement - 1) < 1e-5
    assert abs(s[-1] / d - 1) < 1e-6
    assert np.all(np.diff(s) >= 0.0) and s[-1] > 1.005 * s[0]


@pytest.mark.slow
def test_sine_status_follows_the_field_through_each_cycle(va):
    wf = Sine(1200.0, 1.0, offset=1200.0, n_cycles=2, phase=-math.pi / 2)
    plain = drive(va, wf, points=80, max_step=1 / 100)
    E = plain.max_true_field
    EB = 0.5 * (np.nanmin(E) + np.nanmax(E))
    res = drive(va, wf, points=80, max_step=1 / 100, breakdown_field=EB)
    assert res.first_failure["kind"] == "breakdown"
    k = int(np.argmax(E >= EB))
    # the crossing lies between the output times on either side of it (to a step, 0.01 s:
    # the margins are interpolated linearly between steps, the outputs quadratically)
    assert res.time[k - 1] - 0.01 < res.first_failure["time"] <= res.time[k] + 0.01
    for e, s in zip(E, res.status):
        if e < 0.995 * EB:
            assert s == "ok"  # the margin recovers when the field falls again
        elif e > 1.005 * EB:
            assert s == "breakdown"
    assert res.status.count("ok") > 10 and res.status.count("breakdown") > 10
