"""``hcde bistability`` and ``hcde cycle``: their JSON against the analysis they print,
the files they write."""

import math
from dataclasses import replace

import pytest

from hcde.actuator import Actuator
from hcde.analysis.bifurcation import (
    critical_point,
    pressure_maximum,
    switching_force,
    switching_voltage,
    symmetric_pitchfork,
    voltage_family,
)
from hcde.design import table1_design
from hcde.errors import NoEquilibrium
from hcde.materials import Gent

# --- the command line ---------------------------------------------------------------------------


def _run_json(capsys, argv):
    import json

    from hcde.cli import main

    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_cli_bistability_json_contract(tmp_path, capsys, act):
    out = _run_json(capsys, ["bistability", "--out", str(tmp_path), "--points", "40", "--json"])
    pf = symmetric_pitchfork(act)
    A = act.design.top.length_unit
    assert out["critical_volume_normalized"] == pytest.approx(pf.value, rel=1e-9)
    assert out["critical_volume"] == pytest.approx(pf.value * A**3, rel=1e-9)
    assert out["critical_apex_height_normalized"] == pytest.approx(
        pf.state.normalized("top_apex_height"), rel=1e-9)
    assert out["critical_apex_height"] == pytest.approx(
        out["critical_apex_height_normalized"] * A, rel=1e-12)
    assert out["bistable"] is False and len(out["rest_states"]) == 1
    import pandas as pd

    frame = pd.read_csv(tmp_path / "bistability.csv")
    assert {"total_volume [m^3]", "top_apex_height [m]", "stable"} <= set(frame.columns)
    assert (tmp_path / "bistability.png").stat().st_size > 10_000


def test_cli_bistability_of_an_overfilled_design(tmp_path, capsys, bistable):
    design = tmp_path / "over.toml"
    volume = bistable.design.volume * 1e9  # [mm^3]
    design.write_text(f'name = "over"\nbased_on = "table1"\n[membrane]\nfield_unit = "1.73e7 V/m"\n'
                      f'[fluid]\nvolume = "{volume!r} mm^3"\n')
    out = _run_json(capsys, ["bistability", str(design), "--out", str(tmp_path / "o"),
                             "--points", "30", "--json"])
    assert out["bistable"] is True
    assert [s["stable"] for s in out["rest_states"]] == [True, False, True]
    sw = switching_voltage(bistable)
    assert out["switching_voltage"] == pytest.approx(sw.si, rel=1e-6)
    assert out["switching_force_normalized"] == pytest.approx(switching_force(bistable).value,
                                                              rel=1e-6)


def test_cli_cycle_of_the_snapping_actuator(tmp_path, capsys, snapping):
    design = tmp_path / "snap.toml"
    design.write_text('based_on = "table1"\n[membrane]\nprestretch = 2.0\nmaterial = "gent"\njm = 100\n'
                      'field_unit = "1.73e7 V/m"\n[fluid]\napex_height = "5 mm"\n')
    fam = voltage_family(snapping, snapping.rest(), until="end")
    e_max = fam.folds[0].value
    e_to = 0.5 * (e_max + math.sqrt(fam.curve.x[-1, 3]))  # below the loss of tension
    out = _run_json(capsys, ["cycle", str(design), "--to", str(e_to), "--normalized",
                             "--points", "10", "--out", str(tmp_path), "--json"])
    assert out["status"] == "ok" and out["returned"] is True
    assert [j["phase"] for j in out["jumps"]] == ["up", "down"]
    assert out["jumps"][0]["voltage_normalized"] == pytest.approx(e_max, rel=1e-9)
    import pandas as pd

    frame = pd.read_csv(tmp_path / "cycle.csv")
    assert list(frame["phase"]).count("jump") == 2
    assert frame["voltage [V]"].iloc[0] == 0.0 and frame["voltage [V]"].iloc[-1] == 0.0


@pytest.mark.slow
def test_no_pressure_maximum_means_no_critical_volume(tmp_path, capsys):
    d = table1_design().with_membranes(material=Gent(100.0))
    act = Actuator(d)
    with pytest.raises(NoEquilibrium):
        pressure_maximum(act.pair.top)  # the Gent curve stiffens before it can turn
    design = tmp_path / "gent.toml"
    design.write_text('name = "gent"\nbased_on = "table1"\n[membrane]\nmaterial = "gent"\njm = 100.0\n'
                      '[fluid]\napex_height = "1.78 mm"\n')
    out = _run_json(capsys, ["bistability", str(design), "--out", str(tmp_path / "o"),
                             "--points", "20", "--json"])
    assert out["critical_volume"] is None and out["critical_kind"] is None
    assert "does not lose stability" in out["critical_message"]
    assert out["bistable"] is False and len(out["rest_states"]) == 1


@pytest.mark.slow
def test_critical_point_of_an_overfilled_dissimilar_design_ignores_its_rest(tmp_path, capsys):
    d = table1_design()
    d = replace(d, bottom=replace(d.bottom, shear_modulus=1.02 * d.bottom.shear_modulus))
    small = critical_point(Actuator(d))
    over = replace(d, apex_height=None, volume=300.0 * d.top.volume_unit)
    from hcde.io.config import dump_design

    design = tmp_path / "over.toml"
    design.write_text(dump_design(over))
    out = _run_json(capsys, ["bistability", str(design), "--out", str(tmp_path / "o"),
                             "--points", "20", "--no-switching", "--json"])
    assert out["critical_volume_normalized"] == pytest.approx(small.value, rel=1e-9)
    assert out["volume_normalized"] == pytest.approx(300.0, rel=1e-12)
    built = replace(d, apex_height=out["critical_apex_height"])
    assert Actuator(built).total_volume == pytest.approx(small.value, rel=1e-8)
    assert out["critical_fold_top_apex_height_normalized"] == pytest.approx(
        small.state.normalized("top_apex_height"), rel=1e-9)
