"""Running a survey: the dataset and its files, the engines (processes, a local Dask cluster,
a scheduler address), checkpoints and resuming, workers that do not outlive the survey."""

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
from hcde.io.config import override
from hcde.surveys.results import load_results, to_frame
from hcde.surveys.run import CHECKPOINT, run_survey
from hcde.surveys.spec import loads_survey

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
                assert status[i, j].startswith("infeasible: free_stroke: FoldPassed")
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


@pytest.mark.slow
def test_two_processes_give_the_same_numbers(small_reference, tmp_path):
    with time_limit(120):
        result = run_survey(loads_survey(SMALL), tmp_path, workers=2, chunk_size=1)
    assert result.engine == "processes" and result.workers == 2
    xr.testing.assert_identical(result.dataset, small_reference.dataset)


@pytest.mark.cluster
def test_local_dask_cluster_gives_the_same_numbers(small_reference):
    pytest.importorskip("distributed")
    with time_limit(150):
        result = run_survey(loads_survey(SMALL), None, local_cluster=2, chunk_size=2)
    assert result.engine == "dask" and result.workers == 2
    xr.testing.assert_identical(result.dataset, small_reference.dataset)


@pytest.mark.cluster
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


@pytest.mark.cli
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


@pytest.mark.cli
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


@pytest.mark.slow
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
