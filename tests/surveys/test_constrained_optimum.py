"""The constrained optimum at a target stroke: the holding force of a Braille-sized dot
under a supply, a field limit, a fold margin and no overhang. It holds every limit when
solved again by ``hcde solve``, its force is the one it reports, it beats every feasible
point of its own survey and of a finer grid over the same box, and its Pareto front of
holding force against the voltage needed rises."""

from __future__ import annotations

import csv
import json
import math

import pytest

from hcde.cli import main
from hcde.errors import ConfigError
from hcde.surveys import load_survey, loads_survey, run_survey
from hcde.surveys.optimize import optimize
from hcde.surveys.problem import problem_from_survey

DOT = """
name = "dot"
[membrane]
prestretch = 3.5
thickness = "20 um"
material = "vhb4910-wang2012"
[top]
ring_radius = "0.72 mm"
[bottom]
ring_radius = "2.0 mm"
thickness = "80 um"
[fluid]
apex_height = "0.65 mm"
"""
BOX = """
top.thickness = {{ from = "6 um", to = "14 um", points = {n} }}
bottom.thickness = {{ from = "60 um", to = "110 um", points = {n} }}
apex_height = {{ from = "0.55 mm", to = "0.70 mm", points = {n} }}
"""
SURVEY = """
design = "dot.toml"
[parameters]
{box}
[metrics]
voltage_at_stroke = {{ stroke = "0.48 mm" }}
[optimize]
objective = "holding_force"
stroke = "0.48 mm"
max_voltage = "3 kV"
breakdown_field = "1e8 V/m"
fold_margin = 0.05
starts = 1
maxiter = 60
"""
V_SUPPLY, E_BREAKDOWN, MARGIN, STROKE = 3000.0, 1e8, 0.05, 0.48e-3


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("optimum")
    (folder / "dot.toml").write_text(DOT)
    (folder / "opt.toml").write_text(SURVEY.format(box=BOX.format(n=3)))
    out = folder / "out"
    assert main(["optimize", str(folder / "opt.toml"), "--out", str(out), "--workers", "1",
                 "--no-progress"]) == 0
    return folder, out, json.loads((out / "optimum.json").read_text())


def _solve(capsys, *args):
    code = main(["solve", *args, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_the_optimum_solved_again_meets_every_limit_and_its_force_is_its_report(run, capsys):
    folder, out, data = run
    best = data["best"]
    assert best["feasible"] and best["stroke"] == STROKE
    design = str(out / "optimum.toml")
    code, free = _solve(capsys, design, "--stroke", "0.48 mm")
    assert code == 0 and free["verdict"] == "ok" and free["overhang"] is False
    assert free["voltage"] == pytest.approx(best["voltage_at_stroke"], rel=1e-9)
    assert free["voltage"] <= V_SUPPLY * (1 + 1e-9)
    assert free["max_true_field"] <= E_BREAKDOWN
    assert free["max_true_field"] == pytest.approx(best["peak_true_field"], rel=1e-9)
    assert free["max_voltage"] >= (1 + MARGIN) * free["voltage"] * (1 - 1e-9)
    code, held = _solve(capsys, design, "--punch-displacement", "0.48 mm")
    assert code == 0 and held["force"] == pytest.approx(best["objective"], rel=1e-9)
    assert best["objective_normalized"] == pytest.approx(held["force_normalized"], rel=1e-9)
    # the rest state of the optimum does not overhang either
    code, rest = _solve(capsys, design, "--voltage", "0 V")
    assert rest["overhang"] is False


def test_the_active_constraints_are_those_at_their_bounds(run):
    _, _, data = run
    best = data["best"]
    cons = best["constraints"]
    assert set(cons) == {"fold", "supply", "field", "overhang", "stable"}
    assert all(v <= 0 for v in cons.values())
    assert best["active_constraints"] == [k for k, v in cons.items() if v >= -1e-3]
    assert best["active_constraints"]  # a holding-force optimum sits on a limit
    # the supply constraint is V / V_supply - 1, the field's E / E_b - 1
    assert cons["supply"] == pytest.approx(best["voltage_at_stroke"] / V_SUPPLY - 1, abs=1e-12)
    assert cons["field"] == pytest.approx(best["peak_true_field"] / E_BREAKDOWN - 1, abs=1e-12)


def test_the_optimum_beats_every_feasible_point_of_its_survey_and_of_a_finer_grid(run):
    folder, _, data = run
    best = data["best"]["objective"]
    survey = load_survey(folder / "opt.toml")
    problem = problem_from_survey(survey)
    finer = loads_survey(SURVEY.format(box=BOX.format(n=4)), base_dir=folder)
    for s in (survey, finer):
        result = run_survey(s.with_metrics((problem.metric(),)), workers=1, progress=False)
        feasible = [v["objective"] for v, status in result.records.values()
                    if status == "ok" and v["objective_violation"] <= 0]
        assert feasible, "the grid has feasible points to beat"
        assert best >= max(feasible)
    assert data["survey_best"]["objective"] < best  # the constrained search improved on it


def test_the_pareto_front_rises_in_force_with_the_voltage(run):
    _, out, data = run
    with open(out / "pareto.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and "holding_force [N]" in rows[0] and "voltage_at_stroke [V]" in rows[0]
    v = [float(r["voltage_at_stroke [V]"]) for r in rows]
    f = [float(r["holding_force [N]"]) for r in rows]
    assert v == sorted(v) and all(b > a for a, b in zip(f, f[1:]))
    # the optimum under the supply is on the front (its largest force within the supply)
    within = [fi for vi, fi in zip(v, f) if vi <= V_SUPPLY * (1 + 1e-9)]
    assert max(within) == pytest.approx(data["best"]["objective"], rel=1e-9)
    assert (out / "pareto.png").stat().st_size > 1000
    assert len(data["pareto_front"]) == len(rows)


@pytest.mark.parametrize("table, words", [
    ({"objective": "holding_force", "max_voltage": "3 kV"}, "needs the stroke"),
    ({"objective": "free_stroke", "stroke": "0.48 mm"}, "with a stroke the objective"),
    ({"stroke": "0.48 mm", "voltage": "2 kV"}, "give max_voltage"),
    ({"stroke": "0.48 mm", "pareto": 99}, r"pareto: must be an integer in \[0, 50\]"),
    ({"voltage": "2 kV", "method": "slsqp"}, "slsqp follows the constraint values"),
    ({"stroke": "0.48 mm", "overhang": "no"}, "overhang: must be true or false"),
])
def test_bad_optimize_tables_are_one_line_errors(table, words, tmp_path):
    (tmp_path / "dot.toml").write_text(DOT)
    lines = [f'{k} = {json.dumps(v)}' for k, v in table.items()]
    text = SURVEY.format(box=BOX.format(n=2)).split("[optimize]")[0] + "[optimize]\n" + \
        "\n".join(lines) + "\n"
    with pytest.raises(ConfigError, match=words):
        loads_survey(text, base_dir=tmp_path)


def test_no_feasible_design_in_reach_is_one_line(tmp_path):
    (tmp_path / "dot.toml").write_text(DOT)
    text = SURVEY.format(box=BOX.format(n=2)).replace('max_voltage = "3 kV"',
                                                      'max_voltage = "100 V"')
    survey = loads_survey(text, base_dir=tmp_path)
    with pytest.raises(Exception, match="no design met satisfies the constraints") as err:
        optimize(survey, workers=1, progress=False)
    assert "\n" not in str(err.value) and not math.isnan(len(str(err.value)))
