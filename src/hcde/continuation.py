"""Paths of equilibria that pass folds: continuation in a monotone parameter.

Under voltage control the voltage of the actuator rises from rest to a
maximum and falls after it (snap-through); the apical displacement of the top
membrane grows monotonically through that fold. The voltage branch is
therefore traced in the displacement, with the voltage as an unknown, and the
fold is located by solving d(e2)/d(displacement) = 0 (Brent's method on the
tangent of the path, from central-difference Jacobians).

Punch paths are traced in the reference contact radius B, which grows
monotonically as the punch presses in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.optimize import brentq

from hcde.errors import ConfigError, FoldPassed, HCDEError, NoEquilibrium, SolverError
from hcde.membrane import kernel as K
from hcde.results import Fold, Path, State


@dataclass
class BranchPoint:
    d: float  #: apical displacement / A_top
    x: np.ndarray  #: (st, p, sb, e2)


@dataclass
class VoltageBranch:
    """Coarse continuation of the free actuator from rest, in the apical displacement."""

    points: list[BranchPoint]
    fold: Fold | None
    end_status: str
    end_message: str
    h0: float  #: rest apex height of the top membrane / A_top
    _arrays: tuple = field(default=None, repr=False)

    def _as_arrays(self):
        if self._arrays is None:
            d = np.array([p.d for p in self.points])
            x = np.array([p.x for p in self.points])
            # cubic interpolation of the unknowns along the branch: guesses good to
            # ~1e-6, so that Newton needs one or two steps from them
            spline = CubicSpline(d, x, axis=0) if len(d) >= 4 else None
            d_fold = self.fold.value if self.fold is not None else d[-1]
            stable = d <= d_fold + 1e-15
            e2s, dd = x[stable, 3], d[stable]
            if self.fold is not None and d_fold > dd[-1]:
                e2s, dd = np.append(e2s, self.fold.state.e2), np.append(dd, d_fold)
            e2s = np.maximum.accumulate(e2s)
            keep = np.concatenate([[True], np.diff(e2s) > 0])
            inverse = PchipInterpolator(e2s[keep], dd[keep]) if keep.sum() >= 2 else None
            self._arrays = (d, x, spline, inverse, e2s[keep], dd[keep])
        return self._arrays

    @property
    def end_displacement(self) -> float:
        return self.points[-1].d

    def guess_at(self, d: float) -> np.ndarray:
        """Unknowns (st, p, sb, e2) interpolated at displacement d."""
        ds, xs, spline, _, _, _ = self._as_arrays()
        if spline is not None and ds[0] <= d <= ds[-1]:
            return spline(d)
        return np.array([np.interp(d, ds, xs[:, j]) for j in range(4)])

    def displacement_for_e2(self, e2: float) -> float:
        """Displacement on the stable part (rest to the fold) where the field is e2."""
        _, _, _, inverse, e2s, dd = self._as_arrays()
        if inverse is None or not e2s[0] <= e2 <= e2s[-1]:
            return float(np.interp(e2, e2s, dd))
        return float(inverse(e2))

    def guess_for_e2(self, e2: float) -> np.ndarray:
        return self.guess_at(self.displacement_for_e2(e2))


def _point(act, d, guess):
    """Solve the free actuator at apical displacement d (normalised)."""
    prob = act._height_problem(act.rest().normalized("top_apex_height") - d)
    # a path point starts from a close predictor: give up early rather than grind near a
    # turning point, and let the step control shorten the step
    return prob, act._solve(prob, guess, f"voltage path at displacement {d:.6g}",
                            maxiter=10, slow_after=5, max_halvings=4)


def _de2_dd(act, d, guess):
    """(d e2 / d displacement, solved point) along the voltage path, central differences."""
    prob, pt = _point(act, d, guess)
    ev = prob.jacobian(pt.x, central=True)
    rhs = np.zeros(4)
    rhs[prob.equations.index("height_t")] = -1.0  # dF/dd of the height equation
    tangent = np.linalg.solve(ev.J, rhs)
    return float(tangent[3]), pt, prob


def trace_voltage_branch(act, *, max_step: float = 0.05, min_step: float = 1e-4,
                         max_points: int = 600) -> VoltageBranch:
    """Trace the free actuator from rest, through the maximum voltage, to the end of the branch.

    Steps (fractions of the rest apex height) adapt to the Newton effort; the
    branch ends where no equilibrium is found even with the smallest step
    (typically the bottom membrane losing tension as the pressure vanishes),
    or where the top membrane becomes flat.
    """
    rest = act.rest()
    h0 = rest.normalized("top_apex_height")
    x = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch, 0.0])
    pts = [BranchPoint(0.0, x)]
    step = 0.02 * h0
    end_status, end_message = "ok", "the top membrane became flat"
    fold = None
    while len(pts) < max_points:
        d_new = pts[-1].d + step
        if d_new >= h0 * (1 - 1e-9):
            end_status, end_message = "ok", "the top membrane became flat"
            break
        if len(pts) >= 2:
            a, b = pts[-2], pts[-1]
            guess = b.x + (b.x - a.x) * (d_new - b.d) / (b.d - a.d)
        else:
            guess = pts[-1].x
        try:
            prob, pt = _point(act, d_new, guess)
        except HCDEError as exc:
            step *= 0.5
            if step < min_step * h0:
                end_status = type(exc).__name__
                end_message = _diagnose_end(act, pts[-1], exc)
                break
            continue
        if pt.x[3] < 0:
            end_status, end_message = "negative_field", "the path would need a negative e^2"
            break
        pts.append(BranchPoint(d_new, pt.x))
        step = min(step * 1.6, max_step * h0)
        if fold is None and len(pts) >= 3 and pts[-1].x[3] < pts[-2].x[3] >= pts[-3].x[3]:
            fold = _locate_voltage_fold(act, pts[-3], pts[-2], pts[-1])
    return VoltageBranch(pts, fold, end_status, end_message, h0)


def _diagnose_end(act, last: BranchPoint, exc: Exception) -> str:
    """Say why the voltage branch cannot be continued past its last point."""
    prob, pt = _point(act, last.d, last.x)
    ev = prob.jacobian(pt.x, central=True)
    cond = float(np.linalg.cond(ev.J))
    b = pt.bottom_out
    facts = (f"bottom membrane: min ds1/dl1 = {b[K.MIN_S11]:.3g} mu, min s1 = {b[K.MIN_S1]:.3g} "
             f"mu, apex stretch {pt.x[2]:.4g}")
    if cond > 1e5:
        return (f"the apical displacement reaches its largest value ({last.d:.6g} A) here: the "
                f"path turns back (Jacobian condition {cond:.2g}; {facts})")
    return f"no equilibrium past displacement {last.d:.6g} A ({facts}): {exc}"


def _locate_voltage_fold(act, a: BranchPoint, m: BranchPoint, b: BranchPoint) -> Fold:
    """The maximum of e2 between a and b (m the highest point): root of de2/dd."""
    def slope(d):
        guess = np.array([np.interp(d, [a.d, m.d, b.d], [a.x[j], m.x[j], b.x[j]]) for j in range(4)])
        return _de2_dd(act, d, guess)[0]

    fa, fb = slope(a.d), slope(b.d)
    if not (fa > 0 > fb):
        lo, hi = (a.d, m.d) if slope(m.d) < 0 else (m.d, b.d)
    else:
        lo, hi = a.d, b.d
    d_fold = brentq(slope, lo, hi, xtol=1e-12, rtol=1e-12)
    guess = np.array([np.interp(d_fold, [a.d, m.d, b.d], [a.x[j], m.x[j], b.x[j]])
                      for j in range(4)])
    _, pt, prob = _de2_dd(act, d_fold, guess)
    state = act._state(prob, pt, "voltage", status="fold",
                       message="maximum voltage: snap-through under voltage control")
    return Fold("max_voltage", state, "apical_displacement", d_fold)


def voltage_path(act, *, points: int = 100, to: float | None = None,
                 normalized: bool = False, progress=None) -> Path:
    """Voltage sweep from rest.

    With ``to`` at or below the maximum voltage: ``points`` states equally
    spaced in voltage from 0 to ``to`` on the stable branch. Otherwise (``to``
    above the maximum, or None) the path is continued in the apical
    displacement through the maximum voltage (inserted as a "fold" state) to the
    end of the branch; the states past the fold are unstable under voltage
    control, and ``status`` says why the path went there.
    """
    if not isinstance(points, int) or points < 2:
        raise ConfigError(f"points must be an integer >= 2, got {points!r}")
    branch = act.voltage_branch()
    fold = branch.fold
    e2_max = fold.state.e2 if fold is not None else math.inf
    status, message = "ok", ""
    if to is not None:
        e2_to = act.e2_of(to, normalized=normalized)
        if e2_to <= e2_max:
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
                   "the fold on the branch that is unstable under voltage control")
    d_end = branch.end_displacement
    ds = np.linspace(0.0, d_end, points)
    states: list[State] = []
    for i, d in enumerate(ds):
        if i == 0:
            states.append(act.rest())
        else:
            prob, pt = _point(act, d, branch.guess_at(d))
            states.append(act._state(prob, pt, "voltage"))
        if progress is not None:
            progress(i + 1, points)
    folds = []
    if fold is not None:
        k = int(np.searchsorted(ds, fold.value))
        states.insert(k, fold.state)
        folds.append(fold)
    if branch.end_status != "ok" and not message:
        status = "ok"
    end_note = f"path ends at displacement {d_end:.6g} A: {branch.end_message}"
    message = f"{message}; {end_note}" if message else end_note
    return Path(states, "apical_displacement", folds, status, message)


# --- punch -------------------------------------------------------------------------------


@dataclass
class PunchBranch:
    """Coarse continuation in the reference contact radius B at a fixed voltage."""

    e2: float
    B: np.ndarray
    x: np.ndarray  #: (st, p, sb) at each B
    height: np.ndarray  #: punch face height / A_top
    force: np.ndarray  #: / (mu A H)
    contact: np.ndarray  #: deformed b / A_top
    end_message: str

    def guess(self, key: str, value: float) -> np.ndarray | None:
        """(st, p, B, sb) interpolated where ``key`` ("height", "force", "contact") = value."""
        q = getattr(self, key)
        series = -q if key == "height" else q  # height falls as B grows
        v = -value if key == "height" else value
        idx = np.nonzero(np.diff(np.sign(series - v)))[0]
        if series[0] == v:
            idx = np.array([0])
        if idx.size == 0:
            return None
        i = int(idx[0])
        t = (v - series[i]) / (series[i + 1] - series[i])
        B = self.B[i] + t * (self.B[i + 1] - self.B[i])
        x = self.x[i] + t * (self.x[i + 1] - self.x[i])
        return np.array([x[0], x[1], B, x[2]])


def trace_punch_branch(act, e2: float = 0.0, *, stop=None, b_max: float = 0.98) -> PunchBranch:
    """Trace the punched actuator in B from first contact until ``stop(branch_arrays)`` or failure."""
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
            pt = act._solve(prob, guess, f"punch path at B = {B:.4g}")
        except HCDEError as exc:
            # refine once between the last good B and this one before giving up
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
    """A guess (st, p, B, sb) for a punch state, from a punch branch traced far enough."""
    if B is not None:
        key, value = None, B
        branch = trace_punch_branch(act, e2, stop=lambda h, f, c, _B=B: False, b_max=B + 0.026)
        i = int(np.clip(np.searchsorted(branch.B, B), 1, len(branch.B) - 1))
        t = (B - branch.B[i - 1]) / (branch.B[i] - branch.B[i - 1])
        x = branch.x[i - 1] + t * (branch.x[i] - branch.x[i - 1])
        return np.array([x[0], x[1], B, x[2]])
    if height is not None:
        key, value = "height", height
        stop = lambda h, f, c: h <= height  # noqa: E731
    elif force is not None:
        key, value = "force", force
        stop = lambda h, f, c: f >= force  # noqa: E731
    else:
        key, value = "contact", contact
        stop = lambda h, f, c: c >= contact  # noqa: E731
    branch = trace_punch_branch(act, e2, stop=stop)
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
        branch = trace_punch_branch(act, e2, stop=lambda h, f, c: h <= target_h)
        if branch.guess("height", target_h) is None:
            raise NoEquilibrium(_unreachable(act, branch, "height", target_h))
        values = np.linspace(h_free, target_h, points)
        key, param = "height", "punch_displacement"
    else:
        fn = to_force if normalized else to_force / top.force_unit
        if not (math.isfinite(fn) and fn > 0):
            raise ConfigError(f"to_force must be a positive force, got {to_force!r}")
        branch = trace_punch_branch(act, e2, stop=lambda h, f, c: f >= fn)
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
