"""The optimiser's problem: objective, constraints and settings of a survey's ``[optimize]``.

Parsed and checked here, below the optimiser and the survey engine, so that a
survey file can be checked without importing either.
"""

from __future__ import annotations

from dataclasses import dataclass

from hcde import limits
from hcde.errors import ConfigError
from hcde.surveys.metrics import OBJECTIVES, MetricSpec
from hcde.units import as_si, quoted

OPTIMIZE_KEYS = ("objective", "voltage", "stroke", "max_voltage", "breakdown_field",
                 "fold_margin", "stable", "overhang", "parameters", "starts", "maxiter", "method",
                 "xatol", "pareto")
#: the optimisers: a penalty (nelder-mead), or scipy's constrained methods (the others; with a
#: stroke their constraints are the metric's constraint values, NonlinearConstraint for
#: differential evolution)
METHODS = ("nelder-mead", "differential-evolution", "slsqp", "trust-constr")
#: the objectives taken at the target stroke (the punch held there, voltage off)
STROKE_OBJECTIVES = ("holding_force", "blocking_force")
METRIC_NAME = "objective"


@dataclass(frozen=True)
class Problem:
    """Objective, constraints and optimiser settings (SI).

    Usually read from a survey's ``[optimize]`` table by :func:`problem_from_survey`
    (see :mod:`hcde.surveys.optimize` for what each entry means).

    Parameters
    ----------
    objective : str, default "free_stroke"
        "free_stroke" [m], "blocking_force" [N] or "work" [J], at the operating
        voltage; or "holding_force" [N], the punch held at ``stroke`` with the voltage
        off; maximised.
    voltage : float, default 0.0
        Operating voltage [V] (0 with a stroke: the voltage is the one that reaches it).
    max_voltage : float, optional
        Voltage limit of the supply [V] (with a stroke: on the voltage that reaches it).
    breakdown_field : float, optional
        The peak true field at the operating voltage (or at the stroke) must stay
        below it [V/m].
    fold_margin : float, default 0.05
        The maximum voltage must be at least (1 + fold_margin) x the operating
        voltage (or the voltage that reaches the stroke) [-].
    stable : bool, default True
        The free state (and, for force and work, the blocked state) must be stable.
    parameters : tuple of str, default ()
        Survey parameters varied by the optimiser (empty: all continuous ones).
    starts : int, default 3
        Number of best feasible survey points the optimiser starts from.
    maxiter : int, default 200
        Evaluations per start at most.
    method : str, default "nelder-mead"
        "nelder-mead" or "differential-evolution"; at a stroke also "slsqp" (the default
        there) or "trust-constr", which follow the constraint values.
    xatol : float, default 1e-3
        Tolerance of Nelder-Mead in the unit box [-].
    stroke : float, optional
        The free stroke the design must reach [m] (with "holding_force").
    overhang : bool, default False
        Allow a membrane to reach outside its ring (at rest or in the operating state).
    pareto : int, default 0
        Supply levels at which the front of holding force against the voltage needed
        is refined by the constrained optimiser (0: the front of the designs met).
    """

    objective: str = "free_stroke"
    voltage: float = 0.0  #: operating voltage [V] (0 with a stroke)
    max_voltage: float | None = None  #: supply limit [V]
    breakdown_field: float | None = None  #: [V/m]
    fold_margin: float = 0.05
    stable: bool = True
    parameters: tuple[str, ...] = ()  #: varied parameters (empty: all continuous)
    starts: int = 3
    maxiter: int = 200
    method: str = "nelder-mead"
    xatol: float = 1e-3
    stroke: float | None = None  #: the free stroke the design must reach [m]
    overhang: bool = False  #: allow a membrane outside its ring
    pareto: int = 0  #: supply levels of a refined Pareto front (0: the designs met)

    @property
    def at_stroke(self) -> bool:
        """True for a problem at a target stroke (objective holding_force)."""
        return self.stroke is not None

    def metric(self) -> MetricSpec:
        """The survey metric that scores a design for this problem.

        Returns
        -------
        MetricSpec
            The ``objective`` metric: the objective (SI), its violation (<= 0 where
            every constraint holds) and the peak true field.
        """
        if self.at_stroke:
            return MetricSpec(name=METRIC_NAME, kind="objective", stroke=self.stroke,
                              breakdown_field=self.breakdown_field, objective=self.objective,
                              fold_margin=self.fold_margin, stable=self.stable,
                              max_voltage=self.max_voltage, overhang=self.overhang)
        return MetricSpec(name=METRIC_NAME, kind="objective", voltage=self.voltage,
                          breakdown_field=self.breakdown_field, objective=self.objective,
                          fold_margin=self.fold_margin, stable=self.stable,
                          overhang=self.overhang)

    def describe(self) -> dict:
        """The problem as plain data (SI), with the objective's unit.

        Returns
        -------
        dict
            Every field, plus ``objective_units``.
        """
        return {
            "objective": self.objective, "objective_units": OBJECTIVES[self.objective],
            "voltage": self.voltage, "max_voltage": self.max_voltage,
            "breakdown_field": self.breakdown_field, "fold_margin": self.fold_margin,
            "stable": self.stable, "parameters": list(self.parameters), "starts": self.starts,
            "maxiter": self.maxiter, "method": self.method, "xatol": self.xatol,
            "stroke": self.stroke, "overhang": self.overhang, "pareto": self.pareto,
        }


def problem_from_survey(survey, **overrides) -> Problem:
    """The problem of the survey's ``[optimize]`` table with ``overrides`` (None: not given).

    Overrides take the file's spelling: quantities as text with units
    (``max_voltage="4 kV"``) or SI floats, ``parameters`` as a list of names.
    """
    table = dict(survey.optimize)
    for key in table:
        if key not in OPTIMIZE_KEYS:
            raise ConfigError(f"[optimize] {key}: unknown key; allowed: {', '.join(OPTIMIZE_KEYS)}")
    table.update({k: v for k, v in overrides.items() if v is not None})

    def quantity(key, kind):
        if key not in table:
            return None
        raw = table[key]
        value = as_si(raw, kind, f"[optimize] {key}")  # SI float, "2.5 kV" or a Quantity
        if not value > 0 and kind != "dimensionless":
            raise ConfigError(f"[optimize] {key}: must be > 0, got {raw!r}")
        return value

    stroke = quantity("stroke", "length")
    objective = table.get("objective", "holding_force" if stroke is not None else "free_stroke")
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise ConfigError(f"[optimize] objective: must be one of {', '.join(OBJECTIVES)}; "
                          f"got {objective!r}")
    voltage = quantity("voltage", "voltage")
    limit = quantity("max_voltage", "voltage")
    if objective == "holding_force" and stroke is None:
        raise ConfigError("[optimize] stroke: objective holding_force needs the stroke the "
                          "design must reach, e.g. stroke = \"0.48 mm\"")
    if stroke is not None:
        if objective not in STROKE_OBJECTIVES:
            raise ConfigError(f"[optimize] objective: with a stroke the objective is the "
                              f"holding force ({' or '.join(STROKE_OBJECTIVES)}); got "
                              f"{objective!r}")
        if voltage is not None:
            raise ConfigError("[optimize] voltage: with a stroke the voltage is the one that "
                              "reaches it; give max_voltage (the supply's limit) instead")
        voltage = 0.0
    elif voltage is None and limit is None:
        raise ConfigError("[optimize] voltage: give the operating voltage or max_voltage "
                          "(the supply's limit, then also the operating voltage)")
    elif voltage is None:
        voltage = limit
    if stroke is None and limit is not None and voltage > limit:
        raise ConfigError(f"[optimize] voltage: the operating voltage {quoted(voltage, 'voltage')} "
                          f"exceeds max_voltage {quoted(limit, 'voltage')}")
    breakdown = quantity("breakdown_field", "field")
    margin = quantity("fold_margin", "dimensionless")
    margin = 0.05 if margin is None else margin
    if margin < 0:
        raise ConfigError(f"[optimize] fold_margin: must be >= 0, got {margin!r}")
    flags = {}
    for key, default in (("stable", True), ("overhang", False)):
        flags[key] = table.get(key, default)
        if not isinstance(flags[key], bool):
            raise ConfigError(f"[optimize] {key}: must be true or false, got {flags[key]!r}")
    stable = flags["stable"]
    continuous = [p.name for p in survey.parameters if p.continuous]
    names = table.get("parameters", continuous)
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"[optimize] parameters: must be a list of parameter names, got {names!r}")
    for n in names:
        if n not in continuous:
            raise ConfigError(
                f"[optimize] parameters: {n!r} is not a continuous parameter of the survey "
                f"(those are: {', '.join(continuous) or 'none'})"
            )
    if not names:
        raise ConfigError("[optimize] parameters: the survey has no continuous parameter to vary")
    ints = {}
    for key, default in (("starts", 3), ("maxiter", 200), ("pareto", 0)):
        v = table.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int):  # a count: 3.0 in TOML is a mistake
            raise ConfigError(f"[optimize] {key}: must be {limits.RANGES[key].text()}, got {v!r}")
        ints[key] = limits.check(key, v, f"[optimize] {key}")
    if ints["pareto"] and stroke is None:
        raise ConfigError("[optimize] pareto: the front of holding force against voltage needs "
                          "a stroke")
    method = table.get("method", "slsqp" if stroke is not None else "nelder-mead")
    if not isinstance(method, str) or method not in METHODS:
        raise ConfigError(f"[optimize] method: must be one of {', '.join(METHODS)}; got {method!r}")
    if method in ("slsqp", "trust-constr") and stroke is None:
        raise ConfigError(f"[optimize] method: {method} follows the constraint values of a "
                          "problem at a stroke; without one use nelder-mead or "
                          "differential-evolution")
    xatol = table.get("xatol", 1e-3)
    if isinstance(xatol, bool) or not isinstance(xatol, (int, float)) or not 0 < xatol < 1:
        raise ConfigError(f"[optimize] xatol: must be a number in (0, 1), got {xatol!r}")
    if any(m.name == METRIC_NAME or m.name.startswith(METRIC_NAME + "_") for m in survey.metrics):
        raise ConfigError(f"[metrics] {METRIC_NAME}: this name is taken by hcde optimize; rename "
                          "the metric")
    return Problem(objective=objective, voltage=voltage, max_voltage=limit,
                   breakdown_field=breakdown, fold_margin=float(margin), stable=stable,
                   parameters=tuple(names), starts=ints["starts"], maxiter=ints["maxiter"],
                   method=method, xatol=float(xatol), stroke=stroke,
                   overhang=flags["overhang"], pareto=ints["pareto"])
