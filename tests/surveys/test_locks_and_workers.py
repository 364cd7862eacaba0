"""One survey per output directory, no more workers than cores, and a cluster that does not
start is an error, not a hang."""

from __future__ import annotations

import os
import threading

import pytest

from hcde.cli import main
from hcde.errors import ConfigError

# --- surveys: one run per output, workers the machine has -------------------------------------


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("hcde: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


SURVEY = """
name = "edge"
[parameters]
prestretch = { values = [3.5, 4.0] }
[metrics]
rest_pressure = {}
"""


def test_a_second_survey_on_the_same_out_fails_at_once(tmp_path):
    from hcde.surveys.run import LOCK, run_survey, survey_lock
    from hcde.surveys.spec import loads_survey

    survey = loads_survey(SURVEY)
    with survey_lock(tmp_path):  # the other run
        with pytest.raises(ConfigError) as info:
            run_survey(survey, tmp_path, workers=1)
    message = str(info.value)
    assert "another survey is running on this directory" in message
    assert f"{tmp_path / LOCK} held by pid {os.getpid()}" in message
    assert not (tmp_path / "checkpoint.jsonl").exists()
    # the lock goes with its holder: the next run works
    assert run_survey(survey, tmp_path, workers=1).complete


def test_more_workers_than_cores_are_refused_before_anything_starts(tmp_path, capsys):
    survey = tmp_path / "s.toml"
    survey.write_text(SURVEY)
    many = str(max(2, os.cpu_count() or 1) + 1)
    for option in ("--local-cluster", "--workers"):
        assert main(["survey", str(survey), "--out", str(tmp_path / "out"), option, many]) == 2
        err = one_line_error(capsys)
        assert f"{option}: {many} workers are more than the {os.cpu_count()} cores" in err
    assert not (tmp_path / "out").exists()


def test_a_cluster_that_does_not_start_is_an_error_not_a_hang():
    from hcde.surveys.run import _start_local_cluster

    release = threading.Event()

    class StuckCluster:  # a LocalCluster whose workers never come up
        def __init__(self, **kwargs):
            release.wait(30)

    class FakeDistributed:
        LocalCluster = StuckCluster

    try:
        with pytest.raises(ConfigError, match=r"^the local Dask cluster of 2 workers did not "
                                              r"start within 0.2 s"):
            _start_local_cluster(FakeDistributed, 2, 0.2)
    finally:
        release.set()
