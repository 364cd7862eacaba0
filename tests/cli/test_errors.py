"""One-line errors of the command line (exit status 2, no traceback): malformed and absurd
values, non-finite results, unwritable outputs, missing design keys; and where each design
value comes from."""

from __future__ import annotations

import json
import math
import os
import stat
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from hcde import Actuator, table1_design
from hcde.analysis.reports import check_finite
from hcde.cli import main
from hcde.errors import SolverError
from hcde.io.config import dump_design

ROOT = Path(__file__).resolve().parents[2]


T1 = 'based_on = "table1"\n'


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


def test_a_decimal_comma_on_the_command_line_exits_2(capsys):
    assert main(["solve", "--voltage", "0,5 kV"]) == 2
    err = one_line_error(capsys)
    assert "--voltage: cannot read '0,5 kV'" in err and "comma" in err


def test_a_decimal_comma_in_a_voltage_list_is_not_two_voltages(capsys):
    assert main(["experiment", "--voltages", "0,5kV,1kV"]) == 2
    err = one_line_error(capsys)
    assert "commas separate the voltages, so 0,5kV is read as two of them" in err
    assert '"0.5kV"' in err


def test_the_cli_refuses_an_absurd_modulus_in_one_line(tmp_path, capsys):
    design = tmp_path / "absurd.toml"
    design.write_text(T1 + '[membrane]\nshear_modulus = "1e300 Pa"\n')
    assert main(["solve", str(design), "--voltage", "2 kV"]) == 2
    err = one_line_error(capsys)
    assert "shear_modulus: must be in [1 Pa, 1e+09 Pa]" in err and "nan" not in err


def test_check_finite_names_the_non_finite_fields():
    with pytest.raises(SolverError, match=r"^solve: the model gave a non-finite result "
                                          r"\(voltage = nan, force = inf\)"):
        check_finite({"voltage": math.nan, "stable": True, "force": math.inf, "x": 1.0}, "solve")
    check_finite({"voltage": 1.0, "status": "ok", "max_voltage": None}, "solve")


def test_a_non_finite_state_is_an_error_never_printed(monkeypatch, capsys):
    state = Actuator().solve(voltage=1000.0)
    broken = replace(state, pressure_n=math.nan)
    monkeypatch.setattr(Actuator, "solve", lambda self, **kw: broken)
    for flag in ([], ["--json"]):
        assert main(["solve", "--voltage", "1 kV", *flag]) == 2
        captured = capsys.readouterr()
        assert captured.out == ""
        assert captured.err.count("\n") == 1 and "non-finite result (pressure = nan" in captured.err


# --- unwritable outputs ----------------------------------------------------------------------


def test_sweep_to_a_full_disk_fails_and_leaves_the_device_alone(capsys):
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full here")
    assert main(["sweep", "voltage", "--to", "1 kV", "--points", "3", "--out", "/dev/full"]) == 2
    err = one_line_error(capsys)
    assert "--out: cannot write '/dev/full': No space left on device" in err
    assert "wrote" not in err
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # not renamed over by a regular file


@pytest.mark.cli
def test_stdout_on_a_full_disk_is_a_one_line_error():
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full here")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "hcde", "solve", "--voltage", "1 kV",
                               "--json"], stdout=full, stderr=subprocess.PIPE, text=True,
                              env=env, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.startswith("hcde: error: ") and proc.stderr.count("\n") == 1, proc.stderr
    assert "No space left on device" in proc.stderr


@pytest.mark.parametrize("command", [
    ["reproduce", "--points", "2"],
    ["bistability", "--points", "3"],
    ["cycle", "--to", "1 kV", "--points", "2"],
    ["envelope", "--points", "2", "--workers", "1"],
])
def test_an_output_directory_that_is_a_file_is_a_one_line_error(command, tmp_path, capsys):
    blocker = tmp_path / "taken"
    blocker.write_text("not a directory\n")
    assert main([*command, "--out", str(blocker)]) == 2
    assert "exists and is not a directory" in one_line_error(capsys)
    assert main([*command, "--out", str(blocker / "below")]) == 2
    assert "cannot create the directory" in one_line_error(capsys)


def test_sweep_and_experiment_outputs_under_a_file_are_one_line_errors(tmp_path, capsys):
    blocker = tmp_path / "taken"
    blocker.write_text("x\n")
    assert main(["sweep", "voltage", "--to", "1 kV", "--points", "3", "--out",
                 str(blocker / "s.csv")]) == 2
    assert "--out: cannot write" in one_line_error(capsys)
    assert main(["experiment", "--voltages", "1kV", "--out", str(blocker)]) == 2
    assert "not a directory" in one_line_error(capsys)


# --- where each design value comes from -------------------------------------------------------


def test_a_design_file_without_a_key_is_refused_naming_it(tmp_path, capsys):
    text = dump_design(table1_design()).replace('apex_height = "1.78 mm"\n', "")
    design = tmp_path / "no_fluid.toml"
    design.write_text(text)
    assert main(["solve", str(design), "--voltage", "1 kV"]) == 2
    err = one_line_error(capsys)
    assert "missing [fluid] apex_height (or volume)" in err and "no_fluid.toml" in err


def test_based_on_lists_what_the_file_takes_on_stderr(tmp_path, capsys):
    design = tmp_path / "stiff.toml"
    design.write_text(T1 + '[membrane]\nshear_modulus = "15 kPa"\n')
    assert main(["solve", str(design), "--voltage", "1 kV", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["design"] == "stiff"
    note = captured.err.strip()
    assert note.startswith(f"hcde: note: {design} takes from its based_on set: ring_radius = "
                           "10 mm, prestretch = 4.0, thickness = 60.6 µm, material = neo-hookean")
    assert "relative_permittivity = 4.7, apex_height = 1.78 mm" in note
    assert "shear_modulus" not in note


def test_no_design_file_is_still_table1(capsys):
    assert main(["solve", "--voltage", "1 kV", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["design"] == "table1" and captured.err == ""


@pytest.mark.parametrize("argv,fragment", [
    (["solve", "--voltage", "2.5"], "no unit"),
    (["solve", "--voltage", "2.5 mm"], "expected a voltage"),
    (["solve", "--voltage", "-1 kV"], "--voltage: must be a voltage >= 0 kV"),
    (["solve", "--voltage", "nan kV"], "voltage"),
    (["solve", "--voltage", "9 kV"], "maximum voltage"),
    (["solve", "--punch-displacement", "5 mm"], "punch_displacement"),
    (["solve"], "give --voltage"),
    (["solve", "missing.toml", "--voltage", "1 kV"], "not found"),
    (["sweep", "voltage", "--points", "1"], "--points"),
    (["sweep", "punch"], "--to"),
    (["sweep", "sideways", "--to", "1 kV"], "'voltage' or 'punch'"),
])
def test_bad_input_exits_2_with_one_line(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hcde: error:")
    assert fragment in err


@pytest.mark.parametrize("text,fragment", [
    ('[membrane]\nthickness = "-60.6 um"\n', "thickness"),
    ('[membrane]\nmaterial = "rubberish"\n', "material"),
    ('[membrane]\nthickness = "3 kPa"\n', "thickness"),
    ('[membrane]\nthicknes = "60 um"\n', "thicknes"),
    ('[fluid]\napex_height = "1 mm"\nvolume = "500 mm^3"\n', "apex_height"),
    ('[membrane]\nprestretch = 6.0\nmaterial = "gent"\njm = 20\n', "prestretch"),
])
def test_bad_design_files_exit_2(tmp_path, text, fragment, capsys):
    design = tmp_path / "bad.toml"
    design.write_text('based_on = "table1"\n' + text)
    assert main(["solve", str(design), "--voltage", "1 kV"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err


@pytest.mark.cli
def test_console_entry_point_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "hcde", "solve", "--voltage", "abc"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.startswith("hcde: error:")
