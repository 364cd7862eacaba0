"""The bench protocol of Fig. 2 and its loaded variant: physics and bookkeeping, loads with
units."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hcde import Actuator, table1_design
from hcde.analysis.paths import punch_path
from hcde.errors import ConfigError, FoldPassed, UnitError
from hcde.protocols.bench import (
    blocking_force,
    blocking_states,
    experiment,
    force_stroke,
    free_stroke,
)
from hcde.units import unit_registry

VOLTAGES = [0.0, 1000.0, 2000.0, 2500.0, 2900.0]


@pytest.fixture(scope="module")
def act():
    return Actuator(table1_design())


@pytest.fixture(scope="module")
def act15():
    return Actuator(table1_design(shear_modulus=15e3))


@pytest.fixture(scope="module")
def exp(act):
    return experiment(act, voltages=VOLTAGES)


def test_free_stroke_starts_at_zero_and_grows_with_voltage(act, exp):
    s = free_stroke(act, VOLTAGES)
    assert s[0] == 0.0
    assert np.all(np.diff(s) > 0)
    np.testing.assert_allclose(exp.column("stroke"), s, rtol=0, atol=1e-15)
    # the normalised twin: displacement / A
    np.testing.assert_allclose(exp.column("stroke", normalized=True),
                               s / act.design.top.length_unit, rtol=1e-14)


def test_blocking_force_equals_the_punch_path_force_at_the_same_displacement(act, exp):
    strokes = exp.column("stroke")
    forces = exp.column("blocking_force")
    assert forces[0] == 0.0 and np.all(np.diff(forces) > 0)
    for s, f in zip(strokes[1:], forces[1:], strict=True):
        path = punch_path(act, voltage=0.0, to_displacement=s, points=4)
        end = path.states[-1]
        assert end.apical_displacement == pytest.approx(s, rel=1e-9)
        assert f == pytest.approx(end.force, rel=1e-8)


def test_blocking_force_obeys_eq13_force_is_pressure_times_contact_area(exp):
    b = exp.column("contact_radius")
    p = exp.column("pressure_blocked")
    f = exp.column("blocking_force")
    np.testing.assert_allclose(f[1:], math.pi * b[1:] ** 2 * p[1:], rtol=1e-12)
    assert np.all(b[1:] > 0)
    # the voltage lowers the fluid pressure of the free actuator; the punch raises it
    pa = exp.column("pressure_actuated")
    assert np.all(np.diff(pa) < 0) and np.all(p[1:] > pa[0])


def test_blocking_force_scales_with_the_shear_modulus_of_the_force_design(act, act15, exp):
    """F = mu A H f(d / A): the same strokes with mu = 15 kPa give forces x 15 / mu."""
    two = experiment(act, act15, voltages=VOLTAGES)
    np.testing.assert_array_equal(two.column("stroke"), exp.column("stroke"))
    ratio = 15e3 / act.design.top.shear_modulus
    np.testing.assert_allclose(two.column("blocking_force")[1:],
                               ratio * exp.column("blocking_force")[1:], rtol=1e-8)
    # normalised forces use the force design's unit mu A H, hence are equal
    np.testing.assert_allclose(two.column("blocking_force", normalized=True)[1:],
                               exp.column("blocking_force", normalized=True)[1:], rtol=1e-8)
    assert two.force_design.top.shear_modulus == 15e3


def test_voltages_above_the_maximum_are_recorded_not_raised(act):
    vmax = act.max_voltage().state.voltage
    result = experiment(act, voltages=[1000.0, 1.1 * vmax, 2000.0])
    assert result.status == "partial"
    frame = result.frame
    assert list(frame["status"]) == ["ok", "beyond_max_voltage", "ok"]
    assert "maximum voltage" in frame["message"][1]
    assert math.isnan(frame["stroke [m]"][1]) and math.isnan(frame["blocking_force [N]"][1])
    assert frame["stroke [m]"][2] > frame["stroke [m]"][0] > 0
    assert "1 of 3 voltages failed" in result.message
    with pytest.raises(FoldPassed):
        free_stroke(act, [1.1 * vmax])


def test_blocking_states_at_a_voltage_and_out_of_range(act):
    h0 = act.rest().top_apex_height
    with pytest.raises(ConfigError, match="rest apex"):
        blocking_states(act, [h0])
    with pytest.raises(ConfigError):
        blocking_states(act, [-1e-4])
    # with the voltage on, a punch above the free stroke does not press
    s = free_stroke(act, [2500.0])[0]
    f = blocking_force(act, [0.5 * s, 1.5 * s], voltage=2500.0)
    assert f[0] == 0.0 and f[1] > 0.0
    # and presses less than with the voltage off at the same position
    assert f[1] < blocking_force(act, [1.5 * s])[0]


def test_experiment_csv_has_si_and_normalised_columns(exp, tmp_path):
    path = tmp_path / "experiment.csv"
    exp.to_csv(path)
    back = pd.read_csv(path)
    for label in ("voltage [V]", "voltage / (H sqrt(mu/eps))", "stroke [m]", "stroke / A",
                  "blocking_force [N]", "blocking_force / (mu A H)", "contact_radius [m]",
                  "status"):
        assert label in back.columns
    np.testing.assert_allclose(back["stroke [m]"], exp.column("stroke"), rtol=1e-9)
    assert [p.name for p in tmp_path.iterdir()] == ["experiment.csv"]


# --- the loaded variant ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def loaded(act):
    return force_stroke(act, [0.0, 1000.0, 2500.0], to_displacement=1.0e-3, quad_points=16)


@pytest.mark.slow
def test_loaded_curves_start_at_the_free_stroke_and_lie_below_the_voltage_off_curve(act, loaded):
    curves = loaded.curves
    off = curves[curves["voltage [V]"] == 0.0]
    on = curves[curves["voltage [V]"] == 2500.0]
    s = free_stroke(act, [2500.0])[0]
    assert on["punch_displacement [m]"].iloc[0] == pytest.approx(s, rel=1e-12)
    assert on["force [N]"].iloc[0] == 0.0
    assert on["punch_displacement [m]"].iloc[-1] == pytest.approx(1e-3, rel=1e-9)
    f_off_at = np.interp(on["punch_displacement [m]"], off["punch_displacement [m]"],
                         off["force [N]"])
    assert np.all(on["force [N]"].to_numpy()[1:] < f_off_at[1:])


@pytest.mark.slow
def test_work_per_cycle_definitions(act, loaded):
    work = loaded.work
    assert list(work["status"]) == ["ok", "ok", "ok"]
    assert work["work [J]"][0] == 0.0 and work["work_free [J]"][0] == 0.0
    w, wf = work["work [J]"].to_numpy()[1:], work["work_free [J]"].to_numpy()[1:]
    assert np.all(w > wf) and np.all(wf > 0) and np.all(np.diff(w) > 0)
    # work_free = integral of the voltage-off force from 0 to the free stroke: the trapezoid
    # rule on punch paths converges to it at second order
    s = work["stroke [m]"][2]
    errors = []
    for points in (200, 400):
        path = punch_path(act, to_displacement=s, points=points)
        d, f = path.array("apical_displacement"), path.array("force")
        trapezoid = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(d)))
        errors.append(abs(trapezoid / work["work_free [J]"][2] - 1.0))
    assert errors[1] < 3e-6
    assert 3.5 < errors[0] / errors[1] < 4.5
    # the blocking force there is the one of the protocol
    assert work["blocking_force [N]"][2] == pytest.approx(blocking_force(act, [s])[0], rel=1e-9)


@pytest.mark.slow
def test_work_integrals_converge_with_the_quadrature(act, loaded):
    finer = force_stroke(act, [1000.0, 2500.0], to_displacement=1.0e-3, quad_points=32)
    np.testing.assert_allclose(finer.work["work [J]"], loaded.work["work [J]"][1:], rtol=1e-9)
    np.testing.assert_allclose(finer.work["work_free [J]"], loaded.work["work_free [J]"][1:],
                               rtol=1e-8)
    unit = act.design.top.force_unit * act.design.top.length_unit
    np.testing.assert_allclose(finer.work["work / (mu A^2 H)"] * unit, finer.work["work [J]"],
                               rtol=1e-12)


@pytest.mark.slow
def test_free_stroke_past_the_deepest_punch_position_keeps_the_protocol_values(act):
    # regression: with s(V) >= D, work_free used the 0..D integral and the blocking
    # force was NaN; both depend on s only
    s = free_stroke(act, [2000.0])[0]
    D = 0.5 * s
    result = force_stroke(act, [2000.0], to_displacement=D, quad_points=16, points=5)
    row = result.work.iloc[0]
    assert row["status"] == "ok"
    assert row["blocking_force [N]"] == pytest.approx(blocking_force(act, [s])[0], rel=1e-9)
    deep = force_stroke(act, [2000.0], to_displacement=1.5 * s, quad_points=16, points=5)
    assert row["work_free [J]"] == pytest.approx(deep.work["work_free [J]"][0], rel=1e-9)
    # with no contact at V on, the cycle work is the whole voltage-off integral to D,
    # less than the free-stroke work (F_0 > 0 between D and s)
    assert row["loaded_force [N]"] == 0.0
    assert 0.0 < row["work [J]"] < row["work_free [J]"]


def test_loaded_variant_flags_voltages_beyond_the_maximum(act):
    vmax = act.max_voltage().state.voltage
    result = force_stroke(act, [1.2 * vmax], to_displacement=1e-3, quad_points=8, points=5)
    assert result.status == "failed"
    assert result.work["status"][0] == "beyond_max_voltage"
    with pytest.raises(ConfigError, match="to_displacement"):
        force_stroke(act, [1000.0], to_displacement=act.rest().top_apex_height)


def test_protocols_and_fit_take_loads_with_units(act):
    from hcde.protocols.bench import blocking_force, free_stroke

    ureg = unit_registry()
    si = free_stroke(act, [1000.0, 2000.0])
    np.testing.assert_array_equal(free_stroke(act, ["1 kV", ureg.Quantity(2, "kV")]), si)
    np.testing.assert_array_equal(blocking_force(act, ["0.2 mm"]), blocking_force(act, [2e-4]))
    with pytest.raises(UnitError, match=r"^voltages\[1\]: expected a voltage"):
        free_stroke(act, ["1 kV", "1 mm"])
