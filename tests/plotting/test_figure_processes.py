"""``reproduce`` draws its panels in a forked child where that helps: never from a daemonic
process; the parent draws what a dead child left; the files are the same from one process
or two."""

import multiprocessing
import os
from dataclasses import replace

import pytest

from hcde import Actuator, table1_design

pytestmark = pytest.mark.slow


def _fork_helps_here():
    from hcde.plotting import figures

    return figures._fork_helps()


def test_no_fork_from_a_daemonic_process():
    with multiprocessing.get_context("spawn").Pool(1) as pool:  # its workers are daemonic
        assert pool.apply(_fork_helps_here) is False


def _killed(*args):
    os._exit(1)  # as a child killed by the system would end: no result, no exception


def test_a_plotting_child_that_dies_leaves_its_panels_to_the_parent(tmp_path, monkeypatch):
    from hcde.plotting import figures

    monkeypatch.setattr(figures, "_fork_helps", lambda: True)
    monkeypatch.setattr(figures, "_write_forked", _killed)
    figures.reproduce(tmp_path, progress=False, points=8)
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(
        f"{name}.png" for name in figures.PANELS)


def test_the_files_are_the_same_from_one_process_or_two(tmp_path, monkeypatch):
    from hcde.plotting import figures

    written = {}
    for forked in (True, False):
        monkeypatch.setattr(figures, "_fork_helps", lambda forked=forked: forked)
        out = tmp_path / ("two" if forked else "one")
        figures.reproduce(out, progress=False, points=8)
        written[forked] = {p.name: p.read_bytes() for p in out.iterdir()
                           if p.suffix in (".csv", ".png")}
    assert sorted(written[True]) == sorted(f"{n}.{e}" for n in figures.PANELS for e in ("csv", "png"))
    for name, content in written[False].items():
        assert written[True][name] == content, name


def test_a_design_with_a_law_of_four_values_is_reproduced_by_two_processes(tmp_path, monkeypatch):
    # such a law has no compiled exact Jacobians: its rest problem keeps evaluations that do
    # not pickle, and the drawing child receives the data pickled
    import pickle

    from numba import njit

    from hcde import CustomMaterial
    from hcde.plotting import figures

    @njit
    def neo_hookean_four(l1, l2, mp):
        d = 1.0 / (l1 * l1 * l2 * l2)
        return l1 - d / l1, l2 - d / l2, 1.0 + 3.0 * d / (l1 * l1), 2.0 * d / (l1 * l2)

    law = CustomMaterial("nh4", neo_hookean_four)
    t1 = table1_design()
    design = replace(t1, top=replace(t1.top, material=law), bottom=replace(t1.bottom, material=law))
    act = Actuator(design)
    act.solve(voltage=2000.0)
    assert pickle.loads(pickle.dumps(act)).rest().pressure == act.rest().pressure
    monkeypatch.setattr(figures, "_fork_helps", lambda: True)
    figures.reproduce(tmp_path, progress=False, points=8, design=design)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [f"{n}.{e}" for n in figures.PANELS for e in ("csv", "png")]
        + ["summary.json", "summary.txt"])


def test_the_second_process_starts_on_what_runs_now_not_on_the_load_average(monkeypatch):
    from hcde.plotting import figures

    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert figures._other_running() >= 0
    monkeypatch.setattr(os, "getloadavg", lambda: (50.0, 50.0, 50.0))  # a busy past minute
    monkeypatch.setattr(figures, "_other_running", lambda: 0)
    assert figures._fork_helps() is (usable >= 2 and figures.threading.active_count() == 1)
    monkeypatch.setattr(figures, "_other_running", lambda: usable)
    assert figures._fork_helps() is False
