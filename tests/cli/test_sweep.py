"""``hcde sweep``: labelled CSV, the fold reported, punch sweeps to a force."""

import json

import pandas as pd
import pytest

from hcde.cli import main


def run_json(capsys, argv, status=0):
    assert main(argv) == status
    return json.loads(capsys.readouterr().out)


def test_sweep_voltage_writes_labelled_csv(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    assert main(["sweep", "voltage", "--to", "3 kV", "--points", "7", "--out", str(out)]) == 0
    frame = pd.read_csv(out)
    assert len(frame) == 7
    assert frame["voltage [V]"].iloc[-1] == pytest.approx(3000.0)
    assert "voltage / (H sqrt(mu/eps))" in frame.columns
    assert frame["apical_displacement [m]"].is_monotonic_increasing


def test_sweep_through_the_fold_reports_it(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    summary = run_json(capsys, ["sweep", "voltage", "--to", "5 kV", "--points", "12",
                                "--out", str(out), "--json"])
    assert summary["status"] == "beyond_max_voltage"
    assert len(summary["folds"]) == 1
    frame = pd.read_csv(out)
    assert (frame["status"] == "fold").sum() == 1
    # the end of the branch nears the material instability: unstable or undetermined, never stable
    assert str(frame["stable"].iloc[-1]) != "True"


def test_sweep_punch_to_force(tmp_path, capsys):
    out = tmp_path / "punch.csv"
    assert main(["sweep", "punch", "--to", "20 mN", "--points", "5", "--out", str(out)]) == 0
    frame = pd.read_csv(out)
    assert frame["force [N]"].iloc[-1] == pytest.approx(0.02, rel=1e-9)
    assert frame["force [N]"].iloc[0] == 0.0
