"""Progress of the long commands: a bar on stderr on a terminal (or with --progress), none
when stderr is piped or with --no-progress, and never a byte of it on stdout."""

from __future__ import annotations

import fcntl
import json
import os
import struct
import sys
import termios

import pytest

from hcde.cli import build_parser, main, progress
from hcde.io import output
from hcde.time import stepper
from tests.designs import ONE_BRANCH

DESIGN = ONE_BRANCH

#: the commands that can take more than ~2 s, each with the option
LONG = ("reproduce", "sweep", "bistability", "envelope", "fit", "survey", "optimize", "creep",
        "relax", "drive", "snap-map")


@pytest.fixture(autouse=True)
def progress_as_default():
    yield
    output.set_progress(None)


@pytest.fixture
def design(tmp_path):
    path = tmp_path / "visco.toml"
    path.write_text(DESIGN)
    return path


def creep_args(design, *more):
    return ["creep", str(design), "--voltage", "1 kV", "--times", "0.01 s", "0.1 s",
            "--steps", "40", "--json", *more]


class Terminal:
    """A pseudo-terminal for sys.stderr: ``install()`` it in the test's body (pytest's own
    capture sets sys.stderr again between a fixture and the test), ``read()`` what was
    written to it."""

    def __init__(self, monkeypatch):
        self.monkeypatch = monkeypatch
        self.leader, follower = os.openpty()
        # a terminal 100 columns wide (a new pty has none, and tqdm draws its bar in them)
        fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
        self.stream = os.fdopen(follower, "w", buffering=1, encoding="utf-8")

    def install(self) -> None:
        self.monkeypatch.setattr(sys, "stderr", self.stream)

    def read(self) -> str:
        self.stream.flush()
        os.set_blocking(self.leader, False)
        chunks = []
        while True:
            try:
                chunk = os.read(self.leader, 65536)
            except BlockingIOError:
                break
            if not chunk:
                break
            chunks.append(chunk)
        return b"".join(chunks).decode("utf-8", "replace")


@pytest.fixture
def terminal(monkeypatch):
    term = Terminal(monkeypatch)
    yield term
    monkeypatch.undo()
    term.stream.close()
    os.close(term.leader)


def test_every_long_command_takes_progress_and_no_progress(capsys):
    for command in LONG:
        with pytest.raises(SystemExit):
            build_parser([command]).parse_args([command, "--help"])
        assert "--progress, --no-progress" in capsys.readouterr().out, command


def test_shown_on_a_terminal_by_default_and_as_the_option_says(terminal):
    terminal.install()
    assert sys.stderr.isatty()
    output.set_progress(None)
    assert output.progress_shown()
    output.set_progress(False)
    assert not output.progress_shown()
    output.set_progress(True)
    assert output.progress_shown()


def test_a_bar_on_a_terminal_and_stdout_stays_json(design, terminal, capsys):
    terminal.install()
    assert main(creep_args(design)) == 0
    printed = json.loads(capsys.readouterr().out)  # stdout: the JSON and nothing else
    assert printed["time"] == pytest.approx([0.01, 0.1])
    drawn = terminal.read()
    assert "creep:" in drawn and "step" in drawn and "of 0.1 s" in drawn


def test_no_progress_on_a_terminal_draws_nothing(design, terminal, capsys):
    terminal.install()
    assert main(creep_args(design, "--no-progress")) == 0
    json.loads(capsys.readouterr().out)
    assert "creep:" not in terminal.read()


def test_piped_stderr_shows_no_bar_unless_forced(design, capsys):
    assert not sys.stderr.isatty()  # pytest's capture: a pipe
    assert main(creep_args(design)) == 0
    captured = capsys.readouterr()
    json.loads(captured.out)
    assert "creep:" not in captured.err and "step" not in captured.err
    assert main(creep_args(design, "--progress")) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["design"] == "visco"  # forced: stdout still only JSON
    assert "creep:" in captured.err and "step" in captured.err


def dynamic_args(*more):
    return ["drive", "--waveform", "step", "--to", "1.5 kV", "--duration", "5 ms", "--dynamic",
            "--fluid-viscosity", "1000 Pa s", "--fluid-density", "1000", "--points", "5",
            "--steps", "40", "--json", *more]


def test_the_dynamic_drive_draws_its_steps_on_a_terminal(terminal, capsys):
    terminal.install()
    assert main(dynamic_args()) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["dynamic"] is True and printed["time_steps"] > 5
    drawn = terminal.read()
    assert "drive --dynamic:" in drawn and "step" in drawn and "of 0.005 s" in drawn
    assert main(dynamic_args("--no-progress")) == 0
    json.loads(capsys.readouterr().out)
    assert "drive --dynamic:" not in terminal.read()


def test_time_steps_counts_the_steps_and_draws_nothing_without_an_integration(capsys):
    output.set_progress(True)
    with progress.time_steps("idle") as holder:
        pass
    assert holder == [] and "idle" not in capsys.readouterr().err
    with progress.time_steps("work") as holder:
        stepper.WATCHERS[-1](0.0, 0.0, 2.0)
        for t in (0.5, 1.0, 2.0):
            stepper.WATCHERS[-1](0.0, t, 2.0)
        assert holder[0].n == 3
    assert stepper.WATCHERS == []


def test_stages_name_each_stage(capsys):
    output.set_progress(True)
    with progress.stages("bistability", None) as stages:
        stages.next("bifurcation diagram")
        stages.next("rest states")
        assert stages.bar.n == 1
    err = capsys.readouterr().err
    assert "bistability: bifurcation diagram" in err and "bistability: rest states" in err


def test_notices_such_as_the_first_compile_line_follow_the_progress_option(capsys):
    # hcde.cli.run gives hcde.jit.announce_compiling this stream on a terminal
    output.set_progress(False)
    print("hcde: compiling", file=output.NOTICES, flush=True)
    assert capsys.readouterr().err == ""
    output.set_progress(True)
    print("hcde: compiling", file=output.NOTICES, flush=True)
    captured = capsys.readouterr()
    assert captured.err == "hcde: compiling\n" and captured.out == ""
