"""The time commands' JSON (``creep``, ``relax`` both ways, ``drive`` quasi-static and
``--dynamic``, ``snap-map``) carry ``_normalized`` twins by the convention of ``hcde solve
--json``: every SI key with a dimension has its twin, and the twin is the SI value over the
design's unit of that key (voltages H sqrt(mu/eps), lengths A, pressure mu H / A, force
mu A H, field sqrt(mu/eps), energies mu A^2 H); times and rates have none."""

from __future__ import annotations

import json
import math

import pytest

from hcde.cli import main
from hcde.io.config import load_design
from hcde.io.timejson import TIME_NORMALIZED_UNITS
from hcde.results import unit_scales
from tests.designs import TWO_BRANCHES

STEPS = "40"

DESIGN = TWO_BRANCHES

#: the runs, each as short as still reaches every key of its JSON
RUNS = {
    "creep": ["creep", "--voltage", "2 kV", "--duration", "2 s", "--points", "3"],
    "relax": ["relax", "--punch-displacement", "0.5 mm", "--duration", "2 s", "--points", "3"],
    "relax_force": ["relax", "--force", "5 mN", "--voltage", "1 kV", "--duration", "2 s",
                    "--points", "3"],
    "drive_sine": ["drive", "--waveform", "sine", "--amplitude", "1 kV", "--frequency", "1 Hz",
                   "--cycles", "1", "--points", "5", "--steps-per-cycle", "8"],
    "drive_ramp": ["drive", "--waveform", "ramp", "--rate", "2 kV/s", "--points", "4"],
    "drive_dynamic": ["drive", "--waveform", "step", "--to", "1 kV", "--duration", "2 ms",
                      "--dynamic", "--points", "4"],
    "snap_map": ["snap-map", "--points", "1", "--duration", "1 s"],
}

#: the SI keys with a dimension each run must twin, at its top level (nested ones are found)
EXPECTED = {
    "creep": {"voltage", "apical_displacement", "pressure", "max_true_field",
              "top_apex_height", "rest_top_apex_height"},
    "relax": {"voltage", "punch_displacement", "punch_height", "force", "contact_radius",
              "pressure"},
    "relax_force": {"voltage", "force", "apical_displacement", "contact_radius", "pressure"},
    "drive_sine": {"voltage", "apical_displacement", "pressure", "max_true_field",
                   "relaxed_max_voltage", "glassy_max_voltage", "dissipation_per_cycle"},
    "drive_ramp": {"voltage", "snap_through_voltage", "relaxed_max_voltage"},
    "drive_dynamic": {"voltage", "membrane_voltage", "apical_displacement",
                      "static_displacement", "peak_stroke", "static_stroke", "pressure"},
    "snap_map": {"voltage", "relaxed_max_voltage", "glassy_max_voltage"},
}


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("time_json") / "d.toml"
    path.write_text(DESIGN)
    return path


@pytest.fixture(scope="module")
def units(design_file):
    """key -> its unit [SI per normalised], computed here from the design, not the table."""
    d = load_design(design_file)
    scales = unit_scales(d)
    voltage, length = scales["voltage"], scales["apical_displacement"]
    energy = d.top.shear_modulus * d.top.length_unit**2 * d.top.undeformed_thickness
    out = {k: voltage for k in ("voltage", "membrane_voltage", "amplitude", "offset", "to",
                                "start", "snap_through_voltage", "relaxed_max_voltage",
                                "glassy_max_voltage")}
    out |= {k: length for k in ("apical_displacement", "static_displacement",
                                "top_apex_height", "rest_top_apex_height", "punch_displacement",
                                "punch_height", "contact_radius", "peak_stroke",
                                "static_stroke")}
    out |= {"pressure": scales["pressure"], "force": scales["force"],
            "max_true_field": scales["max_true_field"]}
    out |= {k: energy for k in ("electrical_work", "stored_energy_change", "dissipation",
                                "min_step_dissipation", "dissipation_per_cycle", "source_work",
                                "kinetic", "stored_change", "dissipated_fluid",
                                "dissipated_branches", "dissipated_resistor",
                                "source_jump_loss")}
    return out


@pytest.fixture(scope="module")
def printed(design_file):
    import contextlib
    import io

    out = {}
    for name, argv in RUNS.items():
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(io.StringIO()):
            code = main([argv[0], str(design_file), *argv[1:], "--json", "--steps", STEPS,
                         "--no-progress"])
        assert code == 0, name
        out[name] = json.loads(buffer.getvalue())
    return out


def _tables(obj, path=""):
    """(path, table) of every JSON object in ``obj``, itself included."""
    if isinstance(obj, dict):
        yield path, obj
        for key, value in obj.items():
            yield from _tables(value, f"{path}.{key}")
    elif isinstance(obj, list):
        for i, value in enumerate(obj):
            yield from _tables(value, f"{path}[{i}]")


def _same(twin, si, unit):
    if isinstance(si, list):
        return isinstance(twin, list) and len(twin) == len(si) and all(
            _same(t, s, unit) for t, s in zip(twin, si))
    if si is None or (isinstance(si, float) and not math.isfinite(si)):
        return twin is None
    return twin == pytest.approx(si / unit, rel=1e-12, abs=0.0)


def test_the_table_gives_the_units_computed_from_the_design(design_file, units):
    d = load_design(design_file)
    assert set(TIME_NORMALIZED_UNITS) == set(units)
    for key, unit in units.items():
        assert TIME_NORMALIZED_UNITS[key](d) == pytest.approx(unit, rel=1e-14), key


@pytest.mark.parametrize("name", list(RUNS))
def test_every_dimensional_key_has_its_twin_equal_to_si_over_its_unit(name, printed, units,
                                                                      json_style_problems):
    out = printed[name]
    assert EXPECTED[name] <= set(out), (name, EXPECTED[name] - set(out))
    checked = 0
    for path, table in _tables(out):
        for key, value in table.items():
            if key not in units:
                continue
            assert key + "_normalized" in table, f"{name}{path}.{key} has no twin"
            assert _same(table[key + "_normalized"], value, units[key]), f"{name}{path}.{key}"
            checked += 1
    assert checked >= len(EXPECTED[name])
    # a failure record keeps the form of hcde.analysis.failure (its value and limit in the
    # unit it names, its place as R_normalized), as in every other command's JSON
    assert json_style_problems({k: v for k, v in out.items() if k != "first_failure"}) == []
    # times, rates and frequencies stay without a twin: the normalisation has no time scale
    for _, table in _tables(out):
        assert not {"time_normalized", "rate_normalized", "frequency_normalized",
                    "duration_normalized"} & set(table)


def test_a_twin_reads_as_the_state_reports_of_the_same_voltage(printed):
    creep = printed["creep"]
    assert creep["voltage_normalized"] == creep["instantaneous"]["voltage_normalized"]
    assert creep["relaxed"]["voltage_normalized"] == creep["voltage_normalized"]
    sine = printed["drive_sine"]
    assert sine["waveform"]["amplitude_normalized"] == pytest.approx(
        1000.0 / (sine["voltage"][0] / sine["voltage_normalized"][0]), rel=1e-12)
    cycle = sine["cycles"][0]
    assert cycle["dissipation_normalized"] == sine["dissipation_per_cycle_normalized"][0]
    dynamic = printed["drive_dynamic"]
    assert dynamic["energy"]["source_work_normalized"] > 0
    assert dynamic["model"]["voltage_normalized"] == dynamic["waveform"]["to_normalized"]
