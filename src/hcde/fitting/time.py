r"""Viscous branches from time series: least squares on creep and force relaxation.

A time series (:class:`~hcde.io.data.TimeSeriesData`) is measured after a step
applied at t = 0 to an actuator relaxed at rest:

==============  =================================================  =====================
data            model (:class:`~hcde.time.creep.            residual
                ViscoelasticActuator`)
==============  =================================================  =====================
creep           ``creep(voltage, times)``: stroke under the held    s_model(t_i) - s_i [m]
                step voltage
relaxation      ``relax(punch_displacement, times, voltage=V)``:    F_model(t_i) - F_i [N]
                force on the punch pressed at t = 0 and held
==============  =================================================  =====================

What is fitted. The branch moduli G_i [Pa] and relaxation times tau_i [s] of
the branches chosen free (both membranes carry the same branches), optionally
design constants such as the equilibrium shear modulus ``shear_modulus`` (any key
of :func:`hcde.fitting.static.apply_parameters`). The optimiser works in
z = ln(p / p_start) for every parameter p: positivity holds without bounds at
zero, and a relative change is the natural step for quantities that span
decades. The parameters are named ``branch_1.shear_modulus``,
``branch_1.relaxation_time``, ... (in the order of the model's branches) and the
design-file keys; ``branch_i.shear_modulus_normalized`` is G_i / mu.

The model on a grid fixed by the data. An adaptive step size depends on the
parameters, so a model that chooses its steps itself is a staircase at the
scale of its tolerance, which a finite-difference Jacobian amplifies. For creep
the steps are therefore fixed by the data alone (:func:`creep_grid`: every
sample time, ``per_decade`` log-spaced nodes in between and two decades before
the first sample, successive steps growing by at most 2, which keeps variable-step
BDF2 zero-stable), and the model is a smooth function of the parameters.
``hcde.time.creep.ViscoelasticActuator.relax`` has no fixed-output
mode yet: force relaxation uses its adaptive stepper at ``rtol`` (default 1e-6)
and the Jacobian's step (``diff_step``, 1e-3 in ln p) is wide enough that the
staircase does not matter.

Intervals. ``ci95`` comes from the Jacobian J of the weighted residuals in z at
the optimum: covariance s^2 (J^T J)^-1 with s^2 = SS / (n - p), and
p exp(+- t_{0.975, n-p} se_z): an interval in ln p, positive by construction.
``stderr`` is p se_z (the delta method). ``bootstrap=N`` adds percentile
intervals from N refits to case-resampled points, as :func:`hcde.fitting.static.fit` does.

What the data determine (status ``"not_identifiable"``, each reason in
``not_identifiable``):

* a relaxation time shorter than the first sample: the branch has relaxed
  before the data begin, and only adds to the glassy response; longer than the
  last sample: the branch has hardly begun, and the data see G_i / tau_i only;
* a 95 % interval that spans more than a factor :data:`MAX_SPAN` (10): the value
  is not determined in any useful sense;
* a parameter on its bound (tau in [t_first / 1e4, 1e4 t_last], G in
  [1e-4, 1e4] mu), a singular Jacobian, or two parameters correlated beyond 0.9999.

Model failures. A point where the model has no value (a creep that snaps
through before it, a punch that loses contact) gets the weighted residual 1e3
and a flag; if any remain at the optimum the status is ``"model_failed"``.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from hcde import limits
from hcde.design import ActuatorDesign, table1_design
from hcde.errors import ConfigError, HCDEError, NotConverged, SolverError
from hcde.fitting.parameters import parameter_rows
from hcde.fitting.static import apply_parameters, bootstrap_intervals, design_value, jsonable
from hcde.io.config import KEY_KINDS, design_to_dict
from hcde.io.data import TimeSeriesData
from hcde.materials.branches import ViscousBranch
from hcde.materials.viscous_sets import PARAMETER_SETS
from hcde.membrane.model import DEFAULT_STEPS
from hcde.results import Displayed
from hcde.time.creep import ViscoelasticActuator
from hcde.units import SI_UNITS, as_si, quoted

#: the largest ratio hi / lo of a 95 % interval of a meaningful value
MAX_SPAN = 10.0
#: what the residuals of each kind are: (measured column, SI unit)
QUANTITIES = {"creep": ("stroke", "m"), "relaxation": ("force", "N")}
STATUS_MESSAGES = {
    "ok": "converged",
    "not_converged": "least squares stopped before converging",
    "not_identifiable": "the data do not determine every parameter",
    "model_failed": "the model has no value at some data points of the fitted design",
    "no_interval": "no degrees of freedom left for an interval",
}
_FAILED_RESIDUAL = 1e3  #: weighted residual of a point the model cannot give
_MIN_SV_RATIO = 1e-5
_MAX_CORRELATION = 0.9999
_TAU_RANGE = 1e4  #: tau bounded to [t_first / 1e4, 1e4 t_last]
_G_RANGE = 1e4  #: G bounded to [mu / 1e4, 1e4 mu]
_BRANCH_PREFIX = "branch_"


def branch_key(i: int, what: str) -> str:
    """``branch_{i}.{what}``, i from 1: the name of a branch parameter."""
    return f"{_BRANCH_PREFIX}{i}.{what}"


def _is_branch(name: str) -> bool:
    return name.startswith(_BRANCH_PREFIX)


def parameter_kind(name: str) -> str:
    """The unit kind of a parameter name ("pressure", "time", or a design key's)."""
    if _is_branch(name):
        return "time" if name.endswith(".relaxation_time") else "pressure"
    return KEY_KINDS[name.rpartition(".")[2]]


# --- which branches -------------------------------------------------------------------------


def _design_branches(design: ActuatorDesign) -> tuple:
    if design.top.branches != design.bottom.branches:
        raise ConfigError("the design's membranes carry different viscous branches; a time fit "
                          "gives both membranes the same branches (give them as "
                          "[[membrane.branches]])")
    return tuple(design.top.branches)


def spread_branches(n: int, window: tuple[float, float], shear_modulus: float) -> tuple:
    """``n`` starting branches: times log-spaced inside the data's window [s] (at the
    midpoints of n equal log intervals), each of modulus ``shear_modulus`` [Pa]."""
    t0, t1 = window
    if t1 <= t0:
        t1 = 10.0 * t0
    taus = t0 * (t1 / t0) ** ((np.arange(n) + 0.5) / n)
    return tuple(ViscousBranch(float(shear_modulus), float(t)) for t in taus)


def choose_branches(spec, design: ActuatorDesign, data: TimeSeriesData):
    """(branches, free): the model's branches (their starting values) and the 0-based
    indices of those fitted, from ``spec``:

    * an integer N (or ``"N"``): N free branches, starting from the design's own when it
      has N, else :func:`spread_branches` over the data's window with G = mu;
    * ``"NAME"`` or ``"NAME:1,3"``: the branches of parameter set NAME
      (:data:`~hcde.time.PARAMETER_SETS`) or of the ``design``, all free or
      only those listed (1-based; the others held at their values);
    * None: the design's branches, all free.
    """
    if spec is None:
        branches = _design_branches(design)
        if not branches:
            raise ConfigError("the design has no viscous branches: say how many to fit "
                              "(--branches N) or take a parameter set (--branches hossain2012)")
        return branches, tuple(range(len(branches)))
    if isinstance(spec, (int, np.integer)) or (isinstance(spec, str) and spec.strip().isdigit()):
        n = int(spec)
        if not 1 <= n <= 6:
            raise ConfigError(f"--branches: give 1 to 6 branches, got {n}")
        own = _design_branches(design)
        branches = own if len(own) == n else spread_branches(n, data.window,
                                                             design.top.shear_modulus)
        return branches, tuple(range(n))
    name, _, which = str(spec).strip().partition(":")
    name = name.strip().lower()
    if name == "design":
        branches = _design_branches(design)
        if not branches:
            raise ConfigError("--branches design: the design has no viscous branches")
    elif name in PARAMETER_SETS:
        branches = tuple(PARAMETER_SETS[name].branches)
    else:
        raise ConfigError(f"--branches: expected a number of branches, 'design' or a parameter "
                          f"set ({', '.join(sorted(PARAMETER_SETS))}), optionally with ':1,2' "
                          f"for the branches to free; got {spec!r}")
    if not which.strip():
        return branches, tuple(range(len(branches)))
    free = []
    for item in which.split(","):
        item = item.strip()
        if not item.isdigit() or not 1 <= int(item) <= len(branches):
            raise ConfigError(f"--branches {spec}: branch numbers are 1 to {len(branches)}, "
                              f"got {item!r}")
        free.append(int(item) - 1)
    if len(set(free)) != len(free):
        raise ConfigError(f"--branches {spec}: a branch is listed twice")
    return branches, tuple(sorted(free))


# --- the model at the data --------------------------------------------------------------------


def creep_grid(times, *, per_decade: int = 10, lead_decades: float = 2.0) -> np.ndarray:
    """The time nodes [s] a creep model steps through: every time of ``times``, nodes at
    most 1/``per_decade`` decade apart in log t from ``lead_decades`` before the first,
    and no step more than twice the one before (variable-step BDF2 is zero-stable for
    ratios below 1 + sqrt 2). Depends on the times only, not on the parameters."""
    req = np.unique(np.asarray(times, float))
    if req.size == 0 or req[0] <= 0:
        raise ConfigError("creep_grid: times must be > 0")
    limits.check("per_decade", per_decade)
    grow = 10.0 ** (1.0 / per_decade) - 1.0  # the largest step relative to t
    t = float(req[0]) * 10.0 ** (-lead_decades)
    nodes = [t]
    h_prev = t  # the first step, from t = 0
    for target in req:
        while target > t * (1 + 1e-12):
            allowed = min(2.0 * h_prev, grow * t)
            gap = target - t
            if gap <= allowed:
                h = gap
            elif gap <= 2.0 * allowed:
                h = 0.5 * gap  # two equal steps rather than a long and a tiny one
            else:
                h = allowed
            t = target if h == gap else t + h
            nodes.append(t)
            h_prev = h
    return np.array(nodes)


@dataclass(frozen=True)
class TimeLoad:
    """What a time series was measured under (SI).

    kind : str  ``"creep"`` or ``"relaxation"``
    voltage : float  the held voltage [V] (a step at t = 0 for creep)
    punch_displacement : float or None  relaxation: the punch face below the rest apex,
        pressed at t = 0 and held [m]
    """

    kind: str
    voltage: float = 0.0
    punch_displacement: float | None = None

    def __post_init__(self):
        if self.kind not in QUANTITIES:
            raise ConfigError(f"kind must be one of {', '.join(QUANTITIES)}, got {self.kind!r}")
        if not (math.isfinite(self.voltage) and self.voltage >= 0):
            got = (quoted(self.voltage, "voltage") if math.isfinite(self.voltage)
                   else repr(self.voltage))
            raise ConfigError(f"voltage must be >= 0 kV, got {got}")
        if self.kind == "relaxation":
            d = self.punch_displacement
            if d is None or not (math.isfinite(d) and d > 0):
                raise ConfigError("force relaxation data need the held punch displacement "
                                  "(--punch-displacement, > 0)")


def load_of(data: TimeSeriesData, *, voltage=None, punch_displacement=None) -> TimeLoad:
    """The load of ``data``: the voltage from the argument or the file's voltage column
    (they must agree), the punch displacement from the argument."""
    v_file = data.voltage
    if voltage is not None:
        voltage = as_si(voltage, "voltage", "voltage")
        if v_file is not None and not math.isclose(voltage, v_file, rel_tol=1e-9, abs_tol=1e-9):
            raise ConfigError(f"voltage {quoted(voltage, 'voltage')} differs from the voltage "
                              f"column of {data.source} ({quoted(v_file, 'voltage')})")
    else:
        voltage = v_file
    if data.kind == "creep" and voltage is None:
        raise ConfigError(f"{data.source}: creep data need the held step voltage (--voltage, "
                          "or a 'voltage [V]' column)")
    if punch_displacement is not None:
        punch_displacement = as_si(punch_displacement, "length", "punch_displacement")
    if data.kind == "creep" and punch_displacement is not None:
        raise ConfigError("--punch-displacement: applies to force relaxation data, not creep")
    return TimeLoad(data.kind, float(voltage or 0.0), punch_displacement)


def model_values(design: ActuatorDesign, times, load: TimeLoad, *, steps: int = DEFAULT_STEPS,
                 per_decade: int = 10, rtol: float = 1e-6) -> tuple[np.ndarray, list]:
    """The model's stroke [m] (creep) or force [N] (relaxation) at ``times`` [s], and a
    flag per time: ``""``, ``"snap_through"`` (the creep snapped before it), or the failure."""

    times = np.asarray(times, float)
    n = times.size
    try:
        va = ViscoelasticActuator(design, steps=steps)
        if load.kind == "creep":
            grid = creep_grid(times, per_decade=per_decade)
            res = va.creep(load.voltage, grid, fixed_step=math.inf, dense=False, limits=False)
            values = res.apical_displacement[np.searchsorted(grid, times)]
            snapped = res.snap_through_time
        else:
            res = va.relax(load.punch_displacement, times, voltage=load.voltage, rtol=rtol,
                           limits=False)
            values = res.force
            snapped = res.snap_through_time
    except HCDEError as exc:
        flag = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        return np.full(n, math.nan), [flag] * n
    values = np.asarray(values, float)
    bad = ~np.isfinite(values)
    if snapped is not None:
        reason = f"snap_through (at t = {snapped:.4g} s)"
    elif load.kind == "relaxation":
        reason = "no equilibrium of the held punch"
    else:
        reason = "no equilibrium"
    return values, [reason if b else "" for b in bad]


# --- the result -----------------------------------------------------------------------------


@dataclass(frozen=True)
class TimeFitResult(Displayed):
    """A least-squares fit of viscous branches (and design constants) to a time series.

    ``values``, ``ci95``, ``stderr`` are keyed by parameter name (``branch_1.shear_modulus``
    [Pa], ``branch_1.relaxation_time`` [s], design keys in their SI units).
    """

    status: str  #: a key of :data:`STATUS_MESSAGES`
    message: str
    names: tuple[str, ...]
    values: dict  #: fitted value of each parameter [SI]
    ci95: dict  #: (low, high) 95 % interval from the Jacobian in ln p [SI]
    stderr: dict  #: standard error, p times that of ln p [SI]
    initial: dict  #: starting value of each parameter [SI]
    not_identifiable: dict  #: name -> why the data do not determine it
    rms_residual: float  #: RMS of the residuals [m or N]
    sigma: float  #: the scale the residuals were divided by [m or N]
    covariance: np.ndarray = field(repr=False)  #: of ln p, in ``names`` order [-]
    residuals: object = field(repr=False, default=None)  #: pandas DataFrame, one row per point
    design: ActuatorDesign = field(repr=False, default=None)  #: the fitted design
    data: TimeSeriesData = field(repr=False, default=None)
    load: TimeLoad | None = None
    n_points: int = 0
    dof: int = 0
    nfev: int = 0  #: model evaluations (time integrations), the Jacobian's and bootstrap's included
    elapsed: float = 0.0  #: wall time of the fit, bootstrap included [s]
    ci95_bootstrap: dict | None = None
    bootstrap_values: np.ndarray | None = field(repr=False, default=None)  #: N x p [SI]

    @property
    def success(self) -> bool:
        return self.status == "ok"

    @property
    def kind(self) -> str:
        return self.load.kind if self.load is not None else self.data.kind

    def summary_title(self) -> str:
        return f"Fit of a {self.kind} series, {', '.join(self.names)}: {self.status}" + (
            f" ({self.message})" if self.message else "")

    def summary_rows(self) -> list[tuple]:
        rows = parameter_rows(self.names, self.values, self.ci95)
        unit, factor = ("µm", 1e6) if self.kind == "creep" else ("mN", 1e3)
        rows.append(("rms residual", f"{self.rms_residual * factor:.4g}", unit))
        rows.append(("points, degrees of freedom", f"{self.n_points}, {self.dof}", ""))
        return rows

    def normalized(self) -> dict:
        """``branch_i.shear_modulus_normalized``: G_i / mu of the fitted design [-]."""
        mu = self.design.top.shear_modulus
        return {f"{n}_normalized": self.values[n] / mu for n in self.names
                if _is_branch(n) and n.endswith(".shear_modulus")}

    def skipped_rows(self) -> dict:
        skipped = self.data.skipped if self.data is not None else ()
        return {"skipped_rows": len(skipped),
                "skipped": [{"line": int(line), "reason": reason} for line, reason in skipped],
                "skipped_message": self.data.skipped_message() if self.data is not None else ""}

    def summary(self) -> dict:
        """The CLI's JSON (every value SI), in the style of :meth:`FitResult.summary`::

            {"status", "message", "branch_1.shear_modulus": G, "branch_1.shear_modulus_ci95":
             [lo, hi], "branch_1.shear_modulus_normalized": G/mu, ..., "not_identifiable":
             {name: why}, "time_window": [t_first, t_last], "rms_residual": x,
             "skipped_rows": n, "skipped": [...]}
        """
        out: dict = {"status": self.status, "message": self.message, "kind": self.kind}
        norm = self.normalized()
        for name in self.names:
            out[name] = self.values[name]
            out[f"{name}_ci95"] = list(self.ci95[name])
            if self.ci95_bootstrap is not None:
                out[f"{name}_ci95_bootstrap"] = list(self.ci95_bootstrap[name])
            if f"{name}_normalized" in norm:
                out[f"{name}_normalized"] = norm[f"{name}_normalized"]
        out["not_identifiable"] = dict(self.not_identifiable)
        out["time_window"] = list(self.data.window)
        out["rms_residual"] = self.rms_residual
        skipped = self.skipped_rows()
        out["skipped_rows"], out["skipped"] = skipped["skipped_rows"], skipped["skipped"]
        return out

    def to_dict(self) -> dict:
        """Everything, JSON-ready (the design as design-file tables)."""

        cov = np.asarray(self.covariance, float)
        sd = np.sqrt(np.abs(np.diag(cov))) if cov.size else np.zeros(0)
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(sd, sd) if cov.size else cov
        norm = self.normalized()
        params = {}
        for n in self.names:
            params[n] = self.values[n]
            params[f"{n}_ci95"] = list(self.ci95[n])
            params[f"{n}_stderr"] = self.stderr[n]
            params[f"{n}_initial"] = self.initial[n]
            if self.ci95_bootstrap is not None:
                params[f"{n}_ci95_bootstrap"] = list(self.ci95_bootstrap[n])
            if f"{n}_normalized" in norm:
                params[f"{n}_normalized"] = norm[f"{n}_normalized"]
        quantity, unit = QUANTITIES[self.kind]
        load = self.load
        return {
            "status": self.status,
            "message": self.message,
            "data": {"source": self.data.source, "kind": self.kind, "quantity": quantity,
                     "n_points": self.n_points, "time_window": list(self.data.window),
                     "voltage": None if load is None else load.voltage,
                     "punch_displacement": None if load is None else load.punch_displacement,
                     **self.skipped_rows()},
            "parameters": params,
            "units": {n: SI_UNITS[parameter_kind(n)] for n in self.names},
            "not_identifiable": dict(self.not_identifiable),
            "rms_residual": self.rms_residual,
            "rms_unit": unit,
            "sigma": self.sigma,
            "covariance_log": cov.tolist(),
            "correlation": corr.tolist(),
            "dof": self.dof,
            "nfev": self.nfev,
            "elapsed": self.elapsed,
            "bootstrap_samples": (0 if self.bootstrap_values is None
                                  else int(len(self.bootstrap_values))),
            "design": design_to_dict(self.design) if self.design is not None else None,
        }

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text (NaN and inf as null)."""

        return json.dumps(jsonable(self.to_dict()), indent=2, allow_nan=False) + "\n"


# --- the fit ------------------------------------------------------------------------------------


def _design_of(base: ActuatorDesign, branches, values: dict) -> ActuatorDesign:
    """``base`` with the design keys of ``values`` set and the branches, with the branch
    parameters of ``values`` in place of their starting values, on both membranes."""
    elastic = {n: v for n, v in values.items() if not _is_branch(n)}
    d = apply_parameters(base, elastic) if elastic else base
    new = []
    for i, b in enumerate(branches, start=1):
        new.append(ViscousBranch(values.get(branch_key(i, "shear_modulus"), b.shear_modulus),
                                 values.get(branch_key(i, "relaxation_time"), b.relaxation_time)))
    return d.with_membranes(branches=tuple(new))


def _log_bounds(name: str, start: float, window, mu: float) -> tuple[float, float]:
    if _is_branch(name) and name.endswith(".relaxation_time"):
        lo, hi = window[0] / _TAU_RANGE, window[1] * _TAU_RANGE
    elif _is_branch(name):
        lo, hi = mu / _G_RANGE, mu * _G_RANGE
    else:
        lo, hi = start / 1e3, start * 1e3
    lo, hi = min(lo, 0.5 * start), max(hi, 2.0 * start)
    return math.log(lo / start), math.log(hi / start)


def _verdicts(names, values, ci95, z, bounds, window) -> dict:
    """name -> why the data do not determine it (see the module docstring)."""
    out = {}
    t0, t1 = window
    for j, name in enumerate(names):
        lo, hi = ci95[name]
        v = values[name]
        reasons = []
        if _is_branch(name) and name.endswith(".relaxation_time"):
            if v < t0:
                reasons.append(f"{name} = {v:.4g} s is shorter than the first sample "
                               f"({t0:.4g} s): the branch has relaxed before the data begin")
            elif v > t1:
                reasons.append(f"{name} = {v:.4g} s is longer than the last sample "
                               f"({t1:.4g} s): the data see the branch only begin to relax")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo > 0):
            reasons.append(f"the 95 % interval of {name} is not finite")
        elif hi / lo > MAX_SPAN:
            reasons.append(f"the 95 % interval of {name}, [{lo:.4g}, {hi:.4g}] "
                           f"{SI_UNITS[parameter_kind(name)]}, spans a factor {hi / lo:.3g} "
                           f"(> {MAX_SPAN:g})")
        if z[j] <= bounds[0][j] + 1e-6 or z[j] >= bounds[1][j] - 1e-6:
            reasons.append(f"{name} ran to its bound ({v:.4g} {SI_UNITS[parameter_kind(name)]})")
        if reasons:
            out[name] = "; ".join(reasons)
    return out


def time_fit(data: TimeSeriesData, design: ActuatorDesign | None = None, *, branches=None,
             parameters=(), voltage=None, punch_displacement=None, initial: dict | None = None,
             sigma=None, bootstrap: int = 0, seed: int = 0, steps: int = DEFAULT_STEPS,
             per_decade: int = 10, rtol: float = 1e-6, diff_step: float = 1e-3,
             max_nfev: int = 100, throw: bool = True, progress=None) -> TimeFitResult:
    """Fit viscous branches (and design constants) to a creep or relaxation time series.

    data : TimeSeriesData  the measurements (time [s], stroke [m] or force [N])
    design : ActuatorDesign  the known design (default Table 1); its equilibrium modulus
        mu is that of the membranes
    branches : int, str or None  which branches, and which of them are fitted (see
        :func:`choose_branches`): ``2``, ``"hossain2012:1,2"``, ``"design"``
    parameters : sequence of str  design keys also fitted, e.g. ``("shear_modulus",)``
    voltage : float or str  the held voltage [V] (or the file's voltage column)
    punch_displacement : float or str  relaxation data: the held punch [m]
    initial : dict  starting values [SI or text with a unit] by parameter name
    sigma : float  scale of the residuals [m or N] (default: RMS of the data; it does not
        change the estimate)
    bootstrap, seed : int  number of case-resampled refits, and their seed
    steps : int  RK4 steps per membrane
    per_decade : int  creep: model nodes per decade of time (:func:`creep_grid`)
    rtol : float  relaxation: tolerance of the adaptive time stepper
    diff_step : float  the Jacobian's forward-difference step in ln p
    max_nfev : int  function evaluations allowed to the optimiser (scipy's ``max_nfev``: the
        Jacobian's are not counted, ``nfev`` of the result counts all)
    throw : bool  raise on a failed fit (:class:`~hcde.errors.NotConverged`,
        :class:`~hcde.errors.SolverError`) instead of returning the result
    progress : callable(done, total)  after each bootstrap refit
    """
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    # lazy: scipy's submodules cost at import, and only this path needs it
    from scipy.optimize import least_squares

    # lazy: scipy's submodules cost at import, and only this path needs it
    from scipy.special import stdtrit

    started = _time.perf_counter()
    if not isinstance(data, TimeSeriesData):
        raise ConfigError(f"data must be TimeSeriesData (hcde.io.data.read_time_series), got "
                          f"{type(data).__name__}")
    design = design if design is not None else table1_design()
    load = load_of(data, voltage=voltage, punch_displacement=punch_displacement)
    limits.check("bootstrap", bootstrap)
    if isinstance(parameters, str):
        parameters = tuple(p.strip() for p in parameters.split(",") if p.strip())
    model_branches, free = choose_branches(branches, design, data)
    names = tuple(branch_key(i + 1, w) for i in free for w in ("shear_modulus",
                                                               "relaxation_time"))
    names += tuple(parameters)
    if len(set(names)) != len(names):
        raise ConfigError(f"a parameter is named twice in {', '.join(names)}")
    if not names:
        raise ConfigError("nothing to fit: free at least one branch or name a design key")
    start = {}
    for n in names:
        if _is_branch(n):
            i = int(n[len(_BRANCH_PREFIX):].partition(".")[0]) - 1
            b = model_branches[i]
            start[n] = b.shear_modulus if n.endswith(".shear_modulus") else b.relaxation_time
        else:
            start[n] = design_value(design, n)
    for n, v in (initial or {}).items():
        if n not in names:
            raise ConfigError(f"initial value for {n!r}, which is not fitted ({', '.join(names)})")
        start[n] = as_si(v, parameter_kind(n), f"initial {n}")
    for n, v in start.items():
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"{n}: a time fit works in ln p and needs a starting value > 0, "
                              f"got {v!r}")
    p0 = np.array([start[n] for n in names])
    base = _design_of(design, model_branches, {n: v for n, v in start.items()
                                               if not _is_branch(n)})
    mu0 = base.top.shear_modulus
    bounds = np.array([_log_bounds(n, start[n], data.window, mu0) for n in names]).T
    measured = data.values
    n_pts, p = len(measured), len(names)
    if sigma is None:
        rms = float(np.sqrt(np.mean(measured**2)))
        w = rms if rms > 0 else 1.0
    else:
        w = as_si(sigma, "length" if load.kind == "creep" else "force", "sigma")
        if not w > 0:
            raise ConfigError(f"sigma must be > 0, got {sigma!r}")
    cache: dict = {}
    runs = [0]  # model evaluations (the Jacobian's included)

    def predictions(z):
        key = tuple(np.round(z, 14))
        if key not in cache:
            runs[0] += 1
            values = dict(zip(names, p0 * np.exp(z), strict=True))
            try:
                d = _design_of(design, model_branches, values)
            except ConfigError as exc:
                cache[key] = (np.full(n_pts, math.nan), [f"ConfigError: {exc}"] * n_pts)
            else:
                cache[key] = model_values(d, data.time, load, steps=steps,
                                          per_decade=per_decade, rtol=rtol)
            if len(cache) > 64:
                cache.pop(next(iter(cache)))
        return cache[key]

    def weighted(z, index=None):
        pred, _ = predictions(z)
        r = (pred - measured) / w
        r = np.where(np.isfinite(r), r, _FAILED_RESIDUAL)
        return r if index is None else r[index]

    def solve(z_start, index=None):
        return least_squares(weighted, z_start, args=(index,) if index is not None else (),
                             bounds=bounds, method="trf", diff_step=diff_step, x_scale=1.0,
                             ftol=1e-10, xtol=1e-10, gtol=1e-10, max_nfev=max_nfev)

    res = solve(np.zeros(p))
    z = res.x
    values = dict(zip(names, p0 * np.exp(z), strict=True))
    fitted = replace(_design_of(design, model_branches, values), name=f"{design.name}-fit")
    pred, flags = predictions(z)
    r_w = weighted(z)
    dof = n_pts - p
    ss = float(r_w @ r_w)
    J = np.asarray(res.jac, dtype=float)
    status, message = "ok", f"{STATUS_MESSAGES['ok']}: {res.message.rstrip('.')}"
    cov = np.full((p, p), math.nan)
    if dof > 0:
        _, sv, vt = np.linalg.svd(J, full_matrices=False)
        if sv.size and sv[-1] > _MIN_SV_RATIO * sv[0]:
            cov = (ss / dof) * (vt.T / sv**2) @ vt
    se_z = np.sqrt(np.abs(np.diag(cov)))
    tq = float(stdtrit(dof, 0.975)) if dof > 0 else math.nan
    half = np.minimum(tq * se_z, 300.0)  # a factor e^300: beyond any meaningful interval
    ci95 = {n: (values[n] * math.exp(-half[j]), values[n] * math.exp(half[j]))
            for j, n in enumerate(names)}
    stderr = {n: values[n] * float(se_z[j]) for j, n in enumerate(names)}
    unclear = _verdicts(names, values, ci95, z, bounds, data.window) if dof > 0 else {}
    if dof > 0 and not np.all(np.isfinite(cov)):
        weak = names[int(np.argmax(np.abs(vt[-1])))]
        unclear.setdefault(weak, "the Jacobian is singular (its weakest direction is mostly "
                                 f"{weak})")
    elif dof > 0 and p > 1:
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(se_z, se_z)
        np.fill_diagonal(corr, 0.0)
        if np.max(np.abs(corr)) > _MAX_CORRELATION:
            i, j = np.unravel_index(int(np.argmax(np.abs(corr))), corr.shape)
            unclear.setdefault(names[j], f"the correlation of {names[i]} and {names[j]} is "
                                         f"{corr[i, j]:.6f}: fix one of them")
    if unclear:
        status = "not_identifiable"
        # the time window says most plainly why: lead with it where it applies
        first = next((why for why in unclear.values() if "sample" in why),
                     next(iter(unclear.values())))
        more = f" (and {len(unclear) - 1} more: see not_identifiable)" if len(unclear) > 1 else ""
        message = f"the data do not determine {', '.join(unclear)}: {first}{more}"
    if dof <= 0:
        status = "no_interval"
        message += (f"; {n_pts} points for {p} parameters (0 degrees of freedom): no interval")
    if res.status <= 0:
        status, message = "not_converged", f"least squares stopped: {res.message.rstrip('.')}"
    n_failed = sum(bool(f) for f in flags)
    if n_failed:
        status = "model_failed"
        first = next(f for f in flags if f)
        message = f"the model fails at {n_failed} data point(s) of the fitted design: {first}"

    quantity, unit = QUANTITIES[load.kind]
    residuals = pd.DataFrame({
        "line": data.lines.astype(int), "time [s]": data.time,
        "quantity": quantity, "unit": unit, "measured": measured, "model": pred,
        "residual": pred - measured, "weighted_residual": (pred - measured) / w,
        "flag": [f or "ok" for f in flags]})
    finite = np.isfinite(pred)
    rms = float(np.sqrt(np.mean((pred - measured) ** 2))) if finite.all() else math.nan

    ci_boot = boot_values = None
    if bootstrap and status == "ok":
        rng = np.random.default_rng(seed)

        def refit():
            rb = solve(z, np.sort(rng.integers(0, n_pts, n_pts)))
            return p0 * np.exp(rb.x) if rb.status > 0 else None

        ci_boot, boot_values, note = bootstrap_intervals(refit, names, bootstrap, progress)
        message += note

    result = TimeFitResult(
        status=status, message=message, names=names,
        values={k: float(v) for k, v in values.items()},
        ci95={k: (float(a), float(b)) for k, (a, b) in ci95.items()},
        stderr=stderr, initial={k: float(v) for k, v in start.items()},
        not_identifiable=unclear, rms_residual=rms, sigma=float(w), covariance=cov,
        residuals=residuals, design=fitted, data=data, load=load, n_points=n_pts, dof=dof,
        nfev=runs[0], elapsed=_time.perf_counter() - started, ci95_bootstrap=ci_boot,
        bootstrap_values=boot_values)
    if throw and status != "ok":
        if status == "not_converged":
            raise NotConverged(f"fit: {message}")
        raise SolverError(f"fit: {message}")
    return result


def time_curve(result: TimeFitResult, *, points: int = 80, steps: int = DEFAULT_STEPS,
               per_decade: int = 10, rtol: float = 1e-6):
    """The fitted model on ``points`` log-spaced times over the data's window (a pandas
    DataFrame: ``time [s]`` and ``stroke [m]`` or ``force [N]``)."""
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    t0, t1 = result.data.window
    times = np.geomspace(t0, t1, points) if t1 > t0 else np.array([t0])
    values, _ = model_values(result.design, times, result.load, steps=steps,
                             per_decade=per_decade, rtol=rtol)
    quantity, unit = QUANTITIES[result.kind]
    return pd.DataFrame({"time [s]": times, f"{quantity} [{unit}]": values})


__all__ = [
    "MAX_SPAN",
    "QUANTITIES",
    "STATUS_MESSAGES",
    "TimeFitResult",
    "TimeLoad",
    "branch_key",
    "choose_branches",
    "creep_grid",
    "load_of",
    "model_values",
    "parameter_kind",
    "spread_branches",
    "time_curve",
    "time_fit",
]
