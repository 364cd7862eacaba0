"""Bounded work for every input: each count, duration and tolerance of the command line is
checked against the one table of :mod:`hcde.limits` as it is parsed, with the API's message;
an input out of range is refused at once (nothing is computed), on one line, with exit 2."""

from __future__ import annotations

import argparse
import re

import pytest

from hcde.cli import COMMANDS, build_parser, main
from hcde.time import stepper
from tests.designs import ONE_BRANCH

DESIGN = ONE_BRANCH


@pytest.fixture()
def design(tmp_path):
    path = tmp_path / "visco.toml"
    path.write_text(DESIGN)
    return str(path)


@pytest.fixture()
def nothing_computed(monkeypatch):
    """Every time integration and every sweep fails the test if it starts: an input out of
    range is refused before any work."""

    def refuse(*args, **kwargs):
        raise AssertionError("computed although the input is out of range")

    monkeypatch.setattr(stepper, "integrate", refuse)
    monkeypatch.setattr("hcde.cli.sweep.voltage_path", refuse)
    monkeypatch.setattr("hcde.cli.sweep.punch_path", refuse)


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and captured.out == ""
    return err.removeprefix("hcde: error: ").strip()


@pytest.mark.parametrize("argv, message", [
    (["creep", "{d}", "--voltage", "1 kV", "--duration", "1 h", "--points", "100000000"],
     "--points: must be an integer in [1, 10000], got 100000000"),
    (["creep", "{d}", "--voltage", "1 kV", "--duration", "1 h", "--points", "0"],
     "--points: must be an integer in [1, 10000], got 0"),
    (["drive", "{d}", "--waveform", "ramp", "--rate", "1 kV/s", "--points", "0"],
     "--points: must be an integer in [1, 10000], got 0"),
    (["relax", "{d}", "--punch-displacement", "0.5 mm", "--duration", "1 s", "--points", "0"],
     "--points: must be an integer in [1, 10000], got 0"),
    (["creep", "{d}", "--voltage", "1 kV", "--duration", "1 h", "--steps", "0"],
     "--steps: must be an integer in [8, 100000], got 0"),
    (["solve", "--voltage", "1 kV", "--steps", "0"],
     "--steps: must be an integer in [8, 100000], got 0"),
    (["creep", "{d}", "--voltage", "1 kV", "--duration", "1 h", "--rtol", "0"],
     "--rtol: must be a number in [1e-12, 0.5], got 0.0"),
    (["creep", "{d}", "--voltage", "1 kV", "--duration", "1e12 s"],
     "--duration: must be a time in [1e-09 s, 1e+09 s], got 1000000000000.0 s"),
    (["creep", "{d}", "--voltage", "1 kV", "--times", "1 s", "2e10 s"],
     "--times: must be a time in [1e-09 s, 1e+09 s], got 20000000000.0 s"),
    (["drive", "{d}", "--waveform", "sine", "--amplitude", "1 kV", "--frequency", "1 Hz",
      "--cycles", "1e6"], "--cycles: must be a number in (0, 10000], got 1000000.0"),
    (["drive", "{d}", "--waveform", "sine", "--amplitude", "1 kV", "--frequency", "1 Hz",
      "--cycles", "600"],
     "--cycles x --steps-per-cycle (600 x 200 time steps): must be an integer in [1, 100000], "
     "got 120000"),
    (["drive", "{d}", "--waveform", "sine", "--amplitude", "1 kV", "--frequency", "1 Hz",
      "--steps-per-cycle", "2"], "--steps-per-cycle: must be an integer in [4, 100000], got 2"),
    (["sweep", "voltage", "--to", "1 kV", "--points", "1000000"],
     "--points: must be an integer in [2, 100000], got 1000000"),
    (["sweep", "voltage", "--to", "1 kV", "--points", "many"],
     "--points: must be an integer in [2, 100000], got 'many'"),
    (["snap-map", "{d}", "--points", "5000"],
     "--points: must be an integer in [1, 1000], got 5000"),
    (["frequency-response", "--bias", "1 kV", "--from", "1 Hz", "--to", "1 kHz", "--points",
      "1000000"], "--points: must be an integer in [1, 100000], got 1000000"),
    (["frequency-response", "--bias", "1 kV", "--from", "1 Hz", "--to", "1 kHz", "--mesh",
      "100000", "8"], "--mesh COLUMNS: must be an integer in [2, 512], got 100000"),
    (["explore", "--no-browser", "--port", "70000"],
     "--port: must be an integer in [0, 65535], got 70000"),
])
def test_an_input_out_of_range_is_one_line_at_once(argv, message, design, nothing_computed,
                                                   capsys):
    assert main([a.replace("{d}", design) for a in argv]) == 2
    assert one_line_error(capsys) == message


def test_the_steps_of_creep_and_of_solve_are_refused_alike(design, nothing_computed, capsys):
    # creep --steps 0 ran on the default grid while solve --steps 0 was refused
    assert main(["creep", design, "--voltage", "1 kV", "--duration", "1 h", "--steps", "0"]) == 2
    creep = one_line_error(capsys)
    assert main(["solve", "--voltage", "1 kV", "--steps", "0"]) == 2
    assert one_line_error(capsys) == creep


def _commands_with(option: str) -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return [name for name, p in sub.choices.items()
            if any(option in a.option_strings for a in p._actions)]


def _with_required(command: str, design: str) -> list[str]:
    """The least arguments each command with --out needs besides --out."""
    return {
        "sweep": ["sweep", "voltage", "--to", "1 kV"],
        "creep": ["creep", design, "--voltage", "1 kV", "--duration", "1 s"],
        "relax": ["relax", design, "--punch-displacement", "0.5 mm", "--duration", "1 s"],
        "drive": ["drive", design, "--waveform", "ramp", "--rate", "1 kV/s"],
        "snap-map": ["snap-map", design],
        "frequency-response": ["frequency-response", "--bias", "1 kV", "--frequencies", "1"],
        "fit": ["fit", "data.csv", "--fit", "shear_modulus"],
        "survey": ["survey", "survey.toml"],
        "optimize": ["optimize", "survey.toml"],
        "experiment": ["experiment"],
        "cycle": ["cycle", "--to", "1 kV"],
    }.get(command, [command])


@pytest.mark.parametrize("command", _commands_with("--out"))
@pytest.mark.parametrize("empty", ["", " "])
def test_an_empty_out_is_an_error_everywhere(command, empty, design, nothing_computed, capsys):
    # sweep --out "" exited 0 and wrote nothing
    assert main([*_with_required(command, design), "--out", empty]) == 2
    assert one_line_error(capsys) == f"--out: must be a file or directory name, got {empty!r}"


def test_every_count_and_tolerance_option_is_checked_against_the_table():
    """No option of any command parses a bare int or float: each count, duration and
    tolerance takes its range from hcde.limits (the few plain numbers that bound no work
    are named here)."""
    not_work = {"--phase", "--stretch-limit", "--breakdown-exponent",
                "--mesh"}  # --mesh: two counts of two ranges, checked by the command
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == {c.replace("_", "-") for c in COMMANDS}
    bare = [(name, a.option_strings[0]) for name, p in sub.choices.items() for a in p._actions
            if a.type in (int, float) and a.option_strings[0] not in not_work]
    assert bare == []


# --- voltages carry no sign, anywhere ------------------------------------------------------


def test_negative_voltages_are_refused_everywhere_alike(design, tmp_path, nothing_computed,
                                                         capsys):
    table = tmp_path / "bipolar.csv"
    table.write_text("time [s], voltage [kV]\n0, 0\n1, -2\n2, 0\n")
    assert main(["drive", design, "--waveform", str(table)]) == 2
    err = one_line_error(capsys)
    assert "bipolar.csv: row 2: voltage: must be a voltage >= 0 kV, got -2 kV (-2000 V)" in err
    assert main(["solve", "--voltage", "-2 kV"]) == 2
    assert one_line_error(capsys).startswith("--voltage: must be a voltage >= 0 kV, got '-2 kV'")
    assert main(["creep", design, "--voltage", "-2 kV", "--duration", "1 s"]) == 2
    assert one_line_error(capsys).startswith("--voltage: must be a voltage >= 0 kV")
    # a sine below 0 V is refused; by default it swings from 0 V (offset = amplitude)
    assert main(["drive", design, "--waveform", "sine", "--amplitude", "1 kV", "--frequency",
                 "1 Hz", "--offset", "0.5 kV"]) == 2
    assert "the sine would go below 0 kV" in one_line_error(capsys)


def test_relax_above_the_glassy_maximum_is_refused_not_printed_as_nan(design, nothing_computed,
                                                                      capsys):
    # relax --voltage "50 kV" printed NaN rows with an empty status and exited 0
    assert main(["relax", design, "--punch-displacement", "0.5 mm", "--voltage", "50 kV",
                 "--duration", "10 s", "--points", "3"]) == 2
    err = one_line_error(capsys)
    assert err.startswith("relax: no equilibrium at t = 0+ with the punch held 0.5 mm below")
    assert "at 50 kV: 50 kV is above the glassy maximum voltage " in err
    assert re.search(r"glassy maximum voltage [0-9.]+ kV \([0-9.]+ V\); it snaps", err), err
    assert main(["relax", design, "--force", "5 mN", "--voltage", "50 kV", "--duration", "10 s",
                 "--points", "3"]) == 2
    assert "above the glassy maximum voltage" in one_line_error(capsys)
