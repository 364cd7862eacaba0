"""The state at a stroke: the voltage branch from rest where the apex has moved by ``d``.

Along the voltage branch from rest the apical displacement grows through the maximum
voltage (where the voltage turns back, the displacement does not) until the branch ends
or turns back in displacement. The state at a stroke is therefore the free pair with the
top's apex held at h0 - d and the voltage unknown
(:func:`~hcde.actuator.problems.height_problem`), on that branch; under voltage control
its verdict is that of any state (past the maximum voltage it is unstable).

Two ways to it. Before the branch has been traced, a quick march in d from rest
(:func:`march_to_stroke`) vouches for its answer only where every state lies inside the
branch's named ends (:func:`~hcde.actuator.ends.inside_branch_ends`), the voltage stays
above zero and each answer lies near its prediction; otherwise, and once it is traced,
the traced branch decides (:func:`traced_stroke_state`): the first point where the
displacement reaches d, or :class:`~hcde.errors.StrokeNotReached` with the largest stroke
the branch reaches and why it goes no further.
"""

from __future__ import annotations

import numpy as np

from hcde.actuator.branches import height_point
from hcde.actuator.ends import inside_branch_ends
from hcde.errors import HCDEError, NoEquilibrium, StrokeNotReached
from hcde.results import State
from hcde.solvers.march import REACHED, Abort, march
from hcde.solvers.newton import max_abs


def stroke_state(act, d: float) -> State:
    """The state on the voltage branch from rest at apical displacement ``d`` [top A].

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    d : float
        Apical displacement of the top membrane below its rest height / A_top, > 0.

    Returns
    -------
    State
        Control "voltage", the voltage found; its verdict as any voltage state's.

    Raises
    ------
    hcde.errors.StrokeNotReached
        If the branch from rest never reaches ``d`` (the message names the largest stroke
        it reaches and why it goes no further).
    hcde.errors.NoEquilibrium
        If there is no voltage branch from rest (an unstable rest state).
    """
    if d == 0.0:
        return act.rest()
    rest = act.rest()
    if rest.stable is False:
        raise NoEquilibrium("no voltage branch from rest: the rest state is unstable (the "
                            "actuator is bistable at this fluid volume)")
    if act.known_voltage_branch() is None:
        state = march_to_stroke(act, d)
        if state is not None:
            return state
    return traced_stroke_state(act, d)


def traced_stroke_state(act, d: float) -> State:
    """:func:`stroke_state` from the traced branch (traced up to its maximum voltage first,
    and on to its end only when the stroke lies beyond)."""
    branch = act.voltage_branch(whole=False)
    hit = branch.at_displacement(d)
    if hit is None and branch.end_status == "stopped":
        branch = act.voltage_branch()
        hit = branch.at_displacement(d)
    if hit is None:
        raise _not_reached(act, branch, d)
    sigma, guess = hit
    prob, pt = height_point(act, d, guess)
    return act.build_state(prob, pt, "voltage", before_first_fold=sigma < branch.fold_sigma)


def _not_reached(act, branch, d: float) -> StrokeNotReached:
    top, bottom = act.design.top, act.design.bottom
    d_max, e, inside = branch.largest_displacement()
    if inside:
        reason = "max_displacement"
        why = (f"the branch turns back in displacement there (and ends further on: "
               f"{branch.end_message})")
    else:
        reason = branch.end_status
        why = f"the branch ends there: {branch.end_message}"
    return StrokeNotReached(
        f"stroke {d * top.length_unit:.6g} m ({d:.6g} A) is beyond the voltage branch from "
        f"rest: it reaches at most {d_max * top.length_unit:.6g} m ({d_max:.6g} A), at "
        f"{e * bottom.voltage_unit:.6g} V; {why}",
        largest_stroke=d_max * top.length_unit, reason=reason)


def march_to_stroke(act, d: float, *, steps: int = 3, max_halvings: int = 4) -> State | None:
    """The stroke state by a march in the displacement from rest, or None where the march
    cannot vouch for it (see the module docstring): the traced branch then decides.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator (its rest state stable).
    d : float
        Apical displacement / A_top, > 0.
    steps : int, default 3
        Equal first steps of the march (lengthened by half after each success).
    max_halvings : int, default 4
        How many times a step may be halved where Newton fails.

    Returns
    -------
    State or None
    """
    rest = act.rest()
    h0 = rest.normalized("top_apex_height")
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch, 0.0])
    try:
        tangent = _rest_tangent(act, h0, x_rest)
    except (HCDEError, np.linalg.LinAlgError):
        return None
    last = {"x": x_rest, "e2": 0.0, "rising": True}

    def predict(points, q):
        if len(points) < 3:
            q_last, x_last = points[-1]
            return x_last + (q - q_last) * (tangent if len(points) == 1 else
                                            (x_last - points[-2][1]) / (q_last - points[-2][0]))
        (qa, xa), (qb, xb), (qc, xc) = points[-3:]
        # the quadratic through the last three solutions
        la = (q - qb) * (q - qc) / ((qa - qb) * (qa - qc))
        lb = (q - qa) * (q - qc) / ((qb - qa) * (qb - qc))
        lc = (q - qa) * (q - qb) / ((qc - qa) * (qc - qb))
        return la * xa + lb * xb + lc * xc

    def solve(q, guess):
        try:
            return height_point(act, q, guess)
        except HCDEError:
            return None

    def accept(q, answer, guess):
        _, pt = answer
        e2 = float(pt.x[3])
        if not e2 > 0.0 or not inside_branch_ends(act, pt.x, pt.top_out, pt.bottom_out):
            raise Abort  # at or past a named end of the branch: the traced branch decides
        if max_abs(pt.x - guess) > max_abs(guess - last["x"]) + 1e-9:
            return False  # farther from the prediction than it moved: another branch?
        last["rising"] = last["rising"] and e2 > last["e2"]
        last["x"], last["e2"] = pt.x, e2
        return True

    run = march(solve, x_rest, 0.0, d, step=d / steps, grow=1.5, shrink=0.5,
                max_halvings=max_halvings, predict=predict, accept=accept, snap=1e-9,
                solution=lambda answer: answer[1].x)
    if run.status != REACHED:
        return None
    prob, pt = run.answer
    return act.build_state(prob, pt, "voltage", before_first_fold=last["rising"])


def _rest_tangent(act, h0: float, x_rest: np.ndarray) -> np.ndarray:
    """d(st, p, sb, e2)/dd of the branch at rest, from the height problem's Jacobian (the
    height equation's right-hand side is h0 - d)."""
    prob = act.height_problem(h0)
    ev = prob.evaluate(x_rest)
    if ev.status != 0:
        raise NoEquilibrium("the rest state cannot be evaluated as a height problem")
    rhs = np.zeros(len(x_rest))
    rhs[prob.equations.index("height_t")] = -1.0
    return np.linalg.solve(ev.J, rhs)


__all__ = ["march_to_stroke", "stroke_state", "traced_stroke_state"]
