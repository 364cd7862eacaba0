"""The examples are also tests: they run and their numbers are the model's."""

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_quickstart_runs_and_agrees_with_the_model(capsys):
    from hcde import Actuator, table1_design

    result = runpy.run_path(str(EXAMPLES / "quickstart.py"))["main"]()
    act = Actuator(table1_design())
    assert result["max_voltage"] == pytest.approx(act.max_voltage().state.voltage, rel=1e-10)
    assert result["stroke"] == pytest.approx(act.solve(voltage=2500.0).apical_displacement,
                                             rel=1e-10)
    assert "voltage [V]" in result["sweep"].columns
    assert "maximum voltage" in capsys.readouterr().out
