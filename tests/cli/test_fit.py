"""``hcde fit``: the design by position, the data that ``hcde experiment`` writes, the
options of time series refused for bench data. (The report of a fit is tested with the fit,
in tests/fitting/.)"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hcde import Actuator, table1_design
from hcde.cli import main
from hcde.io.data import read_data

# --- fit reads what experiment writes ------------------------------------------------------


@pytest.mark.slow
def test_fit_reads_the_csv_of_experiment_and_counts_the_failed_rows(tmp_path, capsys):
    vmax = Actuator().max_voltage().state.voltage
    voltages = ",".join(f"{v:.6g}V" for v in (500, 1000, 1500, 2000, 2500, 1.2 * vmax, 1.3 * vmax))
    assert main(["experiment", "--voltages", voltages, "--out", str(tmp_path / "bench")]) == 0
    capsys.readouterr()
    data = read_data(tmp_path / "bench" / "experiment.csv")
    assert data.kind == "joint" and len(data) == 5
    assert data.skipped == ((7, "status beyond_max_voltage"), (8, "status beyond_max_voltage"))
    assert main(["fit", str(tmp_path / "bench" / "experiment.csv"), "--fit", "shear_modulus",
                 "--out", str(tmp_path / "fit"), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["status"] == "ok" and printed["skipped_rows"] == 2
    assert printed["skipped"] == [{"line": 7, "reason": "status beyond_max_voltage"},
                                  {"line": 8, "reason": "status beyond_max_voltage"}]
    assert printed["shear_modulus"] == pytest.approx(table1_design().top.shear_modulus,
                                                     rel=1e-6)
    report = json.loads((tmp_path / "fit" / "fit.json").read_text())
    assert report["data"]["skipped_rows"] == 2
    assert main(["fit", str(tmp_path / "bench" / "experiment.csv"), "--fit", "shear_modulus",
                 "--out", str(tmp_path / "fit")]) == 0
    assert "skipped 2 rows: 2 rows with status beyond_max_voltage (lines 7, 8)" in \
        capsys.readouterr().out


ROOT = Path(__file__).resolve().parents[2]


def _fit(args, tmp_path, name):
    out = tmp_path / name
    code = main(["fit", *args, "--fit", "shear_modulus", "--out", str(out)])
    return code, (json.loads((out / "fit.json").read_text()) if code == 0 else None)


@pytest.mark.slow
def test_fit_takes_the_design_by_position_and_keeps_the_option(tmp_path, capsys):
    from hcde import table1_design
    from hcde.io import dump_design

    design = tmp_path / "stiff.toml"
    design.write_text(dump_design(table1_design(shear_modulus=15e3)))
    data = str(ROOT / "examples" / "synthetic_stroke_force.csv")
    code, by_position = _fit([str(design), data], tmp_path, "a")
    assert code == 0
    assert "deprecated" not in capsys.readouterr().err
    code, by_option = _fit(["--design", str(design), data], tmp_path, "b")
    assert code == 0
    assert "fit --design is deprecated" in capsys.readouterr().err
    assert by_position["parameters"] == by_option["parameters"]
    assert by_position["parameters"]["shear_modulus"] == pytest.approx(15e3, rel=0.02)
    # the data alone: Table 1 as the design, as before
    code, default = _fit([data], tmp_path, "c")
    assert code == 0 and default["parameters"]["shear_modulus_initial"] == pytest.approx(12454.86, rel=1e-6)
    assert by_position["parameters"]["shear_modulus_initial"] == 15e3
    # the design twice is refused in one line
    assert main(["fit", str(design), data, "--design", str(design), "--fit", "shear_modulus",
                 "--out", str(tmp_path / "d")]) == 2
    assert "give the design once" in capsys.readouterr().err


def test_cli_time_options_are_refused_for_bench_data_and_creep_needs_a_voltage(tmp_path, capsys):
    bench = tmp_path / "bench.csv"
    bench.write_text("voltage [kV], stroke [mm]\n1, 0.05\n2, 0.2\n", encoding="utf-8")
    assert main(["fit", str(bench), "--fit", "shear_modulus", "--branches", "2",
                 "--out", str(tmp_path / "o")]) == 2
    assert "--branches: for time series" in capsys.readouterr().err
    creep = tmp_path / "creep.csv"
    creep.write_text("time [s], stroke [mm]\n0.1, 0.4\n1, 0.45\n10, 0.5\n", encoding="utf-8")
    assert main(["fit", str(creep), "--branches", "1", "--out", str(tmp_path / "o")]) == 2
    assert "need the held step voltage" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
