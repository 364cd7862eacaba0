"""Folds, branch points, bistability and hysteresis of the fluid-coupled pair.

Everything here is located by solving for it, not read off a sweep:

* a *family* of equilibria (:mod:`hcde.analysis.families`) (the actuator at a fixed fluid volume as the
  voltage or the punch varies) is traced by pseudo-arclength continuation
  (:func:`hcde.analysis.equilibria.trace_curve`), so it passes folds in any of its
  quantities;
* a fold of a family (maximum voltage, maximum punch force, a turning point of
  the punch position) is where the stability sum S of
  :meth:`hcde.actuator.Actuator.stability_sum` under that control vanishes; it
  is bracketed between two nodes and located by Brent's method on S along the
  family (each trial point is on the family: Newton with the family's
  equations plus a hyperplane through the bracket);
* the critical fluid volume of bistability: for identical membranes the
  pitchfork of the symmetric state, the root of S along the symmetric family,
  which coincides with the maximum of one membrane's pressure-volume curve
  (dp/dV = 0, :func:`pressure_maximum`); for dissimilar membranes the
  symmetry is broken, the pitchfork unfolds and bistability begins at a fold
  of the equilibrium family in the total volume (again S = 0), found by
  counting equilibria over the volume and then solving for S = 0 along the
  equal-pressure family.

A quasi-static voltage cycle (:func:`hysteresis_cycle`) follows the current
branch until it ends at a fold and then jumps, at the same voltage and fluid
volume, to the stable equilibrium the fluid flows to: past a maximum of the
voltage the applied field exceeds the one that holds the state, the bottom
membrane is too compliant and the fluid leaves the top membrane (its volume
falls); past a minimum the fluid flows back. The same rule, with the punch
pushing on, picks the state after the maximum force.

Units: normalised as in the physics notes (top membrane's A, mu H / A, mu A H;
voltage in the bottom membrane's H sqrt(mu/eps)); SI through the states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hcde import limits
from hcde.actuator.problems import family_function, free_problem
from hcde.analysis.equilibria import (
    Load,
    characteristic,
    crossings,
    design_total_volume,
    equilibria,
    make_state,
    membrane_scales,
    polish,
    trace_curve,
)
from hcde.analysis.families import (
    Family,
    LimitPoint,
    family_scales,
    locate_between,
    punch_family,
    replace_state,
    sigma_of,
    total_of,
    voltage_family,
)
from hcde.errors import ConfigError, HCDEError, NoEquilibrium, SolverError
from hcde.membrane.characteristics import apex_stretch_monitor, free_function, past_max, pressure_maximum
from hcde.membrane.outputs import KERNEL_ENDS
from hcde.results import (
    CSV_FLOAT_FORMAT,
    QUANTITIES,
    Fold,
    State,
    column_label,
    normalized_label,
)
from hcde.solvers.roots import brentq
from hcde.units import shown

# --- families of the pair -----------------------------------------------------------------------




























# --- the maximum voltage, verified -------------------------------------------------------------






# --- one membrane's pressure maximum and the critical volume --------------------------------------








def _symmetric_state(act, total, guess=None) -> State:
    top = act.pair.top
    fs = top.free_state(volume=total / 2, guess=guess)
    prob = free_problem(act.pair, total)
    res = prob.solve(np.array([fs.apex_stretch, fs.pressure, fs.apex_stretch]))
    if not res.converged:
        raise SolverError(f"symmetric state at total volume {total:.6g}: {res.message}")
    return make_state(act, prob, res.x, "rest")


def symmetric_pitchfork(act) -> Fold:
    """The fluid volume at which the symmetric state of identical membranes loses stability.

    Root of the stability sum S(total) along the symmetric family (pair states
    with V_top = V_bot = total / 2), by Brent's method to 1e-12 relative.
    """
    if not act.pair.identical:
        raise ConfigError("the symmetric pitchfork needs identical membranes "
                          "(use critical_point for dissimilar ones)")
    top = act.pair.top
    lam = top.prestretch
    seen: dict = {}
    curve = trace_curve(free_function(top, 0.0), np.array([lam, 0.0]), np.array([0.0, 1.0]),
                        scales=membrane_scales(top, 12.0 * lam**3), max_step=0.05,
                        first_step=0.01, stop=lambda x, a: past_max(x, a, seen)
                        or a[0] > 60 * lam**3, lower=np.array([1e-3, -np.inf]),
                        monitors=[apex_stretch_monitor(top)], **KERNEL_ENDS)
    guesses = {}

    def S(total):
        V = total / 2
        j = int(np.clip(np.searchsorted(curve.aux[:, 0], V), 1, len(curve) - 1))
        g = curve.x[j - 1] + (V - curve.aux[j - 1, 0]) / (curve.aux[j, 0] - curve.aux[j - 1, 0]) \
            * (curve.x[j] - curve.x[j - 1])
        st = _symmetric_state(act, total, guess=(g[0], g[1]))
        guesses[total] = st
        return st.stability

    vols = 2 * curve.aux[:, 0]
    vals = None
    for j in range(len(vols) - 1, 0, -1):
        if vols[j - 1] <= 0:
            break
        sa, sb = S(vols[j - 1]), S(vols[j])
        if sa > 0 >= sb:
            vals = (vols[j - 1], vols[j])
            break
        if sa > 0 and sb > 0:
            break
    if vals is None:
        raise NoEquilibrium(f"the symmetric state does not lose stability in the traced range "
                            f"of total volumes up to {vols[-1]:.6g} A^3 (one membrane's "
                            f"pressure-volume curve: {curve.status}"
                            f"{': ' + curve.message if curve.message else ''})")
    T = brentq(S, vals[0], vals[1], xtol=1e-13 * vals[1], rtol=1e-14)
    state = replace_state(_symmetric_state(act, T), stable=None)  # marginal: S = 0
    return Fold("pitchfork", state, "total_volume", T, reason="bistability",
                stability=state.stability)


def _pressure_max_volumes(act) -> list[float]:
    """Volumes (top units) at the pressure maxima of the two free membranes, where they exist."""
    out = []
    for mem, vs in ((act.pair.top, 1.0), (act.pair.bottom, act.pair.kv)):
        try:
            out.append(pressure_maximum(mem).volume * vs)
        except NoEquilibrium:
            continue
    return out


def critical_point(act, *, scan: int = 300) -> Fold | None:
    """Where bistability begins as the fluid volume grows (None if there is none).

    Identical membranes: the symmetric pitchfork. Dissimilar membranes: the
    first fold of the zero-load equilibria in the total volume (the count of
    equilibria rises from one to three), located by Brent's method on S along
    the equal-pressure family in the top volume. :func:`critical_search` also
    gives the reason when there is no critical point.
    """
    return critical_search(act, scan=scan)[0]


def critical_search(act, *, scan: int = 300, doublings: int = 4) -> tuple[Fold | None, str]:
    """(critical point or None, message): :func:`critical_point` with the reason for None.

    For dissimilar membranes the total volume is scanned (``scan`` volumes) up to
    2.5 times the sum of the membranes' pressure-maximum volumes; while the count
    of equilibria has not risen the range is doubled (at most ``doublings``
    times), or until a membrane's characteristic ends (it fails).
    """
    if act.pair.identical:
        try:
            return symmetric_pitchfork(act), ""
        except NoEquilibrium as exc:
            return None, f"no critical volume: {exc}"
    vmaxes = _pressure_max_volumes(act)
    if not vmaxes:
        return None, ("no critical volume: neither membrane's pressure-volume curve has a "
                      "maximum, so the zero-load state stays unique")
    v_scan = 2.5 * sum(vmaxes) if len(vmaxes) == 2 else 5.0 * vmaxes[0]
    load = Load()
    lo, prev = None, None
    for _ in range(doublings + 1):
        top = characteristic(act, "top", load, v_max=1.02 * v_scan)
        bot = characteristic(act, "bottom", load, v_max=1.02 * v_scan)
        # the volumes both characteristics cover
        reach = min(v_scan, top.v_max, bot.v_max)
        step = v_scan / scan if lo is None else (v_scan - lo) / scan
        totals = np.arange(step if lo is None else lo + step, reach + 0.5 * step, step)
        totals = totals[totals <= reach * (1 + 1e-12)]
        for T in totals:
            cur = crossings(top, bot, float(T))
            if prev is not None and len(cur) >= len(prev[1]) + 2:
                return _dissimilar_fold(act, top, bot, prev[0], float(T), len(prev[1])), ""
            prev = (float(T), cur)
        ended = [f"{c.membrane} ({c.status}: {c.message})" for c in (top, bot)
                 if c.status != "ok" and c.v_max < v_scan]
        if ended:
            return None, (f"no critical volume up to total volume {reach:.6g} A^3 (top units): "
                          f"the characteristic of the {' and '.join(ended)} ends there")
        lo = v_scan
        v_scan *= 2.0
    return None, (f"no critical volume: the count of zero-load equilibria does not rise in the "
                  f"scanned total volumes up to {lo:.6g} A^3 (top units)")


def _dissimilar_fold(act, top, bot, Ta, Tb, n_before) -> Fold:
    """The fold between the scanned volumes Ta (n_before equilibria) and Tb (two more).

    The two equilibria born at the fold are polished at Tb (well apart, so that
    Newton tells them apart) and the fold is the zero of S on the family arc
    that joins them through smaller volumes.
    """
    old = crossings(top, bot, Ta)
    new = crossings(top, bot, Tb)
    # the two crossings born at the fold: the pair farthest from the continuing ones
    old_v = np.array([c.top_volume for c in old])
    dist = [float(np.min(np.abs(old_v - c.top_volume))) if old_v.size else math.inf for c in new]
    born = sorted(int(k) for k in np.argsort(dist)[-2:])
    load = Load()
    xs = []
    for k in born:
        c = new[k]
        tp, bp = top.pieces[c.top_piece], bot.pieces[c.bottom_piece]
        st = polish(act, load, Tb, [tp.at("s", c.sigma_top), c.pressure,
                                    bp.at("s", c.sigma_bottom)], contact=False)
        if st is None:
            raise SolverError("critical volume: an equilibrium next to the fold did not converge")
        xs.append(np.array([st.top_stretch, st.pressure_n, st.bottom_stretch, Tb]))
    if np.max(np.abs(xs[0] - xs[1])) < 1e-9:
        raise SolverError("critical volume: the two equilibria next to the fold coincide")
    names = ("st", "p", "sb", "total")
    fixed = {"e2": 0.0}
    fun = family_function(act.pair, names, fixed)
    D = family_scales(act, names, xs[0])
    lp = locate_between(act, fun, names, fixed, xs[0], xs[1], D, "voltage", kind="fold",
                         parameter="total_volume", value_of=lambda x: float(x[3]))
    state = replace_state(lp.state, control="rest", status="fold", message="bistability begins",
                          stable=None)
    return Fold("fold", state, "total_volume", lp.value, reason="bistability",
                stability=lp.stability)


def _rest_total_of_height(act, h: float) -> float:
    """Total fluid volume [top A^3] of the design built from the rest apex height h [top A]
    (the core's rest convention: the top membrane at apex height h, the bottom at the same
    fluid pressure)."""

    d = replace(act.design, apex_height=h * act.design.top.length_unit, volume=None)
    return type(act)(d, steps=act.steps).total_volume  # the caller's actuator class


def rest_apex_height(act, total: float, guess: float | None = None) -> float:
    """The rest apex height h [top A] of the design whose rest total volume is ``total``.

    Root of total_volume(h) - total (the core's rest convention, see
    :func:`_rest_total_of_height`) by Brent's method to 1e-14 relative,
    bracketed on a geometric grid of heights up to the design's limit (the
    bracket nearest ``guess``, default the ring radius, when there are several).
    Raises :class:`NoEquilibrium` when no rest apex height gives that volume.
    """
    lam = act.pair.top.prestretch
    h0 = lam if guess is None or not guess > 0 else float(guess)
    h_cap = 4.9 * lam  # the design allows apex heights up to 5 ring radii

    def f(h):
        return _rest_total_of_height(act, h) - total

    def safe(h):
        try:
            return f(h)
        except HCDEError:
            return math.nan

    # bracket on a geometric grid of heights, keeping only heights where the core's rest
    # state converges; of several brackets the one nearest h0
    hs = np.geomspace(0.02 * lam, h_cap, 81)
    fs = np.array([safe(h) for h in hs])
    brackets = [k for k in range(len(hs) - 1)
                if np.isfinite(fs[k]) and np.isfinite(fs[k + 1]) and fs[k] * fs[k + 1] <= 0]
    if not brackets:
        ok = hs[np.isfinite(fs)]
        span = f"{ok.min():.6g} to {ok.max():.6g} A" if ok.size else "no height"
        raise NoEquilibrium(
            f"no rest apex height gives the total volume {total:.6g} A^3: the core's rest "
            f"state (top membrane at the apex height, bottom at the same pressure) converges "
            f"for {span} and does not reach that volume continuously there")
    k = min(brackets, key=lambda j: abs(math.log(hs[j] / h0)))
    lo, hi = float(hs[k]), float(hs[k + 1])
    if fs[k] == 0:
        return lo
    if fs[k + 1] == 0:
        return hi
    try:
        return brentq(f, lo, hi, xtol=1e-14 * hi, rtol=1e-14, maxiter=200)
    except HCDEError as exc:
        raise NoEquilibrium(f"no rest apex height gives the total volume {total:.6g} A^3: "
                            f"{exc}") from exc




# --- the bifurcation diagram ---------------------------------------------------------------------------

#: columns of :attr:`Diagram.table`
DIAGRAM_COLUMNS = ("total_volume", "branch", "top_volume", "pressure", "top_apex_height",
                   "bottom_apex_height", "stability", "stable")


@dataclass(frozen=True)
class Diagram:
    """Zero-load equilibria against the total fluid volume (normalised, top units).

    ``table`` has one row per equilibrium and volume, columns
    :data:`DIAGRAM_COLUMNS`; ``branch`` links rows of neighbouring volumes.
    The states come from the interpolated characteristics (not polished).
    """

    design: object = field(repr=False)
    volumes: np.ndarray
    table: np.ndarray
    critical: Fold | None
    critical_message: str = ""  #: why there is no critical point (when ``critical`` is None)

    def column(self, name: str) -> np.ndarray:
        return self.table[:, DIAGRAM_COLUMNS.index(name)]

    def at(self, index: int) -> np.ndarray:
        """Rows at the ``index``-th volume."""
        return self.table[self.table[:, 0] == self.volumes[index]]

    def to_frame(self):
        # lazy: pandas costs ~0.3 s at import, and only tables need it
        import pandas as pd

        top = self.design.top
        f = {"volume": top.volume_unit, "length": top.length_unit,
             "pressure": top.pressure_unit}
        cols = {
            "total_volume [m^3]": self.column("total_volume") * f["volume"],
            "total_volume / A^3": self.column("total_volume"),
            "branch": self.column("branch").astype(int),
            "top_volume [m^3]": self.column("top_volume") * f["volume"],
            "top_volume / A^3": self.column("top_volume"),
            "pressure [Pa]": self.column("pressure") * f["pressure"],
            "pressure / (mu H / A)": self.column("pressure"),
            "top_apex_height [m]": self.column("top_apex_height") * f["length"],
            "top_apex_height / A": self.column("top_apex_height"),
            "bottom_apex_height [m]": self.column("bottom_apex_height") * f["length"],
            "bottom_apex_height / A": self.column("bottom_apex_height"),
            "stability": self.column("stability"),
            "stable": self.column("stable").astype(bool),
        }
        return pd.DataFrame(cols)

    def to_csv(self, path) -> None:
        self.to_frame().to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT)


def bifurcation_diagram(act, volumes=None, *, points: int = 200, critical: bool = True) -> Diagram:
    """Every zero-load equilibrium at each total fluid volume (normalised A^3).

    Default volumes: ``points`` values from 2 % to 160 % of the critical volume
    (extended to include the design's own volume).
    """
    crit, crit_msg = critical_search(act) if critical else (None, "not searched")
    if volumes is None:
        own = design_total_volume(act)
        ref = crit.value if crit is not None else own
        hi = max(1.6 * ref, 1.2 * own)
        volumes = np.linspace(0.02 * ref, hi, points)
    volumes = np.asarray(volumes, float)
    if volumes.ndim != 1 or volumes.size < 1 or np.any(volumes <= 0):
        raise ConfigError("volumes must be a 1-d array of positive total volumes")
    load = Load()
    vmax = 1.02 * float(np.max(volumes))
    top = characteristic(act, "top", load, v_max=vmax)
    bot = characteristic(act, "bottom", load, v_max=vmax)
    rows = []
    last: list[tuple[float, int]] = []
    nbranch = 0
    for T in volumes:
        cur = []
        for c in crossings(top, bot, float(T)):
            tp, bp = top.pieces[c.top_piece], bot.pieces[c.bottom_piece]
            ht = float(tp.at("h", c.sigma_top))
            hb = float(bp.at("h", c.sigma_bottom))
            frac = c.top_volume / T
            match = [b for f, b in last if abs(f - frac) < 0.05 and b not in [r[1] for r in cur]]
            if match:
                bi = min(match, key=lambda b: abs(dict((bb, ff) for ff, bb in last)[b] - frac))
            else:
                bi = nbranch
                nbranch += 1
            cur.append((frac, bi, c, ht, hb))
        for _frac, bi, c, ht, hb in cur:
            rows.append((T, bi, c.top_volume, c.pressure, ht, hb, c.stability,
                         1.0 if c.stable else 0.0))
        last = [(frac, bi) for frac, bi, *_ in cur]
    table = np.array(rows, float) if rows else np.zeros((0, len(DIAGRAM_COLUMNS)))
    return Diagram(act.design, volumes, table, crit, crit_msg)


# --- bistable states and switching --------------------------------------------------------------------


def stable_rest_states(act, total_volume: float | None = None) -> tuple[State, ...]:
    """The stable zero-load equilibria, highest top apex first (two for a bistable actuator)."""
    return equilibria(act, Load(), total_volume=total_volume).stable


@dataclass(frozen=True)
class Switch:
    """A switch from one stable state to another at a fold of the branch under a load."""

    kind: str  #: "voltage" or "force"
    fold: LimitPoint  #: where the branch from ``before`` ends
    before: State  #: the stable state at zero load the branch starts from
    after: State  #: the stable state the actuator jumps to at the fold's load
    message: str = ""

    @property
    def value(self) -> float:
        """The switching load, normalised (voltage e, or force / (mu A H))."""
        return self.fold.value

    @property
    def si(self) -> float:
        return self.fold.si

    def to_dict(self) -> dict:
        return {"kind": self.kind, "value": self.si, "value_normalized": self.value,
                "fold": self.fold.to_dict(), "before": self.before.to_dict(),
                "after": self.after.to_dict(), "message": self.message}


def _landing(act, load: Load, total: float, fold_state: State, direction: int) -> State | None:
    """The stable state the fluid flows to from a fold: top volume falling (-1) or rising (+1)."""
    eq = equilibria(act, load, total_volume=total)
    v0 = fold_state.normalized("top_volume")
    tol = 1e-6 * total
    cands = [s for s in eq.stable
             if direction * (s.normalized("top_volume") - v0) > tol]
    if not cands:
        return None
    return min(cands, key=lambda s: abs(s.normalized("top_volume") - v0))


def _start_state(act, start):
    if start is not None:
        return start
    stable = stable_rest_states(act)
    if not stable:
        raise NoEquilibrium("the actuator has no stable rest state at its fluid volume")
    return stable[0]


def switching_voltage(act, start: State | None = None) -> Switch:
    """The voltage at which the branch from ``start`` (default: the stable rest state
    with the highest top apex) folds, and the state the actuator jumps to."""
    start = _start_state(act, start)
    fam = voltage_family(act, start, until="fold")
    folds = [f for f in fam.folds if f.kind == "max_voltage"]
    if not folds:
        raise NoEquilibrium(f"the voltage branch has no fold ({fam.status}: {fam.message})")
    fold = folds[0]
    after = _landing(act, Load(fold.state.e2), total_of(start), fold.state, -1)
    if after is None:
        raise NoEquilibrium(f"no stable state to switch to at the maximum voltage "
                            f"{shown(fold.si, 'voltage')}: snap-through to failure")
    return Switch("voltage", fold, start, after)


def switching_force(act, start: State | None = None) -> Switch:
    """The punch force at which the punch path from ``start`` reaches its maximum, and the
    state the actuator jumps to under that force (force control)."""
    start = _start_state(act, start)
    fam = punch_family(act, start)
    folds = [f for f in fam.folds if f.kind == "max_force"]
    if not folds:
        raise NoEquilibrium(f"the punch path has no maximum force ({fam.message})")
    fold = folds[0]
    load = Load(start.e2, force=fold.value)
    after = _landing(act, load, total_of(start), fold.state, -1)
    if after is None:
        raise NoEquilibrium(f"no stable state under the maximum force {shown(fold.si, 'force')}")
    return Switch("force", fold, start, after)


# --- the hysteresis cycle --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Jump:
    """A jump of a quasi-static cycle at a fold: same voltage and fluid volume."""

    fold: LimitPoint
    after: State | None  #: None when there is no stable state to jump to (failure)
    phase: str  #: "up" or "down"


@dataclass(frozen=True)
class Cycle:
    """A quasi-static voltage cycle 0 -> V -> 0: states in order, with the jumps."""

    states: tuple[State, ...]
    phases: tuple[str, ...]  #: "up", "down", "jump" (the state right after a jump) or "fold"
    jumps: tuple[Jump, ...]
    status: str  #: "ok" or "failed" (a fold with no stable state beyond it)
    message: str = ""

    @property
    def start(self) -> State:
        return self.states[0]

    @property
    def end(self) -> State:
        return self.states[-1]

    @property
    def returned(self) -> bool:
        """True when the cycle ends in the state it started from."""
        a, b = self.start, self.end
        total = total_of(a)
        return (self.status == "ok" and abs(b.e2 - a.e2) < 1e-12
                and abs(a.normalized("top_volume") - b.normalized("top_volume")) < 1e-7 * total)

    def to_frame(self):
        # lazy: pandas costs ~0.3 s at import, and only tables need it
        import pandas as pd

        cols: dict = {"phase": list(self.phases)}
        for key, si_unit, n_unit in QUANTITIES:
            if key in ("force", "contact_radius", "reference_contact_radius"):
                continue
            cols[column_label(key, si_unit)] = [s.si(key) for s in self.states]
            cols[normalized_label(key, n_unit)] = [s.normalized(key) for s in self.states]
        cols["stable"] = [s.stable for s in self.states]
        cols["stability"] = [s.stability for s in self.states]
        return pd.DataFrame(cols)

    def to_csv(self, path) -> None:
        self.to_frame().to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT)


def _sample_branch(act, fam: Family, levels, upto_sigma, rising: bool):
    """States of ``fam`` at the squared fields ``levels`` on its monotone part before upto_sigma."""
    e2i = fam.interp("e2")
    sig = fam.curve.sigma
    total = fam.fixed["total"]
    out = []
    for lv in levels:
        # the first sigma where e2 reaches lv (e2 monotone on [0, upto_sigma])
        e2n = fam.column("e2")
        sel = sig <= upto_sigma + 1e-15
        s_nodes, e_nodes = sig[sel], e2n[sel]
        if upto_sigma > s_nodes[-1]:
            s_nodes = np.append(s_nodes, upto_sigma)
            e_nodes = np.append(e_nodes, float(e2i(upto_sigma)))
        j = np.nonzero((e_nodes - lv) * (1 if rising else -1) >= 0)[0]
        if j.size == 0:
            break
        j = int(j[0])
        if j == 0:
            s = s_nodes[0]
        else:
            s = brentq(lambda q, _lv=lv: float(e2i(q)) - _lv, s_nodes[j - 1], s_nodes[j],
                       xtol=1e-14)
        x = fam.x_at(s)
        prob = free_problem(act.pair, total, float(lv))
        res = prob.solve(np.array([x[0], x[1], x[2]]))
        if not res.converged:
            raise SolverError(f"cycle: no state at e2 = {lv:.6g} on the branch ({res.message})")
        out.append(make_state(act, prob, res.x, "voltage"))
    return out


def hysteresis_cycle(act, to: float, *, points: int = 50, start: State | None = None,
                     normalized: bool = False) -> Cycle:
    """Quasi-static cycle of the voltage 0 -> ``to`` -> 0 ([V], or normalised).

    ``points`` voltage levels each way, equally spaced in voltage, from ``start``
    (default: the stable rest state with the highest top apex). The current
    branch is followed until it ends at a fold; there the actuator jumps (same
    voltage, same fluid volume) to the stable state the fluid flows to; with no
    such state the cycle fails (snap-through to failure).
    """
    points = limits.check("points", points)
    e2_to = act.e2_of(to, normalized=normalized)
    if e2_to <= 0:
        raise ConfigError("the cycle needs a positive voltage")
    start = _start_state(act, start)
    total = total_of(start)
    e_levels = np.linspace(0.0, math.sqrt(e2_to), points)
    states: list[State] = [start]
    phases: list[str] = ["up"]
    jumps: list[Jump] = []
    status, message = "ok", ""
    for phase, direction, levels in (("up", 1, (e_levels[1:]) ** 2),
                                     ("down", -1, (e_levels[::-1][1:]) ** 2)):
        current = states[-1]
        remaining = list(levels)
        guard = 0
        while remaining and guard < 20:
            guard += 1
            fam = voltage_family(act, current, direction=direction, until="fold",
                                 e2_stop=e2_to * 1.02 if direction > 0 else None)
            want = "max_voltage" if direction > 0 else "min_voltage"
            fold = next((f for f in fam.folds if f.kind == want), None)
            end_sigma = fam.curve.sigma[-1]
            if fold is not None:
                end_sigma = sigma_of(fam, fold)
            reach = fold.state.e2 if fold is not None else fam.column("e2")[-1]
            if fold is None and direction < 0:
                reach = max(reach, 0.0)
            todo = [lv for lv in remaining if (lv <= reach if direction > 0 else lv >= reach)]
            if direction < 0 and fold is None:
                todo = remaining
            got = _sample_branch(act, fam, todo, end_sigma, rising=direction > 0)
            states.extend(got)
            phases.extend([phase] * len(got))
            remaining = remaining[len(got):]
            if not remaining:
                break
            if fold is None:
                status = "failed"
                message = (f"the branch ends before the voltage "
                           f"{math.sqrt(remaining[0]):.6g} (normalised): {fam.message}")
                break
            after = _landing(act, Load(fold.state.e2), total, fold.state, -direction)
            jumps.append(Jump(fold, after, phase))
            states.append(fold.state)
            phases.append("fold")
            if after is None:
                status = "failed"
                message = (f"no stable state beyond the {fold.kind.replace('_', ' ')} "
                           f"{shown(fold.si, 'voltage')}: snap-through to failure")
                break
            states.append(after)
            phases.append("jump")
            current = after
        if status != "ok":
            break
    return Cycle(tuple(states), tuple(phases), tuple(jumps), status, message)




__all__ = [
    "Cycle",
    "DIAGRAM_COLUMNS",
    "Diagram",
    "Family",
    "Jump",
    "LimitPoint",
    "Switch",
    "bifurcation_diagram",
    "critical_point",
    "critical_search",
    "hysteresis_cycle",
    "punch_family",
    "rest_apex_height",
    "stable_rest_states",
    "switching_force",
    "switching_voltage",
    "symmetric_pitchfork",
    "voltage_family",
]
