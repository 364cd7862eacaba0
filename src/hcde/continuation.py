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
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.optimize import brentq

from hcde.errors import (
    ConfigError,
    FoldPassed,
    HCDEError,
    NoEquilibrium,
    NotConverged,
    SolverError,
)
from hcde.membrane import kernel as K
from hcde.numerics import newton
from hcde.results import Fold, Path, State


@dataclass
class BranchPoint:
    s: float  #: arclength from rest (weighted units)
    d: float  #: apical displacement / A_top
    x: np.ndarray  #: (st, p, sb, e2)
    t: np.ndarray  #: unit tangent in weighted (st, p, sb, e2, d)
    stable: bool | None = None


@dataclass
class VoltageBranch:
    """The free actuator's branch from rest, traced by pseudo-arclength continuation."""

    points: list[BranchPoint]
    fold: Fold | None  #: the limit of the stable branch from rest (see the module docstring)
    end_status: str
    end_message: str
    h0: float  #: rest apex height of the top membrane / A_top
    weights: np.ndarray = field(default=None, repr=False)
    _arrays: tuple = field(default=None, repr=False)

    def _as_arrays(self):
        if self._arrays is None:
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

    def guess_for_e2(self, e2: float) -> np.ndarray:
        """(st, p, sb, e2) on the stable part of the branch where the field is e2."""
        _, _, _, inverse, e2s, ys = self._as_arrays()
        if inverse is None or not e2s[0] <= e2 <= e2s[-1]:
            return np.array([np.interp(e2, e2s, ys[:, j]) for j in range(4)])
        return inverse(e2)[:4]


def height_point(act, d, guess):
    """Solve the free actuator at apical displacement d (normalised), the voltage unknown."""
    prob = act._height_problem(act.rest().normalized("top_apex_height") - d)
    return prob, act._solve(prob, guess, f"voltage branch at displacement {d:.6g}",
                            maxiter=10, slow_after=5, max_halvings=4)


class _Arclength:
    """The voltage branch as a curve in y = (st, p, sb, e2, d): solves and tangents."""

    def __init__(self, act):
        self.act = act
        rest = act.rest()
        self.h0 = rest.normalized("top_apex_height")
        self.problem = act._height_problem(self.h0)
        self.h_row = self.problem.equations.index("height_t")
        # typical sizes: a unit step changes each component by about its own scale
        self.w = 1.0 / np.array([rest.top_stretch, max(abs(rest.pressure_n), 1e-3),
                                 rest.bottom_stretch, 0.05, self.h0])

    def _system(self, y, central=False):
        self.problem.targets["height_t"] = self.h0 - y[4]
        ev = self.problem.jacobian(y[:4], central=central)
        if ev.status != 0:
            return None, None, ev.status
        J = np.zeros((4, 5))
        J[:, :4] = ev.J
        J[self.h_row, 4] = 1.0  # F_height = h_top - (h0 - d)
        return ev.F, J, 0

    def tangent(self, y, previous=None, *, central=False):
        F, J, st = self._system(y, central)
        if st != 0:
            return None
        Jw = J / self.w  # d F / d(weighted y)
        _, _, vt = np.linalg.svd(Jw)
        t = vt[-1]
        if previous is not None:
            if t @ previous < 0:
                t = -t
        elif t[4] < 0:
            t = -t  # leave rest with the displacement growing
        return t

    def solve(self, y_ref, t_ref, ds, guess=None, tol=1e-11):
        """The point at weighted arclength ds from y_ref along t_ref (None if it fails)."""
        if guess is None:
            guess = y_ref + ds * t_ref / self.w

        def fun(y):
            F, J, st = self._system(y)
            if st != 0:
                return None, None, st
            Fa = np.append(F, (t_ref * self.w) @ (y - y_ref) - ds)
            Ja = np.vstack([J, t_ref * self.w])
            return Fa, Ja, 0

        def residual(y):
            self.problem.targets["height_t"] = self.h0 - y[4]
            ev = self.problem.evaluate(y[:4], jacobian=False)
            if ev.status != 0:
                return None, ev.status
            return np.append(ev.F, (t_ref * self.w) @ (y - y_ref) - ds), 0

        lower = np.array([1e-3, -np.inf, 1e-3, -np.inf, -np.inf])
        res = newton(fun, guess, tol=tol, maxiter=12, lower=lower, slow_after=6,
                     max_halvings=4, residual=residual)
        if not res.converged:
            return None, res
        return res.x, res

    def point_state(self, point: BranchPoint, *, status="ok", message=""):
        """The State of a traced point (solved again on its own arclength constraint)."""
        y = np.append(point.x, point.d)
        yy, res = self.solve(y, point.t, 0.0, guess=y, tol=1e-9)
        if yy is None:
            raise NotConverged(f"voltage branch at displacement {point.d:.6g}: {res.message}")
        return self.state(yy, status=status, message=message)

    def state(self, y, *, status="ok", message=""):
        """A State at y, from the last evaluation of the equations when it was at y."""
        from hcde.actuator.actuator import ACCEPT_RESIDUAL, _Point

        last = self.problem.last
        if last is not None and np.array_equal(last[0], y[:4]) and \
                self.problem.targets["height_t"] == self.h0 - y[4]:
            ev = last[1]
            residual = float(np.max(np.abs(ev.F)))
            if residual <= ACCEPT_RESIDUAL and ev.bottom_out is not None:
                pt = _Point(y[:4].copy(), ev.top_out, ev.bottom_out, residual)
                return self.act._state(self.problem, pt, "voltage", status=status,
                                       message=message)
        prob = self.act._height_problem(self.h0 - y[4])
        pt = self.act._solve(prob, y[:4], f"voltage branch at displacement {y[4]:.6g}",
                             maxiter=4)
        return self.act._state(prob, pt, "voltage", status=status, message=message)


def trace_voltage_branch(act, *, max_step: float = 0.2, min_step: float = 1e-4,
                         max_points: int = 400, stop_at_limit: bool = False) -> VoltageBranch:
    """Trace the free actuator from rest through the limit of its stable branch to the end.

    The branch ends where no equilibrium is found even with the smallest step
    (the bottom membrane losing tension or reaching its material instability),
    where the top membrane becomes flat, or where e2 would turn negative. See
    the module docstring for the limit of the stable branch (``fold``). With
    ``stop_at_limit`` the trace stops once that limit is located (all that the
    maximum voltage and the states of the stable branch need).
    """
    arc = _Arclength(act)
    rest = act.rest()
    y = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch, 0.0, 0.0])
    t = arc.tangent(y)
    pts = [BranchPoint(0.0, 0.0, y[:4].copy(), t, rest.stable)]
    end_status, end_message = "ok", "the branch was traced to its end"
    fold = None
    if rest.stable is False:
        end_status = "unstable_rest"
        end_message = ("the rest state is unstable (beyond the critical fluid volume the "
                       "symmetric state is unstable: the actuator is bistable)")
        return VoltageBranch(pts, None, end_status, end_message, arc.h0, arc.w)
    ds = 0.02
    s = 0.0
    while len(pts) < max_points:
        y_new, res = arc.solve(y, t, ds)
        if y_new is None:
            ds *= 0.5
            if ds < min_step:
                end_status = "end"
                end_message = _diagnose_end(act, pts[-1], res)
                break
            continue
        if y_new[3] < 0:
            end_status = "negative_field"
            end_message = "the branch would need a negative e^2 (no voltage can hold it)"
            break
        if y_new[4] >= arc.h0 * (1 - 1e-6):
            end_status, end_message = "ok", "the top membrane became flat"
            break
        t_new = arc.tangent(y_new, t)
        if t_new is None:
            ds *= 0.5
            continue
        if t_new @ t < math.cos(0.15):
            # a sharp turn (a fold, or the displacement turning back) inside the step: shorter
            # steps, so that no fold is stepped over and the branch is not left for another
            ds *= 0.5
            if ds < min_step:
                end_status, end_message = "end", "the branch turns too sharply to follow"
                break
            continue
        if fold is None and t[3] > 0 >= t_new[3]:
            fold = _locate_fold(arc, y, t, ds)
        s += ds
        pts.append(BranchPoint(s, y_new[4], y_new[:4].copy(), t_new, fold is None))
        y, t = y_new, t_new
        if stop_at_limit and fold is not None:
            end_status, end_message = "stopped", "traced up to the maximum voltage only"
            break
        iterations = res.iterations
        ds = min(ds * (1.6 if iterations <= 3 else 1.25 if iterations <= 5 else 0.6), max_step)
    else:
        end_status = "truncated"
        end_message = (f"the trace stopped after {max_points} points (arclength {s:.4g}) with the "
                       "voltage still rising")
    if fold is None and len(pts) > 1:
        if end_status == "truncated":
            state = arc.point_state(pts[-1], status="end", message=end_message)
            fold = Fold("trace_end", state, "apical_displacement", pts[-1].d)
        else:
            state = arc.point_state(pts[-1], status="end", message="the voltage rises up to the "
                                    f"end of the branch: {end_message}")
            fold = Fold("branch_end", state, "apical_displacement", pts[-1].d)
    return VoltageBranch(pts, fold, end_status, end_message, arc.h0, arc.w)


def _locate_fold(arc, y, t, ds) -> Fold:
    """The maximum of the voltage within the step of length ds from y, to ~1e-12 in arclength."""
    def slope(sigma):
        yy, _ = arc.solve(y, t, sigma)
        if yy is None:
            raise SolverError("lost the branch while locating the maximum voltage")
        return float(arc.tangent(yy, t, central=True)[3])

    # the step was flagged with forward-difference tangents; bracket again with central ones
    lo, hi = 0.0, ds
    g_lo, g_hi = slope(lo), slope(hi)
    for _ in range(6):
        if g_lo > 0 >= g_hi:
            break
        if g_lo <= 0:
            lo, g_lo = lo - 0.5 * ds, slope(lo - 0.5 * ds)
        else:
            hi, g_hi = hi + 0.5 * ds, slope(hi + 0.5 * ds)
    else:
        raise SolverError("could not bracket the maximum voltage along the branch")
    sigma = brentq(slope, lo, hi, xtol=1e-13, rtol=1e-12)
    yy, _ = arc.solve(y, t, sigma)
    state = arc.state(yy, status="fold", message="maximum voltage: snap-through under voltage "
                                                  "control")
    return Fold("max_voltage", replace(state, stable=False), "apical_displacement", float(yy[4]))


def _diagnose_end(act, last: BranchPoint, res) -> str:
    """Say why the voltage branch cannot be continued past its last point."""
    arc = _Arclength(act)
    b = arc.point_state(last).bottom_out
    why = f"bottom membrane: min s1 = {b[K.MIN_S1]:.3g} mu, min ds1/dl1 = {b[K.MIN_S11]:.3g} mu"
    if b[K.MIN_S1] < 0.05:
        why += " (it nears loss of tension)"
    elif b[K.MIN_S11] < 0.05:
        why += " (it nears its electromechanical instability)"
    reason = K.STATUS_MESSAGES.get(getattr(res, "status", 0), "") if res is not None else ""
    tail = f" ({reason})" if reason and reason != "ok" else ""
    return (f"no equilibrium past displacement {last.d:.6g} A, voltage "
            f"{math.sqrt(max(last.x[3], 0)):.6g} (normalised){tail}; {why}")


def voltage_path(act, *, points: int = 100, to: float | None = None,
                 normalized: bool = False, progress=None) -> Path:
    """Voltage sweep from rest.

    With ``to`` at or below the maximum voltage: ``points`` states equally
    spaced in voltage from 0 to ``to`` on the stable branch. Otherwise (``to``
    above the maximum, or None) the whole branch: ``points`` states equally
    spaced in arclength from rest through the limit of the stable branch
    (inserted as a "fold" state) to the end of the branch; the states past the
    limit are unstable under voltage control, and ``status`` says why the path
    went there.
    """
    if not isinstance(points, int) or points < 2:
        raise ConfigError(f"points must be an integer >= 2, got {points!r}")
    branch = act.voltage_branch()
    fold = branch.fold
    if fold is None:
        raise NoEquilibrium(f"no voltage branch from rest: {branch.end_message}")
    status, message = "ok", ""
    if to is not None:
        e2_to = act.e2_of(to, normalized=normalized)
        if e2_to <= fold.state.e2:
            e_values = np.linspace(0.0, math.sqrt(e2_to), points)
            states = []
            for i, e in enumerate(e_values):
                states.append(act.solve_voltage(e * e))
                if progress is not None:
                    progress(i + 1, points)
            return Path(states, "voltage", [], "ok", "")
        vmax = fold.state
        status = "beyond_max_voltage"
        message = (f"requested voltage exceeds the maximum voltage {vmax.voltage:.6g} V "
                   f"({vmax.normalized('voltage'):.6g} normalised); the path continues past "
                   "the limit on the branch that is unstable under voltage control")
    arc = _Arclength(act)
    s_values = np.linspace(0.0, branch.length, points)
    ss = np.array([p.s for p in branch.points])
    states: list[State] = []
    for i, s in enumerate(s_values):
        if i == 0:
            states.append(act.rest())
        else:
            k = int(np.clip(np.searchsorted(ss, s) - 1, 0, len(ss) - 1))
            p = branch.points[k]
            y_ref = np.append(p.x, p.d)
            y, res = arc.solve(y_ref, p.t, s - p.s, guess=branch.at_arclength(s))
            if y is None:
                raise SolverError(f"voltage path: lost the branch at arclength {s:.4g}: "
                                  f"{res.message}")
            states.append(arc.state(y))
        if progress is not None:
            progress(i + 1, points)
    folds = [fold]
    if fold.kind != "branch_end":  # the end of the branch is already the last state
        d_f = fold.state.e2
        # insert the limit between the states that bracket it in arclength
        k = next((j for j, st in enumerate(states) if st.stable is False), len(states))
        states.insert(k, fold.state)
        del d_f
    end_note = (f"the branch ends at displacement {branch.end_displacement:.6g} A: "
                f"{branch.end_message}")
    message = f"{message}; {end_note}" if message else end_note
    return Path(states, "arclength", folds, status, message)


# --- punch -------------------------------------------------------------------------------


@dataclass
class PunchBranch:
    """Continuation in the reference contact radius B at a fixed voltage, from first contact."""

    e2: float
    B: np.ndarray
    x: np.ndarray  #: (st, p, sb) at each B
    height: np.ndarray  #: punch face height / A_top
    force: np.ndarray  #: / (mu A H)
    contact: np.ndarray  #: deformed b / A_top
    end_message: str
    _splines: dict = field(default=None, repr=False)

    def _spline(self, name):
        if self._splines is None:
            self._splines = {}
        if name not in self._splines:
            values = self.x if name == "x" else getattr(self, name)
            self._splines[name] = CubicSpline(self.B, values, axis=0) if len(self.B) >= 4 else None
        return self._splines[name]

    def at(self, B: float) -> np.ndarray:
        """(st, p, B, sb) interpolated at contact radius B."""
        spline = self._spline("x")
        if spline is not None and self.B[0] <= B <= self.B[-1]:
            x = spline(B)
        else:
            x = np.array([np.interp(B, self.B, self.x[:, j]) for j in range(3)])
        return np.array([x[0], x[1], B, x[2]])

    def guess(self, key: str, value: float) -> np.ndarray | None:
        """(st, p, B, sb) where ``key`` ("height", "force", "contact") first reaches ``value``."""
        q = getattr(self, key)
        series = -q if key == "height" else q  # height falls as B grows
        v = -value if key == "height" else value
        if series[0] == v:
            return self.at(self.B[0])
        idx = np.nonzero(np.diff(np.sign(series - v)))[0]
        if idx.size == 0:
            return None
        i = int(idx[0])
        lo, hi = self.B[i], self.B[i + 1]
        spline = self._spline(key)
        if spline is not None:
            f = (lambda b: -spline(b) - v) if key == "height" else (lambda b: spline(b) - v)
            if f(lo) * f(hi) < 0:
                return self.at(brentq(f, lo, hi, xtol=1e-14))
        t = (v - series[i]) / (series[i + 1] - series[i])
        return self.at(lo + t * (hi - lo))


def trace_punch_branch(act, e2: float = 0.0, *, stop=None, b_max: float = 0.98) -> PunchBranch:
    """Trace the punched actuator in B from first contact until ``stop(h, F, b)`` or failure."""
    free = act._free_at(e2)
    xs = [np.array([free.top_stretch, free.pressure_n, free.bottom_stretch])]
    Bs = [0.0]
    hs = [free.normalized("top_apex_height")]
    fs = [0.0]
    cs = [0.0]
    B_values = np.concatenate([np.geomspace(1e-3, 0.05, 8), np.arange(0.075, b_max, 0.025)])
    end = f"the contact reached B = {b_max} A"
    i = 0
    while i < len(B_values):
        B = float(B_values[i])
        prob = act._punch_problem(e2, B=B)
        if len(xs) >= 2 and Bs[-1] > 0:
            guess = xs[-1] + (xs[-1] - xs[-2]) * (B - Bs[-1]) / (Bs[-1] - Bs[-2])
        else:
            guess = xs[-1]
        try:
            pt = act._solve(prob, guess, f"punch path at B = {B:.4g}", maxiter=12, slow_after=6)
        except HCDEError as exc:
            # refine between the last good B and this one before giving up
            if B - Bs[-1] > 2e-3:
                B_values = np.insert(B_values, i, 0.5 * (B + Bs[-1]))
                continue
            end = f"no equilibrium beyond B = {Bs[-1]:.4g}: {exc}"
            break
        xs.append(pt.x)
        Bs.append(B)
        st, p = pt.x[0], pt.x[1]
        hs.append(-float(pt.top_out[K.Z_END]))
        fs.append(math.pi * (st * B) ** 2 * p)
        cs.append(st * B)
        i += 1
        if stop is not None and stop(hs[-1], fs[-1], cs[-1]):
            end = "target reached"
            break
    return PunchBranch(e2, np.array(Bs), np.array(xs), np.array(hs), np.array(fs),
                       np.array(cs), end)


def _unreachable(act, branch: PunchBranch, key: str, value: float) -> str:
    """Why a punch target is not on the traced branch, in the user's terms."""
    h0 = act.rest().normalized("top_apex_height")
    if key == "height":
        d = h0 - branch.height
        i = int(np.argmax(d))
        turn = " (a limit point: the punch path turns back)" if i < len(d) - 1 else ""
        return (f"punch displacement {h0 - value:.6g} A cannot be reached: along the punch path "
                f"the displacement reaches at most {d[i]:.6g} A at contact radius B = "
                f"{branch.B[i]:.4g} A{turn}; {branch.end_message}")
    q = getattr(branch, key)
    unit = {"force": "mu A H", "contact": "A"}[key]
    name = {"force": "force", "contact": "contact radius"}[key]
    return (f"punch {name} {value:.6g} ({unit}) cannot be reached: the punch path reaches at most "
            f"{q.max():.6g} ({unit}); {branch.end_message}")


def punch_guess(act, e2, *, B=None, height=None, force=None, contact=None) -> np.ndarray:
    """A guess (st, p, B, sb) for a punch state, from the actuator's punch branch at e2."""
    branch = act.punch_branch(e2)
    if B is not None:
        return branch.at(B)
    key, value = (("height", height) if height is not None else
                  ("force", force) if force is not None else ("contact", contact))
    g = branch.guess(key, value)
    if g is None:
        raise NoEquilibrium(_unreachable(act, branch, key, value))
    if g[2] <= 0:
        g[2] = 1e-3
    return g


def punch_path(act, *, voltage: float = 0.0, to_displacement: float | None = None,
               to_force: float | None = None, points: int = 50, normalized: bool = False,
               progress=None) -> Path:
    """Punch sweep at a fixed voltage, from first contact to a displacement or a force.

    ``to_displacement`` is measured like ``punch_displacement``: the punch face
    below the rest apex height. The states are equally spaced in displacement
    (or in force); the first one is the free state at that voltage.
    """
    if (to_displacement is None) == (to_force is None):
        raise ConfigError("punch sweep: give exactly one of to_displacement or to_force")
    if not isinstance(points, int) or points < 2:
        raise ConfigError(f"points must be an integer >= 2, got {points!r}")
    e2 = act.e2_of(voltage, normalized=normalized)
    top = act.design.top
    free = act._free_at(e2)
    h0 = act.rest().normalized("top_apex_height")
    h_free = free.normalized("top_apex_height")
    if to_displacement is not None:
        dn = to_displacement if normalized else to_displacement / top.length_unit
        if not (math.isfinite(dn) and h0 - h_free < dn < h0):
            raise ConfigError(
                f"to_displacement must lie between the free stroke at this voltage "
                f"({(h0 - h_free) * top.length_unit:.6g} m) and the rest apex height "
                f"({h0 * top.length_unit:.6g} m), got {to_displacement!r}")
        target_h = h0 - dn
        branch = act.punch_branch(e2)
        if branch.guess("height", target_h) is None:
            raise NoEquilibrium(_unreachable(act, branch, "height", target_h))
        values = np.linspace(h_free, target_h, points)
        key, param = "height", "punch_displacement"
    else:
        fn = to_force if normalized else to_force / top.force_unit
        if not (math.isfinite(fn) and fn > 0):
            raise ConfigError(f"to_force must be a positive force, got {to_force!r}")
        branch = act.punch_branch(e2)
        if branch.guess("force", fn) is None:
            raise NoEquilibrium(_unreachable(act, branch, "force", fn))
        values = np.linspace(0.0, fn, points)
        key, param = "force", "force"
    states: list[State] = [free]
    for i, v in enumerate(values[1:], start=2):
        g = branch.guess(key, float(v))
        if g is None:
            raise SolverError(f"punch sweep lost the path at {key} = {v:.6g}")
        kw = {"height": float(v)} if key == "height" else {"force": float(v)}
        states.append(act.solve_punch(e2, guess=g, **kw))
        if progress is not None:
            progress(i, points)
    return Path(states, param, [], "ok", "")


__all__ = [
    "FoldPassed",
    "PunchBranch",
    "VoltageBranch",
    "punch_guess",
    "punch_path",
    "trace_punch_branch",
    "trace_voltage_branch",
    "voltage_path",
]
