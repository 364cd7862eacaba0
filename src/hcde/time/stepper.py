r"""Adaptive implicit time stepping of internal variables for quasi-static problems.

The caller owns the mechanics; the driver owns time. Each step asks the
caller for one elastic equilibrium,

    state = equilibrium(t, dt, frozen)

where ``frozen`` (:class:`Frozen`) says how the internal variables at the end
of the step depend on that equilibrium: a(t) = frozen.offset + frozen.weight u(state),
u = ``target(state)`` being the value a relaxes to at that state (for the
membrane law, (l1^-2, l2^-2, l3^-2) at every point, and then the stress needs
``offset`` only; see :mod:`hcde.materials.viscous`). The driver then completes
the internal variables, estimates the local error, and accepts or rejects the
step. Internal variables ``a`` have shape (n_branches, ...), relaxing with
the branch's time tau_i.

Method ``"bdf2"`` (default): variable-step BDF2, second order, one
equilibrium per step, L-stable in the stiff limit (a branch with dt >> tau
lands on its target), started and restarted (after a breakpoint of the load)
by one backward-Euler step. Method ``"be"``: backward Euler throughout.

Local error. For a scalar y' = (u - y)/tau the BDF2 step's local error is
DD3 h^2 (h + h_prev) / D, D = (1 + 2 omega)/(1 + omega) + h/tau, with DD3 the
third divided difference of y through the new point and three before it
(a confluent node with the known derivative at a restart stands in for a
missing one); backward Euler's is (y_new - y_n - h y'_n)/(1 + h/tau). The
stiff factor D keeps branches that have relaxed from forcing small steps.
The error is weighted by atol + rtol |a| and its RMS (or max) must be <= 1; the next
step is 0.9 err^(-1/(p+1)) times the last, within [0.2, ``max_growth``]
(``max_growth`` <= 2 keeps variable-step BDF2 zero-stable, which needs
omega < 1 + sqrt 2). A log-spaced output over six decades thus takes some
tens of steps at rtol = 1e-4 (50 to 100 in the tests): outputs between
steps are interpolated (quadratic through the last three points after a
BDF2 step, as accurate as the step; linear after a backward-Euler step)
unless ``dense=False``, which steps to every output time exactly. With
the local error held to rtol, the global error of a method of order p goes
as rtol^(p/(p+1)) and the number of steps as rtol^(-1/(p+1)).

Monotonicity. Backward Euler keeps a monotone relaxation monotone (and the
membrane's dissipation >= 0) at any step size. That is exact for the internal
variables; the stroke of the pair, a nonlinear function of them solved to the
membranes' tolerance, follows it to that tolerance: once a creep has saturated it
can fall by ~1e-9 of its span (seen on random designs, never more than 1e-8).
BDF2 does not: for
dt/tau > 1/2 its error oscillates in sign while it decays, so a creep curve
can overshoot its relaxed limit by up to its error. This is not a defect of
BDF2 in particular: a linear method that keeps positivity for every step
size is at most first order (Bolley & Crouzeix, 1978). Use ``method="be"``
where a strict sign is worth more than accuracy.

Folds in time. When the caller raises :class:`hcde.errors.NoEquilibrium`
the step problem has no solution: the step is halved (bisection on the step
size). Accepted steps, still under error control, then aim at the failed
time again, since from a later base the discrete fold may move; the run
ends when a step shorter than ``fold_tol`` times the time fails, and the
snap-through time t* is reported with that bracket (last time with an
equilibrium, first without). An ``event``
function event(t, state) -> float whose sign changes across an accepted step
(e.g. a stability margin) is located by Brent's method on the step size from
the same base point.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from hcde.errors import ConfigError, NoEquilibrium, SolverError
from hcde.solvers.roots import brentq

FINISHED = "finished"
FOLD = "fold"
EVENT = "event"
FOLD_AT_ONCE = "fold_at_once"

STATUS_MESSAGES = {
    FINISHED: "reached the last output time",
    FOLD: "the step problem has no equilibrium beyond the snap-through time",
    EVENT: "a terminal event occurred",
    FOLD_AT_ONCE: "no equilibrium at the start: the load is beyond the glassy limit (snaps at once)",
}

METHODS = {"bdf2": 2, "be": 1}


@dataclass(frozen=True)
class Frozen:
    """The frozen history of one step: a(t) = offset + weight u(state(t)).

    Attributes
    ----------
    offset : ndarray, shape (n_branches, ...)
        The part of the new internal variables fixed by the past [-].
    weight : ndarray, shape (n_branches,)
        Weight of the new relaxed target; 0 for an instantaneous (glassy) response.
    t : float
        End time of the step [s].
    dt : float
        Step size [s]; 0 for the instantaneous response at t.
    left : bool
        True when t is a breakpoint of the load reached from the left: use the
        load's value just before t.
    """

    offset: np.ndarray
    weight: np.ndarray
    t: float
    dt: float
    left: bool = False

    def complete(self, u) -> np.ndarray:
        """Internal variables at the end of the step, given the new target u."""
        w = self.weight.reshape((-1,) + (1,) * (self.offset.ndim - 1))
        return self.offset + w * np.asarray(u)[None]


@dataclass
class TimeResult:
    """Outcome of :func:`integrate`: the internal variables at the output times.

    Parameters
    ----------
    t : ndarray, shape (m,)
        Output times reached [s] (the requested ones up to the end of the run).
    a : ndarray, shape (m, n_branches, ...)
        Internal variables at the output times [-].
    observed : ndarray, shape (m, q)
        ``observe(state)`` at the output times (empty if no ``observe``).
    step_t : ndarray
        Times of the accepted steps [s], start included.
    step_states : list
        The caller's states at those times.
    step_a : list of ndarray
        Internal variables at those times [-].
    status : str
        One of :data:`STATUS_MESSAGES`.
    message : str
        What ended the run, in a sentence.
    snap_time : float or None
        t* [s] of a fold in time (midpoint of ``snap_bracket``), else None.
    snap_bracket : tuple or None
        (last time with an equilibrium, earliest time without) [s].
    event_times : list of float
        Located sign changes of ``event`` [s].
    n_steps, n_rejected, n_solves, n_fallbacks : int
        Accepted steps, rejected attempts, calls of ``equilibrium``, BDF2
        steps redone by backward Euler (see ``admissible``).
    """

    t: np.ndarray
    a: np.ndarray
    observed: np.ndarray
    step_t: np.ndarray
    step_states: list
    step_a: list
    status: str
    message: str
    snap_time: float | None = None
    snap_bracket: tuple | None = None
    event_times: list = field(default_factory=list)
    n_steps: int = 0
    n_rejected: int = 0
    n_solves: int = 0
    n_fallbacks: int = 0

    @property
    def success(self) -> bool:
        """True unless the run stopped before its last output time for a reason other than an event."""
        return self.status in (FINISHED, EVENT)


def _bcast(v, ndim):
    return np.asarray(v, float).reshape((-1,) + (1,) * (ndim - 1))


def be_frozen(a, dt, tau, t, left=False) -> Frozen:
    """Backward-Euler frozen history over dt [s] (any trailing shape of ``a``)."""
    beta = dt / np.asarray(tau, float)
    f = 1.0 / (1.0 + beta)
    return Frozen(a * _bcast(f, a.ndim), beta * f, t, dt, left)


def bdf2_frozen(a_n, a_prev, dt, dt_prev, tau, t, left=False) -> Frozen:
    """Variable-step BDF2 frozen history over dt [s] after dt_prev [s] (any trailing shape)."""
    w = dt / dt_prev
    beta = dt / np.asarray(tau, float)
    D = (1.0 + 2.0 * w) / (1.0 + w) + beta
    off = ((1.0 + w) * a_n - (w * w / (1.0 + w)) * a_prev) / _bcast(D, a_n.ndim)
    return Frozen(off, beta / D, t, dt, left)


def _dd3(ts, ys, deriv0):
    """Third divided difference through 4 nodes; ``ts[3] == ts[2]`` uses ``deriv0`` there."""
    t0, t1, t2, t3 = ts
    y0, y1, y2, y3 = ys
    d01 = (y0 - y1) / (t0 - t1)
    d12 = (y1 - y2) / (t1 - t2)
    d23 = deriv0 if t2 == t3 else (y2 - y3) / (t2 - t3)
    d012 = (d01 - d12) / (t0 - t2)
    d123 = (d12 - d23) / (t1 - t3)
    return (d012 - d123) / (t0 - t3)


#: what follows the steps of every integration (a progress bar, see :func:`watching`)
WATCHERS: list[Callable] = []


@contextmanager
def watching(callback: Callable):
    """Call ``callback(t0, t, t_end)`` [s] once as each integration inside the block starts
    (t = t0) and after each of its accepted steps: how long work shows its progress
    (hcde's command line draws a bar with it). The callback must not raise.
    """
    WATCHERS.append(callback)
    try:
        yield callback
    finally:
        WATCHERS.remove(callback)


def tell_watchers(t0: float, t: float, t_end: float) -> None:
    """Report to every watcher (:func:`watching`) that an integration from ``t0`` to
    ``t_end`` has reached ``t`` [s] (``t == t0``: it starts)."""
    for watcher in WATCHERS:
        watcher(t0, t, t_end)


def integrate(
    equilibrium: Callable,
    target: Callable,
    a0,
    relaxation_times,
    t_eval: Sequence[float],
    *,
    t0: float = 0.0,
    method: str = "bdf2",
    rtol: float = 1e-4,
    atol: float = 1e-8,
    first_step: float | None = None,
    fixed_step: float | None = None,
    max_step: float = math.inf,
    max_growth: float = 2.0,
    dense: bool = True,
    observe: Callable | None = None,
    event: Callable | None = None,
    breakpoints: Sequence[float] = (),
    admissible: Callable | None = None,
    norm: str = "rms",
    fold_tol: float | None = None,
    max_steps: int = 100_000,
) -> TimeResult:
    """Advance internal variables from t0 through the output times ``t_eval``.

    Parameters
    ----------
    equilibrium : callable
        ``equilibrium(t, dt, frozen) -> state``: the elastic equilibrium at time
        t [s] for the frozen history (:class:`Frozen`) of a step of size dt [s];
        dt = 0 asks for the instantaneous response with a = frozen.offset.
        Raise :class:`~hcde.errors.NoEquilibrium` when there is none (a fold).
    target : callable
        ``target(state) -> u``: the relaxed values of the internal variables at
        that state, shape ``a0.shape[1:]``.
    a0 : ndarray, shape (n_branches, ...)
        Internal variables at t0 [-] (just before any load applied at t0).
    relaxation_times : array_like, shape (n_branches,)
        tau_i [s], > 0.
    t_eval : sequence of float
        Increasing output times [s], > t0.
    t0 : float
        Start time [s]; the load is taken as applied at t0 (a breakpoint).
    method : {"bdf2", "be"}
        BDF2 (second order, variable step) or backward Euler.
    rtol, atol : float
        Tolerances on the internal variables [-].
    first_step : float, optional
        Initial step [s]; default from the initial rate of relaxation.
    fixed_step : float, optional
        Constant step [s] without error control (for convergence studies); the
        last step before each breakpoint or output of ``dense=False`` is cut.
    max_step : float
        Largest step [s].
    max_growth : float
        Largest ratio of successive steps, in (1, 2.4).
    dense : bool
        Interpolate the outputs (default) or step to each of them exactly.
    observe : callable, optional
        ``observe(state) -> 1-D array`` of quantities to report at the outputs.
    event : callable, optional
        ``event(t, state) -> float``; its sign changes are located. An attribute
        ``terminal = True`` on it stops the run at the first one.
    breakpoints : sequence of float
        Times [s] where the load jumps: steps end there and the method restarts.
    admissible : callable, optional
        ``admissible(state, a) -> bool``: a BDF2 step whose new internal
        variables fail it is redone by backward Euler (counted in
        ``n_fallbacks``). For the membrane law, :func:`dissipation_admissible`
        makes the dissipation rate >= 0 at every accepted step: backward Euler
        keeps it from an admissible start (see :mod:`hcde.materials.viscous`),
        BDF2 (whose weights are not all positive) only up to its local error.
    norm : {"rms", "max"}
        How the weighted local errors of all internal variables are combined;
        "max" keeps a local error (say, at a contact edge) from hiding in the mean.
    fold_tol : float, optional
        Relative width of the final snap-through bracket; default rtol / 100.
    max_steps : int
        Safety limit on accepted plus rejected steps (raises SolverError).

    Returns
    -------
    TimeResult
        The internal variables and observations at the output times, the accepted
        steps, and how the run ended (a fold in time is a status, not an error).

    Raises
    ------
    hcde.errors.ConfigError
        For invalid arguments (shapes, times, tolerances, options).
    hcde.errors.SolverError
        If the step size underflows or ``max_steps`` is exceeded.
    """
    if norm not in ("rms", "max"):
        raise ConfigError(f"norm must be 'rms' or 'max', got {norm!r}")
    if method not in METHODS:
        raise ConfigError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    order_max = METHODS[method]
    a = np.array(a0, float)
    tau = np.asarray(relaxation_times, float).ravel()
    if a.ndim < 1 or a.shape[0] != tau.size:
        raise ConfigError(f"a0 must have shape (n_branches, ...) with n_branches = {tau.size}")
    if not np.all(np.isfinite(tau) & (tau > 0)):
        raise ConfigError("relaxation_times must be finite and > 0 [s]")
    t_eval = np.asarray(t_eval, float).ravel()
    if t_eval.size == 0 or np.any(np.diff(t_eval) <= 0) or t_eval[0] <= t0:
        raise ConfigError("t_eval must be increasing and after t0")
    if not (rtol > 0 and atol >= 0):
        raise ConfigError(f"rtol must be > 0 and atol >= 0, got {rtol!r}, {atol!r}")
    if not 1.0 < max_growth < 1.0 + math.sqrt(2.0):
        raise ConfigError(f"max_growth must be in (1, 1 + sqrt 2) for BDF2 stability, got {max_growth!r}")
    t_end = float(t_eval[-1])
    bps = sorted(float(b) for b in breakpoints if t0 < b < t_end)
    ftol = rtol / 100.0 if fold_tol is None else float(fold_tol)
    tau_b = _bcast(tau, a.ndim)
    sample = observe if observe is not None else (lambda s: np.empty(0))

    n_solves = 0
    n_steps = n_rej = n_fallback = 0

    def solve(fr):
        nonlocal n_solves
        n_solves += 1
        return equilibrium(fr.t, fr.dt, fr)

    out_t, out_a, out_o = [], [], []
    step_t, step_states, step_a = [t0], [], []
    events = []
    i_out = 0
    t = float(t0)
    tell_watchers(t, t, t_end)

    def finish(status, snap=None, bracket=None, n_steps=0, n_rej=0):
        ta = np.array(out_t)
        aa = np.stack(out_a) if out_a else np.empty((0,) + a.shape)
        oo = np.stack(out_o) if out_o else np.empty((0, 0))
        return TimeResult(ta, aa, oo, np.array(step_t), step_states, step_a, status, STATUS_MESSAGES[status],
                          snap, bracket, events, n_steps, n_rej, n_solves, n_fallback)

    # instantaneous response at t0
    try:
        state = solve(Frozen(a.copy(), np.zeros(tau.size), t, 0.0))
    except NoEquilibrium:
        return finish(FOLD_AT_ONCE, t0, (t0, t0))
    step_states.append(state)
    step_a.append(a.copy())
    u = np.asarray(target(state), float)
    obs = np.atleast_1d(np.asarray(sample(state), float))
    g_prev = event(t, state) if event is not None else None

    # history since the last restart: (t, a, obs), newest last, and the derivative at the restart
    hist = [(t, a, obs)]
    deriv0 = (u[None] - a) / tau_b
    scale0 = atol + rtol * np.abs(a)
    if fixed_step is not None:
        h = float(fixed_step)
    elif first_step is not None:
        h = float(first_step)
    else:
        curv = np.max(np.abs(deriv0) / (tau_b * scale0)) if a.size else 0.0
        h = math.sqrt(2.0 / curv) * 0.5 if curv > 0 else (t_eval[0] - t0)
    h = min(h, max_step, t_end - t0)
    t_fail = math.inf

    def frozen_for(hh, order, left):
        if order == 1:
            return be_frozen(hist[-1][1], hh, tau, t + hh, left)
        return bdf2_frozen(hist[-1][1], hist[-2][1], hh, hist[-1][0] - hist[-2][0], tau, t + hh, left)

    def emit_outputs(t_new, a_new, o_new, order):
        # interpolation of the step's order: quadratic after BDF2, linear after backward Euler
        # (which keeps monotone histories monotone)
        nonlocal i_out
        while i_out < t_eval.size and t_eval[i_out] <= t_new * (1 + 1e-14) + 1e-300:
            te = t_eval[i_out]
            pts = hist[-order:] + [(t_new, a_new, o_new)]
            out_t.append(te)
            out_a.append(_interp(pts, te, 1))
            out_o.append(_interp(pts, te, 2))
            i_out += 1

    while t < t_end * (1 - 1e-15):
        if n_steps + n_rej >= max_steps:
            raise SolverError(f"time stepping took more than max_steps = {max_steps} steps at t = {t:g} s")
        nb = next((b for b in bps if b > t * (1 + 1e-14)), t_end)
        limit = min(nb, t_end)
        if not dense and i_out < t_eval.size:
            limit = min(limit, t_eval[i_out])
        if t_fail < math.inf:  # go back to the earliest failure: from a later base the fold may move
            h = min(h, t_fail - t)
        h = min(h, max_step)
        left = clipped = False
        if t + h >= limit * (1 - 1e-12) or (fixed_step is None and t + 1.1 * h >= limit):
            h = limit - t
            clipped = True
            left = limit == nb and nb < t_end
        order = 1 if (order_max == 1 or len(hist) < 2) else 2
        fr = frozen_for(h, order, left)
        try:
            new_state = solve(fr)
        except NoEquilibrium:
            n_rej += 1
            if h <= ftol * abs(t + h):  # bracket closed from one base point
                return finish(FOLD, t + 0.5 * h, (t, t + h), n_steps, n_rej)
            t_fail = t + h
            h = 0.5 * h
            continue
        u_new = np.asarray(target(new_state), float)
        a_new = fr.complete(u_new)
        if order == 2 and admissible is not None and not admissible(new_state, a_new):
            n_fallback += 1
            order = 1
            fr = frozen_for(h, 1, left)
            try:
                new_state = solve(fr)
            except NoEquilibrium:
                n_rej += 1
                t_fail = t + h
                h = 0.5 * h
                continue
            u_new = np.asarray(target(new_state), float)
            a_new = fr.complete(u_new)
        beta = _bcast(h / tau, a.ndim)
        if fixed_step is not None:
            err = 0.0
        else:
            if order == 1:
                # BE: local error h^2 y''/2 / (1 + beta), y''/2 the second divided difference
                if len(hist) == 1:
                    dd2 = ((a_new - hist[-1][1]) / h - deriv0) / h
                else:
                    d1 = (a_new - hist[-1][1]) / h
                    d0 = (hist[-1][1] - hist[-2][1]) / (hist[-1][0] - hist[-2][0])
                    dd2 = (d1 - d0) / (t + h - hist[-2][0])
                e = dd2 * h * h / (1.0 + beta)
            else:
                h_prev = hist[-1][0] - hist[-2][0]
                w = h / h_prev
                D = (1.0 + 2.0 * w) / (1.0 + w) + beta
                if len(hist) >= 3:
                    ts = (t + h, hist[-1][0], hist[-2][0], hist[-3][0])
                    ys = (a_new, hist[-1][1], hist[-2][1], hist[-3][1])
                else:
                    ts = (t + h, hist[-1][0], hist[-2][0], hist[-2][0])
                    ys = (a_new, hist[-1][1], hist[-2][1], hist[-2][1])
                dd = _dd3(ts, ys, deriv0)
                e = dd * h * h * (h + h_prev) / D
            sc = atol + rtol * np.maximum(np.abs(a_new), np.abs(hist[-1][1]))
            if not e.size:
                err = 0.0
            elif norm == "max":
                err = float(np.max(np.abs(e / sc)))
            else:
                err = float(np.sqrt(np.mean((e / sc) ** 2)))
        if err > 1.0:
            n_rej += 1
            h *= max(0.2, 0.9 * err ** (-1.0 / (order + 1)))
            if h <= 1e-14 * max(abs(t), 1e-300):
                raise SolverError(f"step size underflow at t = {t:g} s")
            continue
        # accepted
        n_steps += 1
        t_old = t
        o_new = np.atleast_1d(np.asarray(sample(new_state), float))
        if event is not None:
            g_new = event(t + h, new_state)
            if g_prev is not None and np.sign(g_new) != np.sign(g_prev) and g_prev != 0:
                def gfun(hh, order=order, left=left, h=h, t_old=t_old):
                    st = solve(frozen_for(hh, order, left and hh == h))
                    return event(t_old + hh, st)

                hh = brentq(gfun, 0.0, h, xtol=ftol * max(abs(t_old), h) + 1e-300,
                            rtol=4 * np.finfo(float).eps)
                events.append(t_old + hh)
                if getattr(event, "terminal", False):
                    fr_e = frozen_for(hh, order, False)
                    st_e = solve(fr_e)
                    a_e = fr_e.complete(np.asarray(target(st_e), float))
                    o_e = np.atleast_1d(np.asarray(sample(st_e), float))
                    emit_outputs(t_old + hh, a_e, o_e, order)
                    step_t.append(t_old + hh)
                    step_states.append(st_e)
                    step_a.append(a_e)
                    return finish(EVENT, None, None, n_steps, n_rej)
            g_prev = g_new
        t = limit if clipped else t + h
        if t >= t_fail:
            t_fail = math.inf
        emit_outputs(t, a_new, o_new, order)
        step_t.append(t)
        step_states.append(new_state)
        step_a.append(a_new)
        hist.append((t, a_new, o_new))
        if len(hist) > 3:
            hist.pop(0)
        tell_watchers(t0, t, t_end)
        if fixed_step is None:
            fac = 0.9 * err ** (-1.0 / (order + 1)) if err > 0 else max_growth
            h_next = h * min(max_growth, max(0.2, fac))
        else:
            h_next = float(fixed_step)
        h = h_next
        if left:  # restart after the load's jump: instantaneous response, BE start
            try:
                state = solve(Frozen(a_new.copy(), np.zeros(tau.size), t, 0.0))
            except NoEquilibrium:
                return finish(FOLD, t, (t, t), n_steps, n_rej)
            step_t.append(t)
            step_states.append(state)
            step_a.append(a_new)
            u = np.asarray(target(state), float)
            o_r = np.atleast_1d(np.asarray(sample(state), float))
            hist = [(t, a_new, o_r)]
            deriv0 = (u[None] - a_new) / tau_b
            if event is not None:
                g_prev = event(t, state)
    return finish(FINISHED, None, None, n_steps, n_rej)


def _interp(pts, te, which):
    """Lagrange interpolation of item ``which`` of the points (t, a, obs) at te (degree len(pts)-1)."""
    ts = [p[0] for p in pts]
    res = 0.0
    for i, p in enumerate(pts):
        w = 1.0
        for j, tj in enumerate(ts):
            if j != i:
                w *= (te - tj) / (ts[i] - tj)
        res = res + w * p[which]
    return np.asarray(res, float)
