"""``hcde survey`` and ``hcde optimize``: the example survey run and resumed, one-line
errors, a bad output directory."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from hcde.cli import main
from hcde.io.config import load_design
from hcde.surveys.results import load_results

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "survey.toml"


# --- command line ----------------------------------------------------------------------------


@pytest.mark.slow
def test_cli_survey_runs_the_example_and_resumes(tmp_path, capsys):
    out = tmp_path / "example"
    assert main(["survey", str(EXAMPLE), "--out", str(out), "--workers", "1", "--plot"]) == 0
    ds = load_results(out)
    assert set(ds.dims) == {"prestretch", "apex_height"}
    for name in ("free_stroke", "max_voltage", "max_voltage_stroke", "blocking_force",
                 "rest_pressure", "peak_true_field", "min_tension"):
        assert name in ds and (out / f"{name}.png").stat().st_size > 1000
    assert (ds["status"] == "ok").all()
    # at 2.5 kV below every design's maximum voltage: the stroke is below the fold's
    assert (ds["free_stroke"] < ds["max_voltage_stroke"]).all()
    assert (ds["max_voltage"] > 2500.0).all()
    capsys.readouterr()
    assert main(["survey", str(EXAMPLE), "--out", str(out), "--workers", "1", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["resumed"] == 9 and summary["computed"] == 0 and summary["complete"]


@pytest.mark.slow
def test_cli_optimize_the_example(tmp_path, capsys):
    out = tmp_path / "opt"
    argv = ["optimize", str(EXAMPLE), "--out", str(out), "--workers", "1", "--starts", "1",
            "--maxiter", "25", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["best"]["feasible"]
    assert data["best"]["objective"] >= data["survey_best"]["objective"]
    assert data["problem"]["max_voltage"] == 3000.0
    # optimum.toml rounds to 12 significant digits: the same design within 1e-10
    assert load_design(out / "optimum.toml").apex_height == pytest.approx(
        data["best"]["parameters"]["apex_height"], rel=1e-10)
    # the text: kV, and each parameter in its text unit (mm), as every command's text
    assert main(argv[:-1]) == 0
    text = capsys.readouterr().out
    assert text.startswith("optimum of free_stroke at 2.5 kV: ")
    height = data["best"]["parameters"]["apex_height"]
    assert re.search(r"^  apex_height = (\d+\.\d+) mm$", text, re.M), text
    assert float(re.search(r"apex_height = ([\d.]+) mm", text).group(1)) == pytest.approx(
        height * 1e3, rel=1e-5)


@pytest.mark.parametrize(("content", "words"), [
    ("[parameters]\nprestrech = { from = 3, to = 4, points = 2 }\n[metrics]\nrest_pressure = {}",
     ["prestrech"]),
    ("[metrics]\nfree_stroke = { voltage = '3' }", ["voltage", "unit"]),
])
def test_cli_errors_exit_2_with_one_line(tmp_path, capsys, content, words):
    path = tmp_path / "bad.toml"
    path.write_text(content)
    assert main(["survey", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1
    for word in words:
        assert word in err
    assert main(["survey", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["optimize", str(EXAMPLE), "--out", str(tmp_path / "o2"), "--voltage", "4 kV",
                 "--max-voltage", "3 kV"]) == 2
    assert "exceeds" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["file", "below_a_file"])
def test_a_bad_out_directory_is_one_line(tmp_path, capsys, kind):
    path = tmp_path / "small.toml"
    path.write_text("[metrics]\nrest_pressure = {}\n")
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = afile if kind == "file" else afile / "sub"
    assert main(["survey", str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1 and str(out) in err
    assert afile.read_text() == "x"
    assert main(["optimize", str(EXAMPLE), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1
