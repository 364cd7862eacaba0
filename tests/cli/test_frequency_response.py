"""``hcde frequency-response``: the JSON contract, the files in --out, one-line errors."""

import json

import numpy as np
import pytest

from hcde.cli import main

CONTRACT = ("frequency", "stroke_gain", "phase", "static_gain", "glassy_gain",
            "resonance_frequency", "bandwidth_3db")


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_json_contract(capsys):
    out = run_json(capsys, ["frequency-response", "--bias", "2.5 kV", "--frequencies", "0.01",
                            "50", "1 kHz", "--json"])
    for key in CONTRACT + ("quality_factor", "effective_mass", "stiffness", "messages"):
        assert key in out
    assert out["frequency"] == [0.01, 50.0, 1000.0]
    assert len(out["stroke_gain"]) == len(out["phase"]) == 3
    assert out["stroke_gain"][0] == pytest.approx(out["static_gain"], rel=1e-6)
    assert out["static_gain"] == pytest.approx(out["static_gain_fd"], rel=1e-6)
    assert out["phase"][2] < -90.0 < out["phase"][1] < 0.0
    assert out["resonance_frequency"] > 50.0 and out["bandwidth_3db"] > out["resonance_frequency"]
    assert out["glassy_gain"] == out["static_gain"]


def test_grid_files_and_no_inertia(capsys, tmp_path):
    out = run_json(capsys, ["frequency-response", "--bias", "2 kV", "--from", "1", "--to", "1e3",
                            "--points", "20", "--membrane-density", "0", "--fluid-density",
                            "0 kg/m^3", "--json", "--out", str(tmp_path)])
    assert len(out["frequency"]) == 20
    np.testing.assert_allclose(out["stroke_gain"], out["static_gain"], rtol=1e-12)
    assert out["resonance_frequency"] is None and out["bandwidth_3db"] is None
    assert (tmp_path / "frequency_response.png").stat().st_size > 0
    table = np.loadtxt(tmp_path / "frequency_response.csv", delimiter=",", skiprows=1)
    assert table.shape == (20, 5)


def test_viscoelastic_set_replaces_the_designs_branches(capsys):
    out = run_json(capsys, ["frequency-response", "--bias", "2.5 kV", "--frequencies", "1",
                            "--viscoelastic", "hossain2012", "--json"])
    assert out["glassy_gain"] < out["stroke_gain"][0] < out["static_gain"]
    assert out["branches"]["source"] == "--viscoelastic hossain2012"
    assert [b["relaxation_time"] for b in out["branches"]["bottom"]] == [0.82, 10.7, 500.0]
    assert out["relaxation_times"] == [0.82, 10.7, 500.0]
    # the built-in Table 1 design has none: the note says what the set replaced
    assert "in place of the design's (top: none; bottom: none)" in out["messages"][0]


@pytest.mark.parametrize("argv", [
    ["frequency-response", "--bias", "2 kV"],
    ["frequency-response", "--bias", "2 kV", "--frequencies", "1", "--from", "1", "--to", "2"],
    ["frequency-response", "--bias", "2 kV", "--frequencies", "1", "--fluid-density", "1 m"],
    ["frequency-response", "--bias", "9 kV", "--frequencies", "1"],
])
def test_errors_are_one_line_exit_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hcde: error:") and "\n" not in err
