"""Pieces shared by the subcommands: design argument, quantities, JSON, progress."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from hcde.errors import ConfigError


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
    parser.add_argument("--steps", type=int, default=None,
                        help="RK4 steps per membrane (default 120; error ~ steps^-4)")


def load_design_arg(args):
    from hcde.io.config import load_design

    path = getattr(args, "design", None)
    if path is not None and not Path(path).exists():
        raise ConfigError(f"design file {path!r} not found")
    return load_design(path)


def make_actuator(args):
    from hcde.actuator import Actuator
    from hcde.membrane.model import DEFAULT_STEPS

    steps = getattr(args, "steps", None)
    steps = DEFAULT_STEPS if steps is None else steps
    return Actuator(load_design_arg(args), steps=steps)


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
        return v
    from hcde.io.units import parse_quantity

    return parse_quantity(text, kind, name)


def kind_of(text: str, kinds: tuple[str, ...], name: str) -> str:
    """Which of ``kinds`` the unit of ``text`` belongs to (e.g. length or force)."""
    from hcde.io.units import parse_quantity

    for kind in kinds:
        try:
            parse_quantity(text, kind, name)
            return kind
        except ValueError:
            continue
    raise ConfigError(f"{name}: {text!r} is not a {' or a '.join(kinds)}")


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    return value


def print_json(obj) -> None:
    """JSON on stdout; NaN and inf become null so that every parser reads it."""
    json.dump(_clean(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def progress_bar(total: int, desc: str, *, disable: bool | None = None):
    """A tqdm bar on stderr (hidden when stderr is not a terminal, unless forced)."""
    from tqdm import tqdm

    if disable is None:
        disable = not sys.stderr.isatty()
    return tqdm(total=total, desc=desc, disable=disable, file=sys.stderr, leave=False)
