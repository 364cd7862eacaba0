"""The rest state: no voltage, no punch, the design's fluid.

The fluid is given by the top membrane's rest apex height or by its volume. By height,
the top membrane's free state at that height fixes the pressure, and the bottom
membrane, inflated from flat, must hold it: a pressure above the largest the bottom's
inflation reaches (its pressure maximum, found once per membrane and kept:
:func:`~hcde.membrane.characteristics.rising_inflation`) is refused at once, with the two
numbers, after the few shots of the top's state. By volume, the pair is filled from flat to it
(:func:`filled_to_volume`): the state the filling reaches is the rest. Either way the
answer is polished as one problem of the pair and built with its verdict.
"""

from __future__ import annotations

import numpy as np

from hcde.actuator.pair import PairProblem
from hcde.actuator.problems import bottom_at_pressure, family_function, free_problem
from hcde.actuator.states import build_state, solve_point
from hcde.design import DEFAULT_GRID_TOLERANCE
from hcde.errors import HCDEError, Infeasible, NoEquilibrium, SolverError
from hcde.membrane import kernel as K
from hcde.membrane.characteristics import (
    CHARACTERISTIC_NODES,
    first_crossing,
    inflated_to_pressure,
    membrane_scales,
    pressure_maximum,
    rising_inflation,
)
from hcde.membrane.outputs import KERNEL_ENDS
from hcde.results import State
from hcde.solvers.curves import trace_curve
from hcde.units import quoted, shown


def filled_to_volume(pair, total: float):
    """(st, p, sb) of the pair at no load filled from flat to the total volume ``total``
    [top A^3]: the state the filling reaches (the rest of a design given by its volume);
    None when the fill ends first (a membrane fails, the pressure passes a maximum that
    cannot hold the volume)."""
    fun = family_function(pair, ("st", "p", "sb", "total"), {"e2": 0.0})
    x0 = np.array([pair.top.prestretch, 0.0, pair.bottom.prestretch, 0.0])
    top_scale = membrane_scales(pair.top, max(total, 1e-6))
    scales = np.array([top_scale[0], top_scale[1], top_scale[0], max(total, 1e-6)])
    curve = trace_curve(fun, x0, np.array([0.0, 0.0, 0.0, 1.0]), scales=scales,
                        max_step=0.05, first_step=0.01,
                        stop=lambda x, aux: x[3] >= total, lower=np.array(
                            [1e-3, -np.inf, 1e-3, -np.inf]), tol=1e-10,
                        max_points=CHARACTERISTIC_NODES, **KERNEL_ENDS)
    x = first_crossing(curve, curve.x[:, 3], total)
    return None if x is None else x[:3]


def largest_pressure(membrane):
    """(pressure maximum, apex height) of a free membrane in its own units, or None."""
    try:
        pm = pressure_maximum(membrane)
    except HCDEError:
        return None
    return pm.pressure, pm.apex_height


#: ends of a rising inflation past which no pressure above its largest can be held
_CLOSED_ENDS = ("pressure_maximum", "stretch_limit")


def bottom_at_rest(design, pair, top) -> float:
    """The bottom membrane's apex stretch at rest, where its inflation from flat first
    reaches the pressure the top needs at its apex height (``top``: the top's free state).

    Raises
    ------
    hcde.errors.Infeasible
        If that pressure is above the largest the bottom's inflation reaches.
    hcde.errors.NoEquilibrium
        If the bottom finds no equilibrium at that pressure otherwise.
    """
    d = design
    needed = pair.kp * top.pressure  # bottom units
    prob = bottom_at_pressure(pair, top.apex_stretch, top.pressure)
    try:
        inflation = rising_inflation(pair.bottom)
    except HCDEError:
        inflation = None
    if inflation is not None and inflation.end in _CLOSED_ENDS and needed > inflation.largest:
        p_max = inflation.largest * d.bottom.pressure_unit
        what = ("its pressure maximum" if inflation.end == "pressure_maximum"
                else "where its inflation reaches the stretch limit of its material")
        raise Infeasible(
            f"rest state: no equilibrium can hold this fluid: the top membrane at apex_height "
            f"{quoted(d.apex_height, 'length')} needs a fluid pressure of "
            f"{top.pressure * d.top.pressure_unit:.6g} Pa, but the bottom membrane holds at "
            f"most {p_max:.6g} Pa ({what}, at apex height "
            f"{shown(inflation.apex_height * d.bottom.length_unit, 'length')}); lower the apex "
            "height or "
            "stiffen the bottom membrane")
    if inflation is not None and needed <= inflation.largest:
        # on the rising part the pressure is met once: Newton from the interpolated stretch
        try:
            sb = solve_point(prob, [inflation.stretch_at(needed)],
                             "rest state (bottom membrane)").x[0]
            if sb <= inflation.apex_stretch * (1 + 1e-9):
                return float(sb)
        except HCDEError:
            pass
    # a law whose inflation has no located maximum: the bottom inflated from flat, traced
    try:
        reached = inflated_to_pressure(pair.bottom, needed)
        if reached is None:
            raise NoEquilibrium("its inflation ends below that pressure")
        return float(solve_point(prob, [reached[0]], "rest state (bottom membrane)").x[0])
    except HCDEError as exc:
        p_si = top.pressure * d.top.pressure_unit
        limit = largest_pressure(pair.bottom)
        if limit is not None and limit[0] < needed:
            p_max = limit[0] * d.bottom.pressure_unit
            raise Infeasible(
                f"rest state: no equilibrium can hold this fluid: the top membrane at "
                f"apex_height {quoted(d.apex_height, 'length')} needs a fluid pressure of "
                f"{p_si:.6g} Pa, but the bottom membrane holds at most {p_max:.6g} Pa (its "
                f"pressure maximum, at apex height "
                f"{shown(limit[1] * d.bottom.length_unit, 'length')}); lower the apex height "
                "or stiffen the bottom membrane") from None
        raise NoEquilibrium(
            f"rest state: with the top membrane at apex_height {quoted(d.apex_height, 'length')} "
            "the fluid "
            f"pressure is {p_si:.6g} Pa, and the bottom membrane finds no equilibrium at that "
            f"pressure (above its pressure maximum, or on another branch); give the fluid by "
            f"volume instead ({exc})") from None


def _top_at_rest(design, pair, where: str, **fluid):
    """The top membrane's free state at its rest fluid; its failure says which fluid in the
    design's units (the membrane's own message has only its normalised ones, in A)."""
    try:
        return pair.top.free_state(**fluid)
    except SolverError as exc:
        unit = shown(design.top.length_unit, "length")
        raise type(exc)(f"rest state: the top membrane {where} (A = {unit}): {exc}") from None


def rest_state(design, pair, steps: int, grid_tolerance: float = DEFAULT_GRID_TOLERANCE
               ) -> tuple[State, PairProblem, float]:
    """The rest state of a design: (state, its problem with its Jacobian, total volume).

    The total volume 2 V0 is in the top membrane's units (/ A^3).

    Raises
    ------
    hcde.errors.NoEquilibrium
        If no equilibrium holds the design's fluid (e.g. the bottom membrane cannot
        reach the pressure the top one needs at its apex height).
    """
    d = design
    if d.apex_height is not None:
        h0 = d.apex_height / d.top.length_unit
        top = _top_at_rest(d, pair, f"at apex_height {quoted(d.apex_height, 'length')}",
                           apex_height=h0)
        sb = top.apex_stretch if pair.identical else bottom_at_rest(design, pair, top)
        # an identical pair: the bottom is the top's mirror image (the same shot)
        bottom_volume = (top.volume if pair.identical
                         else pair.bottom.shot(K.APEX, sb, pair.kp * top.pressure).volume)
        total = top.volume + pair.kv * bottom_volume
        x0 = [top.apex_stretch, top.pressure, sb]
    else:
        total = d.volume / d.top.volume_unit
        top = _top_at_rest(d, pair, f"filled with half the volume {quoted(d.volume, 'volume')}",
                           volume=total / 2)
        if pair.identical:
            x0 = [top.apex_stretch, top.pressure, top.apex_stretch]
        else:
            # the state the filling reaches, from flat: the rest of this volume
            x0 = filled_to_volume(pair, total)
            if x0 is None:
                raise NoEquilibrium(
                    f"rest state: filling the pair from flat does not reach the volume "
                    f"{quoted(d.volume, 'volume')} (a membrane fails, or the pressure passes a "
                    "maximum first)")
    prob = free_problem(pair, total)
    pt = solve_point(prob, x0, "rest state")
    return build_state(pair, design, steps, prob, pt, "rest", rest_height=None,
                       grid_tolerance=grid_tolerance), prob, total


def rest_at_volume(design, pair, steps: int, total: float, guess, what: str,
                   grid_tolerance: float = DEFAULT_GRID_TOLERANCE) -> State:
    """The rest state of ``pair`` holding the total volume ``total`` [top A^3], from
    ``guess`` (st, p, sb): the rest of a pair whose membranes carry a frozen history."""
    prob = free_problem(pair, total)
    pt = solve_point(prob, guess, what)
    return build_state(pair, design, steps, prob, pt, "rest", rest_height=None,
                       grid_tolerance=grid_tolerance)


__all__ = ["bottom_at_rest", "filled_to_volume", "largest_pressure", "rest_at_volume", "rest_state"]
