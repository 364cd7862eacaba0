"""The Braille examples as a user runs them: the dot's design file with its [spec], the cell
report of it, and the survey file, which reads and runs (a few points)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hcde import Actuator
from hcde.cli import main
from hcde.io import load_design
from hcde.surveys import load_survey, run_survey

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_example_dot_travels_its_height_and_its_cell_falls_short(capsys):
    design = load_design(EXAMPLES / "braille-dot.toml")
    assert design.spec == (("braille", "standard"),)
    act = Actuator(design)
    state = act.solve(stroke="0.48 mm")
    assert state.verdict == "ok" and not state.overhang and not act.rest().overhang
    assert main(["cell", str(EXAMPLES / "braille-dot.toml"), "--json"]) == 3
    report = json.loads(capsys.readouterr().out)
    assert report["per_dot"]["voltage"] == pytest.approx(state.voltage, rel=1e-9)
    held = act.solve(punch_displacement="0.48 mm")
    assert report["holding"]["force"] == pytest.approx(held.force, rel=1e-12)
    assert report["holding"]["shortfall_factor"] == pytest.approx(0.2 / held.force, rel=1e-12)


def test_the_example_survey_reads_and_runs():
    survey = load_survey(EXAMPLES / "braille.toml")
    assert survey.optimize["objective"] == "holding_force"
    result = run_survey(survey, workers=1, progress=False, max_points=3)
    assert len(result.records) >= 3
    for values, status in result.records.values():
        if status == "ok":
            assert values["holding_force"] > 0 and values["voltage_at_stroke"] > 0
        else:
            assert status.startswith("infeasible: ")
