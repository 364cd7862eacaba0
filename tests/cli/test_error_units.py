"""Errors quote their values in the units of the text output: lengths in mm, voltages in kV,
forces in mN, fields in MV/m, volumes in mm^3 (the SI value beside it where the units
differ), on one line naming the field and its range; the command line exits 2, no traceback.
One test per family: design ranges, the input table's ranges, loads, rest states,
waveforms."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pytest

from hcde import Actuator, MembraneDesign, table1_design
from hcde.cli import main
from hcde.design import ActuatorDesign
from hcde.errors import ConfigError, Infeasible
from hcde.fitting.static import design_value
from hcde.io.config import loads_design
from hcde.limits import check
from hcde.time.loads import Ramp, Sine, Table
from hcde.units import quoted, shown_range
from tests.designs import braille_dot

T1 = 'based_on = "table1"\n'


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err.removeprefix("hcde: error: ").rstrip("\n")


def test_quoted_gives_the_text_unit_then_si():
    assert quoted(5e-3, "length") == "5 mm (0.005 m)"
    assert quoted(2500.0, "voltage") == "2.5 kV (2500 V)"
    assert quoted(0.02, "force") == "20 mN (0.02 N)"
    assert quoted(5e-7, "volume") == "500 mm^3 (5e-07 m^3)"
    assert quoted(0.0, "voltage") == "0 kV"  # no "(0 V)": nothing to tell apart
    assert quoted(2.0, "time") == "2 s" and quoted(math.inf, "voltage") == "inf kV"
    assert shown_range(1e-6, 10.0, "length") == "[0.001 mm, 10000 mm]"
    assert shown_range(0.0, 0.05, "length", low_open=True) == "(0 mm, 50 mm]"
    assert shown_range(0.0, math.inf, "voltage") == "[0 kV, inf kV)"


# --- design ranges: hcde.design and the design file (hcde.io.config) --------------------------


def test_the_api_design_ranges_are_in_mm():
    with pytest.raises(ConfigError) as err:
        MembraneDesign(ring_radius=-0.01)
    assert str(err.value) == ("ring_radius must be a finite number in (0 mm, inf mm); "
                              "got -10 mm (-0.01 m)")
    with pytest.raises(ConfigError) as err:
        MembraneDesign(thickness=0.02)
    assert str(err.value) == ("thickness 20 mm (0.02 m) must be much smaller than ring_radius "
                              "10 mm (0.01 m): hcde is a membrane model")
    with pytest.raises(ConfigError) as err:
        ActuatorDesign(apex_height=0.06)
    assert str(err.value) == ("apex_height must be in (0 mm, 50 mm] (5 ring radii); "
                              "got 60 mm (0.06 m)")
    with pytest.raises(ConfigError, match=r"^volume must be a finite number in \(0 mm\^3, "
                                          r"inf mm\^3\); got -1000 mm\^3 \(-1e-06 m\^3\)$"):
        ActuatorDesign(apex_height=None, volume=-1e-6)


@pytest.mark.parametrize(("entry", "message"), [
    ('[fluid]\napex_height = "60 mm"\n',
     "[fluid] apex_height: must be in (0 mm, 50 mm] (5 ring radii); got 60 mm (0.06 m) "
     "(given as '60 mm')"),
    ('[fluid]\nvolume = "2000 m^3"\n',
     "[fluid] volume: must be in [1e-15 mm^3, 1e+12 mm^3], a physically meaningful range; "
     "got 2e+12 mm^3 (2000 m^3) (given as '2000 m^3')"),
    ('[membrane]\nring_radius = "0.1 um"\n',
     "[membrane] ring_radius: must be in [0.001 mm, 10000 mm], a physically meaningful range; "
     "got 0.0001 mm (1e-07 m) (given as '0.1 um')"),
    ('[membrane]\nthickness = "20 mm"\n',
     "[membrane] thickness: thickness 20 mm (0.02 m) must be much smaller than ring_radius "
     "10 mm (0.01 m): hcde is a membrane model (given as '20 mm')"),
])
def test_a_design_file_out_of_range_is_quoted_in_mm_on_the_cli(entry, message, tmp_path,
                                                               capsys):
    design = tmp_path / "bad.toml"
    design.write_text(T1 + entry)
    assert main(["solve", str(design), "--voltage", "1 kV"]) == 2
    assert one_line_error(capsys) == f"{message} (in {design})"


# --- the table of ranges (hcde.limits) ---------------------------------------------------------


def test_a_voltage_or_field_out_of_range_reads_in_kv_and_mv_per_m(capsys):
    with pytest.raises(ConfigError, match=r"^to: must be a voltage >= 0 kV, got -2 kV \(-2000 V\)$"):
        check("voltage", -2000.0, "to")
    with pytest.raises(ConfigError, match=r"^bf: must be a field > 0 MV/m, got -1 MV/m "
                                          r"\(-1e\+06 V/m\)$"):
        check("breakdown_field", -1e6, "bf")
    assert main(["solve", "--voltage", "-1 kV"]) == 2
    assert one_line_error(capsys).startswith("--voltage: must be a voltage >= 0 kV, got '-1 kV'")
    assert main(["creep", "--voltage", "1 kV", "--duration", "1 s", "--breakdown-field",
                 "-5 MV/m"]) == 2
    assert one_line_error(capsys) == "--breakdown-field: must be a field > 0 MV/m, got '-5 MV/m'"


# --- loads -------------------------------------------------------------------------------------


@pytest.mark.parametrize(("argv", "message"), [
    (["solve", "--punch-displacement", "5 mm"],
     "punch_displacement must be in [0 mm, 1.78 mm) (the rest apex height), got 5 mm (0.005 m)"),
    (["solve", "--contact-radius", "50 mm"],
     "contact_radius must be in [0 mm, 10 mm) (inside the ring), got 50 mm (0.05 m)"),
    (["solve", "--stroke", "-1 mm"], "--stroke: must be a length > 0 mm, got '-1 mm'"),
    (["solve", "--force", "-5 mN"], "--force: must be a force >= 0 mN, got '-5 mN'"),
    (["sweep", "punch", "--to", "50 mm", "--points", "3"],
     "to_displacement must lie between the free stroke at this voltage (0 mm) and the rest apex "
     "height (1.78 mm), got 50 mm (0.05 m)"),
])
def test_a_load_out_of_range_is_quoted_in_mm(argv, message, capsys):
    assert main(argv) == 2
    assert one_line_error(capsys) == message


def test_the_api_quotes_an_si_load_in_mm_beside_its_metres():
    with pytest.raises(ConfigError, match=r"^punch_displacement must be in \[0 mm, 1.78 mm\) "
                                          r"\(the rest apex height\), got 5 mm \(0.005 m\)$"):
        Actuator().solve(punch_displacement=5e-3)


# --- rest states -------------------------------------------------------------------------------

DOT = braille_dot("1.6 mm", "30 um", "0.6 mm")


def test_a_fluid_no_equilibrium_holds_is_quoted_in_mm(tmp_path, capsys):
    with pytest.raises(Infeasible) as err:
        Actuator(loads_design(DOT)).rest()
    text = str(err.value)
    assert text.startswith("rest state: no equilibrium can hold this fluid: the top membrane "
                           "at apex_height 0.6 mm (0.0006 m) needs a fluid pressure of ")
    assert " m)" not in text.split("(0.0006 m)")[1]  # the apex height it reaches: mm only
    assert re.search(r"\(its pressure maximum, at apex height [0-9.]+ mm\); lower the apex "
                     r"height or stiffen the bottom membrane$", text), text
    design = tmp_path / "dot.toml"
    design.write_text(DOT)
    assert main(["solve", str(design), "--voltage", "100 V"]) == 2
    assert one_line_error(capsys).startswith("rest state: no equilibrium can hold this fluid: "
                                             "the top membrane at apex_height 0.6 mm")


def test_a_volume_past_the_stretch_limit_names_it_in_mm3(tmp_path, capsys):
    design = tmp_path / "full.toml"
    design.write_text(T1 + '[membrane]\nmaterial = "gent"\njm = 40\n[fluid]\n'
                           'volume = "20000 mm^3"\n')
    assert main(["solve", str(design), "--voltage", "1 kV"]) == 2
    err = one_line_error(capsys)
    assert err.startswith("rest state: the top membrane filled with half the volume 20000 mm^3 "
                          "(2e-05 m^3) (A = 2.5 mm): free membrane (e2 = 0, volume 640 A^3): "
                          "the inflation stops at volume "), err
    assert "A^3, where the material nears its stretch limit" in err


# --- waveforms of hcde drive -------------------------------------------------------------------


def test_waveform_errors_read_in_kv():
    with pytest.raises(ConfigError, match=r"^rate: a ramp at -0.1 kV/s \(-100 V/s\) from 0 kV "
                                          r"never reaches 2 kV \(2000 V\)$"):
        Ramp(-100.0, 2000.0)
    with pytest.raises(ConfigError, match=r"^offset: must be >= the amplitude \(1 kV \(1000 V\)\), "
                                          r"got 0.5 kV \(500 V\): the sine would go below 0 kV"):
        Sine(1000.0, 1.0, 500.0)
    with pytest.raises(ConfigError, match=r"^frequency: must be finite and > 0 Hz, got -1 Hz$"):
        Sine(1000.0, -1.0, 1000.0)
    with pytest.raises(ConfigError, match=r"a repeated table must end at its first voltage "
                                          r"\(0 kV\), got 1 kV \(1000 V\)$"):
        Table((0.0, 1.0), (0.0, 1000.0), repeat=2)


@pytest.mark.parametrize(("options", "message"), [
    (["--waveform", "ramp", "--rate", "100 V/s", "--from", "3 kV", "--to", "2 kV"],
     "--rate: a ramp at '100 V/s' from 3 kV (3000 V) never reaches --to 2 kV (2000 V): give a "
     "rate of the sign of to - from"),
    (["--waveform", "sine", "--amplitude", "1 kV", "--frequency", "0 Hz"],
     "--frequency: must be a frequency > 0 Hz, got '0 Hz'"),
    (["--waveform", "sine", "--amplitude", "1 kV", "--frequency", "1 Hz", "--offset", "0.5 kV"],
     "--offset: must be >= --amplitude (1 kV), got '0.5 kV': the sine would go below 0 kV "
     "(voltages are >= 0 in hcde: the dielectric depends on the square of the voltage)"),
])
def test_drive_refuses_a_waveform_in_kv(options, message, tmp_path, capsys):
    design = tmp_path / "vhb.toml"
    design.write_text(T1 + '[membrane]\nmaterial = "hossain2012"\n')
    assert main(["drive", str(design), *options]) == 2
    assert one_line_error(capsys) == message


def test_a_table_below_zero_names_its_row_in_kv(tmp_path, capsys):
    table = tmp_path / "bipolar.csv"
    table.write_text("time [s],voltage [V]\n0,0\n1,-5\n")
    design = tmp_path / "vhb.toml"
    design.write_text(T1 + '[membrane]\nmaterial = "hossain2012"\n')
    assert main(["drive", str(design), "--waveform", str(table)]) == 2
    assert one_line_error(capsys) == (
        "bipolar.csv: row 2: voltage: must be a voltage >= 0 kV, got -0.005 kV (-5 V) (the "
        "dielectric depends on the square of the voltage: give its magnitude)")


def test_relax_quotes_its_limits_in_kv_and_mm(tmp_path, capsys):
    design = tmp_path / "vhb.toml"
    design.write_text(T1 + '[membrane]\nmaterial = "hossain2012"\n')
    assert main(["relax", str(design), "--punch-displacement", "5 mm", "--duration", "1 s"]) == 2
    assert one_line_error(capsys) == ("relax: punch_displacement must be in (0 mm, 1.78 mm) (the "
                                      "rest apex height), got 5 mm (0.005 m)")
    assert main(["relax", str(design), "--force", "-5 mN", "--duration", "1 s"]) == 2
    assert one_line_error(capsys) == "--force: must be a force > 0 mN, got '-5 mN'"


def test_frequency_response_names_the_unit_of_a_negative_option(tmp_path, capsys):
    design = tmp_path / "vhb.toml"
    design.write_text(T1 + '[membrane]\nmaterial = "hossain2012"\n')
    assert main(["frequency-response", str(design), "--bias", "1 kV", "--from", "-1 Hz",
                 "--to", "10 Hz"]) == 2
    assert one_line_error(capsys) == "--from: must be finite and >= 0 Hz, got '-1 Hz'"
    assert main(["frequency-response", str(design), "--bias", "-1 kV", "--frequencies", "1"]) == 2
    assert one_line_error(capsys).startswith("--bias: must be a voltage >= 0 kV, got '-1 kV'")


def test_a_fit_names_a_parameter_that_differs_between_the_membranes_in_mm():
    d = table1_design()
    d = replace(d, bottom=replace(d.bottom, thickness=40e-6))
    with pytest.raises(ConfigError, match=r"^thickness: differs between the membranes \(0.0606 mm "
                                          r"\(6.06e-05 m\) top, 0.04 mm \(4e-05 m\) bottom\)"):
        design_value(d, "thickness")
