"""The viscoelastic actuator in time: limits, order, dissipation, snap-through, force
relaxation."""

from __future__ import annotations

import numpy as np
import pytest

from hcde.design import table1_design
from hcde.materials.branches import ViscousBranch
from hcde.materials.viscous_history import prestretch_history
from hcde.time.creep import ViscoelasticActuator
from tests.designs import FAST_BRANCHES as BRANCHES
from tests.designs import TIME_STEPS as STEPS

# --- limits --------------------------------------------------------------------------------------

def test_zero_modulus_branches_creep_is_the_elastic_state():
    design = table1_design().with_membranes(branches=(ViscousBranch(0.0, 0.5),))
    v = ViscoelasticActuator(design, steps=STEPS)
    c = v.creep(2500.0, [1e-3, 1.0, 100.0])
    ref = v.elastic.solve(voltage=2500.0)
    assert c.instantaneous.apical_displacement == pytest.approx(ref.apical_displacement, rel=1e-10)
    assert np.allclose(c.apical_displacement, ref.apical_displacement, rtol=1e-10, atol=0)
    assert np.allclose(c.pressure, ref.pressure, rtol=1e-10, atol=0)


def test_rest_at_t0_is_the_elastic_rest(va):
    assert va.rest().top_apex_height == pytest.approx(va.elastic.rest().top_apex_height, rel=1e-8)
    assert va.rest().pressure == pytest.approx(va.elastic.rest().pressure, rel=1e-7)


def test_time_course_tends_to_glassy_and_relaxed(va):
    c = va.creep(2500.0, [1e-9, 1e-6, 30.0, 60.0], rtol=1e-6)
    g, r = c.instantaneous, c.relaxed
    # the glassy state is the time course at t = 0+: the first outputs differ by creep only
    assert abs(c.apical_displacement[0] / g.apical_displacement - 1) < 1e-8
    assert abs(c.pressure[0] / g.pressure - 1) < 1e-9
    # relaxed: exp(-30 s / 1 s) ~ 1e-13 of the branch is left
    assert abs(c.apical_displacement[-1] / r.apical_displacement - 1) < 1e-6
    assert abs(c.pressure[-1] / r.pressure - 1) < 1e-6
    assert abs(c.max_true_field[-1] / r.max_true_field - 1) < 1e-6
    # and the glassy limit is not the relaxed one
    assert r.apical_displacement > 1.05 * g.apical_displacement


def test_glassy_maximum_above_relaxed_maximum(maxima, va):
    relaxed, glassy = maxima
    assert glassy > 1.05 * relaxed
    assert va.relaxed(1.01 * relaxed) is None
    assert va.glassy(1.01 * relaxed) is not None


# --- the time integration ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def va_slow():
    """One branch of 1 s: steps of 0.1 s to 0.025 s are in the asymptotic range."""
    design = table1_design().with_membranes(branches=(ViscousBranch(20e3, 1.0),))
    return ViscoelasticActuator(design, steps=STEPS)


@pytest.mark.slow
@pytest.mark.parametrize("method, order", [("be", 1), ("bdf2", 2)])
def test_measured_order_of_the_time_integration(va_slow, method, order):
    va = va_slow
    ref = va.creep(2500.0, [1.0], method=method, fixed_step=1 / 320,
                   limits=False).apical_displacement[0]
    hs = np.array([1 / 10, 1 / 20, 1 / 40])
    err = [abs(va.creep(2500.0, [1.0], method=method, fixed_step=h,
                        limits=False).apical_displacement[0] - ref) for h in hs]
    slope = np.polyfit(np.log(hs), np.log(err), 1)[0]
    assert abs(slope - order) < 0.15


def test_backward_euler_dissipates_and_creeps_monotonically(va):
    times = np.geomspace(1e-4, 30.0, 60)
    c = va.creep(2500.0, times, method="be", rtol=1e-4, limits=False)
    assert c.run.status == "finished"
    assert c.dissipation.size == c.run.n_steps
    assert c.dissipation.min() >= 0.0
    assert np.all(np.diff(c.apical_displacement) >= 0.0)
    assert c.apical_displacement[0] >= c.instantaneous.apical_displacement


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_backward_euler_creep_is_monotone_to_the_solves_tolerance_on_random_designs(seed):
    """The stroke is a nonlinear function of the branches' variables, solved to the
    membranes' tolerance: once saturated it may fall by ~1e-9 of the creep's span, no more."""
    rng = np.random.default_rng(seed)
    for _ in range(2):
        branches = tuple(ViscousBranch(float(10 ** rng.uniform(3.5, 4.7)),
                                       float(10 ** rng.uniform(-2, 2)))
                         for _ in range(int(rng.integers(1, 4))))
        va = ViscoelasticActuator(table1_design().with_membranes(branches=branches), steps=STEPS)
        voltage = float(rng.uniform(0.3, 0.95)) * va.relaxed_max_voltage().state.voltage
        c = va.creep(voltage, np.geomspace(1e-3, 1e3, 60), method="be", limits=False)
        x = c.apical_displacement
        assert c.run.status == "finished"
        assert np.min(np.diff(x)) > -1e-8 * np.ptp(x)  # 1.6e-9 seen


def test_bdf2_overshoot_is_below_its_error(va):
    times = np.geomspace(1e-4, 30.0, 60)
    c = va.creep(2500.0, times, rtol=1e-4)
    r = c.relaxed.apical_displacement
    span = r - c.instantaneous.apical_displacement
    # global error ~ rtol^(2/3) of the creep span: any decrease or overshoot stays below it
    tol = (1e-4) ** (2 / 3) * span
    assert np.max(-np.diff(c.apical_displacement), initial=0.0) < tol
    assert np.max(c.apical_displacement - r) < tol
    assert abs(c.apical_displacement[-1] - r) < tol


# --- snap-through in time ----------------------------------------------------------------------

def test_delayed_snap_through_time_converges(va, maxima):
    relaxed, glassy = maxima
    V = relaxed + 0.3 * (glassy - relaxed)
    ts = [va.creep(V, [1e-3, 100.0], rtol=rtol, limits=False).snap_through_time
          for rtol in (1e-3, 1e-4, 1e-5)]
    assert all(t is not None and 1e-3 < t < 100.0 for t in ts)
    assert abs(ts[2] - ts[1]) < abs(ts[1] - ts[0])
    assert abs(ts[2] / ts[1] - 1) < 0.01


def test_step_above_glassy_maximum_snaps_at_once(va, maxima):
    c = va.creep(1.02 * maxima[1], [1.0, 2.0])
    assert c.snap_through_time == 0.0
    assert c.instantaneous is None and c.relaxed is None
    assert np.all(np.isnan(c.apical_displacement))


def test_step_below_relaxed_maximum_holds(va, maxima):
    c = va.creep(0.95 * maxima[0], [1.0, 20.0], limits=False)
    assert c.snap_through_time is None


# --- histories before t = 0 -----------------------------------------------------------------

def test_prestretch_history_is_the_closed_form():
    from dataclasses import replace

    design = replace(table1_design().with_membranes(branches=BRANCHES), prestretched=3600.0)
    v = ViscoelasticActuator(design, steps=STEPS)
    a0 = v.initial_history()
    flat = prestretch_history(4.0, v.tau, 3600.0)
    assert np.array_equal(a0, np.broadcast_to(flat[:, :, None], a0.shape))


def test_a_long_fill_relaxes_at_the_rest_state(va):
    from dataclasses import replace

    design = replace(va.design, prestretched=60.0, filled=200.0)
    v = ViscoelasticActuator(design, steps=STEPS)
    a0 = v.initial_history()
    assert np.max(np.abs(a0 - va.initial_history())) < 1e-6
    assert v.rest().top_apex_height == pytest.approx(va.rest().top_apex_height, rel=1e-6)


def test_short_fill_creeps_the_rest_state(va):
    from dataclasses import replace

    design = replace(va.design, prestretched=1e5, filled=0.2)
    v = ViscoelasticActuator(design, steps=STEPS)
    # the branches still hold part of the flat prestretch: stiffer, so the rest apex is lower
    assert v.rest().top_apex_height != pytest.approx(va.rest().top_apex_height, rel=1e-4)


# --- force relaxation under a held punch --------------------------------------------------------


@pytest.mark.slow
def test_force_relaxation_tends_to_glassy_and_relaxed_and_never_increases(va):
    d = 0.2 * va.design.top.length_unit
    res = va.relax(d, [1e-9, 1e-3, 1.0, 30.0], method="be", rtol=1e-6)
    g, r = res.instantaneous, res.relaxed
    assert abs(res.force[0] / g.force - 1) < 1e-7
    assert abs(res.force[-1] / r.force - 1) < 1e-6
    assert abs(res.contact_radius[-1] / r.contact_radius - 1) < 1e-6
    assert g.force > 1.01 * r.force
    assert np.all(np.diff(res.force) <= 0.0)
    fine = va.relax(d, np.geomspace(1e-3, 30.0, 40), method="be", rtol=1e-4, limits=False)
    assert np.all(np.diff(fine.force) <= 0.0)
