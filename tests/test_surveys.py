"""Design surveys: the survey file, metrics, engines, checkpoints, results, optimum, CLI."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from hcde import Actuator, table1_design
from hcde.cli import main
from hcde.errors import ConfigError, FoldPassed
from hcde.io.config import load_design, override
from hcde.surveys.metrics import (
    Evaluator,
    MetricSpec,
    blocked_state,
    evaluate_design,
    free_state,
)
from hcde.surveys.optimize import optimize, problem_from_survey
from hcde.surveys.results import load_results, to_frame
from hcde.surveys.run import CHECKPOINT, run_survey
from hcde.surveys.spec import load_survey, loads_survey, unit_samples

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "survey.toml"

SMALL = """
name = "small"
[parameters]
prestretch = { from = 3.5, to = 4.5, points = 3 }
apex_height = { from = "1.2 mm", to = "2.0 mm", points = 2 }
[metrics]
free_stroke = { voltage = "3 kV" }
rest_pressure = {}
peak_true_field = { voltage = "2 kV" }
"""


@contextmanager
def time_limit(seconds: int):
    """Fail (rather than hang) when the block takes longer than ``seconds``."""
    def on_alarm(signum, frame):
        raise TimeoutError(f"took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


# --- the survey file -------------------------------------------------------------------------


def test_grid_parameters_with_units_and_dotted_keys():
    s = loads_survey("""
    [parameters]
    prestretch = { from = 3.0, to = 5.0, points = 5 }
    apex_height = { from = "1 mm", to = "2 mm", points = 4 }
    bottom.prestretch = { values = [3.5, 4.0] }
    [parameters.top]
    thickness = { from = "50 um", to = "70 um", points = 2 }
    [metrics]
    free_stroke = { voltage = "3 kV" }
    """)
    names = [p.name for p in s.parameters]
    assert names == ["prestretch", "apex_height", "bottom.prestretch", "top.thickness"]
    assert s.parameters[0].values == (3.0, 3.5, 4.0, 4.5, 5.0)
    assert s.parameters[1].values[0] == 1e-3 and s.parameters[1].values[-1] == 2e-3
    assert s.parameters[1].values[1] == pytest.approx(4e-3 / 3, rel=1e-15)
    assert s.parameters[3].values == (50e-6, 70e-6)
    assert s.shape == (5, 4, 2, 2) and s.n_points == 80
    assert s.metrics[0].voltage == 3000.0
    # C order over the parameters as listed; the point's design carries every value
    points = s.points()
    assert points[1] == {"prestretch": 3.0, "apex_height": 1e-3, "bottom.prestretch": 3.5,
                         "top.thickness": 70e-6}
    d = s.design_at(points[-1])
    assert (d.top.prestretch, d.bottom.prestretch) == (5.0, 4.0)
    assert d.top.thickness == 70e-6 and d.bottom.thickness == table1_design().bottom.thickness
    assert d.apex_height == 2e-3


def test_quoted_dotted_key_and_log_spacing():
    s = loads_survey("""
    [parameters]
    "bottom.shear_modulus" = { from = "10 kPa", to = "40 kPa", points = 3, spacing = "log" }
    [metrics]
    rest_pressure = {}
    """)
    p = s.parameters[0]
    assert p.name == "bottom.shear_modulus"
    assert p.values == pytest.approx((10e3, 20e3, 40e3), rel=1e-14)
    assert s.design_at({p.name: 20e3}).bottom.shear_modulus == 20e3
    assert s.design_at({p.name: 20e3}).top.shear_modulus == table1_design().top.shear_modulus


def test_membrane_keys_win_over_unscoped_keys_whatever_the_file_order():
    s = loads_survey("""
    [parameters]
    bottom.prestretch = { values = [3.5] }
    prestretch = { values = [4.5] }
    top.material = { values = ["gent"] }
    material = { values = ["neo-hookean"] }
    [metrics]
    rest_pressure = {}
    """)
    d = s.design_at(s.points()[0])
    assert (d.top.prestretch, d.bottom.prestretch) == (4.5, 3.5)
    assert d.top.material.name == "gent" and d.bottom.material.name == "neo-hookean"


def test_design_path_is_relative_to_the_survey_file(tmp_path):
    (tmp_path / "base.toml").write_text('based_on = "table1"\n[membrane]\nprestretch = 3.0\n'
                                        '[fluid]\napex_height = "1.5 mm"\n')
    (tmp_path / "s.toml").write_text('design = "base.toml"\n[metrics]\nrest_pressure = {}\n')
    s = load_survey(tmp_path / "s.toml")
    assert s.design.top.prestretch == 3.0 and s.design.apex_height == 1.5e-3
    assert s.n_points == 1 and s.points() == [{}]


@pytest.mark.parametrize(("text", "words"), [
    ("[parameters]\nprestrech = { from = 3, to = 4, points = 2 }", ["prestrech", "unknown"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, pionts = 2 }", ["prestretch", "pionts"]),
    ("[parameters]\nbottom.apex_height = { from = '1 mm', to = '2 mm', points = 2 }",
     ["bottom.apex_height", "fluid"]),
    ("[parameters]\napex_height = { from = 1, to = 2, points = 2 }", ["apex_height", "unit"]),
    ("[parameters]\nprestretch = { from = 4, to = 3, points = 2 }", ["prestretch", "above"]),
    ("[parameters]\nprestretch = { from = 3, to = 4 }", ["prestretch", "points"]),
    ("[metrics]\nfree_strok = {}", ["free_strok", "unknown metric kind"]),
    ("[metrics]\nfree_stroke = { voltag = '3 kV' }", ["free_stroke", "voltag"]),
    ("[metrics]\nfree_stroke = {}", ["free_stroke", "voltage"]),
    ("[metrics]\nblocking_force = {}", ["blocking_force", "exactly one"]),
    ("[sampling]\nmethod = 'sobol'", ["method", "sobol"]),
    ("[sampling]\nmethod = 'random'", ["samples"]),
    ("[optimize]\nobjectiv = 'free_stroke'", ["objectiv"]),
    ("[optimize]\nobjective = 'speed'\nmax_voltage = '3 kV'", ["objective", "speed"]),
    ("colour = 'red'", ["colour", "top-level"]),
    # output names that would overwrite a results variable or a parameter coordinate
    ("[metrics]\nstatus = { kind = 'free_stroke', voltage = '1 kV' }", ["status", "reserved"]),
    ("[metrics]\npoint = { kind = 'free_stroke', voltage = '1 kV' }", ["point", "reserved"]),
    # list values where a name is expected: one line, no TypeError
    ("[metrics]\nx = { kind = ['free_stroke'] }", ["x kind", "string"]),
    ("[metrics]\nobjective = { objective = ['work'], voltage = '1 kV' }", ["objective"]),
    ("[optimize]\nobjective = ['work']\nvoltage = '1 kV'", ["[optimize] objective"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 2 }\n"
     "[optimize]\nmethod = ['nelder-mead']\nvoltage = '1 kV'", ["[optimize] method"]),
    ("[sampling]\nmethod = ['grid']", ["[sampling] method"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 2, spacing = ['log'] }",
     ["prestretch", "spacing"]),
    # sizes checked when the file is read
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 2000000 }", ["points", "1000000"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 1000 }\n"
     "apex_height = { from = '1 mm', to = '2 mm', points = 1001 }", ["1001000 points"]),
    ("[sampling]\nmethod = 'random'\nsamples = 1000001", ["samples", "1000000"]),
    ("steps = 100001", ["steps", "100000"]),
    # a Gent constant on the neo-Hookean base design: every point would fail
    ("[parameters]\njm = { values = [40, 100] }", ["jm", "gent"]),
    ("[parameters]\nprestretch = { from = 3, to = 5, points = 2 }\n[metrics]\n"
     "prestretch = { kind = 'free_stroke', voltage = '1 kV' }", ["prestretch", "reserved"]),
])
def test_bad_survey_files_name_the_key(text, words):
    rest = "\n[metrics]\nrest_pressure = {}\n" if "[metrics]" not in text else ""
    with pytest.raises(ConfigError) as err:
        loads_survey(text + rest)
    message = str(err.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_latin_hypercube_fills_every_stratum_once_and_is_seeded():
    s = loads_survey("""
    [parameters]
    prestretch = { from = 3.0, to = 5.0 }
    apex_height = { from = "1 mm", to = "2 mm" }
    material = { values = ["neo-hookean", "gent"] }
    [sampling]
    method = "latin-hypercube"
    samples = 10
    seed = 7
    [metrics]
    rest_pressure = {}
    """)
    assert s.shape == (10,)
    u = unit_samples(s.sampling, 3)
    for j in range(3):  # one point in each tenth of every axis
        assert sorted(np.floor(u[:, j] * 10).astype(int)) == list(range(10))
    points = s.points()
    assert points == s.points()  # deterministic
    lam = np.array([p["prestretch"] for p in points])
    assert np.all((lam >= 3.0) & (lam < 5.0))
    assert sorted(np.floor((lam - 3.0) / 0.2).astype(int)) == list(range(10))
    assert {p["material"] for p in points} == {"neo-hookean", "gent"}
    other = loads_survey(s_text := """
    [parameters]
    prestretch = { from = 3.0, to = 5.0 }
    [sampling]
    method = "random"
    samples = 5
    seed = 1
    [metrics]
    rest_pressure = {}
    """)
    assert other.points() == loads_survey(s_text).points()
    assert other.points() != loads_survey(s_text.replace("seed = 1", "seed = 2")).points()


# --- metrics ---------------------------------------------------------------------------------


@pytest.mark.parametrize(("prestretch", "voltage"), [(4.0, 2500.0), (3.5, 2000.0), (4.5, 3000.0)])
def test_fast_free_state_is_the_core_state(prestretch, voltage):
    design = override(table1_design(), "prestretch", prestretch)
    fast = free_state(Actuator(design), voltage)
    core = Actuator(design).solve(voltage=voltage)
    assert fast.apical_displacement == pytest.approx(core.apical_displacement, rel=1e-9)
    assert fast.pressure == pytest.approx(core.pressure, rel=1e-9)
    assert fast.max_true_field == pytest.approx(core.max_true_field, rel=1e-9)
    assert fast.stable and core.stable
    # the stability sum comes from the Jacobian of the last Newton iterate: ~1e-5 relative
    assert fast.stability == pytest.approx(core.stability, rel=1e-4)


@pytest.mark.parametrize("fraction", [0.1, 0.4, 0.8])
def test_fast_blocked_state_is_the_core_state(fraction):
    design = override(table1_design(), "apex_height", 1.5e-3)
    stroke = fraction * 1.5e-3
    fast = blocked_state(Actuator(design), stroke)
    core = Actuator(design).solve(punch_displacement=stroke)
    assert fast.force == pytest.approx(core.force, rel=1e-8)
    assert fast.contact_radius == pytest.approx(core.contact_radius, rel=1e-8)
    assert fast.top_apex_height == pytest.approx(1.5e-3 - stroke, rel=1e-10)
    assert fast.stable == core.stable
    # pressing further needs more force
    assert fast.force > blocked_state(Actuator(design), 0.5 * stroke).force > 0


def test_free_state_above_the_maximum_voltage_raises_fold_passed():
    act = Actuator(table1_design())
    vmax = act.max_voltage().state.voltage
    with pytest.raises(FoldPassed) as err:
        free_state(Actuator(table1_design()), 1.02 * vmax)
    assert err.value.limit == pytest.approx(vmax, rel=1e-12)
    # just below the fold the continuation (or its fallback) still finds the state
    below = free_state(Actuator(table1_design()), 0.99 * vmax)
    assert 0 < below.apical_displacement < act.max_voltage().state.apical_displacement


def test_metrics_match_the_core_protocol():
    design = table1_design()
    metrics = (
        MetricSpec("free_stroke", "free_stroke", voltage=2500.0),
        MetricSpec("max_voltage", "max_voltage"),
        MetricSpec("blocking_force", "blocking_force", voltage=2500.0),
        MetricSpec("work", "work", voltage=2500.0),
        MetricSpec("rest_pressure", "rest_pressure"),
        MetricSpec("peak_true_field", "peak_true_field", voltage=2500.0),
        MetricSpec("field_margin", "field_margin", voltage=2500.0, breakdown_field=2e8),
        MetricSpec("min_tension", "min_tension", voltage=2500.0),
        MetricSpec("max_stretch", "max_stretch"),
    )
    values, status = evaluate_design(design, metrics)
    assert status == "ok"
    act = Actuator(design)
    free = act.solve(voltage=2500.0)
    fold = act.max_voltage().state
    blocked = act.solve(punch_displacement=free.apical_displacement)
    assert values["free_stroke"] == pytest.approx(free.apical_displacement, rel=1e-9)
    assert values["max_voltage"] == fold.voltage
    assert values["max_voltage_stroke"] == fold.apical_displacement
    assert values["max_voltage_snap_through"] == 1.0  # Table 1 snaps through at the fold
    assert values["blocking_force"] == pytest.approx(blocked.force, rel=1e-8)
    assert values["work"] == pytest.approx(0.5 * values["free_stroke"] * values["blocking_force"],
                                           rel=1e-12)
    assert values["rest_pressure"] == act.rest().pressure
    assert values["peak_true_field"] == pytest.approx(free.max_true_field, rel=1e-9)
    assert values["field_margin"] == pytest.approx(2e8 / free.max_true_field, rel=1e-9)
    margins = free.margins
    assert values["min_tension"] == pytest.approx(min(margins["min_s1"], margins["min_s2"]),
                                                  rel=1e-8)
    # at rest the membrane is stretched at least by its prestretch, at the clamp
    assert values["max_stretch"] >= design.top.prestretch
    # physics: the stroke grows with voltage up to the fold, and the force is positive
    assert 0 < values["free_stroke"] < values["max_voltage_stroke"]
    assert values["max_voltage"] > 2500.0 and values["blocking_force"] > 0


def test_a_branch_end_is_not_recorded_as_a_snap_through():
    # Gent jm = 40: the stable branch ends near 10.9 kV with the voltage still rising
    from dataclasses import replace

    from hcde.materials import Gent

    base = table1_design()
    design = replace(base, top=replace(base.top, material=Gent(40.0)),
                     bottom=replace(base.bottom, material=Gent(40.0)))
    fold = Actuator(design).max_voltage()
    assert fold.kind == "branch_end"
    values, status = evaluate_design(design, (MetricSpec("vmax", "max_voltage"),))
    assert status == "ok"
    assert values["vmax"] == fold.state.voltage and values["vmax_snap_through"] == 0.0
    assert "snap-through" not in MetricSpec("vmax", "max_voltage").outputs()["vmax"][1]


def test_an_infeasible_metric_is_recorded_and_the_others_kept():
    design = table1_design()
    vmax = Actuator(design).max_voltage().state.voltage
    metrics = (MetricSpec("stroke_high", "free_stroke", voltage=1.1 * vmax),
               MetricSpec("rest_pressure", "rest_pressure"),
               MetricSpec("force_high", "blocking_force", voltage=1.1 * vmax))
    values, status = evaluate_design(design, metrics)
    # above the maximum voltage the design cannot do it: infeasible, not failed
    assert status.startswith("infeasible: stroke_high: FoldPassed:") and "(and 1 more)" in status
    assert math.isnan(values["stroke_high"]) and math.isnan(values["force_high"])
    assert values["rest_pressure"] == Actuator(design).rest().pressure


def test_a_bad_design_is_a_recorded_failure_not_an_error(tmp_path):
    s = loads_survey("""
    [parameters]
    apex_height = { values = ["1.5 mm", "80 mm"] }   # 80 mm: more than 5 ring radii
    [metrics]
    rest_pressure = {}
    """)
    result = run_survey(s, tmp_path, workers=1)
    ds = result.dataset
    assert ds["status"].values[0] == "ok"
    assert ds["status"].values[1].startswith("design: ConfigError: ")
    assert "apex_height" in ds["status"].values[1]
    assert math.isnan(ds["rest_pressure"].values[1]) and ds["rest_pressure"].values[0] > 0


def test_evaluator_shares_states_between_metrics():
    ev = Evaluator(table1_design())
    a = ev.free(2000.0)
    assert ev.free(2000.0) is a
    force, blocked = ev.blocking_force(voltage=2000.0)
    assert ev.blocking_force(stroke=a.apical_displacement)[1] is blocked


# --- engines, checkpoints, results -----------------------------------------------------------


@pytest.fixture(scope="module")
def small_reference(tmp_path_factory):
    """The small survey on one worker, in this process."""
    out = tmp_path_factory.mktemp("reference")
    return run_survey(loads_survey(SMALL), out, workers=1)


def test_survey_dataset_has_units_dims_and_status(small_reference):
    ds = small_reference.dataset
    assert ds["free_stroke"].dims == ("prestretch", "apex_height")
    assert ds["free_stroke"].attrs["units"] == "m"
    assert ds["rest_pressure"].attrs["units"] == "Pa"
    assert ds["peak_true_field"].attrs["units"] == "V/m"
    assert ds["apex_height"].attrs["units"] == "m"
    assert list(ds["prestretch"].values) == [3.5, 4.0, 4.5]
    status = ds["status"].values
    assert status.shape == (3, 2)
    # values against the core, point by point; failures where the core fails too
    for i, lam in enumerate(ds["prestretch"].values):
        for j, h in enumerate(ds["apex_height"].values):
            design = override(override(table1_design(), "prestretch", lam), "apex_height", h)
            act = Actuator(design)
            assert ds["rest_pressure"].values[i, j] == act.rest().pressure
            try:
                stroke = act.solve(voltage=3000.0).apical_displacement
            except FoldPassed:
                assert status[i, j].startswith("free_stroke: FoldPassed")
                assert math.isnan(ds["free_stroke"].values[i, j])
            else:
                assert status[i, j] == "ok"
                assert ds["free_stroke"].values[i, j] == pytest.approx(stroke, rel=1e-9)
    assert (status == "ok").sum() >= 3 and (status != "ok").sum() >= 1


def test_netcdf_and_csv_round_trip(small_reference):
    out = small_reference.out
    ds = small_reference.dataset
    with xr.open_dataset(out / "survey.nc") as back:
        back = back.load()
    xr.testing.assert_identical(back.drop_vars("status"), ds.drop_vars("status"))
    assert back["status"].values.tolist() == ds["status"].values.tolist()
    xr.testing.assert_identical(load_results(out), ds)
    import pandas as pd

    table = pd.read_csv(out / "survey.csv", keep_default_na=False, na_values=[""])
    assert list(table.columns[:3]) == ["point", "prestretch [1]", "apex_height [m]"]
    assert len(table) == 6
    assert np.array_equal(table["free_stroke [m]"].to_numpy(),
                          ds["free_stroke"].values.reshape(-1), equal_nan=True)
    assert table["status"].tolist() == ds["status"].values.reshape(-1).tolist()
    frame = to_frame(ds)
    assert frame["apex_height [m]"].tolist() == [1.2e-3, 2.0e-3] * 3


def test_dotted_names_and_text_coordinates_survive_netcdf(tmp_path):
    s = loads_survey("""
    [parameters]
    bottom.prestretch = { values = [3.5, 4.5] }
    material = { values = ["neo-hookean", "gent"] }
    [metrics]
    rest_pressure = {}
    free_stroke = { voltage = "2 kV" }
    """)
    result = run_survey(s, tmp_path, workers=1)
    back = load_results(tmp_path)
    assert back["rest_pressure"].dims == ("bottom.prestretch", "material")
    assert back["material"].values.tolist() == ["neo-hookean", "gent"]
    xr.testing.assert_identical(back, result.dataset)
    # the fluid is given by the top's rest apex height: the rest pressure is the top
    # membrane's alone, whatever the bottom; the stroke under voltage does depend on the bottom
    p = back["rest_pressure"].sel(material="neo-hookean").values
    assert p[0] == p[1] == Actuator(table1_design()).rest().pressure
    stroke = back["free_stroke"].sel(material="neo-hookean").values
    assert np.all(stroke > 0) and stroke[0] != pytest.approx(stroke[1], rel=1e-3)


def test_sampled_survey_has_a_point_dimension(tmp_path):
    s = loads_survey("""
    [parameters]
    prestretch = { from = 3.5, to = 4.5 }
    bottom.prestretch = { from = 3.5, to = 4.5 }
    [sampling]
    method = "random"
    samples = 4
    seed = 3
    [metrics]
    rest_pressure = {}
    """)
    ds = run_survey(s, tmp_path, workers=1).dataset
    assert ds["rest_pressure"].dims == ("point",)
    assert ds["bottom.prestretch"].dims == ("point",)
    points = s.points()
    assert ds["prestretch"].values.tolist() == [p["prestretch"] for p in points]
    xr.testing.assert_identical(load_results(tmp_path), ds)


def test_two_processes_give_the_same_numbers(small_reference, tmp_path):
    with time_limit(120):
        result = run_survey(loads_survey(SMALL), tmp_path, workers=2, chunk_size=1)
    assert result.engine == "processes" and result.workers == 2
    xr.testing.assert_identical(result.dataset, small_reference.dataset)


def test_local_dask_cluster_gives_the_same_numbers(small_reference):
    pytest.importorskip("distributed")
    with time_limit(150):
        result = run_survey(loads_survey(SMALL), None, local_cluster=2, chunk_size=2)
    assert result.engine == "dask" and result.workers == 2
    xr.testing.assert_identical(result.dataset, small_reference.dataset)


@pytest.mark.slow
def test_dask_scheduler_address_gives_the_same_numbers(small_reference):
    distributed = pytest.importorskip("distributed")
    with time_limit(150):
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                      scheduler_kwargs={"dashboard": False},
                                      silence_logs=40) as cluster:
            result = run_survey(loads_survey(SMALL), None, scheduler=cluster.scheduler_address,
                                chunk_size=1)
    assert result.engine == "dask" and result.workers == 2
    xr.testing.assert_identical(result.dataset, small_reference.dataset)


def test_interrupted_survey_resumes_to_the_same_points(small_reference, tmp_path):
    survey = loads_survey(SMALL)
    first = run_survey(survey, tmp_path, workers=1, chunk_size=2, max_points=3)
    assert not first.complete and first.dataset is None
    assert first.computed == 4  # two chunks of two
    assert not (tmp_path / "survey.nc").exists()
    lines = (tmp_path / CHECKPOINT).read_text().splitlines()
    assert len(lines) == 1 + 4
    # a torn last line (killed while writing) is dropped, not fatal
    with open(tmp_path / CHECKPOINT, "a") as fh:
        fh.write('{"i": 5, "s": "ok", "v": [0.000')
    second = run_survey(survey, tmp_path, workers=1, chunk_size=2)
    assert second.complete and second.resumed == 4 and second.computed == 2
    xr.testing.assert_identical(second.dataset, small_reference.dataset)
    xr.testing.assert_identical(load_results(tmp_path), small_reference.dataset)
    third = run_survey(survey, tmp_path, workers=1)  # complete: nothing to compute
    assert third.computed == 0 and third.resumed == 6


def test_a_checkpoint_of_another_survey_is_refused(tmp_path):
    run_survey(loads_survey(SMALL), tmp_path, workers=1, max_points=1, chunk_size=1)
    other = loads_survey(SMALL.replace('"3 kV"', '"2.9 kV"'))
    with pytest.raises(ConfigError, match="another survey"):
        run_survey(other, tmp_path, workers=1)


def test_killed_survey_process_resumes_and_loses_no_point(small_reference, tmp_path, capsys):
    survey_file = tmp_path / "small.toml"
    survey_file.write_text(SMALL)
    out = tmp_path / "out"
    code = "import sys; from hcde.cli import main; sys.exit(main())"
    cmd = [sys.executable, "-c", code, "survey", str(survey_file), "--out", str(out),
           "--workers", "1", "--chunk-size", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = out / CHECKPOINT
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if checkpoint.exists() and len(checkpoint.read_bytes().splitlines()) >= 3:
                break
            time.sleep(0.005)
        proc.kill()  # SIGKILL: no clean-up, no final write
    finally:
        proc.wait(timeout=30)
    done = len(checkpoint.read_bytes().splitlines()) - 1
    assert 2 <= done < 6 and not (out / "survey.nc").exists()  # killed midway
    capsys.readouterr()
    assert main(["survey", str(survey_file), "--out", str(out), "--workers", "1", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["resumed"] == done and summary["computed"] == 6 - done
    xr.testing.assert_identical(load_results(out), small_reference.dataset)


def _descendants(pid: int) -> set[int]:
    """Live descendant processes of ``pid`` (Linux /proc), zombies excluded."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    out, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parents.items() if p in frontier} - out
        out |= frontier
    return out


def _alive(pids) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_no_worker_survives_the_survey_process(tmp_path, sig):
    survey_file = tmp_path / "many.toml"
    survey_file.write_text(
        "[parameters]\nprestretch = { from = 3.5, to = 4.5, points = 40 }\n"
        "[metrics]\nfree_stroke = { voltage = '2 kV' }\n")
    out = tmp_path / "out"
    code = "import sys; from hcde.cli import main; sys.exit(main())"
    cmd = [sys.executable, "-c", code, "survey", str(survey_file), "--out", str(out),
           "--workers", "2", "--chunk-size", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = out / CHECKPOINT
    workers: set[int] = set()
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            workers |= _descendants(proc.pid)
            if checkpoint.exists() and len(checkpoint.read_bytes().splitlines()) >= 3:
                break
            time.sleep(0.01)
        workers |= _descendants(proc.pid)
        assert proc.poll() is None and len(workers) >= 2  # the pool is up, mid-survey
        proc.send_signal(sig)
        code = proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    assert code == (143 if sig == signal.SIGTERM else -signal.SIGKILL)
    deadline = time.monotonic() + 15
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(workers)
    assert not (out / "survey.nc").exists()
    assert len(checkpoint.read_bytes().splitlines()) >= 3


# --- the optimum -----------------------------------------------------------------------------

OPT = """
name = "opt"
[parameters]
prestretch = { from = 3.5, to = 4.5, points = 3 }
apex_height = { from = "1.2 mm", to = "2.0 mm", points = 3 }
[metrics]
rest_pressure = {}
[optimize]
objective = "free_stroke"
voltage = "2.5 kV"
max_voltage = "3 kV"
breakdown_field = "5.2e7 V/m"
fold_margin = 0.05
starts = 1
maxiter = 60
"""


def test_optimum_beats_the_survey_and_satisfies_its_constraints(tmp_path):
    survey = loads_survey(OPT)
    problem = problem_from_survey(survey)
    assert (problem.voltage, problem.max_voltage, problem.breakdown_field) == (2500.0, 3000.0,
                                                                               5.2e7)
    opt = optimize(survey, problem, tmp_path, workers=1)
    ds = load_results(tmp_path)
    feasible = (ds["objective_violation"] <= 0) & np.isfinite(ds["objective"])
    survey_best = float(ds["objective"].where(feasible).max())
    assert int(feasible.sum()) >= 1 and int((~feasible).sum()) >= 1  # constraints bite
    assert opt.survey_best.objective == survey_best
    assert opt.best.objective >= survey_best
    assert opt.best.objective > 1.01 * survey_best  # the search did improve on the grid
    # the constraints, checked on a fresh actuator with the core's own calls
    design = load_design(tmp_path / "optimum.toml")
    for key, value in opt.best.values.items():
        assert getattr(design.top, key, None) == value or getattr(design, key, None) == value
    assert 3.5 <= design.top.prestretch <= 4.5 and 1.2e-3 <= design.apex_height <= 2.0e-3
    act = Actuator(design)
    free = act.solve(voltage=2500.0)
    assert free.apical_displacement == pytest.approx(opt.best.objective, rel=1e-9)
    assert act.max_voltage().state.voltage >= 1.05 * 2500.0 * (1 - 1e-9)
    assert free.max_true_field <= 5.2e7
    assert free.stable
    data = json.loads((tmp_path / "optimum.json").read_text())
    assert data["best"]["objective"] == opt.best.objective and data["best"]["feasible"]


# --- command line ----------------------------------------------------------------------------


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


def test_cli_optimize_the_example(tmp_path, capsys):
    out = tmp_path / "opt"
    argv = ["optimize", str(EXAMPLE), "--out", str(out), "--workers", "1", "--starts", "1",
            "--maxiter", "25", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["best"]["feasible"]
    assert data["best"]["objective"] >= data["survey_best"]["objective"]
    assert data["problem"]["max_voltage"] == 3000.0
    assert load_design(out / "optimum.toml").apex_height == data["best"]["parameters"][
        "apex_height"]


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


def test_plots_from_a_dataset(small_reference, tmp_path):
    from hcde.plotting.surveys import plot_lines, plot_map, save_figures

    ds = small_reference.dataset
    ax = plot_map(ds, "rest_pressure")
    assert ax.get_xlabel() == "prestretch" and ax.get_ylabel() == "apex_height [m]"
    ax = plot_lines(ds, "rest_pressure", hue="apex_height")
    assert len(ax.get_lines()) == 2
    assert np.array_equal(ax.get_lines()[0].get_ydata(), ds["rest_pressure"].values[:, 0])
    paths = save_figures(ds, tmp_path)
    assert set(paths) == {"free_stroke", "rest_pressure", "peak_true_field"}
    assert all(p.stat().st_size > 1000 for p in paths.values())


def test_examples_survey_file_is_valid():
    s = load_survey(EXAMPLE)
    assert s.n_points == 9 and s.design == table1_design()
    assert problem_from_survey(s).fold_margin == 0.05
    assert Path(s.source).name == "survey.toml"
