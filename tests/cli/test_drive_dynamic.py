"""``hcde drive --dynamic``: its options' one-line errors and its JSON beside the time layer."""

from __future__ import annotations

import json

import pytest

from hcde.cli import main
from hcde.design import table1_design
from hcde.time.creep import ViscoelasticActuator
from hcde.time.dynamics import dynamic_drive
from hcde.time.loads import Step


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize(("args", "text"), [
    (["--waveform", "step", "--to", "1 kV"], "--waveform step needs --to"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "-1 s", "--dynamic"],
     "--duration: must be a time in [1e-09 s, 1e+09 s], got -1.0 s"),
    (["--waveform", "step", "--to", "-1 kV", "--duration", "1 s", "--dynamic"],
     "--to: must be a voltage >= 0"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 kV", "--dynamic"], "--duration"),
    (["--waveform", "ramp", "--rate", "1 kV/s", "--duration", "1 s"],
     "--duration: only with --waveform step"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--fluid", "water"],
     "--fluid: only with --dynamic"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--source-resistance",
      "1 MOhm"], "--source-resistance: only with --dynamic"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--dynamic",
      "--source-resistance", "-1 ohm"], "--source-resistance: must be >= 0 ohm"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--dynamic",
      "--fluid-viscosity", "-3"], "--fluid-viscosity: must be finite and >= 0"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--dynamic",
      "--fluid", "honey"], "honey"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--dynamic",
      "--coefficient-states", "0"], "--coefficient-states: must be an integer in [1, 64]"),
    (["--waveform", "step", "--to", "1 kV", "--duration", "1 s", "--coefficient-states", "3"],
     "--coefficient-states: only with --dynamic"),
])
def test_bad_dynamic_options_are_one_line_errors(args, text, capsys):
    assert main(["drive", *args]) == 2
    assert text in one_line_error(capsys)


@pytest.mark.slow
def test_dynamic_step_json_is_the_time_layer(capsys, tmp_path, json_style_problems):
    capsys.readouterr()
    assert main(["drive", "--waveform", "step", "--to", "1.5 kV", "--duration", "20 ms",
                 "--dynamic", "--fluid-viscosity", "1000 Pa s", "--fluid-density", "1000",
                 "--points", "10", "--steps", "60", "--json", "--out", str(tmp_path)]) == 0
    d = json.loads(capsys.readouterr().out)
    va = ViscoelasticActuator(table1_design(), steps=60)
    r = dynamic_drive(va, Step(1500.0, 0.02), points=10, fluid_viscosity=1000.0,
                      fluid_density=1000.0)
    assert d["dynamic"] is True and d["waveform"] == {
        "waveform": "step", "to": 1500.0, "to_normalized": 1500.0 / va.design.bottom.voltage_unit,
        "duration": 0.02}
    assert d["apical_displacement"] == pytest.approx(list(r.apical_displacement), rel=1e-12)
    assert d["peak_stroke"] == pytest.approx(r.peak_stroke, rel=1e-12)
    assert d["overshoot"] == 0.0 and d["snap_through_time"] is None
    assert d["settling_time"] is None  # 20 ms: not yet within 2 % (45 ms)
    for key in ("time", "voltage", "pressure", "max_true_field", "status", "first_failure",
                "snap_through_voltage", "end_cause", "relaxed_max_voltage",
                "glassy_max_voltage", "time_steps", "rejected_steps", "message", "energy",
                "static_stroke", "static_displacement", "model"):
        assert key in d
    assert abs(d["energy"]["balance_error"]) < 1e-4
    assert json_style_problems(d) == []
    assert (tmp_path / "drive.csv").exists() and (tmp_path / "drive.png").exists()
