"""``hcde experiment``: the table and the figure of the bench protocol, its JSON, one-line
refusals of bad voltage lists."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from hcde import Actuator, table1_design
from hcde.protocols.bench import (
    blocking_force,
    free_stroke,
)

# --- the command line ----------------------------------------------------------------------


def test_cli_experiment_writes_the_table_and_the_figure(tmp_path, capsys):
    from hcde.cli import main

    out = tmp_path / "exp"
    assert main(["experiment", "--voltages", "1kV,2000V,4kV", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "4 kV: beyond_max_voltage" in captured.err
    assert sorted(p.name for p in out.iterdir()) == ["experiment.csv", "experiment.png"]
    frame = pd.read_csv(out / "experiment.csv")
    assert list(frame["status"]) == ["ok", "ok", "beyond_max_voltage"]
    act = Actuator(table1_design())
    np.testing.assert_allclose(frame["stroke [m]"][:2], free_stroke(act, [1e3, 2e3]), rtol=1e-9)
    assert (out / "experiment.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_experiment_json_with_a_force_design(tmp_path, capsys):
    from hcde.cli import main
    from hcde.io.config import dump_design

    path = tmp_path / "force.toml"
    path.write_text(dump_design(table1_design(shear_modulus=15e3)), encoding="utf-8")
    assert main(["experiment", "--voltages", "0:2kV:3", "--force-design", str(path),
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    rows = report["rows"]
    assert [r["voltage"] for r in rows] == [0.0, 1000.0, 2000.0]
    unit = table1_design().bottom.voltage_unit
    assert rows[1]["voltage_normalized"] == pytest.approx(1000.0 / unit, rel=1e-12)
    act = Actuator(table1_design())
    strokes = free_stroke(act, [1e3, 2e3])
    forces = blocking_force(Actuator(table1_design(shear_modulus=15e3)), strokes)
    np.testing.assert_allclose([r["blocking_force"] for r in rows[1:]], forces, rtol=1e-9)


@pytest.mark.parametrize("voltages", ["", "1kV,,2kV", "1, 2", "0:3kV:x", "1kV:3kV", "3 mm"])
def test_cli_experiment_bad_voltages_are_one_line(voltages, tmp_path, capsys):
    from hcde.cli import main

    out = tmp_path / "exp"
    assert main(["experiment", "--voltages", voltages, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hcde: error: --voltages")
    assert not out.exists()
