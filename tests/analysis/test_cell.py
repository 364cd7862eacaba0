"""The cell report (:func:`hcde.analysis.cell.cell_report`): footprints against the pitch,
the state per dot at full travel, the holding force against the requirement, and the
routes that would close the gap, each predicted by the model's scaling and checked by
solving the scaled design."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from hcde import Actuator
from hcde.analysis.cell import cell_lines, cell_report
from hcde.io.config import loads_design
from hcde.specs import BrailleSpec, named_spec

DOT = """
name = "dot"
[membrane]
prestretch = 3.5
thickness = "12 um"
material = "vhb4910-wang2012"
[top]
ring_radius = "0.72 mm"
[bottom]
ring_radius = "{ring}"
thickness = "75 um"
[fluid]
apex_height = "{h0}"
"""


@pytest.fixture(scope="module")
def report():
    act = Actuator(loads_design(DOT.format(ring="1.93 mm", h0="0.7 mm")))
    return act, cell_report(act, named_spec("braille"), breakdown_field=1e8)


def test_the_dot_travels_its_height_at_the_voltage_of_its_stroke_state(report):
    act, rep = report
    dot = rep["per_dot"]
    state = act.solve(stroke="0.48 mm")
    assert dot["reaches"] and dot["verdict"] == "ok"
    # the same state (a march from rest then, the traced branch now: round-off apart)
    assert dot["voltage"] == pytest.approx(state.voltage, rel=1e-9)
    assert dot["peak_true_field"] == pytest.approx(state.max_true_field, rel=1e-9)
    assert dot["fold_margin"] == pytest.approx(act.max_voltage().state.voltage / state.voltage - 1)
    assert dot["snap_through_margin"] == pytest.approx(
        1 - state.voltage / act.max_voltage().state.voltage)
    assert dot["field_ok"] is (state.max_true_field <= 1e8)
    assert len(rep["dots"]) == 6 and {(d["row"], d["column"]) for d in rep["dots"]} == {
        (r, c) for r in range(3) for c in range(2)}


def test_the_holding_force_against_200_mN(report):
    act, rep = report
    hold = rep["holding"]
    force = act.solve(punch_displacement="0.48 mm").force
    assert hold["force"] == force and hold["required"] == 0.2
    assert hold["margin"] == pytest.approx(force / 0.2 - 1) and hold["meets"] is False
    assert hold["shortfall_factor"] == pytest.approx(0.2 / force)
    assert 50 < hold["shortfall_factor"] < 200  # an HCDE dot of this size: two orders short
    assert rep["meets"] is False


def test_the_footprints_against_the_pitch(report):
    _, rep = report
    fp = rep["footprint"]
    assert fp["top_ring_diameter"] == pytest.approx(1.44e-3) and fp["base_matches"]
    assert fp["top_fits_pitch"] and fp["top_clearance"] == pytest.approx(0.9e-3)
    assert not fp["active_fits_under_dot"]  # 3.86 mm across against a 2.34 mm pitch
    assert fp["active_area"] == pytest.approx(6 * math.pi * 1.93e-3**2)
    assert fp["active_area_fits_cell"] is (fp["active_area"] <= 6.2e-3 * 10e-3)
    assert fp["overhang_at_rest"] == [] and fp["overhang_at_full_height"] == []


def test_the_modulus_route_closes_the_gap_exactly_as_the_scaling_says(report):
    act, rep = report
    gap = rep["to_close_the_gap"]
    g = gap["factor"]
    route = gap["modulus"]
    assert route["checked"]
    assert route["holding_force"] == pytest.approx(0.2, rel=1e-8)
    assert route["voltage"] == pytest.approx(math.sqrt(g) * rep["per_dot"]["voltage"], rel=1e-8)
    assert route["peak_true_field"] == pytest.approx(
        math.sqrt(g) * rep["per_dot"]["peak_true_field"], rel=1e-8)
    assert route["top_shear_modulus"] == pytest.approx(g * act.design.top.shear_modulus)
    # the thickness route would need membranes as thick as their rings: not solved, said why
    thick = gap["thickness"]
    assert thick["checked"] is False and "no longer thin" in thick["why_not_checked"]
    assert thick["predicted_voltage"] == pytest.approx(g * rep["per_dot"]["voltage"])


def test_the_thickness_route_scales_force_and_voltage_alike_where_it_can_be_solved():
    # a requirement twice the force: thickness x 2 stays thin, and is solved
    act = Actuator(loads_design(DOT.format(ring="1.93 mm", h0="0.7 mm")))
    force = act.solve(punch_displacement="0.48 mm").force
    spec = replace(named_spec("braille"), min_holding_force=2.0 * force)
    rep = cell_report(act, spec)
    route = rep["to_close_the_gap"]["thickness"]
    assert route["checked"] and route["thickness_factor"] == pytest.approx(2.0)
    assert route["holding_force"] == pytest.approx(2.0 * force, rel=1e-8)
    assert route["voltage"] == pytest.approx(2.0 * rep["per_dot"]["voltage"], rel=1e-8)
    assert route["peak_true_field"] == pytest.approx(rep["per_dot"]["peak_true_field"], rel=1e-8)


def test_a_dot_that_overhangs_and_one_that_meets_a_small_spec():
    act = Actuator(loads_design(DOT.format(ring="1.0 mm", h0="1.0 mm")))
    small = BrailleSpec(name="test", dot_height=0.1e-3, base_diameter=1.44e-3,
                        dot_pitch=2.34e-3, cell_pitch=6.2e-3, line_pitch=10e-3,
                        min_holding_force=1e-5)
    rep = cell_report(act, small)
    assert rep["footprint"]["overhang_at_rest"] == ["top"] and not rep["footprint"]["fits"]
    assert rep["meets"] is False
    fits = Actuator(loads_design(DOT.format(ring="1.0 mm", h0="0.6 mm")))
    rep = cell_report(fits, small)
    assert rep["footprint"]["fits"] and rep["per_dot"]["reaches"] and rep["holding"]["meets"]
    assert rep["to_close_the_gap"] == {"factor": pytest.approx(1e-5 / rep["holding"]["force"]),
                                       "needed": False}
    assert rep["meets"] is True


def test_the_words_give_the_snap_through_margin_1_minus_v_over_vmax(report):
    # "3.005 kV ... 5.0 % below the maximum voltage 3.156 kV" printed Vmax / V - 1 (5.0 %)
    # where the voltage is 1 - 3.005 / 3.156 = 4.8 % below it
    _, rep = report
    dot = rep["per_dot"]
    line = next(x for x in cell_lines(rep) if "below the maximum voltage" in x)
    below = 100 * (1 - dot["voltage"] / dot["max_voltage"])
    assert f"{below:.1f} % below the maximum voltage {dot['max_voltage'] / 1e3:.4g} kV" in line
    assert below < 100 * dot["fold_margin"]
