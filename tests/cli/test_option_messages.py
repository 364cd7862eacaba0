"""Errors of the command line's options: one line, naming the option, its range and the
value as given (with its unit), exit 2, refused before any work."""

from __future__ import annotations

import pytest

from hcde.analysis.cell import cell_report
from hcde.cli import main
from hcde.errors import ConfigError
from hcde.specs import named_spec


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    return lines[0]


@pytest.mark.parametrize("field", ["0 V/m", "-1e8 V/m"])
@pytest.mark.parametrize("command", [
    ["cell", "examples/braille-dot.toml"],
    ["solve", "--voltage", "1 kV"],
])
def test_a_breakdown_field_not_above_zero_is_refused_naming_the_option(command, field, capsys):
    assert main([*command, "--breakdown-field", field]) == 2
    err = one_line_error(capsys)
    assert err == f"hcde: error: --breakdown-field: must be a field > 0 V/m, got {field!r}"


def test_the_cell_report_refuses_a_breakdown_field_of_zero(act):
    with pytest.raises(ConfigError, match=r"breakdown_field: must be a field > 0 V/m"):
        cell_report(act, named_spec("braille"), breakdown_field=0.0)
