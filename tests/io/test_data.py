"""Measured-data files: units in the headers, one-line errors naming line and column, atomic output."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from hcde.errors import ConfigError, DataError
from hcde.io.data import (
    MeasuredData,
    StagedOutputs,
    atomic_write_text,
    data_text,
    parse_data,
    read_data,
    read_measurements,
    write_data,
)
from hcde.io.examples import EXAMPLE_FILES, example_path

# --- reading -----------------------------------------------------------------------------


def test_voltage_stroke_in_kv_and_mm_becomes_si():
    data = parse_data("voltage [kV], stroke [mm]\n0.5, 0.012\n2.5, 0.451\n")
    assert data.kind == "voltage_stroke"
    assert data.columns == ("voltage", "stroke")
    np.testing.assert_allclose(data.voltage, [500.0, 2500.0], rtol=1e-15)
    np.testing.assert_allclose(data.stroke, [1.2e-5, 4.51e-4], rtol=1e-15)
    assert data.force is None
    assert data.units == {"voltage": "kV", "stroke": "mm"}


@pytest.mark.parametrize(
    ("header", "row", "column", "si"),
    [
        ("voltage [V]", "2500", "voltage", 2500.0),
        ("voltage [MV]", "0.0025", "voltage", 2500.0),
        ("stroke [um]", "451", "stroke", 4.51e-4),
        ("stroke [m]", "0.000451", "stroke", 4.51e-4),
        ("stroke [in]", "1", "stroke", 0.0254),
        ("force [N]", "0.0329", "force", 0.0329),
        ("force [gf]", "1", "force", 9.80665e-3),
        ("force [uN]", "32900", "force", 0.0329),
    ],
)
def test_any_unit_of_the_right_kind(header, row, column, si):
    other = {"voltage": ("stroke [mm]", "0.1"), "stroke": ("force [mN]", "3"),
             "force": ("stroke [mm]", "0.1")}[column]
    data = parse_data(f"{header}, {other[0]}\n{row}, {other[1]}\n")
    assert getattr(data, column)[0] == pytest.approx(si, rel=1e-14)


@pytest.mark.parametrize(
    ("header", "kind"),
    [
        ("voltage [kV], stroke [mm]", "voltage_stroke"),
        ("stroke [mm], force [mN]", "stroke_force"),
        ("force [mN], voltage [kV]", "voltage_force"),
        ("voltage [kV], stroke [mm], force [mN]", "joint"),
        ("time [s], Free Stroke [mm], Blocking-Force [mN], sample", "stroke_force"),
    ],
)
def test_the_kind_follows_from_the_columns(header, kind):
    n = len(header.split(","))
    data = parse_data(header + "\n" + ", ".join(["1"] * n) + "\n")
    assert data.kind == kind


def test_comments_and_blank_lines_are_skipped_and_line_numbers_kept(tmp_path):
    path = tmp_path / "bench.csv"
    path.write_text("# actuator 3, 2024-05-01\n\nvoltage [kV], stroke [mm]\n1, 0.05\n\n"
                    "# a note\n2, 0.26\n", encoding="utf-8")
    data = read_data(path)
    assert data.comments == ("actuator 3, 2024-05-01", "a note")
    assert list(data.lines) == [4, 7]
    assert data.source == "bench.csv"


def test_write_then_read_gives_the_same_si_values(tmp_path):
    rng = np.random.default_rng(3)
    data = MeasuredData(voltage=rng.uniform(0, 3e3, 7), stroke=rng.uniform(0, 1e-3, 7),
                        force=rng.uniform(0, 0.1, 7))
    path = tmp_path / "out.csv"
    write_data(path, data, units={"stroke": "um"}, comments=["synthetic"])
    back = read_data(path)
    assert back.units == {"voltage": "kV", "stroke": "um", "force": "mN"}
    for column in ("voltage", "stroke", "force"):
        np.testing.assert_allclose(getattr(back, column), getattr(data, column), rtol=1e-9)
    assert back.comments == ("synthetic",)


def test_take_resamples_rows_with_their_lines():
    data = parse_data("voltage [kV], stroke [mm]\n1, 0.05\n2, 0.26\n3, 0.77\n")
    sub = data.take([2, 0, 2])
    np.testing.assert_allclose(sub.voltage, [3000.0, 1000.0, 3000.0])
    assert list(sub.lines) == [4, 2, 4]


# --- errors: one line, naming the line and the column ------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # missing columns
        ("voltage [kV]\n1\n", ["line 1", "missing stroke, force"]),
        ("volts [kV], strok [mm]\n1, 2\n", ["line 1", "missing voltage, stroke, force",
                                            "'volts [kV]'"]),
        # non-numeric cells
        ("voltage [kV], stroke [mm]\n1, 0.05\n2, O.26\n", ["line 3, column 2 (stroke [mm])",
                                                           "'O.26'"]),
        ("voltage [kV], stroke [mm]\n1, 0.05 mm\n", ["line 2, column 2", "in the header"]),
        ("voltage [kV], stroke [mm]\n1,\n", ["no data rows", "1 row with an empty stroke cell (line 2)"]),
        ("voltage [kV], stroke [mm]\nnan, 0.1\n", ["line 2, column 1", "not a finite number"]),
        # unit mismatches
        ("voltage [kV], stroke [kV]\n1, 2\n", ["line 1, column 2", "unit mismatch",
                                               "expected a length", "a voltage"]),
        ("voltage [mm], stroke [mm]\n1, 2\n", ["line 1, column 1", "expected a voltage"]),
        ("stroke [mm], force [kPa]\n1, 2\n", ["line 1, column 2", "expected a force",
                                              "a pressure"]),
        ("voltage [kV], stroke [parsecs per fortnight]\n1, 2\n", ["line 1, column 2",
                                                                  "unit mismatch"]),
        ("voltage, stroke [mm]\n1, 2\n", ["line 1, column 1", "no unit", "voltage [kV]"]),
        # empty files and shapes
        ("", ["empty file"]),
        ("# only a comment\n\n", ["empty file"]),
        ("voltage [kV], stroke [mm]\n", ["no data rows"]),
        ("voltage [kV], stroke [mm]\n1, 0.05\n2, 0.26, 7\n", ["line 3", "3 cells",
                                                              "2 columns"]),
        ("voltage [kV], stroke [mm], stroke [um]\n1, 2, 3\n", ["line 1, column 3",
                                                               "second stroke column"]),
        ("voltage [kV], stroke [mm]\n1, 0.05\n-2, 0.26\n", ["line 3", "voltage must be >= 0"]),
        # a known column with its unit in a wrong form is an error, not an ignored column
        ("stroke [mm], force (mN)\n1, 2\n", ["line 1, column 2 (force (mN))", "force [mN]"]),
        ("stroke [mm], Force_mN\n1, 2\n", ["line 1, column 2 (Force_mN)", "force column"]),
        ("voltage [kV], stroke [mm], force [mN] peak\n1, 2, 3\n",
         ["line 1, column 3 (force [mN] peak)", "NAME [UNIT]"]),
        ("# note\nvoltage (kV), stroke [mm]\n1, 2\n", ["line 2, column 1", "voltage [kV]"]),
    ],
)
def test_bad_files_get_one_line_naming_line_and_column(text, expected):
    with pytest.raises(DataError) as info:
        parse_data(text, source="bench.csv")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("bench.csv")
    for part in expected:
        assert part in message, message


def test_unknown_columns_that_only_start_like_a_known_name_are_ignored():
    data = parse_data("voltage [kV], force_sensor_temp [C], stroke [mm], forces\n1, 20, 0.1, 3\n")
    assert data.kind == "voltage_stroke" and data.stroke[0] == pytest.approx(1e-4, rel=1e-15)


def test_unreadable_files(tmp_path):
    with pytest.raises(DataError, match="not found"):
        read_data(tmp_path / "missing.csv")
    path = tmp_path / "latin1.csv"
    path.write_bytes("voltage [kV], stroke [\xb5m]\n".encode("latin-1"))
    with pytest.raises(DataError, match="not UTF-8"):
        read_data(path)


def test_data_error_is_a_value_error():
    with pytest.raises(ValueError):
        parse_data("")


# --- nothing written half ------------------------------------------------------------------------


def test_atomic_write_leaves_the_old_file_when_the_rename_fails(tmp_path, monkeypatch):
    path = tmp_path / "experiment.csv"
    path.write_text("old\n")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(path, "new\n")
    monkeypatch.undo()
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["experiment.csv"]


def test_atomic_write_gives_a_normal_file_mode(tmp_path):
    path = tmp_path / "a.csv"
    atomic_write_text(path, "x\n")
    mask = os.umask(0)
    os.umask(mask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~mask)


def test_staged_outputs_appear_together(tmp_path):
    out = tmp_path / "report"
    with StagedOutputs(out) as stage:
        stage.write_text("a.json", "{}\n")
        stage.path("b.csv").write_text("x\n")
        assert not (out / "a.json").exists()  # nothing visible before the end
    assert sorted(p.name for p in out.iterdir()) == ["a.json", "b.csv"]


def test_staged_outputs_write_nothing_on_failure(tmp_path):
    out = tmp_path / "report"
    with pytest.raises(RuntimeError, match="figure failed"), StagedOutputs(out) as stage:
        stage.write_text("fit.json", "{}\n")
        raise RuntimeError("figure failed")
    assert not out.exists()  # created for the report, removed again

    out.mkdir()
    (out / "keep.txt").write_text("mine\n")
    with pytest.raises(RuntimeError), StagedOutputs(out) as stage:
        stage.write_text("fit.json", "{}\n")
        raise RuntimeError("boom")
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_staged_outputs_refuse_a_promised_file_never_written(tmp_path):
    out = tmp_path / "report"
    with pytest.raises(DataError, match="not written: b.png"), StagedOutputs(out) as stage:
        stage.write_text("a.json", "{}\n")
        stage.path("b.png")
    assert list(out.iterdir()) == []


def test_data_text_round_trips_units():
    data = MeasuredData(stroke=np.array([1e-4, 2e-4]), force=np.array([0.01, 0.02]))
    text = data_text(data, units={"force": "N"})
    assert text.splitlines()[0] == "stroke [mm], force [N]"
    np.testing.assert_allclose(parse_data(text).force, data.force, rtol=1e-12)


# --- the example files installed with the package ------------------------------------------------


def test_the_installed_example_files_are_the_repository_examples():
    examples = Path(__file__).resolve().parents[2] / "examples"
    assert set(EXAMPLE_FILES) == {p.name for p in examples.glob("*.csv")}
    for name in EXAMPLE_FILES:
        installed = example_path(name)
        assert installed.read_bytes() == (examples / name).read_bytes(), name
        assert installed.read_text().startswith("# SYNTHETIC DATA"), name
    assert read_measurements(example_path("synthetic_voltage_stroke.csv")).kind == "voltage_stroke"


def test_an_unknown_example_file_is_a_one_line_error():
    with pytest.raises(ConfigError, match="no example file 'bench.csv'; the example files are"):
        example_path("bench.csv")
