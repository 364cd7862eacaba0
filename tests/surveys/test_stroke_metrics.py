"""Survey metrics at a target stroke: the voltage that reaches it, state metrics taken at
that voltage, the holding force there; a design that cannot reach the stroke (or hold its
fluid) is infeasible with its reason and the largest stroke it reaches, not failed, and
the summary counts ok / infeasible / failed apart."""

from __future__ import annotations

import math

import pytest

from hcde import Actuator
from hcde.cli import main
from hcde.errors import ConfigError, StrokeNotReached
from hcde.surveys import loads_survey, run_survey
from hcde.surveys.metrics import evaluate_design, outcome, parse_metrics
from tests.designs import braille_dot

DOT = braille_dot("2.0 mm", "90 um", "0.7 mm")

SURVEY = """
design = "dot.toml"
[parameters]
bottom.thickness = {{ values = ["30 um", "90 um"] }}
apex_height = {{ values = ["0.5 mm", "0.7 mm"] }}
[metrics]
voltage_at_stroke = {{ stroke = "{stroke}" }}
field = {{ kind = "peak_true_field", stroke = "{stroke}" }}
tension = {{ kind = "min_tension", stroke = "{stroke}" }}
holding_force = {{ kind = "blocking_force", stroke = "{stroke}" }}
overhang = {{ stroke = "{stroke}" }}
"""


@pytest.fixture(scope="module")
def survey(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stroke-survey")
    (folder / "dot.toml").write_text(DOT)
    return loads_survey(SURVEY.format(stroke="0.48 mm"), base_dir=folder)


@pytest.fixture(scope="module")
def result(survey):
    return run_survey(survey, workers=1, progress=False)


def _row(result, survey, thickness, h0):
    points = survey.points()
    i = next(k for k, p in enumerate(points)
             if p["bottom.thickness"] == thickness and p["apex_height"] == h0)
    return result.records[i]


def test_metrics_at_the_stroke_are_those_of_its_state(result, survey):
    values, status = _row(result, survey, 90e-6, 0.7e-3)
    assert status == "ok"
    act = Actuator(survey.design_at({"bottom.thickness": 90e-6, "apex_height": 0.7e-3}))
    v = values["voltage_at_stroke"]
    # the voltage found moves the apex by the stroke on the branch from rest
    assert act.solve(voltage=v).apical_displacement == pytest.approx(0.48e-3, rel=1e-8)
    state = act.solve(stroke="0.48 mm")
    assert values["field"] == pytest.approx(state.max_true_field, rel=1e-10)
    assert values["tension"] == pytest.approx(min(state.margins["min_s1"],
                                                  state.margins["min_s2"]), rel=1e-10)
    assert values["holding_force"] == pytest.approx(
        act.solve(punch_displacement="0.48 mm").force, rel=1e-9)
    assert values["overhang"] == 0.0 and math.isnan(values["voltage_at_stroke_largest_stroke"])


def test_a_design_that_falls_short_is_infeasible_with_its_largest_stroke(result, survey):
    values, status = _row(result, survey, 90e-6, 0.5e-3)
    assert outcome(status) == "infeasible"
    assert status.startswith("infeasible: voltage_at_stroke: StrokeNotReached:")
    assert "(and 3 more)" in status  # the field, the tension and the overhang at the stroke
    act = Actuator(survey.design_at({"bottom.thickness": 90e-6, "apex_height": 0.5e-3}))
    # the largest stroke under voltage control: the one at the maximum voltage
    fold = act.max_voltage()
    assert fold.kind == "max_voltage"
    largest = values["voltage_at_stroke_largest_stroke"]
    assert largest == pytest.approx(fold.state.apical_displacement, rel=1e-7)
    assert largest < 0.48e-3 and "snaps through under voltage control" in status
    # the whole branch (unstable past the maximum) does not reach it either
    with pytest.raises(StrokeNotReached) as err:
        act.solve(stroke="0.48 mm")
    assert largest <= err.value.largest_stroke < 0.48e-3
    assert math.isnan(values["voltage_at_stroke"]) and math.isnan(values["field"])
    # what it can be asked is still there: the holding force at the stroke
    assert values["holding_force"] == pytest.approx(
        act.solve(punch_displacement="0.48 mm").force, rel=1e-9)


def test_a_design_without_a_rest_state_is_infeasible_not_failed(result, survey):
    values, status = _row(result, survey, 30e-6, 0.7e-3)
    assert status.startswith("infeasible: rest: Infeasible: rest state: no equilibrium can "
                             "hold this fluid")
    assert all(math.isnan(v) for v in values.values())


def test_the_summary_counts_ok_infeasible_and_failed_apart(result):
    s = result.summary()
    assert (s["ok"], s["infeasible"], s["failed"]) == (1, 3, 0)
    assert result.failed == 0 and result.infeasible == 3
    assert set(result.dataset["status"].values.ravel().tolist()) >= {"ok"}


def test_the_command_line_summary(tmp_path, capsys):
    (tmp_path / "dot.toml").write_text(DOT)
    (tmp_path / "s.toml").write_text(SURVEY.format(stroke="0.48 mm"))
    assert main(["survey", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out"),
                 "--workers", "1", "--no-progress"]) == 0
    assert "4 points, 1 ok, 3 infeasible, 0 failed" in capsys.readouterr().out


def test_a_stroke_beyond_table1s_branch_is_infeasible_and_the_rest_pressure_kept():
    design = Actuator().design
    metrics = parse_metrics({"v": {"kind": "voltage_at_stroke", "stroke": "5 mm"},
                             "p": {"kind": "rest_pressure"}})
    values, status = evaluate_design(design, metrics)
    assert outcome(status) == "infeasible" and values["p"] > 0


@pytest.mark.parametrize("table, words", [
    ({"v": {"kind": "voltage_at_stroke"}}, "needs 'stroke'"),
    ({"v": {"kind": "voltage_at_stroke", "voltage": "1 kV"}}, "unknown option"),
    ({"f": {"kind": "peak_true_field", "voltage": "1 kV", "stroke": "0.4 mm"}},
     "voltage or stroke, not both"),
    ({"f": {"kind": "peak_true_field", "stroke": "-0.4 mm"}}, "must be > 0"),
    ({"f": {"kind": "max_stretch", "stroke": "2 kV"}}, "length"),
])
def test_bad_stroke_options_are_one_line_errors(table, words):
    with pytest.raises(ConfigError, match=words):
        parse_metrics(table)
