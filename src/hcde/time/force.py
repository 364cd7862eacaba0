r"""A punch held at a force: the stroke creeps.

The force on the punch is pi b^2 p with b = r(B) the deformed contact radius.
On a membrane whose history varies along R the contact disc is not uniform
and the history kernel's start stretch is the disc's centre stretch, so the
pair problem's force equation, pi (st B)^2 p, does not hold there. Here the
force equation of each step is solved on the displacement-controlled step
problem instead: the punch face height h is the unknown of the scalar equation

    F(h) = pi b(h)^2 p(h) = F_held,

solved by the secant method (each evaluation one punched equilibrium of the
step, :meth:`~hcde.time.creep.FrozenActuator.punch_step_state`, whose
b is ``out[N_OUT]`` of the history kernel). Where the punch force of the step
has a maximum below F_held (the held force exceeds what the creeping
membrane can bear) the secant finds no root and the step has no
equilibrium: the stroke snaps, and the stepper locates that time.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from hcde.errors import ConfigError, HCDEError, NoEquilibrium
from hcde.materials.viscous import relaxed_target
from hcde.results import State
from hcde.time import stepper
from hcde.time.creep import FrozenActuator, StepRecord, ViscoelasticActuator, with_contact


@dataclass
class ForceResult:
    """The stroke under a punch force held from t = 0 (SI).

    time : ndarray  output times [s]
    apical_displacement : ndarray  the punch face below the rest apex at t = 0- [m]
    contact_radius, pressure : ndarray  [m] (deformed b), [Pa]
    force : float  the held force [N]
    instantaneous, relaxed : State or None  glassy (t = 0+) and relaxed states at that force
    snap_through_time : float or None  [s], where no step equilibrium bears the force
    status : list of str; first_failure : dict or None  (:mod:`hcde.time.checks`)
    """

    time: np.ndarray
    apical_displacement: np.ndarray
    contact_radius: np.ndarray
    pressure: np.ndarray
    force: float
    instantaneous: State | None
    relaxed: State | None
    rest: State
    snap_through_time: float | None = None
    status: list = field(default_factory=list)
    first_failure: dict | None = None
    run: stepper.TimeResult | None = field(default=None, repr=False)

    def columns(self) -> dict:
        cols = {"time [s]": self.time, "apical_displacement [m]": self.apical_displacement,
                "contact_radius [m]": self.contact_radius, "pressure [Pa]": self.pressure}
        if self.status:
            cols["status"] = self.status
        return cols


def _force_n(state: State) -> float:
    return float(state.normalized("force"))


def solve_at_force(act: FrozenActuator, e2: float, force_n: float, h0: float, x0, *,
                   h1: float | None = None, tol: float = 1e-9, maxiter: int = 30):
    """The punched equilibrium of ``act`` carrying ``force_n`` (/ mu A H), by the secant
    method in the punch face height from ``h0`` (and ``h1``) [top A], step unknowns from
    ``x0``: (state with contact, raw unknowns, raw state, height)."""
    def at(h, x):
        state, x_new, raw = act.punch_step_state(e2, h, x, raw=True)
        return state, x_new, raw, _force_n(state) - force_n

    a = (h0,) + at(h0, x0)
    if abs(a[4]) <= tol * force_n:
        return a[1], a[2], a[3], h0
    if h1 is None:
        h1 = h0 * (1 - 1e-4) if a[4] < 0 else h0 * (1 + 1e-4)
    b = (h1,) + at(h1, a[2])
    for _ in range(maxiter):
        fa, fb = a[4], b[4]
        if fb == fa:
            break
        h = b[0] - fb * (b[0] - a[0]) / (fb - fa)
        step = h - b[0]
        lim = 0.05 * abs(b[0])  # the punch moves by little per step
        if abs(step) > lim:
            h = b[0] + np.sign(step) * lim
        c = (h,) + at(h, b[2])
        a, b = b, c
        # the force is as accurate as the step's Newton (~1e-10): stop there
        if abs(c[4]) <= tol * force_n or abs(step) <= 1e-12 * abs(h):
            return c[1], c[2], c[3], h
    raise NoEquilibrium(f"no step equilibrium carries the punch force {force_n:.6g} (secant "
                        "in the punch height did not converge: past the force maximum)")


def held_force(va: ViscoelasticActuator, force: float, times, *, voltage: float = 0.0,
               rtol: float = 1e-5, method: str = "bdf2", checks: bool = True,
               breakdown_field=None, stretch_limit=None) -> ForceResult:
    """The punch pressed at t = 0 with ``force`` [N] and held at that force, at a held
    ``voltage`` [V]: the stroke creeps from the glassy to the relaxed state."""
    if va.n_branches == 0:
        raise ConfigError("relax: the design has no viscous branches")
    times = va.checked_times(times, rtol)
    top = va.design.top
    F = float(force) / top.force_unit
    if not F > 0:
        raise ConfigError(f"relax --force: the force must be > 0, got {force!r}")
    e2 = va.elastic.e2_of(voltage)
    a0 = va.initial_history()
    rest = va.rest()
    h_rest = rest.normalized("top_apex_height")
    try:
        relaxed = with_contact(va.elastic.solve_punch(e2, force=F))
        relaxed = replace(relaxed, rest_top_height_n=h_rest)
    except HCDEError:
        relaxed = None
    ga = va.glassy_actuator()
    # the glassy state: start at the relaxed state's height (the glassy membrane is
    # stiffer: the punch goes less deep), from the displacement-controlled glassy state
    h_start = relaxed.normalized("top_apex_height") if relaxed is not None else 0.9 * h_rest
    glassy = None
    try:
        g0 = ga.solve_punch(e2, height=h_start)
        x0 = np.array([g0.top_stretch, g0.pressure_n, g0.reference_contact_radius_n,
                       g0.bottom_stretch])
        glassy, x_g, raw_g, h_g = solve_at_force(ga, e2, F, h_start, x0)
    except HCDEError:
        glassy = None
    nan = np.full(times.size, np.nan)
    if glassy is None:
        return ForceResult(times, nan, nan.copy(), nan.copy(), float(force), None, relaxed,
                           rest, 0.0, ["snapped"] * times.size)
    base = va.elastic
    memo = {"x": x_g, "h": h_g}
    heights: dict[float, float] = {}

    def equilibrium(t, dt, frozen):
        pair = va.frozen_pair(frozen.offset)
        act = FrozenActuator(base, pair, rest=rest)
        before = sorted(tt for tt in heights if tt < t)
        h0 = heights[before[-1]] if before else memo["h"]
        h1 = None
        if len(before) >= 2:  # extrapolate the height in time
            t1, t2 = before[-2], before[-1]
            h1 = heights[t2] + (heights[t2] - heights[t1]) * (t - t2) / (t2 - t1)
            if h1 == h0:
                h1 = None
        state, x, raw, h = solve_at_force(act, e2, F, h0, memo["x"], h1=h1)
        for tt in [tt for tt in heights if tt >= t]:
            del heights[tt]
        heights[t] = h
        memo["x"] = x
        lq = va.stretches(pair, state, x)
        return StepRecord(t, state, relaxed_target(lq[0], lq[1]), lq, x, act=act, raw=raw)

    def observe(s: StepRecord):
        st = s.state
        return np.array([h_rest - st.normalized("top_apex_height"),
                         st.normalized("contact_radius"), st.normalized("pressure")])

    run = stepper.integrate(equilibrium, lambda s: s.u, a0, va.tau, times, method=method,
                            rtol=rtol, observe=observe)
    obs = np.full((times.size, 3), np.nan)
    if len(run.t):
        obs[:len(run.t)] = run.observed
    snap = None if run.status in (stepper.FINISHED, stepper.EVENT) else run.snap_time
    status, first = ViscoelasticActuator.checked_steps(run, times, snap, checks, breakdown_field,
                                                  stretch_limit)
    glassy = replace(glassy, rest_top_height_n=h_rest)
    return ForceResult(times, obs[:, 0] * top.length_unit, obs[:, 1] * top.length_unit,
                       obs[:, 2] * top.pressure_unit, float(force), glassy, relaxed, rest, snap,
                       status, first, run)
