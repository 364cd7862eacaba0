"""``hcde cell`` and ``hcde solve --stroke`` as a user runs them: JSON in SI with its twins,
the exit statuses, the design file's [spec] table, one-line errors."""

from __future__ import annotations

import json

import pytest

from hcde.cli import main
from hcde.io.config import loads_design

DOT = """
name = "dot"
[membrane]
prestretch = 3.5
thickness = "12 um"
material = "vhb4910-wang2012"
[top]
ring_radius = "0.72 mm"
[bottom]
ring_radius = "1.93 mm"
thickness = "75 um"
[fluid]
apex_height = "0.7 mm"
"""


def _twins_missing(obj) -> list[str]:
    if isinstance(obj, dict):
        return [k for k in obj if k.endswith("_normalized") and k[:-11] not in obj] + [
            m for v in obj.values() for m in _twins_missing(v)]
    if isinstance(obj, list):
        return [m for v in obj for m in _twins_missing(v)]
    return []


@pytest.fixture
def dot(tmp_path):
    path = tmp_path / "dot.toml"
    path.write_text(DOT + '\n[spec]\nbraille = "standard"\n')
    return path


def test_cell_reports_a_standard_cell_from_the_design_files_spec(dot, capsys):
    assert loads_design(dot.read_text()).spec == (("braille", "standard"),)
    assert main(["cell", str(dot), "--json"]) == 3  # it does not meet the specification
    report = json.loads(capsys.readouterr().out)
    assert report["spec"]["dot_height"] == 0.48e-3 and report["spec"]["cell_pitch"] == 6.2e-3
    assert report["spec"]["sources"]["min_holding_force"]["check"] == "primary"
    assert "10.1007/978-3-319-94274-2_43" in report["spec"]["sources"]["min_holding_force"][
        "citation"]
    assert "cites no source" in report["spec"]["sources"]["min_holding_force"]["note"]
    assert report["spec"]["sources"]["dot_height"]["check"] == "quoted"
    assert report["holding"]["required"] == 0.2 and report["meets"] is False
    assert _twins_missing(report) == []
    assert main(["cell", str(dot)]) == 3
    text = capsys.readouterr().out
    assert "falls short of the required 200 mN" in text and "times too weak" in text
    assert "to close the gap, the shear modulus of both membranes" in text


@pytest.mark.parametrize("args, words", [
    (["--spec", "braile"], "unknown kind 'braile'"),
    (["--spec", "braille/large"], "unknown name 'large'"),
    (["--breakdown-field", "1 kV"], "--breakdown-field"),
])
def test_cell_errors_are_one_line(dot, args, words, capsys):
    assert main(["cell", str(dot), *args]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


def test_cell_without_a_spec_names_the_ways_to_give_one(tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text(DOT)
    assert main(["cell", str(path)]) == 2
    assert "--spec braille" in capsys.readouterr().err


def test_a_bad_spec_table_names_it(tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text(DOT + '\n[spec]\nbraille = 3\n')
    assert main(["solve", str(path), "--voltage", "1 kV"]) == 2
    assert "[spec] braille: must be the name of a specification" in capsys.readouterr().err


def test_solve_at_a_stroke_gives_the_same_json_as_a_solve_at_its_voltage(dot, capsys):
    assert main(["solve", str(dot), "--stroke", "0.3 mm", "--json"]) == 0
    by_stroke = json.loads(capsys.readouterr().out)
    assert by_stroke["apical_displacement"] == pytest.approx(0.3e-3, rel=1e-9)
    assert main(["solve", str(dot), "--voltage", f"{by_stroke['voltage']!r} V", "--json"]) == 0
    by_voltage = json.loads(capsys.readouterr().out)
    assert set(by_stroke) == set(by_voltage)
    for key in ("apical_displacement", "pressure", "max_true_field", "top_stretch"):
        assert by_stroke[key] == pytest.approx(by_voltage[key], rel=1e-8)
    assert by_stroke["verdict"] == by_voltage["verdict"] == "ok"
    assert by_stroke["overhang"] is False


def test_a_stroke_beyond_the_branch_is_exit_2_naming_the_largest(capsys):
    assert main(["solve", "--stroke", "2 mm"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: stroke 2 mm (0.8 A) is beyond the voltage branch from "
                          "rest: it reaches at most 0.84")
    assert "mm (0.33" in err and "turns back in displacement" in err
    assert err.count("\n") == 1
