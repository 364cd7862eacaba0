"""The time-dependent commands (``hcde creep``, ``relax``, ``drive``, ``snap-map``): their
JSON against the time layer, their files, a status beside every time."""

from __future__ import annotations

import json

import pytest

from tests.designs import TIME_STEPS as STEPS
from tests.designs import TWO_BRANCHES

# --- the command --------------------------------------------------------------------------------


DESIGN = TWO_BRANCHES


def _hcde(capsys, *args):
    from hcde.cli import main

    capsys.readouterr()
    assert main(list(args)) == 0
    return capsys.readouterr().out


@pytest.mark.slow
def test_cli_drive_ramp_and_sine(tmp_path, maxima, capsys):
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    d = json.loads(_hcde(capsys, "drive", str(design), "--waveform", "ramp", "--rate", "1 kV/s",
                         "--json", "--steps", str(STEPS), "--points", "30"))
    vr, vg = maxima
    assert vr < d["snap_through_voltage"] < vg
    assert d["relaxed_max_voltage"] == pytest.approx(vr, rel=1e-9)
    assert d["snap_through_voltage"] == pytest.approx(1000.0 * d["snap_through_time"])
    assert len(d["time"]) == len(d["status"]) == len(d["apical_displacement"]) == 30
    assert d["status"][-1] == "snapped" and d["apical_displacement"][-1] is None
    table = tmp_path / "tri.csv"
    table.write_text("time [s], voltage [kV]\n0, 0\n0.5, 2\n1, 0\n")
    d = json.loads(_hcde(capsys, "drive", str(design), "--waveform", str(table), "--repeat", "2",
                         "--json", "--steps", str(STEPS), "--out", str(tmp_path / "o")))
    assert len(d["cycles"]) == 2 and all(c["dissipation"] > 0 for c in d["cycles"])
    assert all(abs(c["balance_error"]) < 2e-3 for c in d["cycles"])
    assert d["dissipation_per_cycle"] == [c["dissipation"] for c in d["cycles"]]
    for name in ("drive.csv", "drive.png", "hysteresis.csv", "hysteresis.png"):
        assert (tmp_path / "o" / name).stat().st_size > 100
    assert (tmp_path / "o" / "drive.csv").read_text().splitlines()[0].endswith(",status")


@pytest.mark.slow
def test_cli_snap_map(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    d = json.loads(_hcde(capsys, "snap-map", str(design), "--points", "3", "--json", "--steps",
                         str(STEPS), "--out", str(tmp_path / "o")))
    t = d["snap_through_time"]
    assert len(t) == 3 and t[0] > t[1] > t[2] > 0
    assert d["relaxed_max_voltage"] < d["voltage"][0] < d["voltage"][-1] < d["glassy_max_voltage"]
    assert (tmp_path / "o" / "snap_map.png").stat().st_size > 1000


@pytest.mark.slow
def test_cli_relax_force_json(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    d = json.loads(_hcde(capsys, "relax", str(design), "--force", "30 mN", "--times", "1 ms",
                         "10 s", "--json", "--steps", str(STEPS)))
    assert "force" not in d or not isinstance(d["force"], list)
    s = d["apical_displacement"]
    assert len(s) == 2 and 0 < s[0] < s[1]
    assert abs(s[1] / d["relaxed"]["apical_displacement"] - 1) < 1e-4
    assert d["status"] == ["ok", "ok"]


def test_cli_creep_lists_a_status_beside_time(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    d = json.loads(_hcde(capsys, "creep", str(design), "--voltage", "3.2 kV", "--times", "1 ms",
                         "10 s", "--json", "--steps", str(STEPS)))
    assert d["status"] == ["ok", "snapped"] and d["end_cause"] == "snap_through"
    assert d["first_failure"]["kind"] == "snap_through"
    assert d["first_failure"]["time"] == d["snap_through_time"]
    assert d["apical_displacement"][1] is None


def test_cli_creep_json(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text("""
based_on = "table1"
[membrane]
shear_modulus = "13.7 kPa"
[[membrane.branches]]
shear_modulus = "20 kPa"
relaxation_time = "0.1 s"
[fluid]
apex_height = "1.78 mm"
""")
    d = json.loads(_hcde(capsys, "creep", str(design), "--voltage", "2.5 kV", "--times", "1 ms",
                         "1 s", "10 s", "--json", "--steps", str(STEPS), "--out",
                         str(tmp_path / "o")))
    assert d["time"] == [1e-3, 1.0, 10.0]
    for key in ("apical_displacement", "pressure", "max_true_field"):
        assert len(d[key]) == 3 and all(v > 0 for v in d[key])
    assert d["snap_through_time"] is None
    for key in ("instantaneous", "relaxed"):
        assert {"apical_displacement", "pressure", "stable", "max_voltage",
                "first_failure"} <= set(d[key])
    assert d["instantaneous"]["max_voltage"] > d["relaxed"]["max_voltage"]
    assert d["instantaneous"]["apical_displacement"] < d["apical_displacement"][0] * (1 + 1e-9)
    assert abs(d["apical_displacement"][-1] / d["relaxed"]["apical_displacement"] - 1) < 1e-6
    assert (tmp_path / "o" / "creep.csv").read_text().startswith("time [s],")
    assert (tmp_path / "o" / "creep.png").stat().st_size > 1000


def test_cli_relax_json(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text('based_on = "table1"\n[[membrane.branches]]\nshear_modulus = "20 kPa"\n'
                      'relaxation_time = "0.1 s"\n[fluid]\napex_height = "1.78 mm"\n')
    d = json.loads(_hcde(capsys, "relax", str(design), "--punch-displacement", "0.5 mm", "--times",
                         "1 ms", "10 s", "--json", "--steps", str(STEPS)))
    assert d["time"] == [1e-3, 10.0]
    assert d["force"][0] > d["force"][1] > 0
    assert abs(d["force"][1] / d["relaxed"]["force"] - 1) < 1e-6
    assert d["instantaneous"]["force"] > d["force"][0]
    assert len(d["contact_radius"]) == len(d["pressure"]) == 2
