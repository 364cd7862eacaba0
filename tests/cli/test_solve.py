"""``hcde solve``: the JSON contract, punch loads and normalised units, design files, the
text report of a crossed failure margin."""

import json
import math

import pytest

from hcde.cli import main

SOLVE_KEYS = ("voltage", "pressure", "apical_displacement", "top_apex_height",
              "bottom_apex_height", "force", "contact_radius", "max_true_field")


def run_json(capsys, argv, status=0):
    assert main(argv) == status
    return json.loads(capsys.readouterr().out)


def test_solve_voltage_json_contract(capsys):
    out = run_json(capsys, ["solve", "--voltage", "2.5 kV", "--json"])
    for key in SOLVE_KEYS:
        assert key in out and key + "_normalized" in out
    assert out["stable"] is True and out["converged"] is True and out["residual"] < 1e-9
    assert out["voltage"] == pytest.approx(2500.0)
    assert out["max_voltage"] == pytest.approx(3046.76, rel=1e-5)
    assert out["max_voltage_normalized"] == pytest.approx(0.181635, rel=1e-5)
    # one equilibrium at 2.5 kV for the Table 1 fluid volume, and it is this one
    assert len(out["all_states"]) == 1 and out["all_states"][0]["stable"] is True
    assert out["all_states"][0]["apical_displacement"] == pytest.approx(out["apical_displacement"],
                                                                        rel=1e-8)
    assert out["first_failure"] is None


def test_solve_reports_the_first_failure_with_a_breakdown_field(capsys):
    # a crossed margin is a flagged answer: exit status 3, as for any verdict but ok
    out = run_json(capsys, ["solve", "--voltage", "2.5 kV", "--breakdown-field", "30 MV/m",
                            "--json"], status=3)
    failure = out["first_failure"]
    assert failure["kind"] == "breakdown" and failure["membrane"] == "bottom"
    assert out["max_true_field"] > 30e6


def test_solve_punch_and_normalised_round_trip(capsys):
    si = run_json(capsys, ["solve", "--punch-displacement", "0.5 mm", "--json"])
    d_n = si["apical_displacement_normalized"]
    n = run_json(capsys, ["solve", "--punch-displacement", str(d_n), "--normalized", "--json"])
    assert n["force"] == pytest.approx(si["force"], rel=1e-9)
    assert si["force"] == pytest.approx(math.pi * si["contact_radius"] ** 2 * si["pressure"],
                                        rel=1e-12)


def test_solve_with_a_design_file(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text('based_on = "table1"\n[membrane]\nprestretch = 3.0\nmaterial = "gent"\njm = 120\n'
                      'shear_modulus = "15 kPa"\n[fluid]\napex_height = "1.5 mm"\n')
    out = run_json(capsys, ["solve", str(design), "--force", "20 mN", "--json"])
    assert out["force"] == pytest.approx(0.02, rel=1e-9)
    assert out["top_apex_height"] < 1.5e-3


def test_solve_text_and_exit_status_report_a_crossed_failure_margin(capsys):
    from hcde.cli import main

    assert main(["solve", "--voltage", "1 kV"]) == 0
    capsys.readouterr()
    # a breakdown field far below the state's field: the margin is crossed, and said so
    assert main(["solve", "--voltage", "1 kV", "--breakdown-field", "1e5 V/m"]) == 3
    out = capsys.readouterr().out
    assert "first failure" in out and "breakdown" in out and "V/m" in out
