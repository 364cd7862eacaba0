"""The metrics of a surveyed design: the quick states are the core's, every metric agrees
with the core protocol, a failing metric or design is recorded, not raised."""

from __future__ import annotations

import math

import pytest

from hcde import Actuator, table1_design
from hcde.errors import FoldPassed
from hcde.io.config import override
from hcde.surveys.metrics import (
    Evaluator,
    MetricSpec,
    blocked_state,
    evaluate_design,
    free_state,
)
from hcde.surveys.run import run_survey
from hcde.surveys.spec import loads_survey

# --- metrics ---------------------------------------------------------------------------------


@pytest.mark.parametrize(("prestretch", "voltage"), [(4.0, 2500.0), (3.5, 2000.0), (4.5, 3000.0)])
def test_fast_free_state_is_the_core_state(prestretch, voltage):
    design = override(table1_design(), "prestretch", prestretch)
    fast = free_state(Actuator(design), voltage)
    core = Actuator(design).solve(voltage=voltage)
    assert fast.apical_displacement == pytest.approx(core.apical_displacement, rel=1e-9)
    assert fast.pressure == pytest.approx(core.pressure, rel=1e-9)
    assert fast.max_true_field == pytest.approx(core.max_true_field, rel=1e-9)
    assert fast.stable and core.stable
    # the stability sum comes from the Jacobian of the last Newton iterate: ~1e-5 relative
    assert fast.stability == pytest.approx(core.stability, rel=1e-4)


@pytest.mark.parametrize("fraction", [0.1, 0.4, 0.8])
def test_fast_blocked_state_is_the_core_state(fraction):
    design = override(table1_design(), "apex_height", 1.5e-3)
    stroke = fraction * 1.5e-3
    fast = blocked_state(Actuator(design), stroke)
    core = Actuator(design).solve(punch_displacement=stroke)
    assert fast.force == pytest.approx(core.force, rel=1e-8)
    assert fast.contact_radius == pytest.approx(core.contact_radius, rel=1e-8)
    assert fast.top_apex_height == pytest.approx(1.5e-3 - stroke, rel=1e-10)
    assert fast.stable == core.stable
    # pressing further needs more force
    assert fast.force > blocked_state(Actuator(design), 0.5 * stroke).force > 0


def test_free_state_above_the_maximum_voltage_raises_fold_passed():
    act = Actuator(table1_design())
    vmax = act.max_voltage().state.voltage
    with pytest.raises(FoldPassed) as err:
        free_state(Actuator(table1_design()), 1.02 * vmax)
    assert err.value.limit == pytest.approx(vmax, rel=1e-12)
    # just below the fold the continuation (or its fallback) still finds the state
    below = free_state(Actuator(table1_design()), 0.99 * vmax)
    assert 0 < below.apical_displacement < act.max_voltage().state.apical_displacement


def test_metrics_match_the_core_protocol():
    design = table1_design()
    metrics = (
        MetricSpec("free_stroke", "free_stroke", voltage=2500.0),
        MetricSpec("max_voltage", "max_voltage"),
        MetricSpec("blocking_force", "blocking_force", voltage=2500.0),
        MetricSpec("work", "work", voltage=2500.0),
        MetricSpec("rest_pressure", "rest_pressure"),
        MetricSpec("peak_true_field", "peak_true_field", voltage=2500.0),
        MetricSpec("field_margin", "field_margin", voltage=2500.0, breakdown_field=2e8),
        MetricSpec("min_tension", "min_tension", voltage=2500.0),
        MetricSpec("max_stretch", "max_stretch"),
    )
    values, status = evaluate_design(design, metrics)
    assert status == "ok"
    act = Actuator(design)
    free = act.solve(voltage=2500.0)
    fold = act.max_voltage().state
    blocked = act.solve(punch_displacement=free.apical_displacement)
    assert values["free_stroke"] == pytest.approx(free.apical_displacement, rel=1e-9)
    assert values["max_voltage"] == fold.voltage
    assert values["max_voltage_stroke"] == fold.apical_displacement
    assert values["max_voltage_snap_through"] == 1.0  # Table 1 snaps through at the fold
    assert values["blocking_force"] == pytest.approx(blocked.force, rel=1e-8)
    assert values["work"] == pytest.approx(0.5 * values["free_stroke"] * values["blocking_force"],
                                           rel=1e-12)
    assert values["rest_pressure"] == act.rest().pressure
    assert values["peak_true_field"] == pytest.approx(free.max_true_field, rel=1e-9)
    assert values["field_margin"] == pytest.approx(2e8 / free.max_true_field, rel=1e-9)
    margins = free.margins
    assert values["min_tension"] == pytest.approx(min(margins["min_s1"], margins["min_s2"]),
                                                  rel=1e-8)
    # at rest the membrane is stretched at least by its prestretch, at the clamp
    assert values["max_stretch"] >= design.top.prestretch
    # physics: the stroke grows with voltage up to the fold, and the force is positive
    assert 0 < values["free_stroke"] < values["max_voltage_stroke"]
    assert values["max_voltage"] > 2500.0 and values["blocking_force"] > 0


def test_a_branch_end_is_not_recorded_as_a_snap_through():
    # Gent jm = 40: the stable branch ends near 10.9 kV with the voltage still rising
    from dataclasses import replace

    from hcde.materials import Gent

    base = table1_design()
    design = replace(base, top=replace(base.top, material=Gent(40.0)),
                     bottom=replace(base.bottom, material=Gent(40.0)))
    fold = Actuator(design).max_voltage()
    assert fold.kind == "branch_end"
    values, status = evaluate_design(design, (MetricSpec("vmax", "max_voltage"),))
    assert status == "ok"
    assert values["vmax"] == fold.state.voltage and values["vmax_snap_through"] == 0.0
    assert "snap-through" not in MetricSpec("vmax", "max_voltage").outputs()["vmax"][1]


def test_an_infeasible_metric_is_recorded_and_the_others_kept():
    design = table1_design()
    vmax = Actuator(design).max_voltage().state.voltage
    metrics = (MetricSpec("stroke_high", "free_stroke", voltage=1.1 * vmax),
               MetricSpec("rest_pressure", "rest_pressure"),
               MetricSpec("force_high", "blocking_force", voltage=1.1 * vmax))
    values, status = evaluate_design(design, metrics)
    # above the maximum voltage the design cannot do it: infeasible, not failed
    assert status.startswith("infeasible: stroke_high: FoldPassed:") and "(and 1 more)" in status
    assert math.isnan(values["stroke_high"]) and math.isnan(values["force_high"])
    assert values["rest_pressure"] == Actuator(design).rest().pressure


def test_a_bad_design_is_a_recorded_failure_not_an_error(tmp_path):
    s = loads_survey("""
    [parameters]
    apex_height = { values = ["1.5 mm", "80 mm"] }   # 80 mm: more than 5 ring radii
    [metrics]
    rest_pressure = {}
    """)
    result = run_survey(s, tmp_path, workers=1)
    ds = result.dataset
    assert ds["status"].values[0] == "ok"
    assert ds["status"].values[1].startswith("design: ConfigError: ")
    assert "apex_height" in ds["status"].values[1]
    assert math.isnan(ds["rest_pressure"].values[1]) and ds["rest_pressure"].values[0] > 0


def test_evaluator_shares_states_between_metrics():
    ev = Evaluator(table1_design())
    a = ev.free(2000.0)
    assert ev.free(2000.0) is a
    force, blocked = ev.blocking_force(voltage=2000.0)
    assert ev.blocking_force(stroke=a.apical_displacement)[1] is blocked
