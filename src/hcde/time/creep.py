r"""The viscoelastic actuator in time: creep under a held voltage, and its limits.

Each membrane carries the viscous branches of its design (G_i, tau_i) on top
of its own stretch energy (the equilibrium branch). The internal variables
live on a fixed material grid of each membrane (:func:`hcde.membrane.history.history_grid`,
m radii); the branches of both membranes are one list, the union of their
relaxation times, and the internal variables of the actuator are one array
``a`` of shape (n_branches, 3, 2 m): columns [0, m) the top membrane's grid,
[m, 2 m) the bottom's. A branch a membrane lacks has modulus 0 there (it
relaxes, but carries no stress).

Every implicit time step is one elastic equilibrium of the pair with the
frozen field A of both membranes (:class:`FrozenActuator`, whose pair is two
:class:`~hcde.membrane.history.HistoryMembrane`\ s and whose equations are
those of :class:`~hcde.actuator.pair.PairProblem`), driven by
:func:`hcde.time.stepper.integrate`.

Limits, computed directly:

* glassy (t = 0+): the pair with the history frozen at its value at t = 0-
  (by default relaxed at the rest state), :meth:`ViscoelasticActuator.glassy`;
* relaxed (t -> infinity): the equilibrium branch alone, the elastic
  :class:`~hcde.actuator.Actuator` of the design, :meth:`ViscoelasticActuator.relaxed`.

Delayed snap-through: a step between the relaxed and the glassy maximum
voltages holds, then creeps into the fold of the step problem; the stepper
locates the time t* where the step problem stops having a stable solution
(bisection on the step size). A step above the glassy maximum snaps at t = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from hcde import limits
from hcde.actuator.actuator import Actuator
from hcde.actuator.ends import VOLTAGE_ENDS, crossed_branch_end
from hcde.actuator.pair import Pair
from hcde.actuator.states import solve_point
from hcde.errors import ConfigError, FoldPassed, HCDEError, NoEquilibrium
from hcde.materials.viscous import dissipation_admissible, relaxed_target, step_dissipation
from hcde.materials.viscous_history import prestretch_history
from hcde.membrane import kernel as K
from hcde.membrane.history import HistoryMembrane, history_grid
from hcde.membrane.model import DEFAULT_STEPS
from hcde.results import Displayed, State
from hcde.time import checks, stepper
from hcde.time.checks import NO_CONTACT, SNAPPED, end_cause
from hcde.time.tables import time_rows
from hcde.units import quoted, shown_range


class FrozenActuator(Actuator):
    r"""An :class:`Actuator` whose membranes carry a frozen viscous history.

    Everything of the elastic actuator (rest, voltage branch, maximum voltage,
    stability, the one State builder) works on it unchanged: its pair is two
    :class:`~hcde.membrane.history.HistoryMembrane`\ s. The fluid volume is the
    base actuator's; the rest state is solved from the base's rest, unless given.
    """

    def __init__(self, base: Actuator, pair: Pair, *, rest: State | None = None):
        super().__init__(base.design, steps=base.steps, pair=pair,
                         total_volume=base.total_volume, rest_guess=base.rest(), rest=rest)

    def step_state(self, e2: float, guess, *, stability: bool = True) -> State:
        """The free state at e2 from ``guess`` (st, p, sb); NoEquilibrium when Newton finds
        none or only an unstable one (past the fold of the step problem), or when the
        state lies beyond a named end of the voltage branch (the same ends that bound the
        glassy and relaxed branches, :func:`hcde.actuator.ends.crossed_branch_end`; the
        exception's ``end`` names it)."""
        prob = self.voltage_problem(e2)
        try:
            pt = solve_point(prob, guess, f"time step (e2 = {e2:.6g})", maxiter=25)
        except HCDEError as exc:
            raise NoEquilibrium(f"no equilibrium of the time step: {exc}") from exc
        end = crossed_branch_end(self, [*pt.x, e2], pt.top_out, pt.bottom_out)
        if end is not None:
            exc = NoEquilibrium(f"the time step's equilibrium lies beyond the branch's end: "
                                f"{VOLTAGE_ENDS[end]}")
            exc.end = end
            raise exc
        state = self.build_state(prob, pt, "voltage", stability=stability)
        if state.stable is False:
            raise NoEquilibrium("the time step's equilibrium is unstable: past the fold")
        return state

    def punch_step_state(self, e2: float, height: float, guess, *, raw: bool = False):
        """The state with the punch face held at ``height`` (top units) from ``guess``
        (st, p, B, sb): (State with the contact of :func:`with_contact`, raw unknowns), and
        with ``raw`` the state as solved (its top_stretch the disc's centre stretch, which
        its profiles and failure margins need)."""
        prob = self.punch_problem(e2, height=height)
        try:
            pt = solve_point(prob, guess, f"time step (punch face at {height:.6g} A)",
                             maxiter=25)
        except HCDEError as exc:
            raise NoEquilibrium(f"no equilibrium of the time step: {exc}") from exc
        if not 0.0 < pt.x[2] < 1.0:
            raise NoEquilibrium("time step: the contact radius left (0, A)")
        state = self.build_state(prob, pt, "displacement")
        if state.stable is False:
            raise NoEquilibrium("the time step's equilibrium is unstable")
        if raw:
            return with_contact(state), pt.x, state
        return with_contact(state), pt.x


def with_contact(state: State) -> State:
    """A punched state whose ``top_stretch`` is b / B, the mean stretch of the contact disc
    (b = r(B) from the shot), so that its force pi b^2 p and contact radius b hold for a
    disc that is not uniform (the history kernel's start stretch is the disc's centre)."""
    B = state.reference_contact_radius_n
    if B > 0 and state.top_out.size > K.N_OUT and math.isfinite(state.top_out[K.N_OUT]):
        return replace(state, top_stretch=float(state.top_out[K.N_OUT]) / B)
    return state


@dataclass
class CreepResult(Displayed):
    """A creep curve under a held step voltage (SI unless noted).

    Attributes
    ----------
    time : ndarray
        The requested output times [s].
    apical_displacement, pressure, max_true_field, top_apex_height : ndarray
        At each output time [m], [Pa], [V/m], [m]; NaN after a snap-through.
        The displacement is measured from the rest state at t = 0-.
    instantaneous : State or None
        The glassy state at t = 0+ (None: the step is above the glassy maximum).
    relaxed : State or None
        The equilibrium branch's state (None: above the relaxed maximum voltage).
    snap_through_time : float or None
        t* [s]; 0 when it snaps at once; None when it holds over the times asked.
    snap_bracket : tuple or None
        (last time with an equilibrium, earliest without) [s].
    rest : State
        The rest state at t = 0- (the reference of the displacement).
    dissipation : ndarray
        Energy dissipated in each accepted step, min over the material points of both
        membranes [units of mu per unit reference volume]; >= 0.
    run : TimeResult
        The stepper's record (steps, states, internal variables).
    """

    time: np.ndarray
    apical_displacement: np.ndarray
    pressure: np.ndarray
    max_true_field: np.ndarray
    top_apex_height: np.ndarray
    instantaneous: State | None
    relaxed: State | None
    snap_through_time: float | None
    snap_bracket: tuple | None
    rest: State
    dissipation: np.ndarray = field(repr=False)
    run: stepper.TimeResult = field(repr=False)
    #: per output time: "ok", a failure kind, or "snapped" (:mod:`hcde.time.checks`)
    status: list = field(default_factory=list)
    #: the earliest failed margin and its time [s] (None: none, or not checked)
    first_failure: dict | None = None
    #: why the run ended before its last time: "snap_through", or a membrane the kernel
    #: cannot integrate further ("loss_of_tension", ...); None when it did not end early
    end_cause: str | None = None

    plot_kind: ClassVar[str] = "creep"

    def summary_title(self) -> str:
        return f"Creep of {self.rest.design.name!r} over {self.time[-1]:.4g} s"

    def summary_rows(self) -> list[tuple]:
        return time_rows(self, "apical_displacement", "stroke", "mm", 1e3)

    def columns(self) -> dict[str, np.ndarray]:
        """Labelled columns for a CSV (``status`` when the steps were checked)."""
        cols = {"time [s]": self.time, "apical_displacement [m]": self.apical_displacement,
                "pressure [Pa]": self.pressure, "max_true_field [V/m]": self.max_true_field,
                "top_apex_height [m]": self.top_apex_height}
        if self.status:
            cols["status"] = self.status
        return cols


@dataclass
class RelaxResult(Displayed):
    """Force relaxation under a punch pressed at t = 0 and held (SI).

    Attributes
    ----------
    time : ndarray
        The output times [s].
    force, contact_radius, pressure : ndarray
        At each output time [N], [m] (deformed, b), [Pa]; NaN after a failure.
    instantaneous, relaxed : State or None
        The glassy punch state at t = 0+ and the equilibrium branch's, at the same punch
        face position (None where there is none).
    punch_height : float
        The held punch face above the ring plane [m].
    rest : State
        The rest state at t = 0-.
    run : TimeResult
    """

    time: np.ndarray
    force: np.ndarray
    contact_radius: np.ndarray
    pressure: np.ndarray
    instantaneous: State | None
    relaxed: State | None
    punch_height: float
    rest: State
    snap_through_time: float | None = None
    run: stepper.TimeResult | None = field(default=None, repr=False)
    #: per output time: "ok", a failure kind, or "snapped" (:mod:`hcde.time.checks`)
    status: list = field(default_factory=list)
    first_failure: dict | None = None  #: the earliest failed margin and its time [s]

    plot_kind: ClassVar[str] = "relaxation"

    def summary_title(self) -> str:
        return (f"Force relaxation of {self.rest.design.name!r}, punch held at "
                f"{self.punch_height * 1e3:.4g} mm above the ring")

    def summary_rows(self) -> list[tuple]:
        return time_rows(self, "force", "punch force", "mN", 1e3)

    def columns(self) -> dict[str, np.ndarray]:
        """Labelled columns for a CSV (``status`` when the steps were checked)."""
        cols = {"time [s]": self.time, "force [N]": self.force,
                "contact_radius [m]": self.contact_radius, "pressure [Pa]": self.pressure}
        if self.status:
            cols["status"] = self.status
        return cols


class StepGuesses:
    """Starting points of the step equilibria: the solutions of the accepted steps so far,
    extrapolated linearly in time to the next one (the first solution when there is none,
    the last one alone after a long gap)."""

    def __init__(self, first: np.ndarray):
        self.first = first
        self._by_time: dict[float, np.ndarray] = {}

    def __bool__(self) -> bool:
        return bool(self._by_time)

    def at(self, t: float) -> np.ndarray:
        g = self._by_time
        before = sorted(tt for tt in g if tt < t)
        if not before:
            return self.first
        if len(before) == 1 or t - before[-1] > 10 * (before[-1] - before[-2]):
            return g[before[-1]]
        t1, t2 = before[-2], before[-1]
        return g[t2] + (g[t2] - g[t1]) * (t - t2) / (t2 - t1)

    def record(self, t: float, x: np.ndarray) -> None:
        """The solution at t; later ones belong to a rejected trial and are dropped."""
        for tt in [tt for tt in self._by_time if tt >= t]:
            del self._by_time[tt]
        self._by_time[t] = x


@dataclass
class StepRecord:
    """One accepted (or tried) time step: the State, the new targets u (3, 2 m), its actuator."""

    t: float
    state: State
    u: np.ndarray
    stretch: np.ndarray  #: (l1, l2) at the grids, shape (2, 2 m)
    x: np.ndarray | None = None  #: the raw unknowns of the step problem
    act: FrozenActuator | None = None  #: the step's actuator (its frozen history)
    raw: State | None = None  #: the state as solved (a punched one before :func:`with_contact`)


class ViscoelasticActuator:
    """The design's actuator with its viscous branches, in time.

    >>> va = ViscoelasticActuator(design)
    >>> creep = va.creep(voltage=3000.0, times=np.geomspace(1e-3, 1e3, 50))
    """

    def __init__(self, design=None, *, steps: int = DEFAULT_STEPS):
        self.elastic = Actuator(design, steps=steps)
        self.design = d = self.elastic.design
        self.steps = steps
        self.radii = history_grid(steps)
        taus = sorted({b.relaxation_time for m in (d.top, d.bottom) for b in m.branches})
        self.tau = np.array(taus, float)

        def moduli(m):
            g = np.zeros(len(taus))
            for b in m.branches:
                g[taus.index(b.relaxation_time)] += b.shear_modulus / m.shear_modulus
            return g

        self.g_top, self.g_bottom = moduli(d.top), moduli(d.bottom)
        self._initial = None
        self._glassy_actuator = None
        #: redo a BDF2 step by backward Euler when its dissipation rate is < 0 somewhere
        self.admissible = False

    # --- histories and pairs -------------------------------------------------------
    @property
    def n_branches(self) -> int:
        return self.tau.size

    @property
    def m(self) -> int:
        return self.radii.size

    def frozen_pair(self, A) -> Pair:
        """The pair with the frozen field A (n_branches, 3, 2 m) on both membranes."""
        base = self.elastic.pair
        m = self.m
        top = HistoryMembrane(base.top, self.g_top, self.radii, A[:, :, :m])
        bottom = HistoryMembrane(base.bottom, self.g_bottom, self.radii, A[:, :, m:])
        return Pair(top, bottom, kp=base.kp, kv=base.kv, ar=base.ar)

    def stretches(self, pair: Pair, state: State, x=None) -> np.ndarray:
        """(l1, l2) at both membranes' history grids, shape (2, 2 m); ``x`` the raw unknowns
        (st, p, B, sb) of a punched state."""
        if x is not None and state.reference_contact_radius_n > 0:
            top = pair.top.stretches(K.PUNCH, x[0], x[1], 0.0, x[2])
        else:
            top = pair.top.stretches(K.APEX, state.top_stretch, state.pressure_n, 0.0, 0.0)
        bot = pair.bottom.stretches(K.APEX, state.bottom_stretch, pair.kp * state.pressure_n,
                                    state.e2, 0.0)
        return np.concatenate([top, bot], axis=1)

    def relaxed_history(self, state: State | None = None) -> np.ndarray:
        """The internal variables of every branch relaxed at a free ``state`` of the
        equilibrium branch (default its rest), shape (n_branches, 3, 2 m): the branches then
        carry no stress there (the bias of a small signal)."""
        state = self.elastic.rest() if state is None else state
        zero = np.zeros((self.n_branches, 3, 2 * self.m))
        pair = self.frozen_pair(zero)
        lq = self.stretches(pair, state)
        u = relaxed_target(lq[0], lq[1])
        return np.repeat(u[None], self.n_branches, axis=0)

    def _elastic_rest_history(self) -> np.ndarray:
        return self.relaxed_history()

    def initial_history(self) -> np.ndarray:
        """a(0-), shape (n_branches, 3, 2 m): relaxed at rest, or the design's history.

        With ``prestretched`` and/or ``filled`` in the design: the branches relaxed in
        the undeformed state, the flat prestretch held for ``prestretched`` (closed
        form; infinitely long when only ``filled`` is given), then the fill held for
        ``filled`` at zero voltage (a time integration of the pair).
        """
        if self._initial is not None:
            return self._initial
        d = self.design
        if d.prestretched is None and d.filled is None:
            self._initial = self._elastic_rest_history()
            return self._initial
        Tp = math.inf if d.prestretched is None else d.prestretched
        a = np.empty((self.n_branches, 3, 2 * self.m))
        for j, mem in enumerate((d.top, d.bottom)):
            flat = prestretch_history(mem.prestretch, self.tau, Tp)  # (nb, 3)
            a[:, :, j * self.m:(j + 1) * self.m] = flat[:, :, None]
        Tf = d.filled or 0.0
        if Tf > 0.0 and self.n_branches:
            run = self._integrate(0.0, a, [Tf], rest=None, rtol=1e-5, method="bdf2")
            if run.status != stepper.FINISHED:
                raise NoEquilibrium(f"the fill history found no equilibrium: {run.message}")
            a = run.step_a[-1]
        self._initial = a
        return a

    def glassy_actuator(self) -> FrozenActuator:
        """The actuator with the history frozen at t = 0- (its rest is the rest at t = 0-)."""
        if self._glassy_actuator is None:
            self._glassy_actuator = FrozenActuator(self.elastic,
                                                   self.frozen_pair(self.initial_history()))
        return self._glassy_actuator

    def rest(self) -> State:
        """The rest state at t = 0- (the elastic rest when the history is relaxed there)."""
        return self.glassy_actuator().rest()

    # --- limits -------------------------------------------------------------------------
    def glassy(self, voltage: float, *, normalized: bool = False) -> State | None:
        """The instantaneous state at t = 0+ under a step voltage; None above the glassy maximum."""
        act = self.glassy_actuator()
        try:
            return act.solve_voltage(act.e2_of(voltage, normalized=normalized))
        except (FoldPassed, NoEquilibrium):
            return None

    def relaxed(self, voltage: float, *, normalized: bool = False) -> State | None:
        """The fully relaxed state (equilibrium branch alone); None above its maximum."""
        act = self.elastic
        try:
            return act.solve_voltage(act.e2_of(voltage, normalized=normalized))
        except (FoldPassed, NoEquilibrium):
            return None

    def glassy_max_voltage(self):
        """The maximum voltage of the glassy response (a :class:`~hcde.results.Fold` or None)."""
        return self.glassy_actuator().max_voltage()

    def relaxed_max_voltage(self):
        """The maximum voltage of the relaxed response (the elastic actuator's)."""
        return self.elastic.max_voltage()

    # --- time integration -------------------------------------------------------------
    def _integrate(self, e2: float, a0, t_eval, *, rest: State | None, rtol: float,
                   method: str, atol: float = 1e-8, fixed_step=None, first_guess=None,
                   dense: bool = True, causes: dict | None = None):
        """The stepper on the pair at a held e2 from a0; observes (d, p, E, h) normalised.
        ``causes`` receives {time: cause} of the failed solves (:func:`checks.end_cause`)."""
        base = self.elastic
        if first_guess is None:
            r = rest if rest is not None else base.rest()
            first_guess = np.array([r.top_stretch, r.pressure_n, r.bottom_stretch])
        guesses = StepGuesses(first_guess)
        rest_fixed = rest

        def equilibrium(t, dt, frozen):
            pair = self.frozen_pair(frozen.offset)
            # without a rest of its own, the base's is the reference for the displacement
            act = FrozenActuator(base, pair,
                                 rest=rest_fixed if rest_fixed is not None else base.rest())
            try:
                state = act.step_state(e2, guesses.at(t) if dt > 0 else first_guess)
            except NoEquilibrium as exc:
                if causes is not None:

                    causes[t] = end_cause(exc)
                raise
            guesses.record(t, np.array([state.top_stretch, state.pressure_n,
                                        state.bottom_stretch]))
            lq = self.stretches(pair, state)
            return StepRecord(t, state, relaxed_target(lq[0], lq[1]), lq, act=act, raw=state)

        def observe(s: StepRecord):
            st = s.state
            return np.array([st.normalized("apical_displacement"), st.normalized("pressure"),
                             st.normalized("max_true_field"), st.normalized("top_apex_height")])

        m = self.m

        def admissible(s: StepRecord, a):
            return (dissipation_admissible(s.stretch[0, :m], s.stretch[1, :m], a[:, :, :m])
                    and dissipation_admissible(s.stretch[0, m:], s.stretch[1, m:], a[:, :, m:]))

        return stepper.integrate(equilibrium, lambda s: s.u, a0, self.tau, t_eval,
                                 method=method, rtol=rtol, atol=atol, fixed_step=fixed_step,
                                 observe=observe, dense=dense,
                                 admissible=admissible if self.admissible else None)

    def creep(self, voltage: float, times, *, normalized: bool = False, rtol: float = 1e-5,
              method: str = "bdf2", fixed_step: float | None = None,
              limits: bool = True, dense: bool = True, checks: bool = True,
              breakdown_field=None, stretch_limit=None) -> CreepResult:
        """Creep under a step voltage applied at t = 0 and held (SI, or normalised).

        ``times`` [s] are the output times, increasing and > 0. ``rtol`` is the
        stepper's local tolerance on the internal variables (global error about
        rtol^(2/3) with BDF2: the default 1e-5 holds the time course to ~2e-4,
        benchmarks/bench_creep.py). ``method`` "bdf2" (second order) or "be" (backward
        Euler: first order, a monotone creep stays monotone to the equilibrium solves'
        tolerance, ~1e-9 of its span). With ``limits`` the
        relaxed state is computed directly (the glassy one always is: it
        starts the time course). With ``checks`` the failure margins are checked at every
        accepted step (``breakdown_field`` [V/m], ``stretch_limit``): ``status`` per output
        time and ``first_failure`` (:mod:`hcde.time.checks`).
        """
        if self.n_branches == 0:
            raise ConfigError("creep: the design has no viscous branches ([[membrane.branches]] "
                              "or a VHB parameter set as material)")
        times = self.checked_times(times, rtol)
        e2 = self.elastic.e2_of(voltage, normalized=normalized)
        a0 = self.initial_history()
        rest = self.rest()
        # the glassy state by continuation from rest (a Newton from rest may miss it): the
        # instantaneous response of the time course, and its first guess
        glassy = self.glassy(math.sqrt(e2), normalized=True)
        relaxed = self.relaxed(math.sqrt(e2), normalized=True) if limits else None
        if relaxed is not None:
            # one reference for every displacement of the result: the rest at t = 0-
            relaxed = replace(relaxed, rest_top_height_n=rest.normalized("top_apex_height"))
        first = None
        if glassy is not None:
            first = np.array([glassy.top_stretch, glassy.pressure_n, glassy.bottom_stretch])
        causes: dict[float, str] = {}
        run = self._integrate(e2, a0, times, rest=rest, rtol=rtol, method=method,
                              fixed_step=fixed_step, first_guess=first, dense=dense,
                              causes=causes)
        n = times.size
        obs = np.full((n, 4), np.nan)
        k = len(run.t)
        if k:
            obs[:k] = run.observed
        top = self.design.top
        snap, bracket = None, None
        if run.status == stepper.FOLD_AT_ONCE:
            snap, bracket, glassy = 0.0, (0.0, 0.0), None
        elif run.status == stepper.FOLD:
            snap, bracket = run.snap_time, run.snap_bracket
        diss = self._dissipation(run)
        cause = None
        if bracket is not None:
            cause = causes.get(bracket[1], "snap_through")
        status, first = self.checked_steps(run, times, snap, checks, breakdown_field, stretch_limit,
                                           end_kind=cause or "snap_through")
        return CreepResult(
            time=times, apical_displacement=obs[:, 0] * top.length_unit,
            pressure=obs[:, 1] * top.pressure_unit,
            max_true_field=obs[:, 2] * self.design.bottom.field_unit,
            top_apex_height=obs[:, 3] * top.length_unit, instantaneous=glassy, relaxed=relaxed,
            snap_through_time=snap, snap_bracket=bracket, rest=rest, dissipation=diss, run=run,
            status=status, first_failure=first, end_cause=cause)

    def checked_times(self, times, rtol: float, name: str = "times") -> np.ndarray:
        """The output times [s] of a run as an array, after the bounds of
        :mod:`hcde.limits`: how many, each in range and increasing, the internal variables
        the run keeps at them, and the stepper's tolerance ``rtol``."""
        t = limits.check_times(times, name)
        limits.check("rtol", rtol)
        values = t.size * self.n_branches * 3 * 2 * self.m
        limits.check("stored_values", values,
                     f"{name}: {t.size} output times x {values // t.size} internal variables")
        return t

    @staticmethod
    def checked_steps(run, times, snap, on, breakdown_field, stretch_limit, *,
                      end_kind: str = "snap_through"):
        """(status per output time, first failure) of a run's accepted steps."""

        if not on:
            return [], None
        steps = [(s.t, s.act, s.raw) for s in run.step_states if s.act is not None]
        tr = checks.track(steps, times, snap_time=snap, breakdown_field=breakdown_field,
                          stretch_limit=stretch_limit,
                          at_once=run.status == stepper.FOLD_AT_ONCE, end_kind=end_kind)
        return tr.status, tr.first_failure

    def relax(self, punch_displacement: float, times, *, voltage: float = 0.0,
              normalized: bool = False, rtol: float = 1e-5, method: str = "bdf2",
              fixed_step: float | None = None, limits: bool = True, checks: bool = True,
              breakdown_field=None, stretch_limit=None) -> RelaxResult:
        """Force relaxation: the punch pressed at t = 0 to ``punch_displacement`` below the
        rest apex (t = 0-) and held, at a held ``voltage`` (SI, or normalised). ``checks``
        as for :meth:`creep`."""
        if self.n_branches == 0:
            raise ConfigError("relax: the design has no viscous branches")
        times = self.checked_times(times, rtol)
        top = self.design.top
        e2 = self.elastic.e2_of(voltage, normalized=normalized)
        d = float(punch_displacement) if normalized else float(punch_displacement) / top.length_unit
        a0 = self.initial_history()
        rest = self.rest()
        h0 = rest.normalized("top_apex_height")
        if not 0.0 < d < h0:
            rng = shown_range(0.0, h0 * top.length_unit, "length", low_open=True, high_open=True)
            raise ConfigError(f"relax: punch_displacement must be in {rng} (the rest apex "
                              f"height), got "
                              f"{d if normalized else quoted(d * top.length_unit, 'length')}")
        height = h0 - d
        ga = self.glassy_actuator()
        try:
            glassy = ga.solve_punch(e2, height=height)
        except HCDEError:
            glassy = None
        relaxed = None
        if limits:
            try:
                relaxed = with_contact(self.elastic.solve_punch(e2, height=height))
                relaxed = replace(relaxed, rest_top_height_n=h0)
            except HCDEError:
                relaxed = None
        nan = np.full(times.size, np.nan)
        if glassy is None or glassy.reference_contact_radius_n <= 0:
            # no glassy state under the punch at t = 0+: it snaps at once, or the voltage has
            # pulled the apex below the punch face (no contact); every row says which
            flag = [SNAPPED if glassy is None else NO_CONTACT] * times.size if checks else []
            return RelaxResult(times, nan, nan.copy(), nan.copy(), None, relaxed,
                               height * top.length_unit, rest, 0.0 if glassy is None else None,
                               status=flag)
        first = np.array([glassy.top_stretch, glassy.pressure_n,
                          glassy.reference_contact_radius_n, glassy.bottom_stretch])
        glassy = with_contact(glassy)
        base = self.elastic
        guesses = StepGuesses(first)

        def equilibrium(t, dt, frozen):
            pair = self.frozen_pair(frozen.offset)
            act = FrozenActuator(base, pair, rest=rest)
            state, x, raw = act.punch_step_state(e2, height, guesses.at(t) if dt > 0 else first,
                                                 raw=True)
            guesses.record(t, x)
            lq = self.stretches(pair, state, x)
            return StepRecord(t, state, relaxed_target(lq[0], lq[1]), lq, x, act=act, raw=raw)

        def observe(s: StepRecord):
            st = s.state
            return np.array([st.normalized("force"), st.normalized("contact_radius"),
                             st.normalized("pressure")])

        run = stepper.integrate(equilibrium, lambda s: s.u, a0, self.tau, times, method=method,
                                rtol=rtol, fixed_step=fixed_step, observe=observe)
        obs = np.full((times.size, 3), np.nan)
        if len(run.t):
            obs[:len(run.t)] = run.observed
        snap = None if run.status in (stepper.FINISHED, stepper.EVENT) else run.snap_time
        status, first = self.checked_steps(run, times, snap, checks, breakdown_field, stretch_limit)
        return RelaxResult(times, obs[:, 0] * top.force_unit, obs[:, 1] * top.length_unit,
                           obs[:, 2] * top.pressure_unit, glassy, relaxed,
                           height * top.length_unit, rest, snap, run, status, first)

    def _dissipation(self, run) -> np.ndarray:
        """Per accepted step, the least energy dissipated over the material points."""
        m = self.m
        out = []
        states = [s for s in run.step_states]
        for j in range(1, len(run.step_a)):
            if j >= len(states):
                break
            lq = states[j].stretch
            a_old, a_new = run.step_a[j - 1], run.step_a[j]
            worst = math.inf
            for g, sl in ((self.g_top, slice(0, m)), (self.g_bottom, slice(m, 2 * m))):
                d = step_dissipation(lq[0, sl], lq[1, sl], a_old[:, :, sl], a_new[:, :, sl], g)
                worst = min(worst, float(d.min()))
            out.append(worst)
        return np.array(out)
