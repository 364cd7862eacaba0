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

import math
from dataclasses import dataclass

import numpy as np

from hcde.actuator.branches import height_point, hermite_point, hermite_root, trace_to_maximum
from hcde.actuator.ends import inside_branch_ends
from hcde.actuator.states import solve_point
from hcde.errors import HCDEError, NoEquilibrium, StrokeNotReached
from hcde.membrane.outputs import OUT
from hcde.results import State
from hcde.solvers.march import REACHED, STOPPED, Abort, march
from hcde.solvers.newton import max_abs
from hcde.solvers.roots import brentq
from hcde.units import quoted, shown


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
    """:func:`stroke_state` from the traced branch: the part traced so far where it holds
    the stroke, else the whole branch (traced once, when the march from rest has not
    reached the stroke: it lies near or past the maximum voltage, or beyond the branch)."""
    known = act.known_voltage_branch()
    hit = None if known is None else known.at_displacement(d)
    branch = known
    if hit is None:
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
        f"stroke {shown(d * top.length_unit, 'length')} ({d:.6g} A) is beyond the voltage "
        f"branch from rest: it reaches at most {shown(d_max * top.length_unit, 'length')} "
        f"({d_max:.6g} A), at {quoted(e * bottom.voltage_unit, 'voltage')}; {why}",
        largest_stroke=d_max * top.length_unit, reason=reason)


@dataclass
class _Point:
    q: float  #: apical displacement / A_top
    x: np.ndarray  #: (st, p, sb, e2)
    tangent: np.ndarray  #: dx/dq
    problem: object = None  #: the height problem solved (None at rest)
    solved: object = None  #: its SolvedPoint


class DisplacementMarch:
    """The voltage branch from rest followed in the apical displacement q (top A).

    Each step solves the height problem (the voltage unknown) from the branch's tangent at
    the last state (dx/dq from the problem's Jacobian there), so that Newton needs two or
    three iterations; a state is accepted only inside every named end of the branch, with
    the voltage above zero and near its prediction. The march follows the branch through
    the maximum voltage (the voltage turns back, q does not) and stops where q would turn
    back or a named end comes: there the traced branch decides.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator; the march starts from its rest state (q = 0, voltage off).
    max_halvings : int, default 4
        How many times a step may be halved where Newton fails or lands off the tangent's
        prediction before the march stalls.
    """

    def __init__(self, act, *, max_halvings: int = 4):
        self.act = act
        self.max_halvings = max_halvings
        rest = act.rest()
        self.h0 = rest.normalized("top_apex_height")
        x = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch, 0.0])
        self.points = [_Point(0.0, x, _tangent(act.height_problem(self.h0), x))]
        self.rising = True  #: the voltage rose at every accepted state

    def _solve(self, q, guess):
        # from the tangent's prediction Newton converges in two or three iterations: one
        # that does not is near a turn in q, where a shorter step (or the engine) is due
        try:
            return height_point(self.act, q, guess, maxiter=8, slow_after=5, max_halvings=2)
        except HCDEError:
            return None

    def _predict(self, q):
        last = min(self.points, key=lambda pnt: abs(pnt.q - q))
        return last.x + (q - last.q) * last.tangent

    def _accept(self, q, answer, guess):
        prob, pt = answer
        last = self.points[-1]
        e2 = float(pt.x[3])
        if not e2 > 0.0 or not inside_branch_ends(self.act, pt.x, pt.top_out, pt.bottom_out):
            raise Abort  # at or past a named end of the branch: the traced branch decides
        if max_abs(pt.x - guess) > 0.5 * max_abs(guess - last.x) + 1e-9:
            return False  # far from the tangent's prediction: another branch near?
        try:
            tangent = _tangent(prob, pt.x)
        except (HCDEError, np.linalg.LinAlgError):
            raise Abort from None  # a singular point of the height problem: a turn in q
        self.rising = self.rising and e2 > float(last.x[3])
        self.points.append(_Point(q, pt.x, tangent, prob, pt))
        return True

    @property
    def turned(self) -> bool:
        """Whether the voltage has passed its maximum (it falls at the last state)."""
        return float(self.points[-1].tangent[3]) <= 0.0

    def extend(self, target: float, *, steps: int = 2, stop_at_turn: bool = False) -> str:
        """March on from the last accepted state to the apical displacement q = ``target``.

        Parameters
        ----------
        target : float
            Apical displacement to reach / A_top, beyond the last accepted one.
        steps : int, default 2
            Equal first steps from the last accepted state to ``target`` (each success
            lengthens the step by half, each failure halves it).
        stop_at_turn : bool, default False
            Stop once the voltage has passed its maximum (it falls at the last accepted
            state) instead of following the branch through it.

        Returns
        -------
        str
            "reached" (the last accepted state is at ``target``), "turned" (with
            ``stop_at_turn``: the voltage passed its maximum first, or at ``target``) or
            "stalled" (a named end of the branch, a turn in q or a step that failed too
            often: the march cannot vouch beyond its last accepted state).
        """
        q0 = self.points[-1].q
        if stop_at_turn and self.turned:
            return "turned"
        run = march(self._solve, self.points[-1].x, q0, target, step=(target - q0) / steps,
                    grow=1.5, shrink=0.5, max_halvings=self.max_halvings,
                    predict=lambda points, q: self._predict(q), accept=self._accept, snap=1e-9,
                    stop=(lambda q, answer: self.turned) if stop_at_turn else None,
                    solution=lambda answer: answer[1].x)
        if run.status == REACHED:
            return "turned" if stop_at_turn and self.turned else "reached"
        return "turned" if run.status == STOPPED else "stalled"

    def state(self, *, before_first_fold: bool | None = None) -> State:
        """The State of the last accepted point (control "voltage").

        Parameters
        ----------
        before_first_fold : bool, optional
            Whether the state lies before the branch's first fold (the maximum voltage),
            as the State records it; None: whether the voltage rose at every accepted
            state (:attr:`rising`).

        Returns
        -------
        State
            The state at the last accepted apical displacement, the voltage found there.
        """
        last = self.points[-1]
        flag = self.rising if before_first_fold is None else before_first_fold
        return self.act.build_state(last.problem, last.solved, "voltage", before_first_fold=flag)

    def maximum(self) -> tuple[float, float]:
        """The apical displacement and the squared voltage at the maximum voltage.

        Once :attr:`turned`: the zero of de2/dq between the last accepted state where the
        voltage rose and the first where it falls (Brent), each trial point solved from the
        tangent at the nearer of the two.

        Returns
        -------
        q : float
            Apical displacement at the maximum voltage / A_top.
        e2 : float
            The squared normalised voltage there, (Phi / (H sqrt(mu/eps)))^2 in the bottom
            membrane's units [-].

        Raises
        ------
        hcde.errors.NoEquilibrium
            If a trial point between the two states cannot be solved.
        """
        i = next(k for k, pnt in enumerate(self.points) if float(pnt.tangent[3]) <= 0.0)
        lo, hi = self.points[i - 1], self.points[i]
        memo = {}

        def slope(q):
            if q == lo.q:
                return float(lo.tangent[3])
            if q == hi.q:
                return float(hi.tangent[3])
            near = lo if abs(q - lo.q) <= abs(q - hi.q) else hi
            got = self._solve(q, near.x + (q - near.q) * near.tangent)
            if got is None:
                raise NoEquilibrium("the maximum voltage could not be located on the march")
            memo[q] = got
            return float(_tangent(got[0], got[1].x)[3])

        q = brentq(slope, lo.q, hi.q, xtol=1e-12 * max(1.0, hi.q), rtol=1e-13)
        e2 = (float(memo[q][1].x[3]) if q in memo else
              float((lo if q == lo.q else hi).x[3]))
        return q, e2


def march_to_stroke(act, d: float, *, steps: int = 2, max_halvings: int = 4) -> State | None:
    """The stroke state by a march in the displacement from rest (:class:`DisplacementMarch`),
    or None where the march cannot vouch for it: the traced branch then decides.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator (its rest state stable).
    d : float
        Apical displacement / A_top, > 0.
    steps : int, default 2
        Equal first steps of the march (lengthened by half after each success).
    max_halvings : int, default 4
        How many times a step may be halved where Newton fails or lands off the tangent.

    Returns
    -------
    State or None
    """
    try:
        run = DisplacementMarch(act, max_halvings=max_halvings)
    except (HCDEError, np.linalg.LinAlgError):
        return None
    if run.extend(d, steps=steps) != "reached":
        return None
    return run.state()


def stable_stroke_state(act, d: float) -> State:
    """The state at stroke ``d`` [top A] on the stable branch from rest, under voltage control.

    Past the maximum voltage the actuator snaps through, so a stroke there is not reached
    under voltage control (:func:`stroke_state` gives the unstable state there all the
    same). The march in the displacement (:class:`DisplacementMarch`) gives the state where
    the voltage rose at every step; where it passes the maximum first, the maximum is
    located between its states; where it stops short of the stroke, the engine traces on
    from its last state to the limit (:func:`hcde.actuator.branches.trace_to_maximum`);
    where neither can tell, the traced stable branch decides.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    d : float
        Apical displacement / A_top, > 0.

    Returns
    -------
    State
        The state that voltage control reaches at the stroke (see above).

    Raises
    ------
    hcde.errors.StrokeNotReached
        If the stroke lies past the maximum voltage (or past the end the voltage rises up
        to): the message and ``largest_stroke`` give the stroke there.
    hcde.errors.NoEquilibrium
        If there is no stable branch from rest.
    """
    top, bottom = act.design.top, act.design.bottom
    if act.rest().stable is False:
        raise NoEquilibrium("no voltage branch from rest: the rest state is unstable (the "
                            "actuator is bistable at this fluid volume)")
    limit = None
    if act.known_voltage_branch() is None:
        try:
            # few halvings: near the maximum the engine takes over sooner than the march
            run = DisplacementMarch(act, max_halvings=2)
            status = run.extend(d, stop_at_turn=True)
            if status == "reached" and run.rising and not run.turned:
                return run.state(before_first_fold=True)
            if status == "turned":
                q, e2 = run.maximum()
                limit = (q, math.sqrt(e2) * bottom.voltage_unit, "max_voltage")
            elif run.rising:  # stalled short of the stroke: the engine on to the limit
                state, limit = _near_the_limit(act, run, d)
                if state is not None:
                    return state
        except (HCDEError, np.linalg.LinAlgError):
            limit = None
    if limit is None:
        branch = act.voltage_branch(whole=False)
        fold = branch.fold
        if fold is None:
            raise NoEquilibrium(f"no stable voltage branch from rest: {branch.end_message}")
        d_fold = fold.state.normalized("apical_displacement")
        if d <= d_fold:
            return traced_stroke_state(act, d)
        limit = (d_fold, fold.state.voltage,
                 "max_voltage" if fold.kind == "max_voltage" else fold.reason)
    q, v, reason = limit
    why = ("where the actuator snaps through under voltage control" if reason == "max_voltage"
           else f"where the branch ends ({reason})")
    raise StrokeNotReached(
        f"stroke {shown(d * top.length_unit, 'length')} ({d:.6g} A) is not reached on the "
        f"stable branch from rest: it reaches at most {shown(q * top.length_unit, 'length')} "
        f"({q:.6g} A), at its maximum voltage {quoted(v, 'voltage')}, {why}",
        largest_stroke=q * top.length_unit, reason=reason)


def _near_the_limit(act, run: DisplacementMarch, d: float):
    """(state at d or None, limit or None): the branch traced by the engine from the
    march's last state to the limit of its stable part
    (:func:`hcde.actuator.branches.trace_to_maximum`); the state where the traced part holds
    d before the limit, else the limit (q, V, name). (None, None) where it cannot tell."""
    last = run.points[-1]
    if not float(last.tangent[3]) > 0.0:
        return None, None
    nodes, (name, node) = trace_to_maximum(act, last.x, last.tangent)
    h0 = run.h0
    limit = (h0 - float(node.aux[1]),
             math.sqrt(max(float(node.x[3]), 0.0)) * act.design.bottom.voltage_unit, name)
    if d > limit[0]:
        return None, limit
    for a, b in zip(nodes, nodes[1:]):
        da, db = h0 - float(a.aux[1]), h0 - float(b.aux[1])
        h = b.sigma - a.sigma
        u = hermite_root(da, db, -float(a.daux[1]) * h, -float(b.daux[1]) * h, d)
        if u is not None:
            prob, pt = height_point(act, d, hermite_point(a.x, b.x, a.dx * h, b.dx * h, u))
            return act.build_state(prob, pt, "voltage", before_first_fold=True), limit
    return None, None  # between the last node and the located limit: the whole trace decides


def march_punch(act, d: float, *, first: float = 0.1, steps: int = 1,
                max_halvings: int = 4) -> State | None:
    """The punch held at a displacement below the rest apex, voltage off, by a march.

    The march starts from first contact and steps in the punch displacement ``d`` [top A];
    it returns None where it cannot vouch for its answer.

    A small contact (reference radius ``first`` A) is solved from the rest state; from
    there the punch face is lowered to h0 - d, each step on the tangent of the punch branch
    (from the problem's Jacobian), the contact growing at every step (a control in the
    displacement follows the branch up to its fold in displacement, never past it).

    Parameters
    ----------
    act : hcde.Actuator
        The actuator (its rest state stable).
    d : float
        Punch displacement / A_top, in (0, h0).
    first : float, default 0.1
        The reference contact radius of the first punched state / A_top.
    steps : int, default 1
        Equal first steps in the displacement (halved where Newton fails).
    max_halvings : int, default 4
        How many times a step may be halved.

    Returns
    -------
    State or None
        Control "displacement", or None (the caller's punch path decides).
    """
    rest = act.rest()
    h0 = rest.normalized("top_apex_height")
    try:
        prob0 = act.punch_problem(0.0, B=first)
        pt0 = solve_point(prob0, [rest.top_stretch, rest.pressure_n, rest.bottom_stretch],
                          "first contact", maxiter=12, slow_after=6)
    except HCDEError:
        return None
    d0 = h0 + float(pt0.top_out[OUT.z_end])
    if not 0.0 < d0 < d:
        return None  # the first contact is already past the stroke: the punch path decides
    x0 = np.array([pt0.x[0], pt0.x[1], first, pt0.x[2]])
    try:
        tangent = _tangent(act.punch_problem(0.0, height=h0 - d0), x0)
    except (HCDEError, np.linalg.LinAlgError):
        return None
    last = {"x": x0, "tangent": tangent}

    def solve(q, guess):
        prob = act.punch_problem(0.0, height=h0 - q)
        try:
            return prob, solve_point(prob, guess, f"punch state (displacement {q:.6g} A)",
                                     maxiter=10, slow_after=5, max_halvings=4)
        except HCDEError:
            return None

    def accept(q, answer, guess):
        prob, pt = answer
        B = float(pt.x[2])
        if not last["x"][2] < B < 1.0:
            raise Abort  # the contact stops growing: near the fold in displacement
        if max_abs(pt.x - guess) > 0.5 * max_abs(guess - last["x"]) + 1e-9:
            return False
        try:
            last["tangent"] = _tangent(prob, pt.x)
        except (HCDEError, np.linalg.LinAlgError):
            raise Abort from None
        last["x"] = pt.x
        return True

    run = march(solve, x0, d0, d, step=(d - d0) / steps, grow=1.5, shrink=0.5,
                max_halvings=max_halvings,
                predict=lambda points, q: points[-1][1] + (q - points[-1][0]) * last["tangent"],
                accept=accept, snap=1e-9, solution=lambda answer: answer[1].x)
    if run.status != REACHED:
        return None
    prob, pt = run.answer
    return act.build_state(prob, pt, "displacement")


def _tangent(prob, x: np.ndarray) -> np.ndarray:
    """dx/dd along a branch at a solved point x of a problem with a height equation (the
    free pair's voltage branch, the punch branch): from its last Jacobian when that is at x
    (to Newton's last step), else from a new one (the height's right-hand side is h0 - d)."""
    last = prob.last_jacobian
    if last is None or max_abs(last[0] - x) > 1e-6 * (1.0 + max_abs(x)):
        ev = prob.evaluate(x)
        if ev.status != 0:
            raise NoEquilibrium("the branch cannot be evaluated at its state")
        J = ev.J
    else:
        J = last[1].J
    rhs = np.zeros(len(x))
    rhs[prob.equations.index("height_t")] = -1.0
    return np.linalg.solve(J, rhs)


__all__ = ["DisplacementMarch", "march_punch", "march_to_stroke", "stable_stroke_state",
           "stroke_state", "traced_stroke_state"]
