"""A Richardson estimate of a membrane shot's discretisation error.

A solved shot is repeated on a grid of half the steps at the same start (stretch,
pressure, field, contact radius); with the scheme's order q (RK4: 4) the shot's own grid
is then in error by about ``(out_half - out) / (2^q - 1)``. A membrane's estimate is the
largest of its clamp and apex height errors over the ring radius (lambda_p, in its own
units) and of its share of the fluid volume's error over the pair's fluid volume: what a
re-integration of the state on an exact grid would find off in the equations of the
pair (clamps and volume) and in the stroke.

The pair's error control (:mod:`hcde.actuator.grid`) refines a membrane's grid where
this estimate is above its tolerance; a :class:`~hcde.results.State` reports it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np

from hcde import limits
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane, design_membranes
from hcde.membrane.outputs import OUT

#: order of each scheme's error in the step
ORDERS = {"rk4": 4, "rk6": 6}
#: the fewest steps a membrane's grid may have for an estimate (its half has eight)
MIN_STEPS = 16


@functools.lru_cache(maxsize=256)
def with_steps(membrane: Membrane, steps: int) -> Membrane:
    """``membrane`` on a grid of ``steps`` (kept: a sweep asks for the same ones again)."""
    if type(membrane) is not Membrane or not limits.RANGES["steps"].contains(steps):
        return replace(membrane, steps=steps)
    # a copy with its grid changed: the rest of a validated membrane holds, and a new
    # design's first estimate would spend a fifth of its cost validating it again
    twin = object.__new__(Membrane)
    twin.__dict__.update(membrane.__dict__)
    object.__setattr__(twin, "steps", int(steps))
    return twin


@functools.lru_cache(maxsize=64)
def design_grid(design, top_steps: int, bottom_steps: int) -> tuple[Membrane, Membrane]:
    """The membranes of a design on the given grids (kept, as :func:`with_steps`)."""
    return design_membranes(design, top_steps, bottom_steps)


def plain(membrane) -> bool:
    """Whether ``membrane`` has an estimate: a plain :class:`Membrane` of at least
    :data:`MIN_STEPS` steps (a membrane carrying a viscous history has that history on
    its own grid, which halving would not carry over)."""
    return type(membrane) is Membrane and membrane.steps >= MIN_STEPS


def membrane_error(membrane, kind: int, s: float, p: float, e2: float, B: float,
                   out: np.ndarray, volume_share: float, volume_ref: float) -> float:
    """One membrane's estimate at a solved shot ``out`` (see the module docstring):
    ``volume_share`` turns its volume into the pair's (kv for the bottom membrane) and
    ``volume_ref`` is the pair's fluid volume. NaN for a membrane without one (not
    :func:`plain`), inf where the half grid's shot fails."""
    if not plain(membrane):
        return math.nan
    return _error(membrane, _half_shot(membrane, kind, s, p, e2, B), out, volume_share,
                  volume_ref)


def _half_shot(membrane, kind, s, p, e2, B):
    """The outputs of ``membrane``'s shot at half its steps (None where it fails)."""
    sh = with_steps(membrane, membrane.steps // 2).shot(kind, s, p, e2, B)
    return sh.out if sh.status == K.OK else None


def _error(membrane, half, out, volume_share, volume_ref) -> float:
    """:func:`membrane_error` from the half grid's outputs ``half``."""
    if half is None:
        return math.inf
    n = membrane.steps
    c, o = half, out
    lam = membrane.prestretch
    err = max(abs(c[OUT.r_end] - o[OUT.r_end]) / lam, abs(c[OUT.z_end] - o[OUT.z_end]) / lam,
              volume_share * abs(c[OUT.volume] - o[OUT.volume]) / volume_ref)
    return float(err) / ((n / (n // 2)) ** ORDERS.get(membrane.scheme, 4) - 1.0)


def pair_errors(top, bottom, kp: float, kv: float, st: float, p: float, B: float, sb: float,
                e2: float, top_out: np.ndarray, bottom_out: np.ndarray) -> tuple[float, float]:
    """(top, bottom) estimates of a state of a pair: the top punched on a contact disc of
    reference radius B (free when 0), the bottom free at the squared field e2; ``kp`` and
    ``kv`` turn the pressure and the volume between the membranes' units."""
    ref = max(abs(float(top_out[OUT.volume])) + kv * abs(float(bottom_out[OUT.volume])), 1e-12)
    if not (plain(top) and bottom is top and B == 0.0 and sb == st and kp == 1.0
            and e2 == 0.0):
        e_t = membrane_error(top, K.PUNCH if B > 0 else K.APEX, st, p, 0.0, B, top_out, 1.0, ref)
        e_b = membrane_error(bottom, K.APEX, sb, kp * p, e2, 0.0, bottom_out, kv, ref)
        return e_t, e_b
    # one membrane for both at the same start (a symmetric pair at rest): the same half
    # grid's shot, made once
    half = _half_shot(top, K.APEX, st, p, 0.0, 0.0)
    return (_error(top, half, top_out, 1.0, ref), _error(bottom, half, bottom_out, kv, ref))


def largest(errors) -> float:
    """The largest of some estimates, NaN when none was made."""
    known = [e for e in errors if not math.isnan(e)]
    return max(known) if known else math.nan


__all__ = ["MIN_STEPS", "ORDERS", "design_grid", "largest", "membrane_error", "pair_errors",
           "plain", "with_steps"]
