"""Paths of equilibria that pass folds: pseudo-arclength continuation.

Under voltage control the voltage of the actuator rises from rest to a
maximum and falls after it (snap-through). Neither the voltage nor the apical
displacement is monotone along the whole branch (past the maximum the
displacement turns back too), so the voltage branch is traced by
pseudo-arclength continuation in y = (unknowns of the pair, displacement): each
step solves the equilibrium equations plus t . (y - y_i) = ds, with t the unit
tangent at the last point (weighted so that every component counts alike).

Along the branch the stability of each state is known (Actuator.stability):
under voltage control it changes only where the compliances of the two
membranes cancel, c_t + c_b = 0, which is a fold of the voltage along the
branch. The limit of the stable branch from rest is therefore the first
maximum of the voltage (the tangent's e2 component changes sign), located by
Brent's method on the arclength of the last step with central-difference
Jacobians. If the voltage rises up to the end of the branch, the end is the
limit.

Punch paths are traced in the reference contact radius B, which grows
monotonically as the punch presses in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hcde.actuator.ends import end_monitors, voltage_monitors
from hcde.actuator.pair import SolvedPoint
from hcde.actuator.problems import free_problem, punch_problem
from hcde.actuator.ramps import ramp_voltage
from hcde.actuator.states import solve_point
from hcde.errors import (
    FoldPassed,
    HCDEError,
    NoEquilibrium,
    ResourceLimit,
    SolverError,
)
from hcde.membrane.outputs import KERNEL_ENDS
from hcde.results import Fold, State
from hcde.solvers.arclength import Continuation, Monitor, Node, trace
from hcde.solvers.roots import brentq
from hcde.units import shown

#: smallest contact radius / A that a punch state resolves (smaller: the free state)
B_RESOLVED = 1e-6


@dataclass
class BranchPoint:
    s: float  #: arclength from rest (weighted units)
    d: float  #: apical displacement / A_top
    x: np.ndarray  #: (st, p, sb, e2)
    t: np.ndarray  #: unit tangent in the scaled (st, p, sb, e2)
    stable: bool | None = None


@dataclass
class VoltageBranch:
    """The free actuator's branch from rest, traced by pseudo-arclength continuation."""

    points: list[BranchPoint]
    fold: Fold | None  #: the limit of the stable branch from rest (see the module docstring)
    end_status: str
    end_message: str
    h0: float  #: rest apex height of the top membrane / A_top
    scales: np.ndarray = field(default=None, repr=False)
    nodes: list = field(default=None, repr=False)  #: the engine's nodes (with their outputs)
    arc: object = field(default=None, repr=False)
    fold_sigma: float = math.inf  #: arclength of the maximum voltage (inf without one)
    fold_node: Node = field(default=None, repr=False)  #: the engine's node at that maximum
    #: the other named ends met at the end (two conditions that meet within the tolerance)
    end_also: tuple = ()
    _arrays: tuple = field(default=None, repr=False)
    _stable: tuple = field(default=None, repr=False)
    _sigmas: np.ndarray = field(default=None, repr=False)

    def _as_arrays(self):
        if self._arrays is None:
            # lazy: scipy.interpolate costs ~0.5 s at import, and only a traced branch's
            # interpolants need it
            from scipy.interpolate import CubicSpline, PchipInterpolator
            s = np.array([p.s for p in self.points])
            y = np.array([np.append(p.x, p.d) for p in self.points])
            spline = CubicSpline(s, y, axis=0) if len(s) >= 4 else None
            # the stable part, rest to the limit, is monotone in e2: guesses by voltage
            e2_lim = self.fold.state.e2 if self.fold is not None else np.inf
            e2s, ys = [], []
            for p in self.points:
                if p.x[3] > e2_lim or (e2s and p.x[3] <= e2s[-1]):
                    break
                e2s.append(p.x[3])
                ys.append(np.append(p.x, p.d))
            if self.fold is not None and e2_lim > e2s[-1]:
                f = self.fold.state
                e2s.append(e2_lim)
                ys.append([f.top_stretch, f.pressure_n, f.bottom_stretch, f.e2,
                           f.normalized("apical_displacement")])
            inverse = (PchipInterpolator(np.array(e2s), np.array(ys), axis=0)
                       if len(e2s) >= 2 else None)
            self._arrays = (s, y, spline, inverse, np.array(e2s), np.array(ys))
        return self._arrays

    @property
    def end_displacement(self) -> float:
        return self.points[-1].d

    @property
    def length(self) -> float:
        return self.points[-1].s

    def at_arclength(self, s: float) -> np.ndarray:
        """(st, p, sb, e2, d) interpolated at arclength s."""
        ss, ys, spline, _, _, _ = self._as_arrays()
        if spline is not None:
            return spline(float(np.clip(s, ss[0], ss[-1])))
        return np.array([np.interp(s, ss, ys[:, j]) for j in range(5)])

    def _stable_nodes(self):
        """(e2 of each node, nodes) from rest to the limit, where e2 rises along the branch."""
        if self._stable is None:
            nodes = []
            for node in self.nodes or ():
                if node.sigma >= self.fold_sigma or (nodes and node.x[3] <= nodes[-1].x[3]):
                    break
                nodes.append(node)
            if self.fold_node is not None and nodes and self.fold_node.x[3] > nodes[-1].x[3]:
                nodes.append(self.fold_node)
            self._stable = (np.array([n.x[3] for n in nodes]), nodes)
        return self._stable

    def guess_for_e2(self, e2: float) -> np.ndarray:
        """(st, p, sb, e2) on the stable part of the branch where the field is e2.

        Cubic Hermite in the arclength through the two nodes around e2, with the
        nodes' tangents (error ~ step^4, against ~ step^3 of an interpolation in e2
        alone, which cannot follow the square root at the maximum voltage).
        """
        e2s, nodes = self._stable_nodes()
        if len(nodes) >= 2 and e2s[0] <= e2 <= e2s[-1]:
            k = min(int(np.searchsorted(e2s, e2, side="right")) - 1, len(nodes) - 2)
            a, b = nodes[k], nodes[k + 1]
            h = b.sigma - a.sigma
            u = _monotone_cubic_root(float(a.x[3]), float(b.x[3]), float(a.dx[3]) * h,
                                     float(b.dx[3]) * h, e2)
            if u is not None:
                return hermite_point(a.x, b.x, a.dx * h, b.dx * h, u)
        _, _, _, inverse, e2s, ys = self._as_arrays()
        if inverse is None or not e2s[0] <= e2 <= e2s[-1]:
            return np.array([np.interp(e2, e2s, ys[:, j]) for j in range(4)])
        return inverse(e2)[:4]

    def node_at(self, s: float) -> Node:
        """The engine's node at arclength s of the traced branch: corrected from the node
        before it (on the plane normal to the Hermite curve through its neighbours), in
        substeps where that fails.

        Raises
        ------
        hcde.errors.SolverError
            If the branch cannot be solved again at s.
        """
        arc, nodes = self.arc, self.nodes
        if self._sigmas is None:
            self._sigmas = np.array([n.sigma for n in nodes])
        ss = self._sigmas
        k = int(np.clip(np.searchsorted(ss, s, side="right") - 1, 0, len(nodes) - 1))
        ref = nodes[k]
        if s - ref.sigma <= 1e-12 * max(1.0, s):
            return ref
        if k + 1 < len(nodes) and nodes[k + 1].sigma > ref.sigma:
            # the cubic Hermite between the nodes around s, with their tangents, corrected on
            # the plane through it normal to the curve there: the guess satisfies the plane's
            # equation, so that the corrector only removes the guess's small residual (two
            # evaluations; on the plane of the node before, three)
            nxt = nodes[k + 1]
            h = nxt.sigma - ref.sigma
            u = (s - ref.sigma) / h
            guess = hermite_point(ref.x, nxt.x, ref.dx * h, nxt.dx * h, u)
            slope = ((6 * u * u - 6 * u) * (ref.x - nxt.x) + (3 * u * u - 4 * u + 1) * ref.dx * h
                     + (3 * u * u - 2 * u) * nxt.dx * h) / arc.scales
            norm = float(np.linalg.norm(slope))
            if norm > 0.0:
                t = slope / norm
                node = arc.cont.correct(ref, float(t @ ((guess - ref.x) / arc.scales)), guess=guess,
                                        direction=t)
                if node is not None:
                    return node
        node = arc.at(ref, s - ref.sigma, guess=self.at_arclength(s)[:4])
        substeps = 2
        while node is None and substeps <= 64:
            # a hard stretch of the branch: walk from the node in shorter steps
            node, h = ref, (s - ref.sigma) / substeps
            for _ in range(substeps):
                node = arc.at(node, h)
                if node is None:
                    break
            substeps *= 4
        if node is None:
            raise SolverError(f"voltage path: the branch traced through arclength {s:.6g} could not "
                              f"be solved again there (from the node at {ref.sigma:.6g})")
        return node

    def _displacements(self):
        """(d, dd/dsigma) of the traced nodes: the apical displacement / A_top and its slope."""
        nodes = self.nodes or ()
        return ([self.h0 - float(n.aux[1]) for n in nodes],
                [-float(n.daux[1]) for n in nodes])

    def at_displacement(self, d: float):
        """(arclength, (st, p, sb, e2)) where the apical displacement first reaches ``d``
        (/ A_top) along the traced branch, cubic Hermite between its nodes; None where the
        traced branch never reaches it."""
        nodes = self.nodes or ()
        ds, slopes = self._displacements()
        for i in range(len(nodes) - 1):
            a, b = nodes[i], nodes[i + 1]
            h = b.sigma - a.sigma
            m0, m1 = slopes[i] * h, slopes[i + 1] * h
            # the cubic stays within 4/27 (|m0| + |m1|) of its chord: skip what cannot hold d
            if max(ds[i], ds[i + 1]) + 4.0 / 27.0 * (abs(m0) + abs(m1)) < d:
                continue
            u = hermite_root(ds[i], ds[i + 1], m0, m1, d)
            if u is not None:
                return a.sigma + u * h, hermite_point(a.x, b.x, a.dx * h, b.dx * h, u)
        return None

    def largest_displacement(self) -> tuple[float, float, bool]:
        """(largest apical displacement / A_top along the traced branch, the voltage there
        (normalised, e), whether it lies inside the branch, where the branch turns back in
        displacement, rather than at its end). An interior maximum is that of the cubic
        Hermite between the nodes around it."""
        nodes = self.nodes or ()
        if not nodes:
            return 0.0, 0.0, False
        ds, slopes = self._displacements()
        i = max(range(len(ds)), key=ds.__getitem__)
        best = (ds[i], math.sqrt(max(float(nodes[i].x[3]), 0.0)))
        for j in (i - 1, i):
            if not 0 <= j < len(nodes) - 1:
                continue
            a, b = nodes[j], nodes[j + 1]
            h = b.sigma - a.sigma
            for u in _cubic_extrema(ds[j], ds[j + 1], slopes[j] * h, slopes[j + 1] * h):
                y = float(hermite_point([ds[j]], [ds[j + 1]], [slopes[j] * h],
                                        [slopes[j + 1] * h], u)[0])
                if y > best[0]:
                    x = hermite_point(a.x, b.x, a.dx * h, b.dx * h, u)
                    best = (y, math.sqrt(max(float(x[3]), 0.0)))
        return best[0], best[1], i < len(ds) - 1


def _cubic_extrema(y0, y1, m0, m1) -> list[float]:
    """The u in (0, 1) where the cubic Hermite through (y0, m0), (y1, m1) has zero slope."""
    a = 3 * (2 * y0 + m0 - 2 * y1 + m1)
    b = 2 * (-3 * y0 - 2 * m0 + 3 * y1 - m1)
    c = m0
    roots = np.roots([a, b, c]) if abs(a) > 1e-300 else (np.array([-c / b]) if b else [])
    return [float(r.real) for r in np.atleast_1d(roots)
            if abs(r.imag) < 1e-12 and 0.0 < r.real < 1.0]


def height_point(act, d, guess, **options):
    """Solve the free actuator at apical displacement d (normalised), the voltage unknown;
    ``options`` of Newton (default maxiter 10, slow_after 5, max_halvings 4)."""
    prob = act.height_problem(act.rest().normalized("top_apex_height") - d)
    newton = {"maxiter": 10, "slow_after": 5, "max_halvings": 4, **options}
    return prob, solve_point(prob, guess, f"voltage branch at displacement {d:.6g}", **newton)



def stable_state_by_displacement(act, e2: float, branch: VoltageBranch) -> State:
    """The stable state at e2 near the maximum voltage, found in the apical displacement.

    Near the fold the two branches meet and Newton in the voltage may land on either;
    in the displacement the voltage rises monotonically up to the fold, so the stable
    state is the root of e2(d) - e2 between the last stable node below e2 and the fold
    (Brent), polished as a voltage-controlled state.
    """
    fold = branch.fold
    d_fold = fold.state.normalized("apical_displacement")
    stable = [p for p in branch.points if p.stable]
    below = [p for p in stable if p.x[3] < e2]
    lo = below[-1].d if below else 0.0
    ds = np.array([p.d for p in stable] + [d_fold])
    xs = np.array([p.x for p in stable] + [[fold.state.top_stretch, fold.state.pressure_n,
                                            fold.state.bottom_stretch, fold.state.e2]])
    memo = {}

    def residual(d):
        if d == d_fold:
            return fold.state.e2 - e2
        guesses = [np.array([np.interp(d, ds, xs[:, j]) for j in range(4)])]
        if memo:
            guesses.insert(0, memo[min(memo, key=lambda q: abs(q - d))][1].x)
        for i, guess in enumerate(guesses):
            try:
                prob, pt = height_point(act, d, guess)
                break
            except HCDEError:
                if i == len(guesses) - 1:
                    raise
        memo[d] = (prob, pt)
        return pt.x[3] - e2

    if fold.state.e2 - e2 <= 0.0:
        return fold.state  # the maximum itself, to round-off (the checks before leave no more)
    f_lo = residual(lo)
    d_star = lo if f_lo >= 0.0 else brentq(residual, lo, d_fold, xtol=1e-14, rtol=1e-13)
    if d_star == d_fold:
        return fold.state  # the requested voltage is the maximum itself
    if d_star not in memo:
        residual(d_star)
    prob, pt = memo[d_star]
    vprob = act.voltage_problem(e2)
    pt = solve_point(vprob, pt.x[:3], f"voltage state (e2 = {e2:.6g})")
    return act.build_state(vprob, pt, "voltage", before_first_fold=True)


class _Arclength:
    """The voltage branch as a curve in x = (st, p, sb, e2) at the rest's fluid volume."""

    def __init__(self, act):
        self.act = act
        rest = act.rest()
        self.h0 = rest.normalized("top_apex_height")
        self.problem = free_problem(act.pair, act.total_volume, curve=True)
        self.fun = self.problem.curve_function()
        # typical sizes: a unit step changes each component by about its own scale
        self.scales = np.array([rest.top_stretch, max(abs(rest.pressure_n), 1e-3),
                                rest.bottom_stretch, 0.05])
        self.cont = Continuation(self.fun, self.scales, lower=np.array([1e-3, -np.inf, 1e-3,
                                                                       -np.inf]), tol=1e-11)

    def displacement(self, node: Node) -> float:
        return self.h0 - float(node.aux[1])

    def monitors(self) -> list[Monitor]:
        return voltage_monitors(self.act, self.h0)

    def node_state(self, node: Node, *, status="ok", message="", before_first_fold=False):
        """The State of a node (its evaluation is at the node; verified by the builder)."""
        top_out, bottom_out = node.extra
        pt = SolvedPoint(node.x.copy(), top_out, bottom_out, node.residual)
        return self.act.build_state(self.problem, pt, "voltage", status=status, message=message,
                               before_first_fold=before_first_fold)

    def at(self, ref: Node, ds: float, guess=None) -> Node | None:
        """The node at arclength ds from ``ref`` (None if the corrector fails)."""
        return self.cont.correct(ref, ds, guess=guess)

    def start(self, rest) -> Node:
        x = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch, 0.0])
        ev = self.cont.evaluate(x)
        if ev.status != 0:
            raise SolverError("voltage branch: the rest state cannot be evaluated")
        node = self.cont.node(x, ev, np.array([0.0, 0.0, 0.0, 1.0]), 0.0)
        if node is None:
            raise SolverError("voltage branch: the rest state is a singular point")
        return node


def trace_voltage_branch(act, *, max_step: float = 0.2, min_step: float = 1e-9,
                         stop_at_limit: bool = False) -> VoltageBranch:
    """Trace the free actuator from rest through the limit of its stable branch to its end.

    The trace ends only at a named end of :data:`VOLTAGE_ENDS` (each located
    on the arclength, so that it does not move with the steps), or at a
    boundary of the equations. See the module docstring for the limit of the
    stable branch (``fold``). Most callers want :meth:`hcde.Actuator.voltage_branch`,
    which caches the trace.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator; the branch starts at its rest state.
    max_step : float, default 0.2
        Largest arclength step (scaled unknowns, dimensionless).
    min_step : float, default 1e-9
        Smallest arclength step before the trace gives up (dimensionless).
    stop_at_limit : bool, default False
        Stop once the limit of the stable branch is located (all that the maximum
        voltage and the states of the stable branch need).

    Returns
    -------
    VoltageBranch
        The traced points (normalised), the limit of the stable branch (``fold``, a
        :class:`~hcde.results.Fold` of kind "max_voltage" or "branch_end"; None
        when the rest state is unstable) and how the branch ended (``end_status``,
        ``end_message``).

    Raises
    ------
    hcde.errors.ResourceLimit
        If the trace reaches its bound on the number of nodes.
    """
    arc = _Arclength(act)
    rest = act.rest()
    if rest.stable is False:
        node = arc.start(rest)
        pts = [BranchPoint(0.0, 0.0, node.x.copy(), node.t, False)]
        return VoltageBranch(pts, None, "unstable_rest",
                             "the rest state is unstable (beyond the critical fluid volume the "
                             "symmetric state is unstable: the actuator is bistable)", arc.h0,
                             arc.scales)
    x0 = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch, 0.0])
    tr = trace(arc.fun, x0, np.array([0.0, 0.0, 0.0, 1.0]), scales=arc.scales,
               monitors=arc.monitors(),
               stop=lambda node, events: stop_at_limit and any(
                   e.name == "max_voltage" for e in events),
               lower=arc.cont.lower, max_step=max_step, first_step=0.02, min_step=min_step,
               max_turn=0.15, **KERNEL_ENDS)
    if tr.status == "resource_limit":
        raise ResourceLimit(f"voltage branch: {tr.message}")
    fold_event = tr.first("max_voltage")
    pts = []
    for node in tr.nodes:
        stable = fold_event is None or node.sigma < fold_event.node.sigma
        pts.append(BranchPoint(node.sigma, arc.displacement(node), node.x.copy(), node.t,
                               stable if node.sigma > 0 else rest.stable))
    end = tr.end
    if end.name == "stop":
        end_status, end_message = "stopped", "traced up to the maximum voltage only"
    else:
        end_status, end_message = end.name, end.message
    if fold_event is not None:
        fs = arc.node_state(fold_event.node, status="fold",
                            message="maximum voltage: snap-through under voltage control")
        fold = Fold("max_voltage", replace(fs, stable=False), "voltage",
                    math.sqrt(max(fold_event.node.x[3], 0.0)), reason="snap-through",
                    stability=fs.stability)
    else:
        es = arc.node_state(end.node, status="end",
                            message=f"the voltage rises up to the end of the branch: {end_message}",
                            before_first_fold=True)
        fold = Fold("branch_end", es, "voltage", math.sqrt(max(end.node.x[3], 0.0)),
                    reason=end_status, stability=es.stability)
    return VoltageBranch(pts, fold, end_status, end_message, arc.h0, arc.scales,
                         nodes=tr.nodes, arc=arc, end_also=end.also,
                         fold_sigma=math.inf if fold_event is None else fold_event.node.sigma,
                         fold_node=None if fold_event is None else fold_event.node)


def trace_to_maximum(act, x0, direction, *, max_step: float = 0.2):
    """The voltage branch from a state x0 = (st, p, sb, e2) on it, traced in ``direction``
    (dx, the unknowns) to the limit of its stable part: the maximum voltage or a named end.

    The same engine, problem, scales and monitors as :func:`trace_voltage_branch`, started
    near the limit instead of at rest (where a march in the displacement stopped short of
    it, :mod:`hcde.actuator.strokes`): ten nodes where the trace from rest takes twenty or
    more, the limit located as there (with a turn of up to 0.3 rad a step, the engine's
    own default: the limit is a located event either way, the same to round-off).

    Returns
    -------
    nodes : list of Node
        The traced nodes, from x0.
    limit : tuple
        (name, node): "max_voltage" and the located maximum, or the end's name and node
        where the branch ends first.

    Raises
    ------
    hcde.errors.ResourceLimit
        If the trace reaches its bound on nodes.
    """
    arc = _Arclength(act)
    tr = trace(arc.fun, np.asarray(x0, float), np.asarray(direction, float), scales=arc.scales,
               monitors=arc.monitors(),
               stop=lambda node, events: any(e.name == "max_voltage" for e in events),
               lower=arc.cont.lower, max_step=max_step, first_step=0.02, min_step=1e-9,
               max_turn=0.3, **KERNEL_ENDS)
    if tr.status == "resource_limit":
        raise ResourceLimit(f"voltage branch: {tr.message}")
    fold = tr.first("max_voltage")
    if fold is not None:
        return tr.nodes, ("max_voltage", fold.node)
    return tr.nodes, (tr.end.name, tr.end.node)


# --- punch -------------------------------------------------------------------------------


@dataclass
class PunchBranch:
    """The punched actuator at a fixed voltage, from first contact, by arclength continuation.

    Arrays run along the branch (arclength ``sigma``); the contact radius B
    need not grow monotonically, nor the force: the folds of the force (the
    maximum a force-controlled punch can hold) and of the displacement are
    located events of the trace (``folds``).
    """

    e2: float
    B: np.ndarray
    x: np.ndarray  #: (st, p, sb) at each node
    height: np.ndarray  #: punch face height / A_top
    force: np.ndarray  #: / (mu A H)
    contact: np.ndarray  #: deformed b / A_top
    end_message: str
    sigma: np.ndarray = None  #: arclength of the nodes (scaled unknowns)
    dx: np.ndarray = None  #: d(st, p, B, sb)/dsigma at the nodes
    dheight: np.ndarray = None
    dforce: np.ndarray = None
    folds: dict = field(default_factory=dict)  #: "max_force", "max_displacement" -> node index
    end_status: str = "ok"

    def _series(self, key):
        if key == "height":
            return self.height, self.dheight
        if key == "force":
            return self.force, self.dforce
        if key == "B":
            return self.B, self.dx[:, 2]
        if key == "contact":
            # b = st B: d b = B d st + st d B
            return self.contact, self.B * self.dx[:, 0] + self.x[:, 0] * self.dx[:, 2]
        raise KeyError(key)

    def _x_at(self, i: int, u: float) -> np.ndarray:
        """(st, p, B, sb) by cubic Hermite on the interval i at fraction u."""
        h = self.sigma[i + 1] - self.sigma[i]
        X = np.column_stack([self.x[:, 0], self.x[:, 1], self.B, self.x[:, 2]])
        return hermite_point(X[i], X[i + 1], self.dx[i] * h, self.dx[i + 1] * h, u)

    def at(self, B: float) -> np.ndarray:
        """(st, p, B, sb) where the contact radius first reaches B."""
        g = self.guess("B", B)
        if g is None:
            i = int(np.argmin(np.abs(self.B - B)))
            return np.array([self.x[i, 0], self.x[i, 1], B, self.x[i, 2]])
        g[2] = B
        return g

    def guess(self, key: str, value: float, *, before: str | None = None) -> np.ndarray | None:
        """(st, p, B, sb) where ``key`` ("height", "force", "contact", "B") first reaches ``value``.

        ``before`` names a fold ("max_force", "max_displacement") past which
        the search does not go: the part of the branch a control can follow.
        """
        q, dq = self._series(key)
        last = len(q) - 1
        if before is not None and before in self.folds:
            last = self.folds[before]
        ql, dql, sl = q.tolist(), dq.tolist(), self.sigma.tolist()
        for i in range(last):
            lo, hi = ql[i] - value, ql[i + 1] - value
            if lo == 0.0:
                return self._x_at(i, 0.0)
            h = sl[i + 1] - sl[i]
            m0, m1 = dql[i] * h, dql[i + 1] * h
            # the cubic stays within 4/27 (|m0| + |m1|) of the chord (the largest value of the
            # basis functions of the slopes on [0, 1]): most intervals cannot hold the value
            reach = 4.0 / 27.0 * (abs(m0) + abs(m1))
            if lo * hi > 0.0 and min(abs(lo), abs(hi)) > reach:
                continue
            u = hermite_root(ql[i], ql[i + 1], m0, m1, value)
            if u is not None:
                return self._x_at(i, u)
            if lo * hi < 0:
                return self._x_at(i, lo / (lo - hi))
        if last >= 0 and q[last] == value:
            return self._x_at(max(last - 1, 0), 1.0 if last > 0 else 0.0)
        return None


def hermite_point(y0, y1, m0, m1, u):
    """The cubic Hermite through (y0, m0) and (y1, m1) at u in [0, 1], for 1-D arrays (in
    floats: numpy's per-call overhead exceeds the arithmetic of a few components)."""
    u2, u3 = u * u, u * u * u
    h00, h01 = 2 * u3 - 3 * u2 + 1, -2 * u3 + 3 * u2
    h10, h11 = u3 - 2 * u2 + u, u3 - u2
    return np.array([h00 * a + h10 * ma + h01 * b + h11 * mb for a, b, ma, mb in
                     zip(np.asarray(y0, float).tolist(), np.asarray(y1, float).tolist(),
                         np.asarray(m0, float).tolist(), np.asarray(m1, float).tolist())])


def _monotone_cubic_root(y0, y1, m0, m1, value) -> float | None:
    """u in [0, 1] where the cubic Hermite through (y0, m0), (y1, m1) equals value, when the
    cubic rises on [0, 1] (slopes >= 0): safeguarded Newton, a few microseconds; else None."""
    if not (m0 >= 0.0 and m1 >= 0.0 and y0 <= value <= y1 and y1 > y0):
        return None
    a = 2 * y0 + m0 - 2 * y1 + m1
    b = -3 * y0 - 2 * m0 + 3 * y1 - m1
    lo, hi = 0.0, 1.0
    u = (value - y0) / (y1 - y0)
    for _ in range(60):
        f = ((a * u + b) * u + m0) * u + y0 - value
        if f > 0.0:
            hi = u
        else:
            lo = u
        df = (3 * a * u + 2 * b) * u + m0
        un = u - f / df if df > 0.0 else 0.5 * (lo + hi)
        if not lo <= un <= hi:
            un = 0.5 * (lo + hi)
        if abs(un - u) <= 1e-15:
            return un
        u = un
    return u


def hermite_root(y0, y1, m0, m1, value) -> float | None:
    """The first u in [0, 1] where the cubic Hermite through (y0, m0), (y1, m1) equals value."""
    # coefficients of y(u) - value = a u^3 + b u^2 + c u + d
    a = 2 * y0 + m0 - 2 * y1 + m1
    b = -3 * y0 - 2 * m0 + 3 * y1 - m1
    c = m0
    d = y0 - value
    roots = np.roots([a, b, c, d]) if abs(a) > 1e-300 or abs(b) > 1e-300 else (
        np.array([-d / c]) if c != 0 else np.array([]))
    real = sorted(float(r.real) for r in np.atleast_1d(roots)
                  if abs(r.imag) < 1e-12 and -1e-12 <= r.real <= 1 + 1e-12)
    return min(max(real[0], 0.0), 1.0) if real else None


def trace_punch_branch(act, e2: float = 0.0, *, stop=None, b_max: float = 0.98) -> PunchBranch:
    """Trace the punched actuator from first contact until ``stop(h, F, b)`` or a named end.

    The trace is the one engine's (:func:`hcde.solvers.arclength.trace`) in
    (st, p, B, sb) at the fluid volume of rest; it passes folds of the force
    and of the displacement and locates them, and ends where the reference
    contact radius reaches ``b_max`` A, where a membrane loses tension, or at a
    boundary of the equations. Most callers want :meth:`hcde.Actuator.punch_branch`,
    which caches the trace per voltage.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator; the branch starts at its free state at ``e2``.
    e2 : float, default 0.0
        Squared normalised voltage of the bottom membrane, (Phi / (H sqrt(mu/eps)))^2.
    stop : callable, optional
        ``stop(h, F, b) -> bool``, called at each node with the punch face height / A,
        the force / (mu A H) and the deformed contact radius / A; True ends the trace.
    b_max : float, default 0.98
        Reference contact radius B / A at which the trace ends.

    Returns
    -------
    PunchBranch
        Arrays along the branch (normalised), the located folds of the force and of
        the displacement (``folds``) and how it ended (``end_status``,
        ``end_message``).

    Raises
    ------
    hcde.errors.SolverError
        If the first punched state cannot be solved, or (a
        :class:`~hcde.errors.ResourceLimit`) the trace reaches its bound on nodes.
    """
    free = act.free_at(e2)
    h_free = free.normalized("top_apex_height")
    B0 = 1e-3
    prob0 = act.punch_problem(e2, B=B0)
    pt = solve_point(prob0, [free.top_stretch, free.pressure_n, free.bottom_stretch],
                    f"punch path at B = {B0:g}", maxiter=12, slow_after=6)
    problem = punch_problem(act.pair, act.total_volume, e2, curve=True)
    fun = problem.curve_function()
    x0 = np.array([pt.x[0], pt.x[1], B0, pt.x[2]])
    scales = np.array([free.top_stretch, max(abs(free.pressure_n), 1e-3), 0.05,
                       free.bottom_stretch])

    top = act.design.top
    h_rest = act.rest().normalized("top_apex_height")

    def where(node):
        d = h_rest - float(node.aux[1])
        return (f"at reference contact radius {shown(node.x[2] * top.length_unit, 'length')}, "
                f"force {shown(node.aux[4] * top.force_unit, 'force')} ({node.aux[4]:.6g} "
                f"mu A H), punch displacement {shown(d * top.length_unit, 'length')} "
                f"({d:.6g} A)")

    monitors = [
        Monitor("max_force", lambda n: float(n.daux[4]), terminal=False, sharp=True,
                message=lambda n: f"maximum force {where(n)}"),
        Monitor("max_displacement", lambda n: -float(n.daux[1]), terminal=False, sharp=True,
                message=lambda n: f"the punch path turns back in displacement {where(n)}"),
        *end_monitors(act, where, lambda n: ((act.pair.top, float(n.x[0]), 0.0),
                                             (act.pair.bottom, float(n.x[3]), e2))),
        Monitor("contact_lost", lambda n: float(n.x[2]) - 1e-4,
                message=lambda n: f"the punch loses contact with the membrane {where(n)}"),
        Monitor("ring", lambda n: b_max - float(n.x[2]),
                message=f"the contact reached B = {b_max} A"),
    ]
    user_stop = None
    if stop is not None:
        def user_stop(node, events):
            return bool(stop(float(node.aux[1]), float(node.aux[4]), float(node.x[0] * node.x[2])))

    tr = trace(fun, x0, np.array([0.0, 0.0, 1.0, 0.0]), scales=scales, monitors=monitors,
               stop=user_stop, lower=np.array([1e-3, -np.inf, 1e-9, 1e-3]), max_step=0.1,
               first_step=0.01, min_step=1e-9, max_turn=0.15, **KERNEL_ENDS)
    if tr.status == "resource_limit":
        raise ResourceLimit(f"punch path: {tr.message}")
    end = tr.end
    end_message = "target reached" if end.name == "stop" else end.message
    nodes = tr.nodes
    # the free state at B = 0 heads the arrays: the force and the contact start from zero there
    x_free = np.array([free.top_stretch, free.pressure_n, free.bottom_stretch])
    dx0 = np.zeros(4)
    dx0[2] = scales[2]  # dB/dsigma on the first interval, where only B is measured
    folds = {}
    for e in tr.events:
        if e.name in ("max_force", "max_displacement") and e.name not in folds:
            folds[e.name] = e
    # located folds become nodes of the arrays, so that "first reach" stops exactly there
    extra = sorted(folds.values(), key=lambda e: e.node.sigma)
    rows = [(n.sigma, n) for n in nodes] + [(e.node.sigma, e.node) for e in extra]
    rows.sort(key=lambda r: r[0])
    nodes_all = [n for _, n in rows]
    X = np.array([n.x for n in nodes_all])
    DX = np.array([n.dx for n in nodes_all])
    AUX = np.array([n.aux for n in nodes_all])
    DAUX = np.array([n.daux for n in nodes_all])
    sig = np.concatenate([[0.0], B0 / scales[2] + np.array([n.sigma for n in nodes_all])])
    fold_index = {name: 1 + nodes_all.index(e.node) for name, e in folds.items()}
    return PunchBranch(
        e2=e2,
        B=np.concatenate([[0.0], X[:, 2]]),
        x=np.vstack([x_free, X[:, [0, 1, 3]]]),
        height=np.concatenate([[h_free], AUX[:, 1]]),
        force=np.concatenate([[0.0], AUX[:, 4]]),
        contact=np.concatenate([[0.0], X[:, 0] * X[:, 2]]),
        end_message=end_message,
        sigma=sig,
        dx=np.vstack([dx0, DX]),
        dheight=np.concatenate([[0.0], DAUX[:, 1]]),
        dforce=np.concatenate([[0.0], DAUX[:, 4]]),
        folds=fold_index,
        end_status=end.name,
    )


def _unreachable(act, branch: PunchBranch, key: str, value: float) -> str:
    """Why a punch target is not on the traced branch, in the user's terms (SI first)."""
    top = act.design.top
    h0 = act.rest().normalized("top_apex_height")
    if key == "height":
        d = h0 - branch.height
        i = int(np.argmax(d))
        turn = " (a limit point: the punch path turns back)" if i < len(d) - 1 else ""
        return (f"punch displacement {shown((h0 - value) * top.length_unit, 'length')} "
                f"({h0 - value:.6g} A) cannot be reached: along the punch path the "
                f"displacement reaches at most {shown(d[i] * top.length_unit, 'length')} "
                f"({d[i]:.6g} A) at reference contact radius "
                f"{shown(branch.B[i] * top.length_unit, 'length', 4)}{turn}; "
                f"{branch.end_message}")
    q = getattr(branch, key)
    kind, factor = {"force": ("force", top.force_unit),
                    "contact": ("length", top.length_unit)}[key]
    n_unit = {"force": "mu A H", "contact": "A"}[key]
    name = {"force": "force", "contact": "contact radius"}[key]
    return (f"punch {name} {shown(value * factor, kind)} ({value:.6g} {n_unit}) cannot be "
            f"reached: the punch path reaches at most {shown(q.max() * factor, kind)} "
            f"({q.max():.6g} {n_unit}); {branch.end_message}")


def punch_guess(act, e2, *, B=None, height=None, force=None, contact=None) -> np.ndarray:
    """A guess (st, p, B, sb) for a punch state, from the actuator's punch branch at e2."""
    branch = act.punch_branch(e2)
    if B is not None:
        return branch.at(B)
    key, value = (("height", height) if height is not None else
                  ("force", force) if force is not None else ("contact", contact))
    # a control follows the branch from rest up to its own fold, never past it
    fold = {"height": "max_displacement", "force": "max_force"}.get(key)
    g = branch.guess(key, value, before=fold)
    if g is None:
        if fold in branch.folds:
            i = branch.folds[fold]
            h0 = act.rest().normalized("top_apex_height")
            top = act.design.top
            if key == "force":
                f_max = branch.force[i]
                raise FoldPassed(
                    f"punch force {shown(value * top.force_unit, 'force')} ({value:.6g} mu A H) "
                    f"is above the maximum force {shown(f_max * top.force_unit, 'force')} "
                    f"({f_max:.6g} mu A H) that the punch path from rest holds, at punch "
                    f"displacement {shown((h0 - branch.height[i]) * top.length_unit, 'length')}"
                    ": under force control "
                    "the actuator snaps through there", limit=f_max * top.force_unit,
                    limit_name="max_force")
            d_max = h0 - branch.height[i]
            raise FoldPassed(
                f"punch displacement {shown((h0 - value) * top.length_unit, 'length')} is "
                f"beyond the largest displacement {shown(d_max * top.length_unit, 'length')} "
                f"of the punch path from rest (it turns back there, at force "
                f"{shown(branch.force[i] * top.force_unit, 'force')})",
                limit=d_max * top.length_unit, limit_name="max_displacement")
        raise NoEquilibrium(_unreachable(act, branch, key, value))
    if g[2] <= 0:
        g[2] = 1e-3
    return g


def stable_voltage_state(act, e2: float, *, guess=None) -> State:
    """The stable state at e2 on the free branch from rest (:meth:`hcde.Actuator.solve_voltage`).

    Before the branch from rest has been traced, a short ramp from rest gives the state
    when it is clearly on the stable branch; otherwise (and for every state near the
    maximum) the traced branch decides.
    """
    if e2 == 0.0:
        return act.rest()
    known = act.known_voltage_branch()
    if known is not None and known.fold is not None and \
            abs(e2 - known.fold.state.e2) <= 1e-12 * known.fold.state.e2:
        return known.fold.state  # the limit itself: its state carries the branch's verdict
    if act.known_voltage_branch() is None and guess is None:
        state = ramp_voltage(act, e2)
        if state is not None:
            return state
    branch = act.voltage_branch(whole=False)
    fold = branch.fold
    if fold is None:
        raise NoEquilibrium(f"no voltage-controlled branch from rest: {branch.end_message}")
    if abs(e2 - fold.state.e2) <= 1e-12 * fold.state.e2:
        return fold.state  # the limit itself (traced just now)
    if e2 > fold.state.e2 * (1 + 1e-12):
        vmax = fold.state
        what = ("snap-through" if fold.kind == "max_voltage"
                else f"the branch ends: {branch.end_message}")
        raise FoldPassed(
            f"voltage {shown(math.sqrt(e2) * act.design.bottom.voltage_unit, 'voltage')} "
            f"({math.sqrt(e2):.6g} normalised) is above the maximum voltage "
            f"{shown(vmax.voltage, 'voltage')} ({vmax.normalized('voltage'):.6g} normalised) "
            f"at apical "
            f"displacement {vmax.apical_displacement * 1e3:.4g} mm: no stable equilibrium on "
            f"the branch from rest ({what})",
            limit=vmax.voltage, limit_name="max_voltage",
        )
    if guess is None:
        guess = branch.guess_for_e2(e2)
    prob = act.voltage_problem(e2)
    d_fold = fold.state.normalized("apical_displacement")
    try:
        pt = solve_point(prob, guess[:3], f"voltage state (e2 = {e2:.6g})")
        state = act.build_state(prob, pt, "voltage", before_first_fold=True)
        # near a maximum the unstable twin lies past it in displacement
        if state.stable and (fold.kind != "max_voltage"
                             or state.normalized("apical_displacement") <= d_fold * (1 + 1e-12)):
            return state
        if fold.kind != "max_voltage":
            raise NoEquilibrium(f"voltage state (e2 = {e2:.6g}): the state found is unstable "
                                f"({state.message or 'stability sum ' + format(state.stability, '.3g')})")
    except HCDEError:
        if fold.kind != "max_voltage":
            raise
    # near the fold the two branches meet: find the stable state in the displacement,
    # in which the voltage rises monotonically up to the fold
    return stable_state_by_displacement(act, e2, branch)


def punch_state(act, e2: float, *, B=None, height=None, force=None, contact=None,
                guess=None) -> State:
    """The top membrane pressed by the punch, bottom at e2 (:meth:`hcde.Actuator.solve_punch`)."""
    free = act.free_at(e2)
    h_free = free.normalized("top_apex_height")
    control = ("contact_radius" if B is not None or contact is not None
               else "displacement" if height is not None else "force")
    if height is not None and height >= h_free:
        return free  # the punch does not reach the membrane: no force
    if force is not None and force == 0.0:
        return free
    if (B is not None and B == 0.0) or (contact is not None and contact == 0.0):
        return free
    if guess is None:
        guess = punch_guess(act, e2, B=B, height=height, force=force, contact=contact)
    contact_guess = B if B is not None else float(guess[2])
    if contact_guess < B_RESOLVED:
        # a contact this small changes the state by O(B^2) ~ 1e-12: the free state it is
        note = (f"punch load below resolution (contact radius < {B_RESOLVED:g} A): the free "
                "state")
        return replace(free, control=control,
                       message=f"{note}; {free.message}" if free.message else note)
    prob = act.punch_problem(e2, B=B, height=height, force=force, contact=contact)
    x0 = guess if B is None else np.asarray(guess)[[0, 1, 3]]
    pt = solve_point(prob, x0, f"punch state ({control})")
    if B is None and not (0.0 < pt.x[2] < 1.0):
        raise NoEquilibrium(f"punch state ({control}): contact radius left (0, A)")
    return act.build_state(prob, pt, control)


__all__ = [
    "B_RESOLVED",
    "BranchPoint",
    "PunchBranch",
    "VoltageBranch",
    "height_point",
    "hermite_point",
    "hermite_root",
    "punch_guess",
    "punch_state",
    "stable_state_by_displacement",
    "stable_voltage_state",
    "trace_punch_branch",
    "trace_to_maximum",
    "trace_voltage_branch",
]
