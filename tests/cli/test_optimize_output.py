"""``hcde optimize``: its text result in units with a sensible number of digits, its
optimum.toml rounded (and read back to the same design), its progress while optimising."""

from __future__ import annotations

from dataclasses import fields, is_dataclass, replace
from pathlib import Path

import pytest

import hcde.surveys.optimize as opt
from hcde.cli import main
from hcde.cli.optimize import shown_value
from hcde.io.config import dump_design, load_design, loads_design
from hcde.surveys.optimize import round_numbers

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("value", "kind", "text"), [
    (1.1442742864866199e-05, "length", "11.44 um"),
    (0.6999999999999938e-3, "length", "0.7 mm"),
    (1.930646344871e-3, "length", "1.931 mm"),
    (25312.4, "pressure", "25.31 kPa"),
    (3.4999999999999996, "dimensionless", "3.5"),
    ("vhb4910-wang2012", "text", "vhb4910-wang2012"),
])
def test_a_parameter_is_printed_with_its_unit(value, kind, text):
    assert shown_value(value, kind) == text


def _floats(obj, prefix=""):
    if is_dataclass(obj):
        for f in fields(obj):
            yield from _floats(getattr(obj, f.name), f"{prefix}{f.name}.")
    elif isinstance(obj, float):
        yield prefix, obj


def test_optimum_toml_is_rounded_and_reads_back_to_the_same_design():
    design = load_design(ROOT / "examples" / "braille-dot.toml")
    noisy = replace(design, apex_height=0.6999999999999938e-3,
                    top=replace(design.top, thickness=1.1442742864866199e-05))
    text = round_numbers(dump_design(noisy))
    assert 'apex_height = "0.7 mm"' in text
    assert "0.6999999999999938" not in text and "1.1442742864866199" not in text
    back = loads_design(text)
    for (name, a), (_, b) in zip(_floats(back), _floats(noisy), strict=True):
        assert a == pytest.approx(b, rel=1e-10, abs=0.0), name


def test_round_numbers_keeps_names_counts_and_comments():
    text = '# made by 3.14159265358979 people\nname = "dot 2.0000000000001"\nsteps = 120\n'
    assert round_numbers(text) == text


@pytest.mark.slow
def test_optimize_shows_progress_while_it_optimises(tmp_path, monkeypatch, capsys):
    bars = []

    class Bar:  # counts what a tqdm bar would show
        n = 0

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def update(self, k=1):
            self.n += k

    def spy(total, desc, *, disable=None):
        bar = Bar()
        bars.append((total, desc, disable, bar))
        return bar

    monkeypatch.setattr(opt, "progress_bar", spy)
    assert main(["optimize", str(ROOT / "examples" / "survey.toml"), "--out",
                 str(tmp_path / "o"), "--workers", "1", "--starts", "1", "--maxiter", "25",
                 "--progress"]) == 0
    (total, desc, disable, bar), = bars
    # shown as --progress asks, whether or not this run's stderr is a terminal
    assert desc == "optimize" and total == 25 and disable is False
    assert 0 < bar.n <= total
    out = capsys.readouterr().out
    assert "e-0" not in out.split("evaluations", 1)[1].split("checkpoint")[0]
