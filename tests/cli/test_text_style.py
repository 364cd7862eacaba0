"""One style in every command's text output: mm for lengths, kV, mN, µm and µJ (never
"um" or "uJ"), a unit in every header; the JSON stays in SI with its normalised twins."""

from __future__ import annotations

import json
import re

import pytest

from hcde import table1_design
from hcde.cli import main
from tests.designs import ONE_BRANCH

#: a number followed by an SI unit that the text output shows in mm, kV, mN, µJ instead
SI_IN_TEXT = re.compile(r"\d (V|m|N|J|kg|m/V|N/m|N/V)(?![\w/^])|\bu[mJ]\b")

VISCO = ONE_BRANCH


def text_of(capsys, *argv) -> str:
    capsys.readouterr()
    assert main(list(argv)) == 0, argv
    captured = capsys.readouterr()
    return captured.out + captured.err


@pytest.fixture
def visco(tmp_path):
    path = tmp_path / "visco.toml"
    path.write_text(VISCO)
    return str(path)


@pytest.mark.slow
def test_the_quick_commands_print_mm_kv_mn(capsys, tmp_path):
    runs = [
        ["solve", "--voltage", "2.5 kV"],
        ["solve", "--force", "10 mN"],
        ["sweep", "voltage", "--to", "3.2 kV", "--points", "8"],
        ["cycle", "--to", "2 kV", "--points", "6", "--out", str(tmp_path / "cycle")],
        ["experiment", "--voltages", "1kV,2kV", "--loaded", "--points", "5"],
        ["frequency-response", "--bias", "2 kV", "--frequencies", "1", "100"],
    ]
    for argv in runs:
        text = text_of(capsys, *argv)
        assert not SI_IN_TEXT.search(text), (argv, SI_IN_TEXT.search(text).group(0), text)
    assert "voltage [kV]" in text_of(capsys, "experiment", "--voltages", "1kV,2kV")
    response = text_of(capsys, "frequency-response", "--bias", "2 kV", "--frequencies", "1")
    assert re.search(r"static_gain +0\.3\d+ mm/kV", response)  # 3.04e-7 m/V
    assert re.search(r"stiffness +\d+\.\d+ mN/mm", response)


def test_the_time_commands_print_kv_and_mm(capsys, visco):
    texts = [
        text_of(capsys, "creep", visco, "--voltage", "2 kV", "--times", "0.01 s", "0.1 s",
                "--steps", "40"),
        text_of(capsys, "relax", visco, "--punch-displacement", "0.5 mm", "--times", "0.1 s",
                "--steps", "40"),
        text_of(capsys, "drive", visco, "--waveform", "sine", "--amplitude", "0.5 kV",
                "--offset", "1 kV", "--frequency", "5 Hz", "--cycles", "1", "--points", "10",
                "--steps", "40"),
    ]
    for text in texts:
        assert not SI_IN_TEXT.search(text), (SI_IN_TEXT.search(text).group(0), text)
    creep, _, drive = texts
    assert "step voltage 2 kV held" in creep
    # every number of the waveform's header has its unit
    assert ("waveform: amplitude 0.5 kV, offset 1 kV, frequency 5 Hz, cycles 1, phase 0 deg "
            "(sine)") in drive
    assert re.search(r"dissipated [\d.e-]+ µJ", drive) and "voltage [kV]" in drive


def test_design_notes_write_micrometres_with_the_micro_sign(capsys, visco):
    text = text_of(capsys, "solve", visco, "--voltage", "1 kV")
    assert "thickness = 60.6 µm" in text and " um" not in text


def test_frequency_response_json_has_the_normalized_twins(capsys, json_style_problems):
    out = json.loads(text_of(capsys, "frequency-response", "--bias", "2 kV", "--frequencies",
                             "1", "50", "--json"))
    assert json_style_problems(out) == []
    d = table1_design()
    gain_unit = d.top.length_unit / d.bottom.voltage_unit
    assert out["bias_normalized"] == pytest.approx(2000.0 / d.bottom.voltage_unit, rel=1e-12)
    assert out["static_gain_normalized"] == pytest.approx(out["static_gain"] / gain_unit,
                                                          rel=1e-12)
    assert out["stroke_gain_normalized"] == pytest.approx(
        [g / gain_unit for g in out["stroke_gain"]], rel=1e-12)
    assert out["stiffness_normalized"] == pytest.approx(
        out["stiffness"] * d.top.length_unit / d.top.force_unit, rel=1e-12)
    assert out["drive_normalized"] == pytest.approx(
        out["drive"] * d.bottom.voltage_unit / d.top.force_unit, rel=1e-12)
