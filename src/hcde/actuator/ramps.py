"""Ramps of the voltage from rest: the quick way to the states of the stable branch.

A ramp needs no trace of the branch: each level starts from a prediction along the
branch (its tangent, or the polynomial in e2 through the last solutions) and is solved
by Newton, its Newton iterations compiled a run of levels at a time
(:meth:`~hcde.actuator.pair.PairProblem.quick_ramp`). A ramp vouches only for states
clearly on the stable branch from rest (the stroke grows, the answer lies near its
prediction, inside every named end, verdict ok and clearly before the maximum); where it
cannot, it stops and the caller asks the traced branch (:mod:`hcde.actuator.branches`),
which alone can tell which state is meant near or past the maximum voltage.

The functions take the :class:`~hcde.actuator.Actuator` (its public interface: its rest
state, its problems and its State builder).
"""

from __future__ import annotations

import numpy as np

from hcde.actuator.ends import inside_branch_ends
from hcde.actuator.fastpair import (
    RAMP_DONE,
    RAMP_HISTORY,
    RAMP_STOP,
    ramp_goes_on,
    ramp_prediction,
)
from hcde.actuator.pair import PairProblem, SolvedPoint, ramp_arrays
from hcde.actuator.states import solve_point
from hcde.actuator.verdict import close
from hcde.errors import HCDEError
from hcde.membrane.outputs import OUT
from hcde.results import State
from hcde.solvers.march import REACHED, Abort, march, secant
from hcde.solvers.newton import max_abs, solve_small

#: levels of a sweep solved per call of the compiled ramp (states a ramp that stops early
#: may have solved in vain, against the call's overhead)
RAMP_CHUNK = 32


def ramp_voltage(act, e2: float, *, steps: int = 3, max_halvings: int = 2) -> State | None:
    """Ramp the voltage up from rest in a few steps: the quick way to one state.

    The squared field rises from 0 in ``steps`` equal steps (halved where
    Newton fails or lands farther from the prediction than the prediction
    moved, at most ``max_halvings`` times), each started on the branch's
    tangent at the last solution; only the last step builds a :class:`State`.
    The answer is accepted when the stroke grew at every step, every state
    lies inside the branch's named ends, and the final state is ok and clearly
    before the maximum; otherwise None, and the caller asks the traced branch,
    which alone can tell which state is meant near or past the maximum voltage.

    Parameters
    ----------
    e2 : float
        Squared normalised voltage of the bottom membrane [-].
    steps : int, default 3
        Number of equal steps in e2.
    max_halvings : int, default 2
        How many times the step may be halved where Newton fails.

    Returns
    -------
    State or None
        The stable state at e2, or None when the ramp cannot vouch for one.
    """
    rest = act.rest()
    if rest.stable is not True or e2 <= 0.0:
        return None
    h0 = rest.normalized("top_apex_height")
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    slopes = {0.0: field_slope(act.rest_problem or act.voltage_problem(0.0), x_rest)}
    last = {"x": x_rest, "d": 0.0}  # the last accepted state's unknowns and stroke

    def predict(points, level):
        e_last, x_last = points[-1]
        slope = slopes.get(e_last)
        # the branch's tangent where it is known, else the secant
        return x_last + (level - e_last) * slope if slope is not None else secant(points, level)

    def solve(level, guess):
        prob = act.voltage_problem(level)
        try:
            return prob, solve_point(prob, guess, f"voltage state (e2 = {level:.6g})", maxiter=8,
                                     slow_after=5, max_halvings=3, far=True)
        except HCDEError:
            return None

    def accept(level, answer, guess):
        prob, pt = answer
        d = h0 + float(pt.top_out[OUT.z_end])
        # an answer farther from the tangent's prediction than the prediction moved
        # is not on this branch (another branch past the maximum): a shorter step
        near = (guess is last["x"]
                or max_abs(pt.x - guess) <= max_abs(guess - last["x"]) + 1e-9)
        if not inside_branch_ends(act, [*pt.x, level], pt.top_out, pt.bottom_out):
            raise Abort  # past a named end of the branch: the traced branch decides
        if d > last["d"] and near:
            if level != e2:
                slopes[level] = field_slope(prob, pt.x)
            last["x"], last["d"] = pt.x, d
            return True
        if level == e2 and d <= last["d"]:
            raise Abort  # the stroke stopped growing: near or past the maximum
        return False

    run = march(solve, x_rest, 0.0, e2, step=e2 / steps, grow=1.0, shrink=0.5,
                max_halvings=max_halvings, predict=predict, accept=accept, snap=1e-9,
                solution=lambda answer: answer[1].x)
    if run.status != REACHED:
        return None
    prob, pt = run.answer
    state = act.build_state(prob, pt, "voltage", before_first_fold=True)
    return state if clearly_stable(act, state) else None


def clearly_stable(act, state: State) -> bool:
    """Whether a state of a quick ramp is ok and clearly before the maximum voltage.

    At the maximum the stability sum vanishes; a ramp's state whose sum is below a
    millionth of the rest's is at the fold to within round-off in the voltage, where
    only the traced branch can tell the fold state (verdict "fold") from its stable
    neighbour.
    """
    return state.verdict == "ok" and state.stability > 1e-6 * abs(act.rest().stability)


def field_slope(problem: PairProblem, x: np.ndarray) -> np.ndarray | None:
    """dx/de2 of the free branch at a solved state x of ``problem`` (None if not found).

    From the Jacobian of Newton's last iterate (within 1e-4 of x: a predictor's
    accuracy) and dF/de2: the field's column of that Jacobian where the compiled Newton
    left one, else one shot of the bottom membrane.
    """
    last = problem.last_jacobian
    ev = (last[1] if last is not None and last[1].J is not None and close(last[0], x)
          else problem.evaluate(x))
    if ev.status != 0:
        return None
    column = ev.bottom_jac.get(2) if ev.bottom_jac else None
    dF = problem.field_sensitivity(x, column)
    if dF is None:
        return None
    try:
        return solve_small(ev.J, -dF)
    except np.linalg.LinAlgError:
        return None


def ramp_states(act, levels, *, progress=None) -> list[State]:
    """States at rising squared fields ``levels`` along the ramp from rest (a sweep).

    Each state starts from the polynomial in e2 through the last
    :data:`~hcde.actuator.fastpair.RAMP_HISTORY` solutions (Newton only: no trace of the
    branch; on a fine sweep most states converge at the prediction, one Jacobian; the
    others take a step and a residual check) and is built with its verdict. The Newton
    iterations of a run of levels are compiled in one call
    (:meth:`~hcde.actuator.pair.PairProblem.quick_ramp`, :data:`RAMP_CHUNK` levels);
    a level it gives up on is solved by the damped Newton. The ramp stops
    at the first level whose state is not clearly on the stable branch from
    rest: Newton fails, the stroke stops growing, the answer lies far from the
    prediction (a jump to another branch), or the verdict is not "ok". The
    states before it are returned (the caller continues on the traced branch,
    which alone can tell which state is meant near or past the maximum).

    Parameters
    ----------
    levels : sequence of float
        Rising squared normalised voltages e2 = (Phi / (H sqrt(mu/eps)))^2 [-]; a
        first level 0 gives the rest state.
    progress : callable, optional
        Called as ``progress(done, total)`` after each state.

    Returns
    -------
    list of State
        The states of the first levels, in order, up to the first one the ramp
        cannot vouch for (empty when the rest state is not stable).
    """
    rest = act.rest()
    states: list[State] = []
    if rest.stable is not True:
        return states
    h0 = rest.normalized("top_apex_height")
    done = [(0.0, np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch]))]
    d_last = 0.0
    levels = [float(v) for v in levels]

    def accept(i, level, prob, pt, kept=None) -> bool:
        # the checks a ramp's state passes besides its stroke and its prediction; ``kept``:
        # the point the predictor keeps for the level (fastpair._kept_point, where it
        # converged at its prediction), None for pt.x
        nonlocal done, d_last
        if not inside_branch_ends(act, [*pt.x, level], pt.top_out, pt.bottom_out):
            return False
        state = act.build_state(prob, pt, "voltage", before_first_fold=True)
        if not clearly_stable(act, state):
            return False
        states.append(state)
        done = done[-(RAMP_HISTORY - 1):] + [(level, pt.x if kept is None else kept)]
        d_last = h0 + float(pt.top_out[OUT.z_end])
        if progress is not None:
            progress(i + 1, len(levels))
        return True

    i = 0
    while i < len(levels):
        level = levels[i]
        if level <= done[-1][0]:
            if level == 0.0 and not states:
                states.append(rest)
                if progress is not None:
                    progress(i + 1, len(levels))
                i += 1
                continue
            break
        # the rising levels from here, a chunk at a time, by the compiled ramp
        j = i + 1
        while j < len(levels) and j - i < RAMP_CHUNK and levels[j] > levels[j - 1]:
            j += 1
        ramp = act.voltage_problem(level).quick_ramp(levels[i:j], done, h0, d_last)
        guess = None
        if ramp is not None:
            count, ended, rows = ramp
            for k in range(count):
                prob = act.voltage_problem(levels[i + k])
                info = rows["info"][k]
                prob.adopt_jacobian(info[3:6], rows["top_jac"][k], rows["bottom_jac"][k])
                pt = SolvedPoint(rows["x"][k], rows["top_out"][k], rows["bottom_out"][k],
                                 float(info[2]))
                if not accept(i + k, levels[i + k], prob, pt, rows["kept"][k]):
                    return states
            i += count
            if ended == RAMP_STOP:
                break
            if ended == RAMP_DONE:
                continue
            # RAMP_HANDOVER: this level by the damped Newton alone (the compiled one
            # gave up on it from this very guess)
            level, guess = levels[i], rows["guess"][count]
        done_e, done_x, n_done = ramp_arrays(done)
        if guess is None:
            guess = np.empty(3)
            ramp_prediction(done_e, done_x, n_done, level, guess)
        prob = act.voltage_problem(level)
        try:
            pt = solve_point(prob, guess, f"voltage state (e2 = {level:.6g})", maxiter=8,
                             slow_after=5, max_halvings=3, quick=ramp is None)
        except HCDEError:
            break
        d = h0 + float(pt.top_out[OUT.z_end])
        if not (ramp_goes_on(pt.x, guess, done_x[n_done - 1], n_done, d, d_last)
                and accept(i, level, prob, pt, prob.kept_point)):
            break
        i += 1
    return states


__all__ = ["RAMP_CHUNK", "clearly_stable", "field_slope", "ramp_states", "ramp_voltage"]
