"""``hcde reproduce`` as a user runs it: its JSON, any design, every file written before
the quick exit, its exit status, a reader that closes the pipe."""

import json
import os

import pandas as pd
import pytest

from hcde import Actuator, table1_design

pytestmark = pytest.mark.slow

RTOL = 1e-9


@pytest.mark.cli
def test_reproduce_as_a_command_ends_with_every_file_written(tmp_path):
    # the command ends without the interpreter's teardown (hcde.cli.run): nothing may be lost
    import json
    import subprocess
    import sys

    from hcde.plotting import figures

    done = subprocess.run([sys.executable, "-m", "hcde", "reproduce", "--out", str(tmp_path),
                           "--points", "8"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("wrote 24 files to ") and "maximum voltage" in done.stdout
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted([f"{n}.{e}" for n in figures.PANELS for e in ("csv", "png")]
                           + ["summary.json", "summary.txt"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["voltage_path"]["states"] >= 8
    assert (tmp_path / "summary.txt").read_text().endswith("\n")
    for name in figures.PANELS:
        assert (tmp_path / f"{name}.png").read_bytes().endswith(b"IEND\xaeB`\x82")


@pytest.mark.cli
def test_the_command_line_exits_with_the_status_of_its_command(tmp_path):
    import subprocess
    import sys

    bad = subprocess.run([sys.executable, "-m", "hcde", "reproduce", "--out", str(tmp_path),
                          "--points", "1"], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "points" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.cli
def test_a_reader_that_closes_the_pipe_ends_the_command_quietly(tmp_path):
    # buffered stdout (no PYTHONUNBUFFERED): the closed pipe shows at main's flush, after
    # the command allowed the quick exit; the exit must not flush the dead streams again
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    with subprocess.Popen([sys.executable, "-m", "hcde", "reproduce", "--points", "5",
                           "--out", str(tmp_path), "--json"], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, env=env) as proc:
        proc.stdout.close()
        err = proc.stderr.read().decode()
        code = proc.wait(timeout=600)
    assert code == 0, err
    assert "lost sys.stderr" not in err and "Traceback" not in err


def test_cli_reproduce_exits_zero(tmp_path, capsys, act):
    from hcde.cli import main

    target = tmp_path / "figs"
    assert main(["reproduce", "--out", str(target), "--points", "12", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    vmax = act.max_voltage().state.voltage
    assert printed["max_voltage"] == pytest.approx(vmax, rel=RTOL)
    assert printed["max_voltage_normalized"] == pytest.approx(
        act.max_voltage().state.normalized("voltage"), rel=RTOL)
    assert all((target / f).exists() for f in printed["files"])
    assert main(["reproduce", "--out", str(target), "--points", "1"]) == 2


def test_reproduce_runs_on_any_design(tmp_path):
    """A Braille-dot-sized design with membranes that differ: every panel, and the limit named."""
    import json

    from hcde.cli import main

    design = tmp_path / "dot.toml"
    design.write_text(
        'name = "dot"\n[membrane]\nring_radius = "1.5 mm"\nshear_modulus = "20 kPa"\n'
        'relative_permittivity = 4.7\n[top]\nmaterial = "mooney-rivlin"\nc2_fraction = 0.1\n'
        'prestretch = 3.5\nthickness = "40 um"\n[bottom]\nmaterial = "gent"\njm = 80\n'
        'prestretch = 3.0\nthickness = "50 um"\n[fluid]\napex_height = "0.5 mm"\n')
    out = tmp_path / "figs"
    assert main(["reproduce", str(design), "--out", str(out), "--points", "12"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["design"]["ring_radius"] == pytest.approx(1.5e-3)
    for name in ("fig5a", "fig5b", "fig6a", "fig7b"):
        assert (out / f"{name}.png").stat().st_size > 0
        assert len(pd.read_csv(out / f"{name}.csv")) >= 2


def test_reproduce_runs_on_a_design_given_by_its_fluid_volume(tmp_path):
    """The summary gives the apex height the rest state reaches, and says how the fluid was given."""
    import json

    from hcde.cli import main

    t1_rest = Actuator(table1_design()).rest()
    volume_mm3 = Actuator(table1_design()).total_volume * table1_design().top.volume_unit * 1e9
    design = tmp_path / "by_volume.toml"
    design.write_text(f'based_on = "table1"\n[fluid]\nvolume = "{volume_mm3:.9g} mm^3"\n')
    out = tmp_path / "figs"
    assert main(["reproduce", str(design), "--out", str(out), "--points", "12"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["design"]["fluid_given_by"] == "volume"
    assert summary["design"]["apex_height"] == pytest.approx(t1_rest.si("top_apex_height"),
                                                             rel=1e-6)
    assert "(reached by the fluid volume given)" in (out / "summary.txt").read_text()
