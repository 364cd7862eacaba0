"""Families of equilibria of the pair and their located folds.

A *family* is the actuator at a fixed fluid volume as the voltage or the punch varies,
traced by pseudo-arclength continuation (:func:`hcde.solvers.curves.trace_curve`) so that
it passes folds in any of its quantities. A fold of a family (maximum voltage, maximum
punch force, a turning point of the punch position) is where the stability sum S of
:meth:`hcde.actuator.Actuator.stability_sum` under that control vanishes: it is bracketed
between two nodes and located by Brent's method on S along the family, each trial point
on the family (Newton with the family's equations plus a hyperplane through the bracket).

Units: normalised as in the physics notes (top membrane's A, mu H / A, mu A H; voltage in
the bottom membrane's H sqrt(mu/eps)); SI through the states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hcde.actuator.ends import end_monitors, voltage_starts
from hcde.actuator.pair import AUX as PAIR_OUTPUTS
from hcde.actuator.problems import family_function, free_problem, punch_problem
from hcde.analysis.equilibria import (
    Curve,
    Hermite,
    make_state,
    stable_rest,
    trace_curve,
)
from hcde.errors import ConfigError, HCDEError, NoEquilibrium, SolverError
from hcde.membrane import kernel as K
from hcde.membrane.outputs import KERNEL_ENDS
from hcde.results import (
    LIMIT_PARAMETERS,
    Fold,
    State,
)
from hcde.solvers.roots import brentq
from hcde.units import shown

AUX = {k: i for i, k in enumerate(PAIR_OUTPUTS)}


#: unit kind and SI factor of each family parameter
#: a limit point is the package's one :class:`~hcde.results.Fold` (kept under this name)
LimitPoint = Fold


_PARAM_UNITS = LIMIT_PARAMETERS


def _e2_tension_loss(act) -> float:
    """e2 at which the flat prestretched bottom membrane loses tension: W1(l, l) / l^3."""
    lam = act.pair.bottom.prestretch
    w1 = float(act.pair.bottom.material.derivatives(lam, lam)[0])
    return w1 / lam**3


def _volume_scale(act) -> float:
    """A volume scale of the pair from its membranes alone [top A^3]: the two prestretched
    hemispherical caps (2 pi / 3) lambda^3, close to the volumes of their pressure maxima."""
    lt, lb = act.pair.top.prestretch, act.pair.bottom.prestretch
    return 2.0 * math.pi / 3.0 * (lt**3 + act.pair.kv * lb**3)


def family_scales(act, names, x0):
    lt, lb = act.pair.top.prestretch, act.pair.bottom.prestretch
    ref = {"st": 0.05 * lt, "sb": 0.05 * lb, "B": 0.2, "e2": 0.2 * _e2_tension_loss(act),
           "total": max(0.1 * _volume_scale(act), 1e-3)}
    out = []
    for i, n in enumerate(names):
        out.append(max(abs(float(x0[i])), 0.02) if n == "p" else ref[n])
    return np.array(out)


def total_of(state: State) -> float:
    return state.normalized("top_volume") + state.normalized("bottom_volume")


@dataclass(frozen=True)
class Family:
    """A traced family of equilibria of the pair at a fixed fluid volume (normalised).

    ``curve`` holds the unknowns ``names`` at the nodes (plus the fixed
    values ``fixed``); ``folds`` are its located limit points, in order along it.
    """

    kind: str  #: "voltage" or "punch"
    names: tuple[str, ...]
    fixed: dict
    curve: Curve
    folds: tuple[Fold, ...]
    status: str = "ok"
    message: str = ""

    def __len__(self):
        return len(self.curve)

    def column(self, name: str) -> np.ndarray:
        """Values at the nodes of an unknown, a fixed value or an output of :data:`hcde.actuator.pair.AUX`."""
        if name in self.names:
            return self.curve.x[:, self.names.index(name)]
        if name in AUX:
            return self.curve.aux[:, AUX[name]]
        return np.full(len(self.curve), float(self.fixed.get(name, 0.0)))

    def slope(self, name: str) -> np.ndarray:
        """d(name)/d(arclength) at the nodes."""
        if name in self.names:
            return self.curve.dx[:, self.names.index(name)]
        if name in AUX:
            return self.curve.daux[:, AUX[name]]
        return np.zeros(len(self.curve))

    def interp(self, name: str) -> Hermite:
        return Hermite(self.curve.sigma, self.column(name), self.slope(name))

    def x_at(self, sigma: float) -> np.ndarray:
        return np.array([float(self.interp(n)(sigma)) for n in self.names])


def _hyperplane_point(fun, xa, xb, D, u, guess=None):
    """The family point on the hyperplane through xa + u (xb - xa), normal to the chord."""
    c = (xb - xa) / D
    cc = float(c @ c)
    x = xa + u * (xb - xa) if guess is None else np.array(guess, float)
    for _ in range(30):
        st, F, J, aux, auxJ = fun(x)
        if st != 0:
            raise SolverError("locating a limit point: " + K.STATUS_MESSAGES.get(st, "failed"))
        g = float(c @ ((x - xa) / D)) - u * cc
        G = np.concatenate([F, [g]])
        if np.max(np.abs(F)) < 1e-12 and abs(g) < 1e-13 * max(cc, 1.0):
            return x
        M = np.vstack([J, c / D])
        dx = np.linalg.solve(M, -G)
        x = x + dx
        if np.max(np.abs(dx / D)) < 1e-15:
            return x
    st, F, *_ = fun(x)
    if st != 0 or np.max(np.abs(F)) > 1e-10:
        raise SolverError("locating a limit point: Newton did not converge on the hyperplane")
    return x


def _state_at(act, names, fixed, x, control, *, status="ok", message="") -> State:
    """The State of a family point x (unknowns ``names``) under ``control``."""
    vals = dict(fixed)
    vals.update({n: float(v) for n, v in zip(names, x)})
    B = vals.get("B", 0.0)
    total, e2 = vals["total"], vals.get("e2", 0.0)
    if B > 0:
        st, p = vals["st"], vals["p"]
        if control == "force":
            prob = punch_problem(act.pair, total, e2, force=math.pi * (st * B) ** 2 * p)
        else:
            prob = punch_problem(act.pair, total, e2,
                                 height=act.pair.top.shot(K.PUNCH, st, p, 0.0, B).apex_height)
        xv = [vals["st"], vals["p"], B, vals["sb"]]
    else:
        prob = free_problem(act.pair, total, e2)
        xv = [vals["st"], vals["p"], vals["sb"]]
    return make_state(act, prob, np.array(xv), control, status=status, message=message)


def _stability_at(act, names, fixed, x, control) -> float:
    vals = dict(fixed)
    vals.update({n: float(v) for n, v in zip(names, x)})
    return act.stability_sum(vals["st"], vals["p"], vals.get("B", 0.0), vals["sb"],
                             vals.get("e2", 0.0), control=control)


def _locate(act, fun, names, fixed, curve: Curve, i: int, D, control, *, kind, parameter,
            value_of, samples: int = 17) -> Fold:
    """The limit point between nodes i and i + 1 of ``curve``: the root of S along the family."""
    return locate_between(act, fun, names, fixed, curve.x[i], curve.x[i + 1], D, control,
                           kind=kind, parameter=parameter, value_of=value_of, samples=samples)


def locate_between(act, fun, names, fixed, xa, xb, D, control, *, kind, parameter, value_of,
                    samples: int = 17) -> Fold:
    """The root of S on the family between its points xa and xb.

    S is sampled on points of the family between them (each on the hyperplane
    normal to the chord); a fold is a zero of S, but S also changes sign
    through a pole where one membrane's own characteristic turns in volume,
    so only sign changes at which S is small are kept (Brent's method on each
    bracket).
    """
    xa, xb = np.asarray(xa, float), np.asarray(xb, float)
    cache: dict = {}

    def point(u):
        if u not in cache:
            guess = None
            if cache:
                nearest = min(cache, key=lambda v: abs(v - u))
                guess = cache[nearest] + (u - nearest) * (xb - xa)
            cache[u] = _hyperplane_point(fun, xa, xb, D, u, guess)
        return cache[u]

    def f(u):
        return _stability_at(act, names, fixed, point(u), control)

    us = np.linspace(0.0, 1.0, samples)
    fs = np.array([f(u) for u in us])
    for k in range(samples - 1):
        if not fs[k] * fs[k + 1] < 0:
            continue
        u = brentq(f, us[k], us[k + 1], xtol=1e-14, rtol=1e-14, maxiter=200)
        s_root = f(u)
        if abs(s_root) > max(abs(fs[k]), abs(fs[k + 1])):
            continue  # a pole of S (a membrane's volume turns), not a fold
        x = point(u)
        state = _state_at(act, names, fixed, x, control, status="fold", message=kind)
        # S = 0 up to the solver's accuracy: the fold is marginal, neither stable nor unstable
        state = replace_state(state, stable=None)
        return Fold(kind, state, parameter, value_of(x), stability=s_root)
    raise SolverError(f"no zero of the stability sum in the {kind} bracket")


def _first_contact(act, start: State, B0: float = 2e-3) -> np.ndarray:
    """(st, p, B0, sb) of the punch touching ``start`` over a disc of reference radius B0."""
    total = total_of(start)
    prob = punch_problem(act.pair, total, start.e2, B=B0)
    res = prob.solve(np.array([start.top_stretch, start.pressure_n, start.bottom_stretch]))
    if not res.converged:
        raise NoEquilibrium(f"first contact of the punch: {res.message}")
    return np.array([res.x[0], res.x[1], B0, res.x[2]])


def voltage_family(act, start: State | None = None, *, direction: int = 1,
                   e2_stop: float | None = None, until: str = "end", max_points: int | None = None,
                   locate: bool = True) -> Family:
    """The free actuator at the fluid volume of ``start`` as the voltage varies.

    Traced from ``start`` (default the rest state; when it is unstable, the stable rest state
    with the highest top apex, noted in the message) towards increasing (``direction``
    = 1) or decreasing (-1) field, through every fold, until the family ends (a
    membrane fails), the field would become negative or exceeds ``e2_stop``
    (default 10 times the field at which the flat bottom membrane loses
    tension), or the top membrane becomes flat; with ``until="fold"`` the trace
    stops just past the first fold. Folds: "max_voltage" / "min_voltage".
    """
    if until not in ("end", "fold"):
        raise ConfigError(f"until must be 'end' or 'fold', got {until!r}")
    note = ""
    if start is None:
        start, note = stable_rest(act)
    if start.reference_contact_radius_n > 0:
        raise ConfigError("a voltage family starts from a free (unpunched) state")
    names = ("st", "p", "sb", "e2")
    fixed = {"total": total_of(start)}
    x0 = np.array([start.top_stretch, start.pressure_n, start.bottom_stretch, start.e2])
    fun = family_function(act.pair, names, fixed)
    D = family_scales(act, names, x0)
    e2_floor = -1e-3 * D[3]
    e2_cap = 10.0 * _e2_tension_loss(act) if e2_stop is None else e2_stop
    sgn = 1.0 if direction >= 0 else -1.0
    seen = {"e2": float(x0[3])}

    def stop(x, aux):
        if x[3] < e2_floor:
            return "the field would become negative"
        if x[3] > e2_cap:
            return "the field passed the requested maximum"
        if until == "fold":
            if sgn * (x[3] - seen["e2"]) < 0:
                return "past the first fold"
            seen["e2"] = float(x[3])
        return False

    # close in on every zero of the stability sum (a fold): steps shrink with |S|, so that
    # two folds close together are not stepped over
    S0 = abs(_stability_at(act, names, fixed, x0, "voltage"))
    max_step = 0.5

    def cap(x, aux):
        if not S0 > 0:
            return max_step
        try:
            S = _stability_at(act, names, fixed, x, "voltage")
        except HCDEError:
            return 0.01 * max_step
        return max_step * min(1.0, max(abs(S) / S0, 0.01))

    h_ref = act.rest().normalized("top_apex_height") if start.control == "rest" else float(
        start.normalized("top_apex_height"))

    vunit, lunit = act.design.bottom.voltage_unit, act.design.top.length_unit

    def where(node):
        e, d = math.sqrt(max(node.x[3], 0.0)), h_ref - float(node.aux[1])
        return (f"at voltage {shown(e * vunit, 'voltage')} ({e:.6g} normalised), apical "
                f"displacement {shown(d * lunit, 'length')} ({d:.6g} A)")

    curve = trace_curve(fun, x0, np.array([0.0, 0.0, 0.0, float(np.sign(direction) or 1)]),
                        scales=D, max_step=max_step, first_step=0.05, stop=stop,
                        max_points=max_points, lower=np.array([1e-3, -np.inf, 1e-3, -np.inf]),
                        step_cap=cap, monitors=end_monitors(act, where, voltage_starts(act)),
                        **KERNEL_ENDS)
    folds = []
    if locate:
        de = curve.dx[:, 3]
        for i in np.nonzero(np.sign(de[:-1]) * np.sign(de[1:]) < 0)[0][:6]:
            kind = "max_voltage" if de[i] > 0 else "min_voltage"
            try:
                folds.append(_locate(act, fun, names, fixed, curve, int(i), D, "voltage",
                                     kind=kind, parameter="voltage",
                                     value_of=lambda x: math.sqrt(max(x[3], 0.0))))
            except (SolverError, ValueError, np.linalg.LinAlgError):
                continue
    message = "; ".join(m for m in (curve.message, note) if m)
    return Family("voltage", names, fixed, curve, tuple(folds), curve.status, message)


def punch_family(act, start: State | None = None, *, b_max: float = 0.975,
                 max_points: int | None = None, locate: bool = True) -> Family:
    """The punch pressing on the top membrane of ``start`` (its voltage and fluid volume).

    Traced in the contact from first touch (B = 0.002 A) to ``b_max``. Folds:
    "max_force" / "min_force" (S under force control vanishes) and
    "min_height" / "max_height" (turning points of the punch position, S under
    displacement control vanishes).
    """
    note = ""
    if start is None:
        start, note = stable_rest(act)
    names = ("st", "p", "B", "sb")
    fixed = {"e2": start.e2, "total": total_of(start)}
    x0 = _first_contact(act, start)
    fun = family_function(act.pair, names, fixed)
    D = family_scales(act, names, x0)
    D[2] = 0.1

    def stop(x, aux):
        return x[2] >= b_max

    curve = trace_curve(fun, x0, np.array([0.0, 0.0, 1.0, 0.0]), scales=D, max_step=0.25,
                        first_step=0.02, stop=stop, max_points=max_points,
                        lower=np.array([1e-3, -np.inf, 1e-9, 1e-3]), **KERNEL_ENDS)
    folds = []
    if locate:
        for col, control, parameter, kinds in (
                (AUX["force"], "force", "force", ("max_force", "min_force")),
                (AUX["top_apex_height"], "displacement", "punch_height",
                 ("max_height", "min_height"))):
            d = curve.daux[:, col]
            for i in np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0][:4]:
                kind = kinds[0] if d[i] > 0 else kinds[1]

                def value_of(x, _c=col):
                    return float(fun(x)[3][_c])

                try:
                    folds.append(_locate(act, fun, names, fixed, curve, int(i), D, control,
                                         kind=kind, parameter=parameter, value_of=value_of))
                except (SolverError, ValueError, np.linalg.LinAlgError):
                    continue
    folds.sort(key=lambda f: f.state.reference_contact_radius_n)
    message = "; ".join(m for m in (curve.message, note) if m)
    return Family("punch", names, fixed, curve, tuple(folds), curve.status, message)


def max_voltage(act, start: State | None = None) -> Fold | None:
    """The maximum voltage on the branch from ``start``, located as S = 0 along the voltage
    family (default: the rest state; when it is unstable, the stable rest state with the
    highest top apex, see :func:`hcde.analysis.equilibria.stable_rest`)."""
    fam = voltage_family(act, start, until="fold")
    for f in fam.folds:
        if f.kind == "max_voltage":
            return f
    return None


def verify_max_voltage(act) -> dict:
    """The core's maximum voltage (Brent on de2/dd) against S = 0 along the traced family.

    Returns both voltages and apical displacements (normalised) and their relative
    differences. Both start from the core's rest state (even an unstable one), so that
    the same branch is compared.
    """
    core: Fold = act.max_voltage()
    mine = max_voltage(act, act.rest())
    if core is None or mine is None:
        return {"core": None if core is None else core.state.normalized("voltage"),
                "located": None if mine is None else mine.value}
    vc, vm = core.state.normalized("voltage"), mine.value
    dc = core.state.normalized("apical_displacement")
    dm = mine.state.normalized("apical_displacement")
    return {"core_voltage": vc, "located_voltage": vm, "voltage_rel_diff": abs(vc - vm) / vm,
            "core_displacement": dc, "located_displacement": dm,
            "displacement_rel_diff": abs(dc - dm) / dm, "located_stability": mine.stability,
            "core_stability": core.state.stability}


def sigma_of(fam: Family, fold: LimitPoint) -> float:
    """Arclength of a located fold along its family (by the nearest e2 extremum)."""
    e2i = fam.interp("e2")
    sig = fam.curve.sigma
    de = fam.slope("e2")
    idx = np.nonzero(np.sign(de[:-1]) * np.sign(de[1:]) < 0)[0]
    best, best_err = sig[-1], math.inf
    for i in idx:
        try:
            s = brentq(lambda q: float(e2i.derivative(q)), sig[i], sig[i + 1], xtol=1e-14)
        except ValueError:
            continue
        err = abs(float(e2i(s)) - fold.state.e2)
        if err < best_err:
            best, best_err = s, err
    return float(best)


def replace_state(state: State, **changes) -> State:
    """A copy of a state with some fields changed."""

    return replace(state, **changes)


__all__ = [
    "AUX",
    "Family",
    "LimitPoint",
    "family_scales",
    "locate_between",
    "max_voltage",
    "punch_family",
    "replace_state",
    "sigma_of",
    "total_of",
    "verify_max_voltage",
    "voltage_family",
]
