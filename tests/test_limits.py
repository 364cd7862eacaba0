"""The one table of ranges (:mod:`hcde.limits`): its messages, and the Python API refusing
what the command line refuses, with the same words, before any work."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hcde import Actuator, limits, table1_design
from hcde.analysis.paths import voltage_path
from hcde.errors import ConfigError
from hcde.materials.branches import ViscousBranch
from hcde.time import stepper
from hcde.time.checks import row_status
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import drive
from hcde.time.loads import Ramp, Sine, Table
from hcde.time.reports import creep_report

VISCO = table1_design().with_membranes(branches=(ViscousBranch(20e3, 0.1),))


@pytest.fixture()
def nothing_computed(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("computed although the input is out of range")

    monkeypatch.setattr(stepper, "integrate", refuse)


def test_the_ranges_read_as_words():
    assert limits.RANGES["time_points"].text() == "an integer in [1, 10000]"
    assert limits.RANGES["cycles"].text() == "a number in (0, 10000]"
    assert limits.RANGES["duration"].text() == "a time in [1e-09 s, 1e+09 s]"
    assert limits.RANGES["voltage"].text() == "a voltage >= 0 kV"
    assert limits.RANGES["breakdown_field"].text() == "a field > 0 MV/m"
    assert [row[0] for row in limits.table_rows()] == list(limits.RANGES)


@pytest.mark.parametrize("key, value, message", [
    ("time_points", 100_000_000, "points: must be an integer in [1, 10000], got 100000000"),
    ("time_points", 0, "points: must be an integer in [1, 10000], got 0"),
    ("time_points", 2.5, "points: must be an integer in [1, 10000], got 2.5"),
    ("time_points", True, "points: must be an integer in [1, 10000], got True"),
    ("rtol", math.nan, "points: must be a number in [1e-12, 0.5], got nan"),
    ("cycles", 0.0, "points: must be a number in (0, 10000], got 0.0"),
    ("voltage", -1.0, "points: must be a voltage >= 0 kV, got -0.001 kV (-1 V)"),
    ("voltage", math.inf, "points: must be a voltage >= 0 kV, got inf kV"),
    ("breakdown_field", -5e6, "points: must be a field > 0 MV/m, got -5 MV/m (-5e+06 V/m)"),
    ("duration", -1.0, "points: must be a time in [1e-09 s, 1e+09 s], got -1.0 s"),
])
def test_check_names_the_field_and_its_range(key, value, message):
    with pytest.raises(ConfigError) as info:
        limits.check(key, value, "points")
    assert str(info.value) == message


def test_check_and_parse_give_back_the_value_in_range():
    assert limits.check("time_points", 10_000) == 10_000
    assert limits.check("time_points", 24.0) == 24 and isinstance(limits.check("steps", 8.0), int)
    assert limits.check("cycles", 10_000) == 10_000.0
    assert limits.parse("time_points", " 24 ") == 24
    assert limits.parse("rtol", "1e-3") == 1e-3
    with pytest.raises(ConfigError, match=r"^points: must be an integer in \[1, 10000\], got '1e3'$"):
        limits.parse("time_points", "1e3", "points")
    narrow = limits.Range(1, 1000, integer=True)
    with pytest.raises(ConfigError, match=r"^points: must be an integer in \[1, 1000\], got 2000$"):
        limits.parse("time_points", "2000", "points", within=narrow)


def test_check_times_counts_bounds_and_orders():
    assert limits.check_times([1.0, 2.0]).tolist() == [1.0, 2.0]
    with pytest.raises(ConfigError,
                       match=r"^times \(how many\): must be an integer in \[1, 10000\], got 10001$"):
        limits.check_times(np.linspace(1, 2, 10_001))
    with pytest.raises(ConfigError, match=r"^times \(how many\): .* got 0$"):
        limits.check_times([])
    with pytest.raises(ConfigError, match=r"^times: must be a time in \[1e-09 s, 1e\+09 s\], got 0.0 s$"):
        limits.check_times([0.0, 1.0])
    with pytest.raises(ConfigError, match=r"^times: must increase, got 1 s after 2 s$"):
        limits.check_times([2.0, 1.0])


# --- the API checks what the command line checks, before any work ----------------------------


def test_a_time_run_refuses_too_many_output_times_at_once(nothing_computed):
    va = ViscoelasticActuator(VISCO)
    with pytest.raises(ConfigError,
                       match=r"^times \(how many\): must be an integer in \[1, 10000\], got 100000$"):
        va.creep(1000.0, np.geomspace(1e-3, 1e3, 100_000))
    with pytest.raises(ConfigError, match=r"^rtol: must be a number in \[1e-12, 0.5\], got 0.0$"):
        va.creep(1000.0, [1.0], rtol=0.0)
    with pytest.raises(ConfigError, match=r"^points: must be an integer in \[1, 10000\], got 0$"):
        drive(va, Ramp(1000.0, 2000.0), points=0)
    with pytest.raises(ConfigError, match=r"^steps: must be an integer in \[8, 100000\], got 0$"):
        creep_report(VISCO, 1000.0, [1.0], steps=0)  # 0 was taken as "the default" before


def test_the_internal_variables_kept_are_bounded(nothing_computed):
    # 10000 output times are allowed on the default grid, not on one 100 times finer
    va = ViscoelasticActuator(VISCO, steps=12_000)
    with pytest.raises(ConfigError, match=r"^times: 10000 output times x \d+ internal variables: "
                                          r"must be an integer in \[0, 50000000\], got \d+$"):
        va.creep(1000.0, np.geomspace(1e-3, 1e3, 10_000))


def test_a_cyclic_drive_refuses_more_time_steps_than_the_stepper_takes(nothing_computed):
    va = ViscoelasticActuator(VISCO)
    with pytest.raises(ConfigError, match=r"^time steps \(600 s in steps of at most 0.005 s\): must "
                                          r"be an integer in \[1, 100000\], got 120000$"):
        drive(va, Sine(1000.0, 1.0, 1000.0, 600.0))


def test_paths_and_grids_refuse_counts_out_of_range():
    with pytest.raises(ConfigError, match=r"^points: must be an integer in \[2, 100000\], got 1000000$"):
        voltage_path(Actuator(), points=1_000_000, to=1000.0)
    with pytest.raises(ConfigError, match=r"^steps: must be an integer in \[8, 100000\], got 4$"):
        Actuator(steps=4)


def test_waveforms_take_no_sign():
    with pytest.raises(ConfigError, match=r"^start: must be a voltage >= 0 kV, got -1 kV \(-1000 V\)$"):
        Ramp(100.0, 2000.0, -1000.0)
    with pytest.raises(ConfigError, match=r"^offset: must be >= the amplitude \(1 kV \(1000 V\)\), "
                                          r"got 0 kV"):
        Sine(1000.0, 1.0)
    with pytest.raises(ConfigError, match=r"row 2: voltage: must be a voltage >= 0 kV, got -2 kV "
                                          r"\(-2000 V\)"):
        Table((0.0, 1.0, 2.0), (0.0, -2000.0, 0.0))
    with pytest.raises(ConfigError, match=r"^repeat: must be an integer in \[1, 10000\], got 0$"):
        Table((0.0, 1.0), (0.0, 0.0), repeat=0)
    with pytest.raises(ConfigError, match=r"^voltage: must be a voltage >= 0 kV, got -2 kV \(-2000 V\)$"):
        Actuator().solve(voltage=-2000.0)
    assert Sine(1000.0, 1.0, 1000.0).voltage(0.75) == pytest.approx(0.0, abs=1e-9)


def test_a_row_without_a_value_never_reads_ok_or_blank():
    nan = math.nan
    assert row_status(["ok", "ok", "loss_of_tension"], [1.0, nan, nan]) == \
        ["ok", "snapped", "loss_of_tension"]
    assert row_status([], [1.0, nan], [2.0, 3.0]) == ["", "snapped"]


def test_a_relaxation_without_a_glassy_state_flags_every_row():
    va = ViscoelasticActuator(VISCO)
    over = va.relax(0.5e-3, [1e-3, 1.0], voltage=50e3)  # far above the glassy maximum voltage
    assert over.instantaneous is None and over.snap_through_time == 0.0
    assert over.status == ["snapped", "snapped"] and np.isnan(over.force).all()
    loose = va.relax(0.05e-3, [1e-3, 1.0], voltage=2.9e3)  # the voltage pulls it off the punch
    assert loose.instantaneous is None and loose.status == ["no_contact", "no_contact"]


def test_the_docs_show_the_table_as_it_is():
    page = (Path(__file__).resolve().parents[1] / "docs" / "inputs.md").read_text()
    rows = [line for line in page.splitlines() if line.startswith("| `")]
    assert rows == [f"| `{key}` | {text} | {what} |" for key, text, what in limits.table_rows()]
