"""Metrics of one design: functions of an actuator that return SI floats.

Each metric of a survey file is ``name = { kind = ..., options }`` (``kind``
defaults to the name). The kinds, their options and their outputs (SI):

================= ========================= ==============================================
kind               options                   outputs
================= ========================= ==============================================
free_stroke        voltage                   NAME: apical displacement at the voltage [m]
voltage_at_stroke  stroke                    NAME: voltage that moves the apex by the stroke,
                                             on the stable branch from rest [V];
                                             NAME_largest_stroke: the largest stroke it
                                             reaches where it falls short [m] (NaN where
                                             the stroke is reached)
max_voltage        (none)                    NAME: highest voltage of the stable branch
                                             from rest [V], NAME_stroke: free stroke
                                             there [m], NAME_snap_through: 1 if the
                                             branch ends in a snap-through (the
                                             voltage turns back), 0 if it ends with
                                             the voltage still rising [-]
blocking_force     voltage | stroke          NAME: force on the punch held at the free-stroke
                                             position (or at ``stroke``: the holding force
                                             there), voltage off [N]
work               voltage                   NAME: free stroke x blocking force / 2 [J]
                                             (the area under a linear force-stroke line)
rest_pressure      (none)                    NAME: fluid pressure at rest [Pa]
overhang           voltage | stroke          NAME: 1 where a membrane reaches outside its
                                             ring at rest or in the state (default: rest
                                             only), else 0 [-]
peak_true_field    voltage | stroke          NAME: highest true field in the active
                   (default: the fold)       membrane [V/m]
field_margin       voltage | stroke,         NAME: breakdown field / peak true field [-]
                   breakdown_field
min_tension        voltage | stroke (def. 0) NAME: least principal nominal stress / mu [-]
max_stretch        voltage | stroke (def. 0) NAME: largest principal stretch [-]
min_stiffness      voltage | stroke (def. 0) NAME: least ds1/dl1 / mu [-] (electromechanical
                                             instability at 0)
objective          objective, voltage |      the optimiser's objective and constraint
                   stroke, ...               violation (see :mod:`hcde.surveys.optimize`)
================= ========================= ==============================================

A state metric given a ``stroke`` is taken at the state of the stable branch from rest
whose apical displacement is the stroke, at the voltage that reaches it
(:func:`hcde.actuator.strokes.stable_stroke_state`). Under voltage control a stroke past
the maximum voltage is not reached (the actuator snaps through first, though ``hcde solve
--stroke`` gives the unstable state there): such a design is infeasible, its largest
stroke the one at its maximum voltage.

A point of a survey is evaluated by :func:`evaluate_point`: it never raises.
A metric that cannot be had leaves NaN in its outputs and the point's status says
which metric and why; the others keep their values. The status tells three outcomes
apart (:func:`outcome`): ``"ok"``; ``"infeasible: METRIC: ..."`` where the design itself
cannot do what the metric asks (no rest state holds its fluid, its branch does not reach
the stroke, the voltage lies above its maximum: :data:`INFEASIBLE`), with the reason and,
for a stroke, the largest stroke it reaches; and ``"METRIC: Error: ..."`` where the
computation failed.

The free state at a voltage is found by natural continuation in the squared
field from the rest state (a few Newton solves, checked for stability and
monotone stroke), falling back to the core's traced voltage branch
(:meth:`hcde.actuator.Actuator.solve_voltage`) whenever that check fails; so
a voltage above the maximum raises :class:`~hcde.errors.FoldPassed` as in
the core.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hcde.actuator import Actuator
from hcde.actuator.problems import punch_problem
from hcde.actuator.ramps import ramp_voltage
from hcde.actuator.strokes import march_punch, stable_stroke_state
from hcde.errors import ConfigError, FoldPassed, HCDEError, Infeasible, NoEquilibrium
from hcde.io.config import KEY_KINDS
from hcde.membrane.model import DEFAULT_STEPS
from hcde.membrane.outputs import OUT
from hcde.solvers.march import STOPPED, march
from hcde.units import parse_quantity

#: option -> unit kind of the metric options
OPTION_KINDS = {
    "voltage": "voltage",
    "max_voltage": "voltage",
    "stroke": "length",
    "breakdown_field": "field",
    "fold_margin": "dimensionless",
}
#: objectives the optimiser knows, with their SI unit
OBJECTIVES = {"free_stroke": "m", "blocking_force": "N", "work": "J", "holding_force": "N"}
#: the errors that say a design cannot do what a metric asks (an answer, not a failure)
INFEASIBLE = (Infeasible, FoldPassed)
#: the outcomes of a point, as the survey's summary counts them
OUTCOMES = ("ok", "infeasible", "failed")
#: the prefix of an infeasible point's status
INFEASIBLE_PREFIX = "infeasible: "


def outcome(status: str) -> str:
    """"ok", "infeasible" or "failed" of a point's status (see the module docstring)."""
    if status == "ok":
        return "ok"
    return "infeasible" if status.startswith(INFEASIBLE_PREFIX) else "failed"


@dataclass(frozen=True)
class MetricSpec:
    """One metric of a survey: output name, kind and options (SI)."""

    name: str
    kind: str
    voltage: float | None = None  #: [V]
    stroke: float | None = None  #: [m]
    breakdown_field: float | None = None  #: [V/m]
    objective: str | None = None  #: for kind "objective"
    fold_margin: float = 0.05  #: for kind "objective": the fold must exceed (1 + margin) V
    stable: bool = True  #: for kind "objective": require stable states
    max_voltage: float | None = None  #: for kind "objective" at a stroke: the supply [V]
    overhang: bool = False  #: for kind "objective": allow a membrane outside its ring

    def identity(self) -> list:
        out = [self.name, self.kind, _r(self.voltage), _r(self.stroke), _r(self.breakdown_field),
               self.objective, _r(self.fold_margin), self.stable]
        if self.max_voltage is not None or self.overhang:
            out += [_r(self.max_voltage), self.overhang]
        return out

    def outputs(self) -> dict[str, tuple[str, str]]:
        """Output variable name -> (SI unit, description)."""
        return KINDS[self.kind].outputs(self)

    def describe(self) -> dict:
        """Options as netCDF-friendly attributes (SI numbers, strings)."""
        out = {"metric_kind": self.kind}
        for key in ("voltage", "stroke", "breakdown_field"):
            v = getattr(self, key)
            if v is not None:
                out[key] = float(v)
        if self.kind == "objective":
            out.update(objective=self.objective, fold_margin=float(self.fold_margin),
                       stable=int(self.stable), overhang=int(self.overhang))
            if self.max_voltage is not None:
                out["max_voltage"] = float(self.max_voltage)
        return out


def _r(v):
    return None if v is None else repr(float(v))


@dataclass(frozen=True)
class _Kind:
    options: tuple[str, ...]  #: allowed option keys (besides "kind")
    required: tuple[str, ...]
    compute: object  #: (Evaluator, MetricSpec) -> dict of outputs
    outputs: object  #: MetricSpec -> {name: (unit, description)}


# --- one design ------------------------------------------------------------------------------


class Evaluator:
    """One actuator and the states the metrics share (each computed once, failures too)."""

    def __init__(self, design, *, steps: int | None = None):
        self.design = design
        self.act = Actuator(design, steps=steps or DEFAULT_STEPS)
        self._cache: dict = {}

    def _cached(self, key, fn):
        if key not in self._cache:
            try:
                self._cache[key] = (True, fn())
            except Exception as exc:  # noqa: BLE001 - replayed to every metric that needs it
                self._cache[key] = (False, exc)
        ok, value = self._cache[key]
        if not ok:
            raise value
        return value

    def rest(self):
        return self._cached("rest", self.act.rest)

    def fold(self):
        def compute():
            self.rest()
            fold = self.act.max_voltage()
            if fold is None:
                branch = self.act.voltage_branch()
                raise NoEquilibrium(
                    "the voltage branch from rest has no maximum voltage: it ends first "
                    f"({branch.end_message})"
                )
            return fold

        return self._cached("fold", compute)

    def free(self, voltage: float):
        """Free state (no punch) at ``voltage`` [V] on the stable branch from rest."""
        if voltage == 0.0:
            return self.rest()
        self.rest()
        return self._cached(("free", float(voltage)), lambda: free_state(self.act, voltage))

    def free_stroke(self, voltage: float) -> float:
        return self.free(voltage).apical_displacement

    def at_stroke(self, stroke: float):
        """The state of the stable branch from rest at apical displacement ``stroke`` [m],
        the voltage that reaches it under voltage control
        (:func:`hcde.actuator.strokes.stable_stroke_state`;
        :class:`~hcde.errors.StrokeNotReached` where the branch reaches its maximum
        voltage, or its end, first)."""
        self.rest()
        d = stroke / self.design.top.length_unit
        return self._cached(("stroke", float(stroke)),
                            lambda: stable_stroke_state(self.act, d))

    def blocked(self, stroke: float):
        """Punch held ``stroke`` [m] below the rest apex height, voltage off."""
        self.rest()
        return self._cached(("blocked", float(stroke)), lambda: blocked_state(self.act, stroke))

    def blocking_force(self, voltage: float | None = None, stroke: float | None = None):
        """(force [N], blocked state) at the free-stroke position of ``voltage`` or at ``stroke``."""
        if stroke is None:
            stroke = self.free_stroke(voltage)
        if stroke <= 0.0:
            return 0.0, self.rest()
        state = self.blocked(stroke)
        return state.force, state


def free_state(act, voltage: float, *, steps: int = 1, max_halvings: int = 3):
    """Free state at ``voltage`` [V]: the actuator's quick ramp from rest
    (:func:`hcde.actuator.ramps.ramp_voltage`), else its traced branch
    (:meth:`Actuator.solve_voltage`, which raises
    :class:`~hcde.errors.FoldPassed` above the maximum voltage)."""
    e2 = act.e2_of(voltage)
    state = ramp_voltage(act, e2, steps=steps, max_halvings=max_halvings) if e2 > 0 else None
    return state if state is not None else act.solve_voltage(e2)


def blocked_state(act, stroke: float, *, first: float = 0.05, step: float = 0.1):
    """Punch held ``stroke`` [m] below the rest apex height, voltage off (the blocking state).

    The quick march of the actuator from first contact in the punch displacement
    (:func:`hcde.actuator.strokes.march_punch`) where it vouches for its state; else a
    coarse continuation in the contact radius B (from ``first``, in steps of ``step``,
    / A) brackets the punch height, and the state is solved by the core
    (:meth:`Actuator.solve_punch` from the interpolated guess). Where the bracket is not
    found, the core's own punch path is used (:meth:`Actuator.solve` with
    ``punch_displacement``).
    """
    h0 = act.rest().normalized("top_apex_height")
    d = stroke / act.design.top.length_unit
    if 0.0 < d < h0:
        state = march_punch(act, d)
        if state is not None:
            return state
    try:
        guess = _punch_bracket(act, stroke, first, step)
    except (HCDEError, ArithmeticError, np.linalg.LinAlgError):
        guess = None
    if guess is not None:
        h0 = act.rest().normalized("top_apex_height")
        height = h0 - stroke / act.design.top.length_unit
        try:
            return act.solve_punch(0.0, height=height, guess=guess)
        except HCDEError:
            pass
    return act.solve(punch_displacement=stroke)


def _punch_bracket(act, stroke, first, step):
    """(st, p, B, sb) interpolated where the punch face reaches its height, or None."""
    rest = act.rest()
    h0 = rest.normalized("top_apex_height")
    target = h0 - stroke / act.design.top.length_unit
    if not 0.0 < target < h0:
        return None

    def solve(B, guess):
        prob = punch_problem(act.pair, act.total_volume, 0.0, B=B)
        res = prob.solve(guess)
        ev = prob.evaluate(res.x) if res.converged else None
        if ev is None or ev.status != 0 or float(np.max(np.abs(ev.F))) > 1e-9:
            return None
        return res.x, -float(ev.top_out[OUT.z_end])

    heights = [h0]  # of the accepted states, in order

    def descends(B, sol, guess):
        # the face goes down as the contact grows; a state above the last is another branch
        if sol[1] >= heights[-1]:
            return False
        heights.append(sol[1])
        return True

    run = march(solve, [rest.top_stretch, rest.pressure_n, rest.bottom_stretch], 0.0, 0.98,
                step=first, grow=2.0, max_step=step, max_halvings=3, accept=descends,
                stop=lambda B, sol: sol[1] <= target, solution=lambda sol: sol[0])
    if run.status != STOPPED:
        return None
    (Ba, xa), (Bb, xb) = run.points[-2], run.points[-1]
    ha, hb = heights[-2], heights[-1]
    t = (ha - target) / (ha - hb)
    x = xa + t * (xb - xa)
    return np.array([x[0], x[1], Ba + t * (Bb - Ba), x[2]])


# --- the kinds -------------------------------------------------------------------------------


def _free_stroke(ev: Evaluator, m: MetricSpec):
    return {m.name: ev.free_stroke(m.voltage)}


def _max_voltage(ev: Evaluator, m: MetricSpec):
    fold = ev.fold()
    # the core's Fold.kind: "max_voltage" is a snap-through (the voltage turns back);
    # "branch_end" / "trace_end": the voltage still rises where the stable branch ends
    return {m.name: fold.state.voltage, m.name + "_stroke": fold.state.apical_displacement,
            m.name + "_snap_through": 1.0 if fold.kind == "max_voltage" else 0.0}


def _blocking_force(ev: Evaluator, m: MetricSpec):
    return {m.name: ev.blocking_force(m.voltage, m.stroke)[0]}


def _work(ev: Evaluator, m: MetricSpec):
    stroke = ev.free_stroke(m.voltage)
    return {m.name: 0.5 * stroke * ev.blocking_force(stroke=stroke)[0]}


def _rest_pressure(ev: Evaluator, m: MetricSpec):
    return {m.name: ev.rest().pressure}


def _voltage_at_stroke(ev: Evaluator, m: MetricSpec):
    return {m.name: ev.at_stroke(m.stroke).voltage, m.name + "_largest_stroke": math.nan}


def _overhang(ev: Evaluator, m: MetricSpec):
    states = [ev.rest()]
    if m.voltage is not None or m.stroke is not None:
        states.append(_state_at(ev, m, "rest"))
    return {m.name: 1.0 if any(s.overhang for s in states) else 0.0}


def _state_at(ev: Evaluator, m: MetricSpec, default: str):
    if m.stroke is not None:
        return ev.at_stroke(m.stroke)
    if m.voltage is None:
        return ev.fold().state if default == "fold" else ev.rest()
    return ev.free(m.voltage)


def _peak_true_field(ev: Evaluator, m: MetricSpec):
    return {m.name: _state_at(ev, m, "fold").max_true_field}


def _field_margin(ev: Evaluator, m: MetricSpec):
    return {m.name: m.breakdown_field / _state_at(ev, m, "fold").max_true_field}


def _min_tension(ev: Evaluator, m: MetricSpec):
    margins = _state_at(ev, m, "rest").margins
    return {m.name: min(margins["min_s1"], margins["min_s2"])}


def _max_stretch(ev: Evaluator, m: MetricSpec):
    return {m.name: _state_at(ev, m, "rest").margins["max_stretch"]}


def _min_stiffness(ev: Evaluator, m: MetricSpec):
    return {m.name: _state_at(ev, m, "rest").margins["min_ds1_dl1"]}


#: the constraints of an objective at a stroke, each <= 0 where it holds (outputs
#: NAME_constraint_KEY): what each bounds
STROKE_CONSTRAINTS = {
    "fold": "the maximum voltage is at least (1 + fold_margin) x the voltage at the stroke, "
            "which the stable branch reaches",
    "supply": "the voltage at the stroke is at most max_voltage",
    "field": "the peak true field at the stroke is at most breakdown_field",
    "overhang": "no membrane reaches outside its ring, at rest or at the stroke",
    "stable": "the state at the stroke and the held punch are stable",
}


def overhang_violation(states) -> float:
    """(slope at the clamp - 90 deg) / 90 deg, the largest over the states' membranes: > 0
    exactly where a membrane overhangs its ring (:func:`hcde.results.overhanging`), and
    smooth in the design, so that an optimiser can follow it."""
    return max((float(out[OUT.theta_end]) - 0.5 * math.pi) / (0.5 * math.pi)
               for s in states for out in (s.top_out, s.bottom_out))


def _objective(ev: Evaluator, m: MetricSpec):
    """Objective at the operating voltage and the largest constraint violation (<= 0: feasible).

    Constraints: the maximum voltage is at least (1 + fold_margin) times the
    operating voltage (violation 1 - V_max / ((1 + margin) V)); the peak true
    field stays below ``breakdown_field`` (violation E / E_b - 1); with
    ``stable``, the free and the blocked states are stable (violation 1 if not);
    without ``overhang``, no membrane reaches outside its ring at rest or at the
    operating voltage (:func:`overhang_violation`). At a ``stroke`` see
    :func:`_objective_at_stroke`.
    """
    if m.stroke is not None:
        return _objective_at_stroke(ev, m)
    name, v_op = m.name, m.voltage
    out = {name: math.nan, name + "_violation": math.nan, name + "_peak_true_field": math.nan}
    violations = []
    v_check = (1.0 + m.fold_margin) * v_op
    try:
        ev.free(v_check)
        violations.append(-m.fold_margin / (1.0 + m.fold_margin))  # a lower bound, < 0
    except FoldPassed as exc:
        if exc.limit is None:
            raise
        violations.append(1.0 - exc.limit / v_check)
    try:
        free = ev.free(v_op)
    except FoldPassed:
        out[name + "_violation"] = max(violations)
        return out  # no state at the operating voltage: infeasible, no objective
    peak = free.max_true_field
    out[name + "_peak_true_field"] = peak
    if m.breakdown_field is not None:
        violations.append(peak / m.breakdown_field - 1.0)
    if not m.overhang:
        violations.append(overhang_violation((ev.rest(), free)))
    stable = bool(free.stable)
    stroke = free.apical_displacement
    if m.objective == "free_stroke":
        value = stroke
    else:
        force, blocked = ev.blocking_force(stroke=stroke)
        stable = stable and (blocked.stable is not False)
        value = force if m.objective == "blocking_force" else 0.5 * stroke * force
    if m.stable and not stable:
        violations.append(1.0)
    out[name] = value
    out[name + "_violation"] = max(violations)
    return out


def _objective_at_stroke(ev: Evaluator, m: MetricSpec):
    """The holding force at the stroke and the constraints at the voltage that reaches it.

    The objective is the force on the punch held at the stroke, voltage off (the holding
    force). Each constraint of :data:`STROKE_CONSTRAINTS` is a number <= 0 where it holds,
    continuous across its boundary: ``fold`` is 1 - V_max / ((1 + margin) V_s) where the
    stroke lies on the stable branch (d <= d_max at the maximum voltage), and
    margin / (1 + margin) + (d - d_max) / d beyond (the two agree at d = d_max), so that
    a design which cannot reach the stroke still says how far it falls short.
    """
    name, d = m.name, m.stroke
    out = {key: math.nan for key in _objective_outputs(m)}
    cons = {}
    fold = ev.fold()
    v_max, d_max = fold.state.voltage, fold.state.apical_displacement
    margin = m.fold_margin / (1.0 + m.fold_margin)
    force, blocked = ev.blocking_force(stroke=d)
    out[name] = force
    states = [ev.rest(), blocked]
    stable = blocked.stable is not False
    if d > d_max:
        cons["fold"] = margin + (d - d_max) / d
    else:
        state = ev.at_stroke(d)
        states.append(state)
        v_s = state.voltage
        out[name + "_voltage"] = v_s
        out[name + "_peak_true_field"] = state.max_true_field
        cons["fold"] = 1.0 - v_max / ((1.0 + m.fold_margin) * v_s)
        if m.max_voltage is not None:
            cons["supply"] = v_s / m.max_voltage - 1.0
        if m.breakdown_field is not None:
            cons["field"] = state.max_true_field / m.breakdown_field - 1.0
        stable = stable and state.verdict == "ok"
    if not m.overhang:
        cons["overhang"] = overhang_violation(states)
    if m.stable:
        cons["stable"] = -1.0 if stable else 1.0
    for key, value in cons.items():
        out[f"{name}_constraint_{key}"] = value
    out[name + "_violation"] = max(cons.values())
    return out


def _objective_outputs(m: MetricSpec) -> dict:
    """The outputs of an objective metric: name -> (unit, description)."""
    unit = OBJECTIVES.get(m.objective, "1")
    if m.stroke is None:
        return {m.name: (unit, f"objective {m.objective} at {m.voltage:g} V"),
                m.name + "_violation": ("1", "largest constraint violation (<= 0: feasible)"),
                m.name + "_peak_true_field": ("V/m", f"peak true field at {m.voltage:g} V")}
    at = f"at the voltage that reaches the stroke {m.stroke:g} m"
    out = {m.name: (unit, f"holding force: the punch held at the stroke {m.stroke:g} m, "
                          "voltage off"),
           m.name + "_violation": ("1", "largest constraint violation (<= 0: feasible)"),
           m.name + "_voltage": ("V", f"voltage that reaches the stroke {m.stroke:g} m"),
           m.name + "_peak_true_field": ("V/m", f"peak true field {at}")}
    for key in stroke_constraints(m):
        out[f"{m.name}_constraint_{key}"] = ("1", STROKE_CONSTRAINTS[key] + " (<= 0: holds)")
    return out


def stroke_constraints(m: MetricSpec) -> tuple[str, ...]:
    """The keys of :data:`STROKE_CONSTRAINTS` that an objective at a stroke applies."""
    return tuple(key for key, on in (
        ("fold", True), ("supply", m.max_voltage is not None),
        ("field", m.breakdown_field is not None), ("overhang", not m.overhang),
        ("stable", m.stable)) if on)


def _one(unit, text):
    return lambda m: {m.name: (unit, text(m))}


def _at(m: MetricSpec, default="rest") -> str:
    if m.stroke is not None:
        return f"at the voltage that reaches the stroke {m.stroke:g} m"
    return f"at {m.voltage:g} V" if m.voltage is not None else (
        "at the maximum voltage" if default == "fold" else "at rest")


KINDS: dict[str, _Kind] = {
    "free_stroke": _Kind(("voltage",), ("voltage",), _free_stroke,
                         _one("m", lambda m: f"free stroke (apical displacement) {_at(m)}")),
    "voltage_at_stroke": _Kind(("stroke",), ("stroke",), _voltage_at_stroke, lambda m: {
        m.name: ("V", f"voltage that reaches the stroke {m.stroke:g} m on the stable branch "
                      "from rest"),
        m.name + "_largest_stroke": ("m", "largest stroke of the stable branch from rest "
                                     "where it falls short of the target (NaN where it "
                                     "reaches it)")}),
    "overhang": _Kind(("voltage", "stroke"), (), _overhang, _one("1", lambda m: (
        "1 where a membrane reaches outside its ring at rest" + (
            "" if m.voltage is None and m.stroke is None else " or " + _at(m))))),
    "max_voltage": _Kind((), (), _max_voltage, lambda m: {
        m.name: ("V", "highest voltage of the stable branch from rest (see NAME_snap_through)"),
        m.name + "_stroke": ("m", "free stroke at the maximum voltage"),
        m.name + "_snap_through": ("1", "1: the branch ends in a snap-through (the voltage "
                                   "turns back); 0: it ends with the voltage still rising "
                                   "(branch or trace end)")}),
    "blocking_force": _Kind(("voltage", "stroke"), (), _blocking_force, _one("N", lambda m: (
        "blocking force, voltage off, punch at the free-stroke position " + _at(m)
        if m.voltage is not None else f"blocking force, voltage off, punch at {m.stroke:g} m"))),
    "work": _Kind(("voltage",), ("voltage",), _work,
                  _one("J", lambda m: f"free stroke x blocking force / 2 {_at(m)}")),
    "rest_pressure": _Kind((), (), _rest_pressure, _one("Pa", lambda m: "fluid pressure at rest")),
    "peak_true_field": _Kind(("voltage", "stroke"), (), _peak_true_field, _one("V/m", lambda m: (
        "peak true field in the active membrane " + _at(m, "fold")))),
    "field_margin": _Kind(("voltage", "stroke", "breakdown_field"), ("breakdown_field",),
                          _field_margin,
                          _one("1", lambda m: "breakdown field / peak true field " +
                               _at(m, "fold"))),
    "min_tension": _Kind(("voltage", "stroke"), (), _min_tension, _one("1", lambda m: (
        "least principal nominal stress / shear modulus " + _at(m)))),
    "max_stretch": _Kind(("voltage", "stroke"), (), _max_stretch,
                         _one("1", lambda m: "largest principal stretch " + _at(m))),
    "min_stiffness": _Kind(("voltage", "stroke"), (), _min_stiffness,
                           _one("1", lambda m: "least ds1/dl1 / shear modulus " + _at(m))),
    "objective": _Kind(("objective", "voltage", "stroke", "breakdown_field", "fold_margin",
                        "stable", "max_voltage", "overhang"),
                       ("objective",), _objective, _objective_outputs),
}


# --- parsing ---------------------------------------------------------------------------------


def parse_metrics(table: Mapping) -> tuple[MetricSpec, ...]:
    """The [metrics] table -> specs, in file order; errors name the metric and option."""
    specs = [parse_metric(name, options) for name, options in table.items()]
    names: dict[str, str] = {}
    reserved = reserved_names()
    for spec in specs:
        for out in spec.outputs():
            if out in reserved:
                raise ConfigError(f"[metrics] {spec.name}: output {out!r} is reserved (a "
                                  "variable of the results or a design key); rename the metric")
            if out in names:
                raise ConfigError(f"[metrics] {spec.name}: output {out!r} clashes with metric "
                                  f"{names[out]!r}; rename one")
            names[out] = spec.name
    return tuple(specs)


def reserved_names() -> frozenset[str]:
    """Names no metric output may take: result variables and design keys (parameters)."""

    return frozenset(("status", "point", "_row", "material", *KEY_KINDS))


def parse_metric(name: str, options) -> MetricSpec:
    where = f"[metrics] {name}"
    if not isinstance(options, Mapping):
        raise ConfigError(f"{where}: must be a table such as {{ voltage = \"3 kV\" }} (or {{}}), "
                          f"got {options!r}")
    if not name.isidentifier():
        raise ConfigError(f"{where}: a metric name must be a plain identifier (letters, digits, _)")
    kind = options.get("kind", name)
    if not isinstance(kind, str):
        raise ConfigError(f"{where} kind: must be a string such as \"free_stroke\", got {kind!r}")
    if kind not in KINDS:
        raise ConfigError(f"{where}: unknown metric kind {kind!r}; allowed: {', '.join(KINDS)} "
                          "(or name = { kind = ..., ... })")
    spec = KINDS[kind]
    values: dict = {}
    for key, raw in options.items():
        if key == "kind":
            continue
        if key not in spec.options:
            allowed = ", ".join(spec.options) or "none"
            raise ConfigError(f"{where} {key}: unknown option of {kind}; allowed: {allowed}")
        if key == "objective":
            if not isinstance(raw, str) or raw not in OBJECTIVES:
                raise ConfigError(f"{where} objective: must be one of {', '.join(OBJECTIVES)}; "
                                  f"got {raw!r}")
            values[key] = raw
        elif key in ("stable", "overhang"):
            if not isinstance(raw, bool):
                raise ConfigError(f"{where} {key}: must be true or false, got {raw!r}")
            values[key] = raw
        else:
            values[key] = parse_quantity(raw, OPTION_KINDS[key], f"{where} {key}")
    for key in spec.required:
        if key not in values:
            raise ConfigError(f"{where}: {kind} needs {key!r}")
    if kind == "blocking_force" and ("voltage" in values) == ("stroke" in values):
        raise ConfigError(f"{where}: blocking_force needs exactly one of voltage or stroke")
    if kind == "objective" and ("voltage" in values) == ("stroke" in values):
        raise ConfigError(f"{where}: objective needs exactly one of voltage or stroke")
    if "voltage" in values and "stroke" in values:
        raise ConfigError(f"{where}: give voltage or stroke, not both (a state at a stroke is "
                          "taken at the voltage that reaches it)")
    for key in ("voltage", "stroke", "breakdown_field", "max_voltage"):
        if key in values and not values[key] > 0:
            raise ConfigError(f"{where} {key}: must be > 0, got {options[key]!r}")
    if values.get("fold_margin", 0.0) < 0:
        raise ConfigError(f"{where} fold_margin: must be >= 0")
    return MetricSpec(name=name, kind=kind, **values)


def output_names(metrics) -> dict[str, tuple[str, str, MetricSpec]]:
    """Every output of a metric list: name -> (unit, description, spec), in order."""
    out = {}
    for m in metrics:
        for key, (unit, text) in m.outputs().items():
            out[key] = (unit, text, m)
    return out


# --- points ----------------------------------------------------------------------------------


def reason(exc: BaseException) -> str:
    """One-line ASCII reason of a failure: ``"FoldPassed: voltage ... above ..."``."""
    text = " ".join(str(exc).split())
    text = text.encode("ascii", "replace").decode("ascii")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def evaluate_design(design, metrics, *, steps: int | None = None) -> tuple[dict, str]:
    """The metrics of one design, in SI, and its status; never raises for a failure of the physics.

    Parameters
    ----------
    design : ActuatorDesign
        The design.
    metrics : sequence of MetricSpec
        The metrics to compute.
    steps : int, optional
        RK4 steps per membrane (None: the core's default).

    Returns
    -------
    outputs : dict
        Each output of the metrics (SI; NaN where a metric could not be had).
    status : str
        "ok"; ``"METRIC: Error: message"`` for the first metric that failed
        (``"rest: ..."`` when there is not even a rest state); or, where no metric
        failed but the design cannot do what one asks (:data:`INFEASIBLE`),
        ``"infeasible: METRIC: Error: message"`` (:func:`outcome`).
    """
    values = {key: math.nan for key in output_names(metrics)}
    failures, infeasible = [], []
    try:
        ev = Evaluator(design, steps=steps)
        ev.rest()
    except INFEASIBLE as exc:
        return values, f"{INFEASIBLE_PREFIX}rest: {reason(exc)}"
    except Exception as exc:  # noqa: BLE001 - one bad design never stops a survey
        return values, f"rest: {reason(exc)}"
    for m in metrics:
        try:
            result = KINDS[m.kind].compute(ev, m)
        except INFEASIBLE as exc:
            infeasible.append(f"{m.name}: {reason(exc)}")
            largest = getattr(exc, "largest_stroke", None)
            if m.kind == "voltage_at_stroke" and largest is not None:
                values[m.name + "_largest_stroke"] = float(largest)
            continue
        except Exception as exc:  # noqa: BLE001
            failures.append(f"{m.name}: {reason(exc)}")
            continue
        for key, value in result.items():
            values[key] = _as_float(value)
    # a failure of the computation says more than an answer about the design
    listed, prefix = (failures, "") if failures else (infeasible, INFEASIBLE_PREFIX)
    if not listed:
        return values, "ok"
    more = f" (and {len(listed) - 1} more)" if len(listed) > 1 else ""
    return values, prefix + listed[0] + more


def _as_float(value) -> float:
    if isinstance(value, numbers.Real):
        return float(value)
    raise TypeError(f"a metric returned {type(value).__name__}, not a number")


def evaluate_point(survey, values: Mapping) -> tuple[dict, str]:
    """(outputs, status) of the survey's base design with one point's parameter ``values``."""
    try:
        design = survey.design_at(values)
    except Exception as exc:  # noqa: BLE001
        return {key: math.nan for key in output_names(survey.metrics)}, f"design: {reason(exc)}"
    return evaluate_design(design, survey.metrics, steps=survey.steps)
