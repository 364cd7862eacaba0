"""The optimum of a survey beats the survey's best point and meets its constraints, checked
on a fresh actuator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hcde import Actuator
from hcde.io.config import load_design
from hcde.surveys.optimize import optimize, problem_from_survey
from hcde.surveys.results import load_results
from hcde.surveys.spec import loads_survey

pytestmark = pytest.mark.slow

# --- the optimum -----------------------------------------------------------------------------


OPT = """
name = "opt"
[parameters]
prestretch = { from = 3.5, to = 4.5, points = 3 }
apex_height = { from = "1.2 mm", to = "2.0 mm", points = 3 }
[metrics]
rest_pressure = {}
[optimize]
objective = "free_stroke"
voltage = "2.5 kV"
max_voltage = "3 kV"
breakdown_field = "5.2e7 V/m"
fold_margin = 0.05
starts = 1
maxiter = 60
"""


def test_optimum_beats_the_survey_and_satisfies_its_constraints(tmp_path):
    survey = loads_survey(OPT)
    problem = problem_from_survey(survey)
    assert (problem.voltage, problem.max_voltage, problem.breakdown_field) == (2500.0, 3000.0,
                                                                               5.2e7)
    opt = optimize(survey, problem, tmp_path, workers=1)
    ds = load_results(tmp_path)
    feasible = (ds["objective_violation"] <= 0) & np.isfinite(ds["objective"])
    survey_best = float(ds["objective"].where(feasible).max())
    assert int(feasible.sum()) >= 1 and int((~feasible).sum()) >= 1  # constraints bite
    assert opt.survey_best.objective == survey_best
    assert opt.best.objective >= survey_best
    assert opt.best.objective > 1.01 * survey_best  # the search did improve on the grid
    # the constraints, checked on a fresh actuator with the core's own calls
    design = load_design(tmp_path / "optimum.toml")
    for key, value in opt.best.values.items():  # optimum.toml rounds to 12 digits
        read = getattr(design.top, key, None)
        read = getattr(design, key) if read is None else read
        assert read == pytest.approx(value, rel=1e-10), key
    assert 3.5 <= design.top.prestretch <= 4.5 and 1.2e-3 <= design.apex_height <= 2.0e-3
    act = Actuator(design)
    free = act.solve(voltage=2500.0)
    assert free.apical_displacement == pytest.approx(opt.best.objective, rel=1e-9)
    assert act.max_voltage().state.voltage >= 1.05 * 2500.0 * (1 - 1e-9)
    assert free.max_true_field <= 5.2e7
    assert free.stable
    data = json.loads((tmp_path / "optimum.json").read_text())
    assert data["best"]["objective"] == opt.best.objective and data["best"]["feasible"]
