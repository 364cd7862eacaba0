"""``.plot()`` of the result types: the Axes they return hold the results' own numbers."""

from __future__ import annotations

import numpy as np
import pytest

from hcde.analysis.paths import punch_path, voltage_path
from hcde.results import PLOTTERS


def test_a_state_draws_its_two_membranes_in_mm(act):
    state = act.solve(voltage=2500.0)
    ax = state.plot()
    top, bottom = state.profiles()
    lines = {line.get_label(): line for line in ax.lines}
    np.testing.assert_allclose(lines["top (passive)"].get_xdata(), top.r * 1e3, rtol=1e-15)
    np.testing.assert_allclose(lines["top (passive)"].get_ydata(), top.z * 1e3, rtol=1e-15)
    np.testing.assert_allclose(lines["bottom (active)"].get_ydata(), -bottom.z * 1e3, rtol=1e-15)
    # the apex of the top membrane at its apex height, the clamps at the ring radius
    assert lines["top (passive)"].get_ydata()[0] == pytest.approx(state.top_apex_height * 1e3)
    assert lines["top (passive)"].get_xdata()[-1] == pytest.approx(10.0, rel=1e-9)
    assert ax.get_xlabel() == "radius r [mm]" and "2.5 kV" in ax.get_title()
    # it draws on the Axes given
    assert act.rest().plot(ax=ax) is ax


def test_a_punched_state_draws_the_punch_at_the_apex(act):
    state = act.solve(voltage=2000.0, force=0.01)
    ax = state.plot()
    (punch,) = [line for line in ax.lines if line.get_label().startswith("punch")]
    assert punch.get_label() == "punch, 10 mN"
    np.testing.assert_allclose(punch.get_ydata(), [state.top_apex_height * 1e3] * 2, rtol=1e-12)
    assert max(punch.get_xdata()) > state.contact_radius * 1e3


def test_a_path_draws_its_curve_its_folds_and_its_ends(act):
    path = voltage_path(act, points=30)
    fold = path.folds[0]
    ax = path.plot()
    xs = np.concatenate([line.get_xdata() for line in ax.lines if line.get_label() == "table1"
                         or line.get_label().startswith("_child")])
    assert set(np.round(path.array("apical_displacement") * 1e3, 12)) <= set(np.round(xs, 12))
    marks = {line.get_label().split(" (")[0].split(":")[0]: line for line in ax.lines
             if not line.get_label().startswith("_")}
    assert marks["start"].get_xdata()[0] == 0.0 and marks["start"].get_ydata()[0] == 0.0
    assert marks["end"].get_ydata()[0] == pytest.approx(path.states[-1].voltage * 1e-3)
    assert marks["max voltage"].get_xdata()[0] == pytest.approx(
        fold.state.apical_displacement * 1e3, rel=1e-12)
    assert marks["max voltage"].get_ydata()[0] == pytest.approx(fold.si * 1e-3, rel=1e-12)
    assert ax.get_ylabel() == "voltage [kV]" and ax.get_xlabel() == "apical displacement [mm]"
    # a punch path: the force [mN] against the stroke
    punched = punch_path(act, voltage=2000.0, to_force=0.02, points=6)
    ax = punched.plot()
    assert ax.get_ylabel() == "punch force [mN]"
    assert ax.lines[-1].get_ydata()[0] == pytest.approx(20.0, rel=1e-9)  # the end marker


def test_the_plotting_layer_registers_every_kind_of_result():
    import hcde.plotting  # noqa: F401 - registers

    assert {"state", "path", "creep", "relaxation", "held_force", "drive", "snap_map"} <= \
        set(PLOTTERS)


def test_a_creep_result_shows_its_limits_and_draws_its_curve():
    from hcde.design import table1_design
    from hcde.materials.viscous_sets import PARAMETER_SETS
    from hcde.time.creep import ViscoelasticActuator

    design = table1_design().with_membranes(branches=PARAMETER_SETS["hossain2012"].branches[:1])
    creep = ViscoelasticActuator(design).creep(2000.0, [0.1, 1.0, 10.0])
    html = creep._repr_html_()
    glassy = creep.instantaneous.apical_displacement * 1e3
    assert f"<td style=\"text-align:right\">{glassy:.5g}</td>" in html and "glassy (t = 0+)" in html
    ax = creep.plot()
    (curve,) = [line for line in ax.lines if line.get_label() == "creep"]
    np.testing.assert_allclose(curve.get_ydata(), creep.apical_displacement * 1e3, rtol=1e-15)
    np.testing.assert_allclose(curve.get_xdata(), creep.time, rtol=1e-15)
