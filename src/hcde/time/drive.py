r"""Voltages that are functions of time: ramps, sines, tables; snap-through on a ramp;
hysteresis loops and the energy dissipated per cycle; the map of t* over voltage.

The drive is quasi-static: every accepted time step is one elastic equilibrium
of the pair with the frozen history of that step at the voltage V(t) of the
waveform (:mod:`hcde.time.loads`), solved by the stepper of
:mod:`hcde.time.stepper` with breakpoints at the waveform's corners.

Snap-through on a ramp. Where the step problem stops having a stable
solution the stepper bisects the step down to ``fold_tol`` t and reports the
bracket: t* and V(t*). A ramp slower than every tau_i keeps the branches
relaxed and snaps at the relaxed maximum voltage; a ramp faster than every
tau_i leaves them glassy and snaps at the glassy maximum; in between the snap
voltage rises with the rate.

Energy. Per unit reference volume, in units of mu, the membrane stores
W(l1, l2) + sum_i psi_i(l, a_i); the bottom membrane's charge is
Q = (eps V / H) A^2 \int (l1 l2)^2 2 pi R dR (R / A), and its electrostatic
energy at the held voltage is Q V / 2. With no mechanical work done on the
sealed pair, the source's work is

    \int V dQ = Delta [ \int (W + psi) dV_ref + Q V / 2 ] + D,

D the energy the branches dissipate, \int g_i/(2 tau_i) (l1^2 a_i1 + l2^2 a_i2 + l3^2 a_i3 - 3).
Over a cycle \oint V dQ is the area of the loop in the (Q, V) plane; once the
cycles are periodic the stored energy returns and loop area = D. Both sides
are computed independently (trapezoids in time of V dQ and of the dissipation
rate; Simpson over the history grid, whose points are the shots' nodes and
midpoints) and agree to the time integration's error (second order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde import limits
from hcde.errors import ConfigError, NoEquilibrium
from hcde.materials.viscous import branch_energy, dissipation_rate, relaxed_target
from hcde.results import State
from hcde.time import checks, stepper
from hcde.time.checks import SNAP_THROUGH, end_cause
from hcde.time.creep import FrozenActuator, StepGuesses, ViscoelasticActuator
from hcde.time.loads import Ramp


def radial_weights(radii: np.ndarray) -> np.ndarray:
    """Weights w with sum w f(R) ~ \\int_0^1 f(R) 2 pi R dR on the history grid.

    Simpson on each (node, midpoint, node) triple of the grid (odd length), and the
    disc inside the first point at its value there.
    """
    R = np.asarray(radii, float)
    n = R.size
    w = np.zeros(n)
    if n % 2 == 1 and n >= 3:
        for i in range(0, n - 2, 2):
            h = R[i + 2] - R[i]
            w[i] += h / 6 * 2 * math.pi * R[i]
            w[i + 1] += 4 * h / 6 * 2 * math.pi * R[i + 1]
            w[i + 2] += h / 6 * 2 * math.pi * R[i + 2]
    else:
        for i in range(n - 1):
            h = R[i + 1] - R[i]
            w[i] += h / 2 * 2 * math.pi * R[i]
            w[i + 1] += h / 2 * 2 * math.pi * R[i + 1]
    w[0] += math.pi * R[0] ** 2
    return w


@dataclass
class CycleEnergy:
    """Energy balance of one cycle (SI, J).

    start, end : float  the cycle's times [s]
    electrical_work : float  \\oint V dQ, the area of the (Q, V) loop [J]
    stored_change : float  change of the stored (elastic, branch and electrostatic) energy [J]
    dissipation : float  the branches' dissipated energy, summed over the steps [J]
    min_step_dissipation : float  the least dissipation of a step (dt > 0) in the cycle [J] (>= 0)
    """

    start: float
    end: float
    electrical_work: float
    stored_change: float
    dissipation: float
    min_step_dissipation: float

    @property
    def balance_error(self) -> float:
        """(W - Delta F - D) / D: the disagreement of the two measures of D [-]."""
        d = self.dissipation
        return (self.electrical_work - self.stored_change - d) / d if d else math.nan

    def to_dict(self) -> dict:
        return {"start": self.start, "end": self.end, "electrical_work": self.electrical_work,
                "stored_energy_change": self.stored_change, "dissipation": self.dissipation,
                "min_step_dissipation": self.min_step_dissipation,
                "balance_error": self.balance_error}


@dataclass
class DriveResult:
    """A drive by a voltage waveform (SI).

    Attributes
    ----------
    time, voltage, apical_displacement, pressure, max_true_field : ndarray
        At each output time [s], [V], [m], [Pa], [V/m]; NaN after a snap-through.
    status : list of str
        Per output time: ``"ok"``, a failure kind, or ``"snapped"`` (:mod:`hcde.time.checks`).
    first_failure : dict or None
        The earliest failed margin and its time [s].
    snap_through_time, snap_through_voltage : float or None
        t* [s] and V(t*) [V] where the step problem stops having a stable solution
        (``end_cause`` says whether that is a snap-through or a membrane that cannot be
        integrated any further: loss of tension s1 <= 0, material instability, stretch limit).
    snap_bracket : tuple or None
        (last time with an equilibrium, earliest without) [s].
    cycles : list of CycleEnergy
        The energy balance of each full cycle of a cyclic drive.
    step_time, step_voltage, step_displacement, step_charge : ndarray
        At the accepted steps [s], [V], [m], [C] (the hysteresis loops).
    rest : State
    run : TimeResult
    """

    time: np.ndarray
    voltage: np.ndarray
    apical_displacement: np.ndarray
    pressure: np.ndarray
    max_true_field: np.ndarray
    status: list
    first_failure: dict | None
    snap_through_time: float | None
    snap_through_voltage: float | None
    snap_bracket: tuple | None
    cycles: list
    step_time: np.ndarray
    step_voltage: np.ndarray
    step_displacement: np.ndarray
    step_charge: np.ndarray
    rest: State
    waveform: object = None
    run: stepper.TimeResult | None = field(default=None, repr=False)
    failures: checks.FailureTrack | None = field(default=None, repr=False)
    #: why the run ended early (:data:`END_CAUSES`), None when it reached the end
    end_cause: str | None = None

    def columns(self) -> dict:
        """Labelled columns for a CSV (status as text)."""
        return {"time [s]": self.time, "voltage [V]": self.voltage,
                "apical_displacement [m]": self.apical_displacement,
                "pressure [Pa]": self.pressure, "max_true_field [V/m]": self.max_true_field,
                "status": self.status}

    def loop_columns(self) -> dict:
        """The hysteresis loop at the accepted steps."""
        return {"time [s]": self.step_time, "voltage [V]": self.step_voltage,
                "apical_displacement [m]": self.step_displacement,
                "charge [C]": self.step_charge}


@dataclass
class _DriveStep:
    t: float
    e2: float
    voltage: float
    act: FrozenActuator
    state: State
    u: np.ndarray
    stretch: np.ndarray


class Energies:
    """The energy measures of a :class:`ViscoelasticActuator` at its history grid (SI)."""

    def __init__(self, va: ViscoelasticActuator):
        d = va.design
        self.va = va
        self.m = va.m
        w = radial_weights(va.radii)
        self.scale = []
        for mem in (d.top, d.bottom):
            vol = mem.undeformed_radius ** 2 * mem.undeformed_thickness  # A^2 H: R is / A
            self.scale.append(mem.shear_modulus * vol * w)  # J per (mu-unit energy density)
        b = d.bottom
        self.charge_w = b.permittivity / b.undeformed_thickness * b.undeformed_radius ** 2 * w
        self.materials = (d.top.material, d.bottom.material)
        self.g = (va.g_top, va.g_bottom)

    def _split(self, arr):
        m = self.m
        return arr[..., :m], arr[..., m:]

    def charge(self, lq: np.ndarray, voltage: float) -> float:
        """Q [C] on the bottom membrane at stretches lq (2, 2 m) and voltage [V]."""
        l1, l2 = lq[0, self.m:], lq[1, self.m:]
        return float(voltage * np.sum(self.charge_w * (l1 * l2) ** 2))

    def stored(self, lq: np.ndarray, a: np.ndarray, voltage: float) -> float:
        """Elastic + branch + electrostatic energy [J]."""
        total = 0.5 * voltage * self.charge(lq, voltage)
        for j, sl in enumerate((slice(0, self.m), slice(self.m, 2 * self.m))):
            l1, l2 = np.ascontiguousarray(lq[0, sl]), np.ascontiguousarray(lq[1, sl])
            dens = np.asarray(self.materials[j].energy(l1, l2), float)
            if self.g[j].size:
                dens = dens + branch_energy(l1, l2, np.ascontiguousarray(a[:, :, sl]), self.g[j])
            total += float(np.sum(self.scale[j] * dens))
        return total

    def dissipation_rate(self, lq: np.ndarray, a: np.ndarray) -> float:
        """Dissipated power of all branches [W]."""
        total = 0.0
        for j, sl in enumerate((slice(0, self.m), slice(self.m, 2 * self.m))):
            if not self.g[j].size:
                continue
            l1, l2 = np.ascontiguousarray(lq[0, sl]), np.ascontiguousarray(lq[1, sl])
            rate = dissipation_rate(l1, l2, np.ascontiguousarray(a[:, :, sl]), self.g[j],
                                    self.va.tau)
            # a branch relaxed at its state has l.a - 3 = 0 up to round-off (~1e-16): not a
            # negative dissipation (the tolerance of law.dissipation_admissible)
            floor = 3e-12 * float(np.sum(self.g[j] / (2.0 * self.va.tau)))
            rate = np.where((rate < 0.0) & (rate >= -floor), 0.0, rate)
            total += float(np.sum(self.scale[j] * rate))
        return total


def drive(va: ViscoelasticActuator, waveform, times=None, *, points: int = 200,
          rtol: float = 1e-5, method: str = "bdf2", fixed_step: float | None = None,
          max_step: float | None = None, checks_on: bool = True, breakdown_field=None,
          stretch_limit=None, fold_tol: float | None = None) -> DriveResult:
    """Drive ``va`` from its rest state (t = 0-) by the voltage ``waveform`` (SI).

    ``times`` [s] are the output times (default: ``points`` evenly over the waveform's
    duration). ``max_step`` [s] defaults to a 200th of a cycle for a cyclic drive (a loop
    is then resolved even where the branches have relaxed; the two measures of the
    dissipation per cycle then agree to ~1e-3, and the error falls as the step squared).
    ``checks_on``: the failure margins at every accepted step (:mod:`hcde.time.checks`).
    """
    if va.n_branches == 0:
        raise ConfigError("drive: the design has no viscous branches ([[membrane.branches]] "
                          "or a VHB parameter set as material)")
    T = limits.check("duration", float(waveform.duration), "the waveform's duration")
    if times is None:
        times = np.linspace(0.0, T, limits.check("time_points", points, "points") + 1)[1:]
    times = va.checked_times(times, rtol)
    if times[-1] > T * (1 + 1e-12):
        raise ConfigError(f"drive: times beyond the waveform's end ({T:g} s)")
    base = va.elastic
    vu = va.design.bottom.voltage_unit
    a0 = va.initial_history()
    rest = va.rest()
    v0 = float(waveform.voltage(0.0))
    first = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    if v0 != 0.0:
        g = va.glassy(abs(v0))
        if g is not None:
            first = np.array([g.top_stretch, g.pressure_n, g.bottom_stretch])
    guesses = StepGuesses(first)

    causes: dict[float, str] = {}

    def equilibrium(t, dt, frozen):
        V = float(waveform.voltage(t, left=frozen.left))
        e2 = (V / vu) ** 2
        pair = va.frozen_pair(frozen.offset)
        act = FrozenActuator(base, pair, rest=rest)
        try:
            state = act.step_state(e2, guesses.at(t) if dt > 0 or guesses else first)
        except NoEquilibrium as exc:
            causes[t] = end_cause(exc)
            raise
        guesses.record(t, np.array([state.top_stretch, state.pressure_n, state.bottom_stretch]))
        lq = va.stretches(pair, state)
        return _DriveStep(t, e2, V, act, state, relaxed_target(lq[0], lq[1]), lq)

    def observe(s: _DriveStep):
        st = s.state
        return np.array([st.normalized("apical_displacement"), st.normalized("pressure"),
                         st.normalized("max_true_field")])

    cyc = tuple(getattr(waveform, "cycles", ()))
    if max_step is None:
        max_step = (cyc[0][1] - cyc[0][0]) / 200 if cyc else math.inf
    if max_step < math.inf:
        # at least duration / max_step steps: refused at once rather than met at the limit
        limits.check("time_steps", math.ceil(T / max_step * (1 - 1e-12)),
                     f"time steps ({T:g} s in steps of at most {max_step:g} s)")
    run = stepper.integrate(equilibrium, lambda s: s.u, a0, va.tau, times, method=method,
                            rtol=rtol, fixed_step=fixed_step, observe=observe,
                            breakpoints=tuple(waveform.breakpoints), max_step=max_step,
                            fold_tol=fold_tol)
    n = times.size
    obs = np.full((n, 3), np.nan)
    if len(run.t):
        obs[:len(run.t)] = run.observed
    top = va.design.top
    snap = bracket = None
    if run.status == stepper.FOLD_AT_ONCE:
        snap, bracket = 0.0, (0.0, 0.0)
    elif run.status == stepper.FOLD:
        snap, bracket = run.snap_time, run.snap_bracket
    recs = list(run.step_states)
    cause = None
    if bracket is not None:
        cause = causes.get(bracket[1], SNAP_THROUGH)
    track = None
    if checks_on:
        track = checks.track([(r.t, r.act, r.state) for r in recs], times, snap_time=snap,
                             breakdown_field=breakdown_field, stretch_limit=stretch_limit,
                             at_once=run.status == stepper.FOLD_AT_ONCE,
                             end_kind=cause or SNAP_THROUGH)
        status = track.status
    else:
        status = [checks.SNAPPED if snap is not None and t >= snap else checks.OK for t in times]
    energies = Energies(va)
    step_t = np.array([r.t for r in recs])
    step_v = np.array([r.voltage for r in recs])
    step_d = np.array([r.state.apical_displacement for r in recs])
    step_q = np.array([energies.charge(r.stretch, r.voltage) for r in recs])
    cycles = []
    if cyc and recs:
        stored = np.array([energies.stored(r.stretch, a, r.voltage)
                           for r, a in zip(recs, run.step_a)])
        rate = np.array([energies.dissipation_rate(r.stretch, a)
                         for r, a in zip(recs, run.step_a)])
        for start, end in cyc:
            if snap is not None and snap <= end:
                break
            idx = np.nonzero((step_t >= start - 1e-12 * end) & (step_t <= end * (1 + 1e-12)))[0]
            if idx.size < 2:
                continue
            i0, i1 = idx[0], idx[-1]
            # the restarts at a breakpoint repeat the time: take the state after it at the
            # start, the state reached at the end
            while i0 + 1 <= i1 and step_t[i0 + 1] == step_t[i0]:
                i0 += 1
            seg = np.arange(i0, i1 + 1)
            dq = np.diff(step_q[seg])
            work = float(np.sum(0.5 * (step_v[seg][1:] + step_v[seg][:-1]) * dq))
            dts = np.diff(step_t[seg])
            steps_d = 0.5 * (rate[seg][1:] + rate[seg][:-1]) * dts
            cycles.append(CycleEnergy(float(start), float(end), work,
                                      float(stored[i1] - stored[i0]), float(np.sum(steps_d)),
                                      float(np.min(steps_d[dts > 0])) if np.any(dts > 0)
                                      else 0.0))
    sv = None if snap is None else float(waveform.voltage(snap))
    return DriveResult(
        time=times, voltage=np.asarray(waveform.voltage(times), float),
        apical_displacement=obs[:, 0] * top.length_unit, pressure=obs[:, 1] * top.pressure_unit,
        max_true_field=obs[:, 2] * va.design.bottom.field_unit, status=status,
        first_failure=None if track is None else track.first_failure,
        snap_through_time=snap, snap_through_voltage=sv, snap_bracket=bracket, cycles=cycles,
        step_time=step_t, step_voltage=step_v, step_displacement=step_d, step_charge=step_q,
        rest=rest, waveform=waveform, run=run, failures=track, end_cause=cause)


def ramp_snap(va: ViscoelasticActuator, rate: float, *, to: float | None = None,
              rtol: float = 1e-5, method: str = "bdf2", checks_on: bool = False) -> DriveResult:
    """A ramp from 0 V at ``rate`` [V/s] up to ``to`` [V] (default 1.2 x the glassy maximum):
    the result's ``snap_through_voltage`` is where it snaps (None if it does not)."""
    if to is None:
        to = 1.2 * va.glassy_max_voltage().state.voltage

    return drive(va, Ramp(rate, to), points=2, rtol=rtol, method=method, checks_on=checks_on)


def snap_voltage_by_rate(va: ViscoelasticActuator, rates, *, rtol: float = 1e-5,
                         method: str = "bdf2") -> np.ndarray:
    """The snap voltage [V] of ramps from 0 V at each of ``rates`` [V/s] (NaN where a ramp
    to 1.2 x the glassy maximum does not snap): rises from the relaxed maximum voltage
    (rate -> 0) to the glassy one (rate -> infinity)."""
    to = 1.2 * va.glassy_max_voltage().state.voltage
    out = []
    for rate in np.asarray(rates, float).ravel():
        v = ramp_snap(va, float(rate), to=to, rtol=rtol, method=method).snap_through_voltage
        out.append(math.nan if v is None else v)
    return np.array(out)


@dataclass
class SnapMap:
    """The snap-through time over the step voltage (SI).

    voltage : ndarray  the step voltages [V]
    snap_time : ndarray  t* [s]; NaN where it holds over ``duration``; 0 where it snaps at once
    bracket_low, bracket_high : ndarray  the stepper's bracket of t* [s]
    relaxed_max_voltage, glassy_max_voltage : float  [V]
    duration : float  the longest time searched [s]
    """

    voltage: np.ndarray
    snap_time: np.ndarray
    bracket_low: np.ndarray
    bracket_high: np.ndarray
    relaxed_max_voltage: float
    glassy_max_voltage: float
    duration: float
    rtol: float

    def columns(self) -> dict:
        return {"voltage [V]": self.voltage, "snap_through_time [s]": self.snap_time,
                "bracket_low [s]": self.bracket_low, "bracket_high [s]": self.bracket_high}


def snap_map(va: ViscoelasticActuator, voltages=None, *, points: int = 12,
             duration: float | None = None, rtol: float = 1e-5, method: str = "bdf2",
             progress=None) -> SnapMap:
    """t* of a step voltage held from t = 0, over ``voltages`` [V] (default ``points``
    between the relaxed and the glassy maximum voltages, 2 % of the span inside each).

    ``duration`` [s]: how long each step is held (default 1000 tau_max); t* is located by
    the stepper's bisection (to rtol / 100 of t*), not read off an output grid.
    """
    vr = va.relaxed_max_voltage().state.voltage
    vg = va.glassy_max_voltage().state.voltage
    if voltages is None:
        voltages = vr + (vg - vr) * np.linspace(0.02, 0.98, max(int(points), 1))
    voltages = np.asarray(voltages, float).ravel()
    if duration is None:
        duration = 1000.0 * float(np.max(va.tau))
    ts, lo, hi = [], [], []
    for V in voltages:
        c = va.creep(float(V), [duration], rtol=rtol, method=method, limits=False)
        ts.append(math.nan if c.snap_through_time is None else c.snap_through_time)
        b = c.snap_bracket or (math.nan, math.nan)
        lo.append(b[0])
        hi.append(b[1])
        if progress is not None:
            progress.update(1)
    return SnapMap(voltages, np.array(ts), np.array(lo), np.array(hi), vr, vg, float(duration),
                   rtol)


__all__ = ["CycleEnergy", "DriveResult", "Energies", "SnapMap", "drive", "end_cause",
           "radial_weights", "ramp_snap", "snap_map", "snap_voltage_by_rate"]

