"""One free membrane's characteristics: its inflation from flat and its pressure maximum.

A free membrane at a fixed field has a one-parameter family of equilibria, its
pressure-volume characteristic p(V), parametrised by the apex stretch (never by the
pressure alone, which passes a maximum). Here it is traced from flat by the one
continuation engine (:func:`hcde.solvers.curves.trace_curve`), ended at the kernel's
boundaries and at the material's stretch limit, and read for what the actuator needs:
where an inflation first reaches a pressure (:func:`inflated_to_pressure`) and where its
pressure is largest (:func:`pressure_maximum`). Everything is in the membrane's own
normalised units (lengths / A, pressure / (mu H / A), volume / A^3).

The largest pressure an inflation from flat can reach is what decides whether a fluid can
be held at all (:func:`rising_inflation`): it is found in a few tens of shots by
following the rising part of the characteristic in the apex stretch, and kept per
membrane, so that every design sharing a membrane (a survey over thicknesses, rings and
fluids: the normalised membrane is the same) asks for it once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcde.errors import NoEquilibrium
from hcde.membrane import kernel as K
from hcde.membrane.outputs import KERNEL_ENDS, OUT
from hcde.solvers.arclength import Monitor
from hcde.solvers.curves import Curve, trace_curve
from hcde.solvers.roots import brentq

#: stretch margin (Gent: 1 - (I - 3)/Jm) at which a branch ends at the stretch limit
STRETCH_MARGIN = 1e-3


#: nodes a punched characteristic may take: a resource limit, reported as such (a contact
#: disc stretched without end on a law with no stretch limit would otherwise run away)
CHARACTERISTIC_NODES = 20_000


def free_function(mem, e2):
    lam = mem.prestretch

    def fun(x):
        sh = mem.shot(K.APEX, x[0], x[1], e2, 0.0, (0, 1))
        if not sh.ok:
            return sh.status, None, None, None, None
        F = np.array([sh.out[OUT.r_end] - lam])
        J = sh.jac[OUT.r_end][None, :]
        aux = np.array([sh.out[OUT.volume], -sh.out[OUT.z_end]])
        auxJ = np.vstack([sh.jac[OUT.volume], -sh.jac[OUT.z_end]])
        return 0, F, J, aux, auxJ

    return fun


def apex_stretch_monitor(mem) -> Monitor:
    """Ends a free membrane's trace where its apex (its most stretched point) nears the
    stretch limit of its material: a stiffening law (Gent) inflates there with a pressure
    that grows without bound while the volume saturates."""
    material = mem.material
    return Monitor("stretch_limit",
                   lambda n: float(material.stretch_margin(n.x[0], n.x[0])) - STRETCH_MARGIN,
                   message="the apex nears the stretch limit of the material")


def membrane_scales(mem, v_end):
    """Units (stretch, pressure) of arclength for one membrane traced up to volume v_end."""
    s_cap, p_cap = mem.cap_guess(volume=max(v_end, 1e-6))
    return np.array([max(0.05 * mem.prestretch, abs(s_cap - mem.prestretch)),
                     max(abs(p_cap), 1e-4)])


def trace_free(mem, e2, v_end, nodes, *, h_end=None) -> Curve:
    """Free membrane from flat (s = lambda, p = 0) until its volume reaches v_end (own units)."""
    scales = membrane_scales(mem, v_end)
    fun = free_function(mem, e2)
    x0 = np.array([mem.prestretch, 0.0])
    st = fun(x0)[0]
    if st != 0:
        return Curve(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)),
                     np.zeros(0), status_name(st),
                     "no equilibrium even when flat: " + K.STATUS_MESSAGES.get(st, ""))

    def stop(x, aux):
        if aux[0] >= v_end:
            return True
        if h_end is not None and aux[1] >= h_end:
            return True
        return x[1] < 0 and "the pressure became negative"

    return trace_curve(fun, x0, np.array([0.0, 1.0]), scales=scales,
                       max_step=5.0 / max(nodes, 4), first_step=0.5 / max(nodes, 4),
                       stop=stop, lower=np.array([1e-3, -np.inf]), tol=1e-8,
                       monitors=[apex_stretch_monitor(mem)], **KERNEL_ENDS)


def first_crossing(curve: Curve, values: np.ndarray, target: float) -> np.ndarray | None:
    """The unknowns where ``values`` along the curve first reach ``target`` (linear), or None."""
    above = np.nonzero(values >= target)[0]
    if above.size == 0:
        return None
    i = int(above[0])
    if i == 0:
        return curve.x[0].copy()
    w = (target - values[i - 1]) / (values[i] - values[i - 1])
    return curve.x[i - 1] + w * (curve.x[i] - curve.x[i - 1])


def inflated_to_pressure(mem, pressure: float, *, e2: float = 0.0):
    """(apex stretch, pressure) where the free membrane, inflated from flat, first reaches
    ``pressure`` (own units); None when its inflation ends first (its pressure maximum
    lies below, or a limit of the material comes first)."""
    lam = mem.prestretch
    scales = membrane_scales(mem, 1.0)
    curve = trace_curve(free_function(mem, e2), np.array([lam, 0.0]), np.array([0.0, 1.0]),
                        scales=scales, max_step=0.05, first_step=0.01,
                        stop=lambda x, aux: x[1] >= pressure or (x[1] < -1e-12 and "the "
                                                                 "pressure became negative"),
                        lower=np.array([1e-3, -np.inf]), tol=1e-10,
                        monitors=[apex_stretch_monitor(mem)], max_points=CHARACTERISTIC_NODES,
                        **KERNEL_ENDS)
    x = first_crossing(curve, curve.x[:, 1], pressure)
    return None if x is None else (float(x[0]), float(x[1]))


def status_name(status: int) -> str:
    return {K.STRETCH_LIMIT: "stretch_limit", K.MATERIAL_INSTABILITY: "material_instability",
            K.LOSS_OF_TENSION: "loss_of_tension"}.get(status, "no_equilibrium")



@dataclass(frozen=True)
class PressureMaximum:
    """The maximum of one free membrane's p(V) at a fixed field (its own normalised units)."""

    volume: float  #: [A^3]
    pressure: float  #: [mu H / A]
    apex_height: float  #: [A]
    apex_stretch: float


def pressure_maximum(membrane, *, e2: float = 0.0, v_max: float | None = None) -> PressureMaximum:
    """The first maximum of a free membrane's pressure-volume curve: dp/dV = 0.

    Bracketed on the traced characteristic, then located by Brent's method on
    :meth:`Membrane.stiffness` along free states parametrised by their volume.
    Raises :class:`NoEquilibrium` when the curve has no maximum before ``v_max``
    (default 60 lambda^3) or before the membrane fails.
    """
    lam = membrane.prestretch
    v_end = 60.0 * lam**3 if v_max is None else v_max
    fun = free_function(membrane, e2)
    seen = {"up": False}

    def stop(x, aux):
        if aux[0] >= v_end:
            return "volume limit"
        return False

    scales = membrane_scales(membrane, 0.2 * v_end)
    curve = trace_curve(fun, np.array([lam, 0.0]), np.array([0.0, 1.0]), scales=scales,
                        max_step=0.05, first_step=0.01, stop=lambda x, a: past_max(x, a, seen)
                        or stop(x, a), lower=np.array([1e-3, -np.inf]),
                        monitors=[apex_stretch_monitor(membrane)], **KERNEL_ENDS)
    dp = curve.dx[:, 1]
    idx = np.nonzero((dp[:-1] > 0) & (dp[1:] <= 0))[0]
    if idx.size == 0:
        raise NoEquilibrium(f"the pressure-volume curve has no maximum before V = "
                            f"{curve.aux[-1, 0]:.6g} A^3 ({curve.status}: {curve.message})")
    i = int(idx[0])
    Va, Vb = curve.aux[i, 0], curve.aux[i + 1, 0]
    xa, xb = curve.x[i], curve.x[i + 1]

    def state(V):
        t = (V - Va) / (Vb - Va)
        g = xa + t * (xb - xa)
        return membrane.free_state(volume=V, e2=e2, guess=(g[0], g[1]), tol=1e-13)

    def k(V):
        fs = state(V)
        return membrane.stiffness(K.APEX, fs.apex_stretch, fs.pressure, e2)

    V = brentq(k, Va, Vb, xtol=1e-13 * Vb, rtol=1e-14)
    fs = state(V)
    return PressureMaximum(fs.volume, fs.pressure, fs.apex_height, fs.apex_stretch)


def past_max(x, aux, seen):
    """Stop a free trace a little after the pressure starts to fall."""
    p = x[1]
    if "pmax" not in seen or p > seen["pmax"]:
        seen["pmax"] = p
        return False
    return p < seen["pmax"] * (1 - 1e-3) and "past the pressure maximum"


#: apex stretch / prestretch beyond which a rising inflation counts as without a maximum
RISING_STRETCH_LIMIT = 40.0
#: rising inflations kept (per membrane and field); the oldest are dropped beyond
RISING_CACHE_SIZE = 256


@dataclass(frozen=True)
class Inflation:
    """A free membrane inflated from flat up to its largest pressure (own units).

    The rising part of the characteristic, from the flat membrane (apex stretch lambda,
    p = 0) to the first maximum of the pressure, or to where the inflation ends first (a
    stretch limit, a boundary of the equations). Along it the pressure grows with the apex
    stretch, so a pressure below :attr:`largest` is met there exactly once.
    """

    stretch: np.ndarray  #: apex stretches of the nodes, from lambda up [-]
    pressure: np.ndarray  #: their pressures [mu H / A], rising
    largest: float  #: the largest pressure the inflation reaches [mu H / A]
    apex_stretch: float  #: the apex stretch there [-]
    apex_height: float  #: the apex height there [A]
    volume: float  #: the volume of the bulge there [A^3]
    end: str  #: "pressure_maximum", or why the inflation ends before one
    message: str  #: the end in words

    def stretch_at(self, pressure: float) -> float | None:
        """The apex stretch where the inflation first reaches ``pressure`` (interpolated on
        the nodes: a start for Newton), or None above :attr:`largest`."""
        if not pressure <= self.largest:
            return None
        return float(np.interp(pressure, self.pressure, self.stretch))


_RISING: dict = {}


def rising_inflation(membrane, *, e2: float = 0.0) -> Inflation:
    """The rising part of a free membrane's characteristic and its largest pressure (cached).

    Followed from flat in u = sqrt(s - lambda) (s the apex stretch; p grows like u near
    flat), each node a Newton in the pressure at fixed s; the first maximum of p(s) is
    located by Brent's method on dp/ds. Kept per (membrane, e2): a second call costs a
    lookup. The maximum is that of p(V) as well (the volume grows with s on the rising
    part), which :func:`pressure_maximum` finds by another route.

    Parameters
    ----------
    membrane : hcde.membrane.model.Membrane
        The membrane (normalised: its material, prestretch and grid).
    e2 : float, default 0.0
        Squared nominal field [-].

    Returns
    -------
    Inflation
    """
    key = (membrane, float(e2))
    try:
        hit = _RISING.get(key)
    except TypeError:  # a membrane whose law cannot be a key: computed each time
        return _rising_inflation(membrane, float(e2))
    if hit is None:
        hit = _rising_inflation(membrane, float(e2))
        if len(_RISING) >= RISING_CACHE_SIZE:
            _RISING.pop(next(iter(_RISING)))
        _RISING[key] = hit
    return hit


def clear_rising_inflations() -> None:
    """Forget every kept :func:`rising_inflation` (a benchmark's cold start)."""
    _RISING.clear()


def _pressure_at_stretch(membrane, s: float, p: float, e2: float):
    """(p, dp/ds, shot) of the free membrane at apex stretch s, by Newton in p from ``p``;
    None where the shots fail or Newton does not converge."""
    lam = membrane.prestretch
    for _ in range(30):
        sh = membrane.shot(K.APEX, s, p, e2, 0.0, (0, 1))
        if not sh.ok:
            return None
        f_s, f_p = float(sh.jac[OUT.r_end, 0]), float(sh.jac[OUT.r_end, 1])
        if f_p == 0.0 or not math.isfinite(f_p):
            return None
        f = float(sh.out[OUT.r_end]) - lam
        dp = -f / f_p
        p += dp
        if abs(dp) <= 1e-12 * max(1.0, abs(p)) or abs(f) <= 1e-14 * lam:
            # the slope from the Jacobian one (quadratically small) step before
            return p, -f_s / f_p, sh
    return None


def _rising_inflation(membrane, e2: float) -> Inflation:
    lam = membrane.prestretch
    material = membrane.material
    s1, p1 = membrane.cap_guess(apex_height=0.02 * lam, e2=e2)
    u = math.sqrt(max(s1 - lam, 1e-12))
    first = _pressure_at_stretch(membrane, lam + u * u, p1, e2)
    if first is None:
        raise NoEquilibrium("the free membrane finds no equilibrium even for a small bulge")
    nodes = [(0.0, 0.0, math.inf), (u, first[0], first[1] * 2 * u)]  # (u, p, dp/du)
    shots = {u: first[2]}
    step = u
    end, message = "", ""
    halvings = 0
    while True:
        u_last, p_last, slope_last = nodes[-1]
        u_new = u_last + step
        s_new = lam + u_new * u_new
        if s_new > RISING_STRETCH_LIMIT * lam:
            end, message = "no_maximum", (f"the pressure still rises at apex stretch "
                                          f"{s_new:.4g} ({RISING_STRETCH_LIMIT:g} lambda)")
            break
        if float(material.stretch_margin(s_new, s_new)) < STRETCH_MARGIN:
            if halvings < 30 and step > 1e-9:
                step *= 0.5
                halvings += 1
                continue
            end, message = "stretch_limit", "the apex nears the stretch limit of the material"
            break
        got = _pressure_at_stretch(membrane, s_new, p_last + slope_last * step
                                   if math.isfinite(slope_last) else p_last, e2)
        if got is None:
            if halvings < 30 and step > 1e-9:
                step *= 0.5
                halvings += 1
                continue
            end, message = "no_equilibrium", "the inflation finds no equilibrium beyond"
            break
        p_new, dpds, sh = got
        slope = dpds * 2 * u_new
        if p_new < p_last and slope >= 0.0:
            # a step that jumped past the maximum and back onto rising ground: shorter
            step *= 0.5
            halvings += 1
            continue
        nodes.append((u_new, p_new, slope))
        shots[u_new] = sh
        if slope <= 0.0:
            end = "pressure_maximum"
            break
        step *= 1.5
    if end == "pressure_maximum":
        (ua, pa, _), (ub, _, _) = nodes[-2], nodes[-1]
        memo = {}

        def slope_at(uu):
            guess = pa if not memo else memo[min(memo, key=lambda q: abs(q - uu))][0]
            got = _pressure_at_stretch(membrane, lam + uu * uu, guess, e2)
            if got is None:
                raise NoEquilibrium("the pressure maximum could not be located")
            memo[uu] = got
            return got[1]

        um = brentq(slope_at, ua, ub, xtol=1e-13, rtol=1e-14)
        if um not in memo:
            slope_at(um)
        p_max, _, sh = memo[um]
        nodes[-1] = (um, p_max, 0.0)
        message = "the pressure maximum"
    else:
        i = max(range(len(nodes)), key=lambda k: nodes[k][1])
        nodes = nodes[:i + 1]
        um, p_max = nodes[-1][0], nodes[-1][1]
        sh = shots.get(um)
    us = np.array([n[0] for n in nodes])
    ps = np.array([n[1] for n in nodes])
    return Inflation(stretch=lam + us * us, pressure=ps, largest=float(p_max),
                     apex_stretch=float(lam + um * um),
                     apex_height=-float(sh.out[OUT.z_end]) if sh is not None else 0.0,
                     volume=float(sh.out[OUT.volume]) if sh is not None else 0.0,
                     end=end, message=message)


__all__ = [
    "CHARACTERISTIC_NODES",
    "Inflation",
    "PressureMaximum",
    "RISING_STRETCH_LIMIT",
    "STRETCH_MARGIN",
    "apex_stretch_monitor",
    "clear_rising_inflations",
    "first_crossing",
    "free_function",
    "inflated_to_pressure",
    "membrane_scales",
    "past_max",
    "pressure_maximum",
    "rising_inflation",
    "status_name",
    "trace_free",
]
