"""The one pseudo-arclength continuation engine of hcde.

Every branch the package traces (the voltage branch from rest, punch paths
under displacement or force, the membranes' pressure-volume characteristics,
families in the fluid volume) is a curve of solutions of F(x) = 0 with one
more unknown than equations. :func:`trace` follows such a curve from a known
solution, passes folds of any of its coordinates, and ends only where the
caller's physics says the branch ends:

* a **monitor** (a scalar of the node, positive before its event) changes
  sign: the crossing is located by Brent's method on the arclength of the
  step, so that the end does not move with the step size (loss of tension,
  the material's instability margin, a stretch limit, a target reached);
  non-terminal monitors record an event and go on (a fold of the voltage);
* the equations cannot be evaluated past a boundary (the kernel reports a
  stretch limit, loss of tension, material instability): the boundary is
  located by bisection on the arclength and the end is named by the status;
* ``stop(node, events)`` says the caller has what it needs.

Before it gives up at a point where Newton fails without a kernel status,
the engine recovers: shorter steps, a tangent from central differences, a
secant predictor from the last two nodes. A resource limit on the number of
nodes exists only to bound a runaway; reaching it is reported as
``status="resource_limit"`` and is never an end of the branch.

Arclength is measured in the scaled unknowns x / scales.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from hcde.errors import SolverError
from hcde.solvers.newton import solve_small
from hcde.solvers.roots import brentq

#: node count that only a runaway trace reaches; reaching it is reported, never an end
RESOURCE_LIMIT = 100_000
#: residual (in tolerances) that the corrector accepts once Newton has had three iterations:
#: the round-off floor of a stiff membrane's equations (near a stretch limit, ds1/dl1 ~ 1e3 mu)
ROUND_OFF_FLOOR = 10.0


@dataclass(frozen=True)
class Evaluation:
    """What a continuation problem returns at x.

    ``status`` is 0 when the equations could be evaluated (else a kernel
    status); F (m), J (m x n), aux (k outputs) and auxJ (k x n) their
    Jacobian; ``extra`` is anything the monitors need (raw kernel outputs).
    """

    status: int
    F: np.ndarray | None = None
    J: np.ndarray | None = None
    aux: np.ndarray | None = None
    auxJ: np.ndarray | None = None
    extra: object = None


@dataclass(frozen=True)
class Node:
    """A solution on the traced curve."""

    sigma: float  #: arclength from the start (scaled unknowns)
    x: np.ndarray  #: unknowns
    t: np.ndarray  #: unit tangent in the scaled unknowns
    dx: np.ndarray  #: dx / dsigma
    aux: np.ndarray  #: outputs
    daux: np.ndarray  #: d aux / dsigma
    extra: object = field(default=None, repr=False)
    residual: float = 0.0
    iterations: int = 0


@dataclass(frozen=True)
class Monitor:
    """A scalar of a node whose sign change is an event of the branch.

    ``value(node)`` is positive before the event. A terminal monitor ends the
    trace at the located crossing; a non-terminal one records it and goes on.
    ``message(node)`` says what happened, in the caller's terms.
    """

    name: str
    value: Callable[[Node], float]
    terminal: bool = True
    message: Callable[[Node], str] | str = ""
    #: the value depends on the tangent: locate it with central-difference Jacobians
    sharp: bool = False

    def describe(self, node: Node) -> str:
        return self.message(node) if callable(self.message) else self.message


@dataclass(frozen=True)
class Event:
    """A located event of the branch: a monitor's crossing, a boundary, a stop."""

    name: str
    node: Node
    message: str
    terminal: bool = True
    #: the other terminal monitors that cross at the same end (within ``meet_tol``)
    also: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        """Every end met here: the first in the monitors' order, then the others."""
        return (self.name, *self.also)


@dataclass
class Trace:
    """The nodes of a traced branch, its events and how it ended."""

    nodes: list[Node]
    events: list[Event]
    end: Event | None  #: the terminal event (None only for a resource limit)
    status: str = "ended"  #: "ended" (a named end) or "resource_limit"
    message: str = ""

    @property
    def sigma(self) -> np.ndarray:
        return np.array([n.sigma for n in self.nodes])

    @property
    def x(self) -> np.ndarray:
        return np.array([n.x for n in self.nodes])

    @property
    def dx(self) -> np.ndarray:
        return np.array([n.dx for n in self.nodes])

    @property
    def aux(self) -> np.ndarray:
        return np.array([n.aux for n in self.nodes])

    @property
    def daux(self) -> np.ndarray:
        return np.array([n.daux for n in self.nodes])

    def first(self, name: str) -> Event | None:
        return next((e for e in self.events if e.name == name), None)


def null_vector(A: np.ndarray, guess: np.ndarray) -> np.ndarray | None:
    """Unit null vector of the (n-1) x n matrix A, on the side of ``guess``."""
    n = A.shape[1]
    M = np.vstack([A, guess])
    rhs = np.zeros(n)
    rhs[-1] = 1.0
    try:
        z = solve_small(M, rhs)
    except np.linalg.LinAlgError:
        return None
    nz = float(np.linalg.norm(z))
    if not (nz > 0 and math.isfinite(nz)):
        return None
    z = z / nz
    return z if z @ guess >= 0 else -z


class Continuation:
    """A curve F(x) = 0 (m equations, m + 1 unknowns) and its corrector.

    ``fun(x, central=False)`` returns an :class:`Evaluation`; ``central``
    asks for central-difference Jacobians (used when a tangent must be sharp).
    """

    def __init__(self, fun: Callable, scales: Sequence[float], *, lower=None,
                 tol: float = 1e-11, maxiter: int = 8):
        self.fun = fun
        self.D = np.asarray(scales, float)
        self.lower = None if lower is None else np.asarray(lower, float)
        self.tol = tol
        self.maxiter = maxiter
        self.last_status = 0

    def evaluate(self, x, *, central=False) -> Evaluation:
        return self.fun(x, central=central)

    def node(self, x, ev: Evaluation, orient: np.ndarray, sigma: float, iterations=0) -> Node | None:
        """A node at the solution x (evaluation ``ev``), its tangent on the side of ``orient``."""
        t = null_vector(ev.J * self.D, orient)
        if t is None:
            return None
        dx = self.D * t
        daux = ev.auxJ @ dx if ev.auxJ is not None else np.zeros(0)
        aux = np.zeros(0) if ev.aux is None else np.asarray(ev.aux, float)
        return Node(float(sigma), np.array(x, float), t, dx, aux, daux, ev.extra,
                    float(np.max(np.abs(ev.F))) if ev.F.size else 0.0, iterations)

    def correct(self, ref: Node, h: float, *, guess=None, direction=None) -> Node | None:
        """The solution at scaled arclength h from ``ref`` along its tangent (None if none)."""
        t = ref.t if direction is None else direction
        xp = ref.x + h * self.D * t if guess is None else np.asarray(guess, float)
        y = xp.copy()
        self.last_status = 0
        for it in range(1, self.maxiter + 1):
            ev = self.evaluate(y)
            if ev.status != 0:
                self.last_status = ev.status
                return None
            g = t @ ((y - ref.x) / self.D) - h
            res = np.max(np.abs(ev.F))
            # a stiff membrane (near a stretch limit) has a round-off floor of a few times the
            # tolerance: past the third iteration, within ROUND_OFF_FLOOR tolerances is converged
            tol = self.tol if it < 3 else ROUND_OFF_FLOOR * self.tol
            if res < tol and abs(g) < 1e-9 * max(1.0, abs(h)):
                return self.node(y, ev, ref.t, ref.sigma + h, it)
            M = np.vstack([ev.J * self.D, t])
            try:
                dz = solve_small(M, -np.append(ev.F, g))
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(dz)):
                return None
            y = y + self.D * dz
            if self.lower is not None and np.any(y <= self.lower):
                return None
        return None


def _sharpened(cont: Continuation, node: Node | None) -> Node | None:
    """The node with its tangent from central-difference Jacobians."""
    if node is None:
        return None
    ev = cont.evaluate(node.x, central=True)
    if ev.status != 0:
        return node
    sharp = cont.node(node.x, ev, node.t, node.sigma, node.iterations)
    return sharp if sharp is not None else node


def _locate(cont: Continuation, prev: Node, h: float, monitor: Monitor,
            v_prev: float, v_new: float) -> Node | None:
    """The node within the step (0, h] from ``prev`` where the monitor crosses zero."""
    value = monitor.value
    if monitor.sharp:
        # the step was flagged with forward-difference tangents: bracket with sharp ones
        v_prev = float(value(_sharpened(cont, prev)))
        end = _sharpened(cont, cont.correct(prev, h))
        v_new = float(value(end)) if end is not None else -1.0
    if not (v_prev > 0.0 >= v_new):
        return None
    memo: dict[float, Node | None] = {}

    def f(s):
        if s not in memo:
            node = cont.correct(prev, s)
            memo[s] = _sharpened(cont, node) if monitor.sharp else node
        node = memo[s]
        if node is None:  # past a boundary of the equations: counts as past the event
            return -1.0
        return float(value(node))

    try:
        s_star = brentq(f, 0.0, h, xtol=1e-13 * max(1.0, h), rtol=1e-12, maxiter=200)
    except (ValueError, RuntimeError):
        return None
    # the last evaluated point with f > 0 side may be the boundary itself: take the node at s*
    node = memo.get(s_star) or cont.correct(prev, s_star)
    if node is None:
        # s* sits on a boundary of the equations: the last point before it
        ok = [s for s, n in memo.items() if n is not None and s <= s_star]
        node = memo[max(ok)] if ok else None
    return node


def _boundary(cont: Continuation, prev: Node, h_fail: float) -> Node:
    """The last solvable node before the equations stop, by bisection on the arclength."""
    lo, hi, best = 0.0, h_fail, prev
    for _ in range(48):
        mid = 0.5 * (lo + hi)
        node = cont.correct(prev, mid)
        if node is None:
            hi = mid
        else:
            lo, best = mid, node
        if hi - lo < 1e-12 * max(1.0, h_fail):
            break
    return best


def _met_end(finish, monitors, values, hits, first: Monitor, node: Node,
             meet_tol: float) -> Trace:
    """The end at the first terminal crossing ``node``, named by every terminal monitor
    that meets it there (see ``meet_tol`` in :func:`trace`)."""
    met = {first.name}
    for sigma, m, _ in hits:
        if m.terminal and sigma <= node.sigma + meet_tol:
            met.add(m.name)
    for m, v0 in zip(monitors, values):
        if m.terminal and m.name not in met and v0 > 0.0 >= float(m.value(node)):
            met.add(m.name)
    ordered = [m for m in monitors if m.name in met]
    lead = ordered[0]
    message = "; ".join(m.describe(node) for m in ordered)
    trace_ = finish(lead.name, node, message)
    end = Event(lead.name, node, message, also=tuple(m.name for m in ordered[1:]))
    trace_.events[-1] = end
    trace_.end = end
    return trace_


def trace(fun: Callable, x0, direction, *, scales, monitors: Sequence[Monitor] = (),
          stop: Callable[[Node, list], bool | str] | None = None, lower=None, tol: float = 1e-11,
          max_step: float = 0.05, first_step: float | None = None, min_step: float = 1e-9,
          max_turn: float = 0.3, step_cap: Callable[[Node], float] | None = None,
          max_nodes: int = RESOURCE_LIMIT, maxiter: int = 8,
          boundary_names: dict[int, str] | None = None,
          status_message: Callable[[int], str] = str, meet_tol: float = 1e-6) -> Trace:
    """Follow the curve F(x) = 0 from the solution x0 (see the module docstring).

    Parameters
    ----------
    fun : callable
        ``fun(x[, central=False]) -> Evaluation``.
    x0 : array
        A solution (n unknowns).
    direction : array
        Picks the side of the tangent at x0 (n components, in the unknowns).
    scales : array
        Units of the unknowns in which arclength is measured.
    monitors : sequence of Monitor
        Events of the branch (see :class:`Monitor`).
    stop : callable, optional
        ``stop(node, events)`` ends the trace after a node (True, or a message).
    lower : array, optional
        Lower bounds of the unknowns (stretches stay positive).
    max_step, first_step, min_step : float
        Step sizes in scaled arclength.
    max_turn : float
        Largest turn of the tangent per step [rad]: no fold is stepped over.
    step_cap : callable, optional
        ``step_cap(node)`` caps the step after a node.
    max_nodes : int
        Resource limit (see the module docstring).
    boundary_names : dict, optional
        Evaluation status -> end name: the statuses at which the equations stop (a
        boundary, located by bisection); other failed statuses are recovered from.
    status_message : callable
        Says what an evaluation status means, for the messages.
    meet_tol : float
        Terminal monitors that cross within this arclength of the first (or have crossed at
        its node) meet there: the end is named by the first of them in the order of
        ``monitors`` (a name that does not depend on which the grid puts first), and lists
        the others (``Event.also``).

    Returns
    -------
    Trace
    """
    cont = Continuation(fun, scales, lower=lower, tol=tol, maxiter=maxiter)
    names = dict(boundary_names or {})
    x = np.asarray(x0, float).copy()
    ev = cont.evaluate(x)
    if ev.status != 0:
        raise SolverError(f"the start of the trace is not a valid state "
                          f"({status_message(ev.status)})")
    start = cont.node(x, ev, np.asarray(direction, float) / cont.D, 0.0)
    if start is None:
        raise SolverError("the start of the trace is a singular point of the equations")
    nodes, events = [start], []
    values = [float(m.value(start)) for m in monitors]
    h = first_step if first_step is not None else max_step
    cos_turn = math.cos(max_turn)

    def finish(name, node, message, *, append=True):
        if append and node is not nodes[-1]:
            nodes.append(node)
        end = Event(name, node, message)
        events.append(end)
        return Trace(nodes, events, end, "ended", message)

    if stop is not None:
        why = stop(start, events)
        if why:
            return finish("stop", start, why if isinstance(why, str) else "target reached",
                          append=False)
    recovered = False
    seen_status = 0  # the last kernel status met by a failed step
    while len(nodes) < max_nodes:
        prev = nodes[-1]
        if len(nodes) > 12 and prev.sigma - nodes[-12].sigma < 1e-4 * max_step:
            # crawling: every longer step fails, the branch closes in on a boundary
            if seen_status in names:
                return finish(names[seen_status], prev,
                              f"the branch reaches a boundary of the equations: "
                              f"{status_message(seen_status)}")
            return finish("singular_point", prev, "the branch closes in on a singular point "
                          "of the equations (the steps shrink without end)")
        new = cont.correct(prev, h)
        if new is not None and (new.t @ prev.t < cos_turn or not np.any(new.x != prev.x)):
            new = None  # a sharp turn inside the step: shorter steps, no fold stepped over
        if new is None:
            status = cont.last_status
            if status:
                seen_status = status
            if h > min_step:
                h *= 0.5
                continue
            if status in names:
                node = _boundary(cont, prev, 4 * min_step)
                return finish(names[status], node,
                              f"the branch reaches a boundary of the equations: "
                              f"{status_message(status)}")
            if not recovered:
                # recovery: a sharp tangent from central differences, then a secant predictor
                recovered = True
                ev_c = cont.evaluate(prev.x, central=True)
                if ev_c.status == 0:
                    sharp = cont.node(prev.x, ev_c, prev.t, prev.sigma)
                    if sharp is not None:
                        nodes[-1] = sharp
                if len(nodes) >= 2:
                    chord = (nodes[-1].x - nodes[-2].x) / cont.D
                    nc = float(np.linalg.norm(chord))
                    if nc > 0:
                        h_try = 0.5 * nc
                        trial = cont.correct(nodes[-1], h_try, direction=chord / nc,
                                             guess=nodes[-1].x + h_try * cont.D * chord / nc)
                        if trial is not None and trial.t @ nodes[-1].t > 0:
                            trial = Node(nodes[-1].sigma + float(np.linalg.norm(
                                (trial.x - nodes[-1].x) / cont.D)), trial.x, trial.t, trial.dx,
                                trial.aux, trial.daux, trial.extra, trial.residual,
                                trial.iterations)
                            new = trial
                h = max(min_step, 1e-3 * max_step)
                if new is None:
                    continue
            else:
                return finish("no_equilibrium", prev,
                              "no equilibrium continues the branch (Newton fails at the "
                              "smallest step, with no kernel limit reached)")
        recovered = False
        # monitors: the earliest crossing inside the step ends it (terminal) or is recorded
        new_values = [float(m.value(new)) for m in monitors]
        hits = []
        step = new.sigma - prev.sigma
        for m, v0, v1 in zip(monitors, values, new_values):
            if v0 > 0.0 >= v1:
                located = _locate(cont, prev, step, m, v0, v1) or new
                hits.append((located.sigma, m, located))
        hits.sort(key=lambda item: item[0])
        terminal = next(((m, nd) for _, m, nd in hits if m.terminal), None)
        for _, m, nd in hits:
            if terminal is not None and nd.sigma > terminal[1].sigma:
                break
            if not m.terminal:
                events.append(Event(m.name, nd, m.describe(nd), terminal=False))
        if terminal is not None:
            return _met_end(finish, monitors, values, hits, *terminal, meet_tol)
        nodes.append(new)
        values = new_values
        if stop is not None:
            why = stop(new, events)
            if why:
                return finish("stop", new, why if isinstance(why, str) else "target reached",
                              append=False)
        grow = 1.6 if new.iterations <= 3 else 1.25 if new.iterations <= 5 else 0.7
        h = min(h * grow, max_step)
        if step_cap is not None:
            h = min(h, max(float(step_cap(new)), 4 * min_step))
    message = (f"the trace reached its resource limit of {max_nodes} nodes at arclength "
               f"{nodes[-1].sigma:.6g} before any end of the branch (a runaway: report it)")
    return Trace(nodes, events, None, "resource_limit", message)
