"""Pieces shared by the subcommands: design argument, quantities, JSON, progress."""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from hcde import limits, units
from hcde.actuator import Actuator
from hcde.design import check_grid_tolerance
from hcde.errors import ConfigError
from hcde.io import output
from hcde.io.config import load_design
from hcde.membrane.model import DEFAULT_STEPS
from hcde.units import parse_quantity

_QUICK_EXIT = [False]


def allow_quick_exit(allowed: bool = True) -> None:
    """Say that this command's work is complete and closed: every output written and
    closed, no child process or cluster left running. :func:`hcde.cli.run` may then end
    the process without the interpreter's teardown (see there)."""
    _QUICK_EXIT[0] = allowed


def quick_exit_allowed() -> bool:
    return _QUICK_EXIT[0]


def plain_text(text: str) -> str:
    """``text`` without the reST markup of a docstring, for ``--help``: a role
    (``:mod:`hcde.x```, ``:func:`~hcde.x.f```) becomes its target's name, a literal
    (````--spec````) its text."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text)
    return re.sub(r"``([^`]+)``", r"\1", text)


def add_design_argument(parser, *, required: bool = False) -> None:
    """Positional DESIGN.toml (the built-in Table 1 actuator when omitted)."""
    parser.add_argument(
        "design", nargs=None if required else "?", default=None, metavar="DESIGN.toml",
        help="design file (TOML with units); the built-in Table 1 actuator if omitted",
    )


def add_common_options(parser, *, json_flag: bool = True, normalized: bool = True) -> None:
    if json_flag:
        parser.add_argument("--json", action="store_true", help="print the result as JSON")
    if normalized:
        parser.add_argument("--normalized", action="store_true",
                            help="take and give the paper's normalised values instead of SI")
    parser.add_argument("--steps", type=limited("steps"), default=None,
                        help="RK4 steps per membrane (default 120; error ~ steps^-4)")
    parser.add_argument("--grid-tolerance", type=limited("grid_tolerance"), default=None,
                        metavar="TOL",
                        help="largest estimated discretisation error of a state: a membrane's "
                             "grid is refined above it, and a state that stays above it is "
                             "flagged 'inaccurate' (default: the design file's, else 1e-8)")


def limited(key: str):
    """An argparse ``type``: the option's text as a value in the range of
    ``hcde.limits.RANGES[key]``, checked as it is parsed. The error is the API's
    (``--points: must be an integer in [1, 10000], got '0'``), on one line."""

    def parse(text):
        try:
            return limits.parse(key, text, "")
        except ValueError as exc:  # argparse puts "argument --points" before the message
            raise argparse.ArgumentTypeError(str(exc).removeprefix(": ")) from None

    parse.__name__ = key  # argparse names the type in some messages
    return parse


def out_path(text: str) -> str:
    """An argparse ``type`` for ``--out``: a file or directory name, never empty (an empty
    one would write nothing, or into the current directory, without saying so)."""
    if not str(text).strip():
        raise argparse.ArgumentTypeError(f"must be a file or directory name, got {text!r}")
    if any(ord(c) < 32 for c in str(text)):
        raise argparse.ArgumentTypeError(f"must not hold control characters, got {text!r}")
    return text


def load_design_arg(args):
    """The design of the positional DESIGN.toml (Table 1 without one); what it takes from
    its ``based_on`` set is noted on stderr."""
    return load_design_file(getattr(args, "design", None), "design file")


def load_design_file(path, what: str = "design file"):
    """A design file (``None``: Table 1), with a note on stderr of what it inherits."""

    if path is not None and not Path(path).exists():
        raise ConfigError(f"{what} {path!r} not found")
    design = load_design(path)
    note_inherited(design, path)
    return design


#: notes for stderr, printed once the command has succeeded (an error stays one line)
NOTES: list[str] = []


def note_inherited(design, source) -> None:
    """Note ``hcde: note: d.toml takes from its based_on set: ring_radius = 10 mm, ...``."""
    if design.inherited:
        listed = ", ".join(f"{key} = {value}" for key, value in design.inherited)
        NOTES.append(f"hcde: note: {source} takes from its based_on set: {listed}")


def flush_notes(*, show: bool) -> None:
    """Print the collected notes on stderr (``show``) and forget them."""
    if show:
        for line in NOTES:
            print(line, file=sys.stderr)
    NOTES.clear()


def make_actuator(args):
    steps = getattr(args, "steps", None)
    steps = DEFAULT_STEPS if steps is None else steps
    return Actuator(load_design_arg(args), steps=steps, grid_tolerance=grid_tolerance(args))


def grid_tolerance(args) -> float | None:
    """The ``--grid-tolerance`` of a command (None: the design's, else the default),
    checked: one line for a value out of range."""
    value = getattr(args, "grid_tolerance", None)
    return None if value is None else check_grid_tolerance(value, "--grid-tolerance")


def quantity(text, kind: str, name: str, *, normalized: bool = False) -> float:
    """A CLI value: SI from text with a unit, or a plain number with --normalized."""
    if text is None:
        return None
    if normalized:
        try:
            v = float(text)
        except ValueError:
            raise ConfigError(f"{name}: with --normalized give a plain number, got {text!r}") from None
        if not math.isfinite(v):
            raise ConfigError(f"{name}: must be finite, got {text!r}")
    else:
        v = parse_quantity(text, kind, name)
    if kind == "voltage" and not v >= 0:  # no sign: the dielectric depends on V^2 (hcde.limits)
        raise ConfigError(f"{name}: must be {limits.RANGES['voltage'].text()}, got {text!r} "
                          "(the dielectric depends on the square of the voltage)")
    if kind == "field" and not limits.RANGES["breakdown_field"].contains(v):
        # a field given on the command line is a breakdown field: a limit, > 0
        raise ConfigError(f"{name}: must be {limits.RANGES['breakdown_field'].text()}, "
                          f"got {text!r}")
    return v


def kind_of(text: str, kinds: tuple[str, ...], name: str) -> str:
    """Which of ``kinds`` the unit of ``text`` belongs to (e.g. length or force)."""

    for kind in kinds:
        try:
            parse_quantity(text, kind, name)
            return kind
        except ValueError:
            continue
    raise ConfigError(f"{name}: {text!r} is not a {' or a '.join(kinds)}")


# the printers of every front end (re-exported for the commands)
print_json = output.print_json
progress_bar = output.progress_bar


#: ``name_normalized`` beside a JSON's SI values (:func:`hcde.io.output.with_normalized_twins`)
with_normalized_twins = output.with_normalized_twins


def add_progress_option(parser) -> None:
    """``--progress`` / ``--no-progress``: a bar on stderr while the command works (shown on a
    terminal by default); stdout keeps only the command's output (e.g. its --json)."""
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show the progress on stderr, or hide it with --no-progress "
                             "(default: shown when stderr is a terminal)")


def use_progress(args) -> None:
    """Show progress as the parsed options say (``--progress`` / ``--no-progress``)."""
    output.set_progress(getattr(args, "progress", None))


#: the units of every command's text output (:data:`hcde.units.TEXT_UNITS`) and their
#: printer (:func:`hcde.units.shown`), re-exported for the commands
TEXT_UNITS = units.TEXT_UNITS
shown = units.shown
