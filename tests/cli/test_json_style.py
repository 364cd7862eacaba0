"""Every JSON that hcde prints or writes has one style: SI names, the normalised twin beside
them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hcde import Actuator
from hcde.cli import main

SURVEY = """
name = "edge"
[parameters]
prestretch = { values = [3.5, 4.0] }
[metrics]
rest_pressure = {}
"""


# --- one JSON style ------------------------------------------------------------------------------


@pytest.mark.slow
def test_every_json_has_one_style(tmp_path, capsys, json_style_problems):
    runs = [
        ["solve", "--voltage", "2 kV", "--json"],
        ["experiment", "--voltages", "1kV,2kV,9kV", "--loaded", "--points", "5", "--json"],
        ["sweep", "voltage", "--to", "1 kV", "--points", "3", "--json"],
    ]
    for argv in runs:
        assert main(argv) == 0, argv
        printed = json.loads(capsys.readouterr().out)
        assert json_style_problems(printed) == [], argv
    assert printed["kind"] == "voltage" and printed["max_voltage_normalized"] > 0
    survey = tmp_path / "s.toml"
    survey.write_text(SURVEY)
    assert main(["survey", str(survey), "--out", str(tmp_path / "sv"), "--workers", "1",
                 "--json", "--no-progress"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json_style_problems(printed) == [] and printed["elapsed"] > 0


def test_fit_json_has_one_style(tmp_path, capsys, json_style_problems):
    from hcde.io.data import MeasuredData, write_data
    from hcde.protocols.bench import free_stroke

    volts = np.array([500.0, 1000.0, 1500.0, 2000.0])
    path = tmp_path / "bench.csv"
    write_data(path, MeasuredData(voltage=volts, stroke=free_stroke(Actuator(), volts) * 1.001))
    assert main(["fit", str(path), "--fit", "shear_modulus", "--out", str(tmp_path / "f"),
                 "--json"]) == 0
    assert json_style_problems(json.loads(capsys.readouterr().out)) == []
    report = json.loads((tmp_path / "f" / "fit.json").read_text())
    assert json_style_problems({k: v for k, v in report.items() if k != "design"}) == []
