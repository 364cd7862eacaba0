"""Fitting viscous branches to time series: recovery, intervals, time windows, data, the CLI.

Speed: the synthetic data are made once per module with the adaptive stepper at
rtol = 1e-7 (an integration independent of the fit's fixed time grid); the fits
use few points (8 to 24) and the default grid of 10 nodes per decade, whose error
(< 2.5e-7 m, test_the_fixed_grid_model_converges_to_the_adaptive_reference) is a
quarter of the 1 um noise. The force-relaxation fit uses the adaptive stepper at
rtol = 1e-5 instead of the default 1e-6 (a force error ~1e-8 N, against a noise of
20 uN); it still takes ~20 s (a punched step costs ~5 times a free one) and is
marked slow.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hcde import table1_design
from hcde.cli import main
from hcde.errors import ConfigError, DataError, SolverError
from hcde.fitting.time import (
    TimeLoad,
    choose_branches,
    creep_grid,
    model_values,
    time_fit,
)
from hcde.io.config import load_design
from hcde.io.data import (
    MeasuredData,
    TimeSeriesData,
    parse_time_series,
    read_measurements,
)
from hcde.time import parameter_set
from hcde.time.creep import ViscoelasticActuator

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HOSSAIN = parameter_set("hossain2012").branches  #: (56.4 kPa, 0.82 s), (31.5 kPa, 10.7 s), (19.8 kPa, 500 s)
VOLTAGE = 2.6e3  #: [V], below the relaxed maximum voltage (3.05 kV) of Table 1
NOISE = 1e-6  #: [m]


def _design(*branches):
    return table1_design().with_membranes(branches=tuple(branches))


def _creep(design, times, *, seed, noise=NOISE):
    stroke = ViscoelasticActuator(design).creep(VOLTAGE, times, rtol=1e-7,
                                                limits=False).apical_displacement
    noisy = stroke + np.random.default_rng(seed).normal(0.0, noise, stroke.size)
    return TimeSeriesData(time=np.asarray(times, float), stroke=noisy, voltage=VOLTAGE), stroke


def _inside(result, name, truth):
    lo, hi = result.ci95[name]
    return lo < truth < hi


# --- the model on a grid fixed by the data -----------------------------------------------------


def test_the_creep_grid_holds_every_time_and_grows_gently():
    times = np.array([0.05, 0.051, 0.3, 2.0, 2.0001, 150.0])
    grid = creep_grid(times, per_decade=10)
    assert np.all(np.isin(times, grid))
    assert grid[0] == pytest.approx(0.05e-2, rel=1e-12)  # two decades before the first time
    steps = np.diff(np.concatenate([[0.0], grid]))
    assert np.max(steps[1:] / steps[:-1]) <= 2.0 * (1 + 1e-12)  # BDF2 zero-stability
    assert np.max(steps[1:] / grid[:-1]) <= 10 ** 0.1 - 1 + 1e-12  # <= 1/10 decade
    # the grid is the data's, not the parameters': the same times give the same nodes
    np.testing.assert_array_equal(grid, creep_grid(times[::-1], per_decade=10))


@pytest.mark.slow
def test_the_fixed_grid_model_converges_to_the_adaptive_reference():
    design = _design(*HOSSAIN[:2])
    times = np.geomspace(0.05, 200.0, 24)
    ref = ViscoelasticActuator(design).creep(VOLTAGE, times, rtol=1e-7,
                                             limits=False).apical_displacement
    load = TimeLoad("creep", VOLTAGE)
    err = {k: float(np.max(np.abs(model_values(design, times, load, per_decade=k)[0] - ref)))
           for k in (10, 20)}
    assert err[10] < 2.5e-7  # a quarter of the noise of the synthetic data
    assert err[10] / err[20] > 2.5  # second order: 4 for a halved step


# --- recovery and intervals ----------------------------------------------------------------------


@pytest.mark.slow
def test_two_hossain_branches_are_recovered_within_their_intervals(tmp_path, capsys):
    """The example file through ``hcde fit``: two branches from spread starting values."""
    spec = importlib.util.spec_from_file_location("make_synthetic_creep",
                                                  EXAMPLES / "make_synthetic_creep.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # the shipped file is what the script writes
    made = module.make(tmp_path / "made")
    assert made.read_text() == (EXAMPLES / "synthetic_creep.csv").read_text()
    out = tmp_path / "fit"
    assert main(["fit", str(EXAMPLES / "synthetic_creep.csv"), "--branches", "2",
                 "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["status"] == "ok" and printed["kind"] == "creep"
    mu = table1_design().top.shear_modulus
    for i, b in enumerate(module.BRANCHES, start=1):
        for what, truth in (("shear_modulus", b.shear_modulus),
                            ("relaxation_time", b.relaxation_time)):
            lo, hi = printed[f"branch_{i}.{what}_ci95"]
            assert lo < truth < hi, (i, what, lo, truth, hi)
            assert hi / lo < 1.5  # determined to better than +-20 %
        G = printed[f"branch_{i}.shear_modulus"]
        assert printed[f"branch_{i}.shear_modulus_normalized"] == pytest.approx(G / mu, rel=1e-12)
    assert printed["time_window"] == [0.05, 200.0]
    assert 0.5 * NOISE < printed["rms_residual"] < 1.5 * NOISE
    assert sorted(p.name for p in out.iterdir()) == ["fit.json", "fit.png",
                                                     "fitted_design.toml", "residuals.csv"]
    fitted = load_design(out / "fitted_design.toml")
    assert [b.relaxation_time for b in fitted.top.branches] == pytest.approx(
        [printed["branch_1.relaxation_time"], printed["branch_2.relaxation_time"]], rel=1e-12)
    report = json.loads((out / "fit.json").read_text())
    assert report["units"]["branch_1.relaxation_time"] == "s"
    assert report["units"]["branch_1.shear_modulus"] == "Pa"
    assert report["data"]["voltage"] == pytest.approx(VOLTAGE, rel=1e-12)


@pytest.fixture(scope="module")
def one_branch_fits():
    """One hossain2012 branch (56.4 kPa, 0.82 s) from 8 and from 32 points over 0.05-20 s."""
    design = _design(HOSSAIN[0])
    out = {}
    for n in (8, 32):
        data, _ = _creep(design, np.geomspace(0.05, 20.0, n), seed=4)
        out[n] = time_fit(data, table1_design(), branches=1, throw=False,
                          bootstrap=8 if n == 32 else 0, seed=1)
    return out


@pytest.mark.slow
def test_one_branch_is_recovered_and_its_intervals_shrink_with_more_data(one_branch_fits):
    b = HOSSAIN[0]
    for result in one_branch_fits.values():
        assert result.status == "ok", result.message
        assert _inside(result, "branch_1.shear_modulus", b.shear_modulus)
        assert _inside(result, "branch_1.relaxation_time", b.relaxation_time)
    for name in ("branch_1.shear_modulus", "branch_1.relaxation_time"):
        width = {n: math.log(r.ci95[name][1] / r.ci95[name][0])
                 for n, r in one_branch_fits.items()}
        # four times the points: about half the width (8 -> 32 points measured: 0.45)
        assert width[32] < 0.6 * width[8], (name, width)


@pytest.mark.slow
def test_the_bootstrap_interval_brackets_the_estimate_like_the_jacobian_one(one_branch_fits):
    result = one_branch_fits[32]
    assert result.bootstrap_values.shape == (8, 2)
    assert "bootstrap: 8 of 8 refits" in result.message
    for name in result.names:
        lo, hi = result.ci95_bootstrap[name]
        jlo, jhi = result.ci95[name]
        assert lo < result.values[name] < hi
        assert 0.2 < math.log(hi / lo) / math.log(jhi / jlo) < 3.0


@pytest.mark.slow
def test_a_branch_beyond_the_time_window_is_reported_not_identifiable():
    """Branches 1 and 3 of hossain2012, data up to 20 s: tau_3 = 500 s cannot be found."""
    data, _ = _creep(_design(HOSSAIN[0], HOSSAIN[2]), np.geomspace(0.05, 20.0, 14), seed=3)
    result = time_fit(data, _design(HOSSAIN[0], HOSSAIN[2]), branches="design", throw=False)
    assert result.status == "not_identifiable"
    why = result.not_identifiable["branch_2.relaxation_time"]
    assert "longer than the last sample (20 s)" in why
    assert "branch_2.relaxation_time" in result.message
    assert result.values["branch_2.relaxation_time"] > 20.0
    # the branch inside the window is still found
    assert "branch_1.relaxation_time" not in result.not_identifiable
    assert _inside(result, "branch_1.relaxation_time", HOSSAIN[0].relaxation_time)
    with pytest.raises(SolverError, match="longer than the last sample"):
        time_fit(data, _design(HOSSAIN[0], HOSSAIN[2]), branches="design", max_nfev=30)


@pytest.mark.slow
def test_a_branch_faster_than_the_first_sample_is_reported_not_identifiable():
    """tau = 0.82 s, data from 5 s: the branch has relaxed (to e^-6) before the data begin."""
    data, _ = _creep(_design(HOSSAIN[0]), np.geomspace(5.0, 200.0, 8), seed=7)
    result = time_fit(data, table1_design(), branches=1, throw=False)
    assert result.status == "not_identifiable"
    assert result.values["branch_1.relaxation_time"] < 5.0
    assert "shorter than the first sample (5 s)" in result.not_identifiable[
        "branch_1.relaxation_time"]
    assert "shorter than the first sample" in result.message


@pytest.mark.slow
def test_the_equilibrium_modulus_is_fitted_with_the_branch():
    """mu from 11 kPa and one free branch: the relaxed end of the creep fixes mu."""
    data, _ = _creep(_design(HOSSAIN[0]), np.geomspace(0.05, 20.0, 12), seed=6)
    result = time_fit(data, table1_design().with_membranes(shear_modulus=11e3), branches=1,
                      parameters=("shear_modulus",), throw=False)
    assert result.status == "ok", result.message
    mu = table1_design().top.shear_modulus
    assert _inside(result, "shear_modulus", mu)
    assert result.ci95["shear_modulus"][1] / result.ci95["shear_modulus"][0] < 1.01
    assert _inside(result, "branch_1.shear_modulus", HOSSAIN[0].shear_modulus)
    assert _inside(result, "branch_1.relaxation_time", HOSSAIN[0].relaxation_time)
    assert result.summary()["branch_1.shear_modulus_normalized"] == pytest.approx(
        result.values["branch_1.shear_modulus"] / result.values["shear_modulus"], rel=1e-12)


@pytest.mark.slow
def test_force_relaxation_recovers_one_branch():
    """A punch held 0.8 mm below the rest apex; rtol 1e-5 of the stepper (see the docstring)."""
    design = _design(HOSSAIN[0])
    times = np.geomspace(0.05, 20.0, 8)
    force = ViscoelasticActuator(design).relax(0.8e-3, times, rtol=1e-8, limits=False).force
    noisy = force + np.random.default_rng(2).normal(0.0, 2e-5, force.size)
    data = TimeSeriesData(time=times, force=noisy)
    result = time_fit(data, table1_design(), branches=1, punch_displacement="0.8 mm",
                      rtol=1e-5, throw=False)
    assert result.status == "ok", result.message
    assert result.kind == "relaxation"
    assert _inside(result, "branch_1.shear_modulus", HOSSAIN[0].shear_modulus)
    assert _inside(result, "branch_1.relaxation_time", HOSSAIN[0].relaxation_time)
    assert result.rms_residual < 4e-5


# --- which branches --------------------------------------------------------------------------------


def test_branches_of_a_named_set_can_be_freed_one_by_one():
    data = TimeSeriesData(time=np.array([0.1, 1.0, 10.0]), stroke=np.zeros(3), voltage=1.0)
    branches, free = choose_branches("hossain2012:1,3", table1_design(), data)
    assert branches == HOSSAIN and free == (0, 2)
    branches, free = choose_branches(2, table1_design(), data)
    assert free == (0, 1)
    # spread over the window's log midpoints, G = mu
    assert [b.relaxation_time for b in branches] == pytest.approx([10 ** -0.5, 10 ** 0.5])
    assert branches[0].shear_modulus == table1_design().top.shear_modulus
    with pytest.raises(ConfigError, match="branch numbers are 1 to 3"):
        choose_branches("hossain2012:4", table1_design(), data)
    with pytest.raises(ConfigError, match="no viscous branches"):
        choose_branches(None, table1_design(), data)


# --- data ------------------------------------------------------------------------------------------


def test_a_time_series_with_failed_rows_is_read_with_the_rows_skipped_and_counted(tmp_path):
    text = ("# creep, synthetic\n"
            "time [ms], stroke [um], voltage [kV], status\n"
            "50, 430.1, 2.6, ok\n"
            "100, 431.5, 2.6, ok\n"
            "200, , 2.6, ok\n"
            "400, 433.0, 2.6, sensor_saturated\n"
            "800, 434.2, 2.6, ok\n")
    path = tmp_path / "creep.csv"
    path.write_text(text, encoding="utf-8")
    data = read_measurements(path)
    assert isinstance(data, TimeSeriesData) and data.kind == "creep"
    np.testing.assert_allclose(data.time, [0.05, 0.1, 0.8], rtol=1e-15)
    np.testing.assert_allclose(data.stroke, [430.1e-6, 431.5e-6, 434.2e-6], rtol=1e-15)
    assert data.voltage == pytest.approx(2600.0, rel=1e-15)
    assert data.lines.tolist() == [3, 4, 7]
    assert data.skipped == ((5, "empty stroke"), (6, "status sensor_saturated"))
    assert data.skipped_message() == ("skipped 2 rows: 1 row with an empty stroke cell (line 5); "
                                      "1 row with status sensor_saturated (line 6)")


def test_bench_data_with_a_time_stamp_stay_bench_data(tmp_path):
    path = tmp_path / "bench.csv"
    path.write_text("time [s], voltage [kV], stroke [mm]\n1, 1.0, 0.05\n2, 2.0, 0.2\n",
                    encoding="utf-8")
    data = read_measurements(path)
    assert isinstance(data, MeasuredData) and data.kind == "voltage_stroke"
    path.write_text("time [s], stroke [mm], force [mN]\n1, 0.1, 2\n2, 0.2, 4\n", encoding="utf-8")
    assert read_measurements(path).kind == "stroke_force"


def test_time_series_errors_name_the_line():
    with pytest.raises(DataError, match="line 3: the voltage of a time series must be held"):
        parse_time_series("time [s], stroke [mm], voltage [kV]\n1, 0.1, 2\n2, 0.2, 2.5\n")
    with pytest.raises(DataError, match="line 2: time must be > 0"):
        parse_time_series("time [s], force [mN]\n0, 3\n1, 2\n")
    with pytest.raises(DataError, match="line 3: times must increase"):
        parse_time_series("time [s], force [mN]\n2, 3\n1, 2\n")
