"""Errors of the command line's options: one line, naming the option, its range and the
value as given (with its unit), exit 2, refused before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from hcde.analysis.cell import cell_report
from hcde.cli import main
from hcde.errors import ConfigError
from hcde.specs import named_spec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    return lines[0]


@pytest.mark.parametrize("field", ["0 V/m", "-1e8 V/m"])
@pytest.mark.parametrize("command", [
    ["cell", str(EXAMPLES / "braille-dot.toml")],
    ["solve", "--voltage", "1 kV"],
])
def test_a_breakdown_field_not_above_zero_is_refused_naming_the_option(command, field, capsys):
    assert main([*command, "--breakdown-field", field]) == 2
    err = one_line_error(capsys)
    assert err == f"hcde: error: --breakdown-field: must be a field > 0 MV/m, got {field!r}"


def test_the_cell_report_refuses_a_breakdown_field_of_zero(act):
    with pytest.raises(ConfigError, match=r"breakdown_field: must be a field > 0 MV/m"):
        cell_report(act, named_spec("braille"), breakdown_field=0.0)


@pytest.mark.parametrize(("option", "text", "expected"), [
    ("--stroke", "-0.1 mm", "--stroke: must be a length > 0 mm, got '-0.1 mm'"),
    ("--stroke", "0 mm", "--stroke: must be a length > 0 mm, got '0 mm'"),
    ("--force", "-5 mN", "--force: must be a force >= 0 mN, got '-5 mN'"),
    ("--punch-displacement", "-1 mm",
     "--punch-displacement: must be a length >= 0 mm, got '-1 mm'"),
])
def test_a_load_of_the_wrong_sign_names_its_option_and_unit(option, text, expected, capsys):
    assert main(["solve", f"{option}={text}"]) == 2
    assert one_line_error(capsys) == f"hcde: error: {expected}"


def test_a_stroke_of_parsecs_is_refused_before_the_branch_is_traced(monkeypatch, capsys):
    def traced(*args, **kwargs):
        raise AssertionError("the branch was traced")

    monkeypatch.setattr("hcde.actuator.loads.stroke_state", traced)
    assert main(["solve", "--stroke", "10 parsecs"]) == 2
    err = one_line_error(capsys)
    assert err.startswith("hcde: error: --stroke: must be a length in (0, 30 mm] "
                          "(3 top ring radii), got '10 parsecs'")


def test_the_api_refuses_a_stroke_beyond_a_few_ring_radii(act):
    with pytest.raises(ConfigError, match=r"stroke: must be a length in \(0 mm, 30 mm\] "
                                          r"\(3 top ring radii\), got 1000 mm \(1 m\)"):
        act.solve(stroke="1 m")


@pytest.mark.parametrize(("option", "text", "expected"), [
    ("--fold-margin", "nan", "--fold-margin: must be a number >= 0, got nan"),
    ("--fold-margin", "-1", "--fold-margin: must be a number >= 0, got -1.0"),
    ("--max-voltage", "0 kV", "--max-voltage: must be > 0, got '0 kV'"),
    ("--breakdown-field", "0 V/m", "--breakdown-field: must be a field > 0 MV/m, got '0 V/m'"),
])
def test_optimize_names_its_option_not_the_file_key(option, text, expected, tmp_path, capsys):
    out = tmp_path / "o3"
    assert main(["optimize", str(EXAMPLES / "braille.toml"), "--out", str(out),
                 f"{option}={text}"]) == 2
    err = one_line_error(capsys)
    assert err == f"hcde: error: {expected}"
    assert "[optimize]" not in err
    assert not out.exists()
