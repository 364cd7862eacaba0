"""Material constants from bench data: least squares on the model of the Fig. 2 protocol.

The constants are named by their design-file keys (``shear_modulus``,
``relative_permittivity``, ``field_unit``, ``jm``, ``prestretch``,
``apex_height``, or any other key of :func:`hcde.io.config.override`, with a
``top.`` / ``bottom.`` prefix for one membrane) and applied to the design with
:func:`~hcde.io.config.override`. :func:`fit` minimises, with
:func:`scipy.optimize.least_squares`, the misfit in the *measured* quantity of
each data set (:class:`~hcde.io.data.MeasuredData`):

=================  =================================  ==========================
data set           model                              residual
=================  =================================  ==========================
voltage-stroke     free stroke s(Phi)                 s_model(Phi_i) - s_i [m]
stroke-force       blocking force F(d), voltage off   F_model(d_i) - F_i [N]
voltage-force      F(s(Phi)): the protocol of Fig. 2  F_model(Phi_i) - F_i [N]
joint (3 columns)  voltage-stroke and stroke-force    both, weighted; with
                                                      ``force_at="voltage"``:
                                                      voltage-stroke and
                                                      voltage-force
=================  =================================  ==========================

What the data determine. In the normalised model the voltage curve depends on
the voltage unit H sqrt(mu/eps) only, and the force curve scales with mu A H.
Voltage-stroke data therefore fix sqrt(mu/eps): fitting ``shear_modulus`` with
the permittivity given (as the paper did: sqrt(mu/eps) = 1.73e7 V/m, i.e.
mu = 12.5 kPa at eps = 4.7 eps0) or ``field_unit`` are the same fit, and
fitting mu and eps together from them is refused as unidentifiable.
Stroke-force data fix mu (the paper's 15.0 kPa) and do not see eps.

Joint fits use **one** design for both curves: a single mu and a single eps.
The paper instead fitted a different mu to each curve (12.5 and 15.0 kPa at
eps = 4.7 eps0). With ``shear_modulus`` alone a joint fit finds the compromise
mu; with ``shear_modulus`` and ``relative_permittivity`` (or ``shear_modulus``
and ``field_unit``; the two pairs describe the same design) the force curve
sets mu and the voltage curve sets sqrt(mu/eps), which reproduces both of the
paper's curves with one design (mu = 15 kPa, eps = 5.64 eps0): the paper's
discrepancy then shows up as an effective permittivity. The shared shape
constants (``jm``, ``prestretch``, ``apex_height``) are what a joint fit adds.
When ``shear_modulus`` and ``field_unit`` are fitted together, ``field_unit``
is realised by the permittivity (eps = mu / field_unit^2), not by mu.

Joint data: where is the force? Each row of a joint file is one run of the
protocol: voltage, free stroke, blocking force. By default (``force_at="stroke"``)
the force is modelled at the row's measured stroke: right when the punch was
held where the stroke was read, so that a stroke error is an error of the
punch position that the force then feels. When the stroke readings have
errors of their own (the punch held at the true free position), the force
residuals also carry dF/dd times the stroke error, correlated with the stroke
residual of the same row; the weights absorb the extra scatter but the
interval of mu comes out too narrow (coverage ~87 % instead of 95 % in a
simulation with 5 um and 0.5 mN of noise on the Table 1 actuator). Then use
``force_at="voltage"``: the force is modelled at the model's free stroke at the
row's voltage (the voltage-force data set), which involves no measured stroke.

Weights. The residuals of each data set are divided by its scale sigma_k [its
SI unit]; by default sigma_k is the RMS of its measured values for a single
data set (which does not change the estimate), and for a joint fit it is
re-estimated from the residuals of a first fit and the fit is repeated, so
that each data set counts by its own scatter.

Intervals. ``ci95`` comes from the Jacobian J of the weighted residuals at the
optimum (the optimiser's forward differences): covariance s^2 (J^T J)^-1 with s^2 = SS / (n - p),
half-width t_{0.975, n-p} x standard error. ``bootstrap=N`` adds percentile
intervals from N fits to case-resampled data (resampled within each data set,
seeded).

Failure points. A data voltage above the model's maximum voltage has no free
stroke (:class:`~hcde.errors.FoldPassed`): its model value is replaced by the
stroke at the fold plus a penalty of 10 h0 (Phi/Phi_max - 1) (the force at the
fold plus 10 F_fold (Phi/Phi_max - 1) for voltage-force data), so that the
optimiser is pushed back below the fold; a point the model cannot solve at all
gets a weighted residual of 1e3. Such points are flagged in ``residuals``; if
any remain at the optimum the fit fails with status ``"beyond_max_voltage"``
(or ``"model_failed"``).

Speed. Each parameter set reuses one :class:`~hcde.actuator.Actuator` per
*shape* (the design normalised by mu and eps: mu and eps only rescale the
normalised solution), solves the free states in increasing voltage from the
previous solution, and starts every state from its solution at the previous
parameter set; a fit of mu to stroke-force data needs the model only once.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace

import numpy as np

from hcde import limits
from hcde.actuator import Actuator
from hcde.analysis.paths import punch_path, voltage_path
from hcde.design import ActuatorDesign, table1_design
from hcde.errors import ConfigError, FoldPassed, HCDEError, NotConverged, SolverError
from hcde.fitting.model import DATASETS, FAILED_RESIDUAL, KIND_DATASETS, ModelAtData
from hcde.fitting.parameters import (
    FIT_KEYS,
    apply_parameters,
    design_value,
    parameter_bounds,
    split_key,
)
from hcde.io.config import KEY_KINDS, design_to_dict
from hcde.io.data import MeasuredData
from hcde.membrane.model import DEFAULT_STEPS
from hcde.protocols.bench import experiment
from hcde.units import SI_UNITS, as_si

#: identifiability: least / largest singular value of the weighted-residual Jacobian (in
#: relative changes of the constants), and the largest |correlation| of two constants
_MIN_SV_RATIO = 1e-5
_MAX_CORRELATION = 0.9999


# --- parameters <-> designs ----------------------------------------------------------------












# --- the model at the data points ------------------------------------------------------------






# --- the result ----------------------------------------------------------------------------


@dataclass(frozen=True)
class FitResult:
    """A least-squares fit of design constants to bench data (all values SI).

    Built by :func:`fit`. The dicts of constants are keyed by the design-file names of
    the fitted constants, in their SI units (:data:`hcde.io.config.KEY_KINDS`).

    Parameters
    ----------
    status : str
        "ok", "not_converged", "beyond_max_voltage", "model_failed",
        "not_identifiable", or "no_interval" (as many constants as points: no degree
        of freedom left).
    message : str
        What the status means for this fit ("" or a note when ok).
    names : tuple of str
        The fitted constants, in order.
    values : dict
        Fitted value of each constant [SI].
    ci95 : dict
        (low, high) 95 % interval of each constant from the Jacobian [SI].
    stderr : dict
        Standard error of each constant from the Jacobian [SI].
    initial : dict
        Starting value of each constant [SI].
    rms_residual : float
        RMS of the residuals [m or N]; for a joint fit of the weighted residuals [-].
    rms_by_dataset : dict
        RMS residual of each data set ("stroke" [m], "force" / "force_v" [N]).
    sigma : dict
        The scale each data set's residuals were divided by [its SI unit].
    covariance : numpy.ndarray
        Covariance of the constants [SI^2], in ``names`` order.
    residuals : pandas.DataFrame, optional
        One row per data point: ``dataset``, ``line``, the data columns (SI),
        ``measured``, ``model``, ``residual`` (model - measured, SI),
        ``weighted_residual`` and ``flag`` ("ok" or why the model failed there).
    design : ActuatorDesign, optional
        The fitted design.
    data : hcde.io.data.MeasuredData, optional
        The data fitted.
    n_points : int, default 0
        Number of data points.
    dof : int, default 0
        Degrees of freedom, n_points - number of constants.
    nfev : int, default 0
        Model evaluations of the optimiser.
    ci95_bootstrap : dict, optional
        (low, high) percentile intervals from the bootstrap [SI].
    bootstrap_values : numpy.ndarray, optional
        The bootstrap's refitted constants, N x len(names) [SI].
    max_voltage : float, optional
        Maximum voltage of the fitted design [V].
    max_voltage_kind : str, optional
        What ends its stable branch: "max_voltage" (snap-through), "branch_end" or
        "trace_end".
    """

    #: "ok", "not_converged", "beyond_max_voltage", "model_failed", "not_identifiable",
    #: "no_interval" (as many constants as points: no degree of freedom left)
    status: str
    message: str
    names: tuple[str, ...]
    values: dict  #: fitted value of each constant [SI]
    ci95: dict  #: (low, high) 95 % interval from the Jacobian [SI]
    stderr: dict  #: standard error from the Jacobian [SI]
    initial: dict  #: starting value of each constant [SI]
    rms_residual: float  #: RMS of the residuals [m or N] (joint fits: of the weighted residuals [-])
    rms_by_dataset: dict  #: RMS residual of each data set [its SI unit]
    sigma: dict  #: the scale each data set's residuals were divided by [its SI unit]
    covariance: np.ndarray = field(repr=False)  #: of the constants [SI^2], in ``names`` order
    residuals: object = field(repr=False, default=None)  #: pandas DataFrame, one row per point
    design: ActuatorDesign = field(repr=False, default=None)  #: the fitted design
    data: MeasuredData = field(repr=False, default=None)
    n_points: int = 0
    dof: int = 0  #: n_points - number of constants
    nfev: int = 0  #: model evaluations of the optimiser
    ci95_bootstrap: dict | None = None  #: (low, high) percentile intervals [SI]
    bootstrap_values: np.ndarray | None = field(repr=False, default=None)  #: N x p
    max_voltage: float | None = None  #: of the fitted design [V]
    #: what ends its stable branch: "max_voltage" (snap-through), "branch_end", "trace_end"
    max_voltage_kind: str | None = None

    @property
    def success(self) -> bool:
        """True when ``status`` is "ok"."""
        return self.status == "ok"

    def summary(self) -> dict:
        """The CLI's JSON, in hcde's one style (every value SI).

        The keys::

            {"status", "message", "shear_modulus": 12454.8, "shear_modulus_ci95": [lo, hi],
             ("shear_modulus_ci95_bootstrap": [lo, hi],) "rms_residual": x,
             "rms_by_dataset": {dataset: SI}, "skipped_rows": n, "skipped": [...]}

        ``rms_residual`` is in the data set's SI unit [m or N] for a single data set,
        but for a joint fit it is the RMS of the *weighted* residuals [-] (each data set
        divided by its ``sigma``); ``rms_by_dataset`` is always in SI, per data set
        (``"stroke"`` [m], ``"force"`` / ``"force_v"`` [N]). ``skipped`` lists the rows
        of the data file that were not fitted (a failed status, empty cells).

        Returns
        -------
        dict
            The summary, JSON-ready.
        """
        out: dict = {"status": self.status, "message": self.message}
        for name in self.names:
            out[name] = self.values[name]
            out[f"{name}_ci95"] = list(self.ci95[name])
            if self.ci95_bootstrap is not None:
                out[f"{name}_ci95_bootstrap"] = list(self.ci95_bootstrap[name])
        out["rms_residual"] = self.rms_residual
        out["rms_by_dataset"] = dict(self.rms_by_dataset)
        skipped = self.skipped_rows()
        out["skipped_rows"], out["skipped"] = skipped["skipped_rows"], skipped["skipped"]
        return out

    def skipped_rows(self) -> dict:
        """The rows of the data file that were not fitted (a failed status, empty cells).

        Returns
        -------
        dict
            ``{"skipped_rows": n, "skipped": [{"line", "reason"}, ...],
            "skipped_message"}``.
        """
        skipped = self.data.skipped if self.data is not None else ()
        return {"skipped_rows": len(skipped),
                "skipped": [{"line": int(line), "reason": reason} for line, reason in skipped],
                "skipped_message": self.data.skipped_message() if self.data is not None else ""}

    def to_json(self) -> str:
        """The fit as JSON text: :meth:`to_dict`, NaN and inf as null.

        Returns
        -------
        str
            Indented JSON, ending with a newline.
        """

        return json.dumps(jsonable(self.to_dict()), indent=2, allow_nan=False) + "\n"

    def to_dict(self) -> dict:
        """Everything, JSON-ready (the design as design-file tables).

        Returns
        -------
        dict
            Status, data, ``parameters`` (each constant with its ``_ci95``,
            ``_stderr``, ``_initial`` and ``_ci95_bootstrap`` companions, SI),
            ``units``, residuals, ``covariance``, ``correlation``, ``dof``, ``nfev``,
            the maximum voltage and the fitted ``design``.
        """

        kinds = {n: KEY_KINDS[split_key(n)[1]] for n in self.names}
        cov = np.asarray(self.covariance, float)
        sd = np.sqrt(np.abs(np.diag(cov))) if cov.size else np.zeros(0)
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(sd, sd) if cov.size else cov
        return {
            "status": self.status,
            "message": self.message,
            "data": {"source": self.data.source if self.data else None,
                     "kind": self.data.kind if self.data else None,
                     "n_points": self.n_points,
                     **self.skipped_rows()},
            # one style in every JSON of hcde: name in SI, its companions beside it
            "parameters": {
                key: value for n in self.names for key, value in (
                    (n, self.values[n]), (f"{n}_ci95", list(self.ci95[n])),
                    (f"{n}_stderr", self.stderr[n]), (f"{n}_initial", self.initial[n]),
                    *(((f"{n}_ci95_bootstrap", list(self.ci95_bootstrap[n])),)
                      if self.ci95_bootstrap is not None else ()))},
            "units": {n: SI_UNITS[kinds[n]] for n in self.names},
            "rms_residual": self.rms_residual,
            "rms_by_dataset": dict(self.rms_by_dataset),
            "rms_units": {k: DATASETS[k][2] for k in self.rms_by_dataset},
            "sigma": self.sigma,
            "covariance": cov.tolist(),
            "correlation": corr.tolist(),
            "dof": self.dof,
            "nfev": self.nfev,
            "max_voltage": self.max_voltage,
            "max_voltage_kind": self.max_voltage_kind,
            "bootstrap_samples": (0 if self.bootstrap_values is None
                                  else int(len(self.bootstrap_values))),
            "design": design_to_dict(self.design) if self.design is not None else None,
        }


def jsonable(value):
    """``value`` with numpy scalars and arrays as Python numbers and lists, NaN and inf as
    None: ready for ``json.dumps(..., allow_nan=False)``."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


# --- the fit --------------------------------------------------------------------------------


def bootstrap_intervals(refit, names, count: int, progress=None):
    """(95 % percentile intervals by name or None, the refitted values, a note for the
    message) from ``count`` case-resampled refits; ``refit()`` returns the parameters of one
    (SI) or None when it did not converge."""
    samples, failures = [], 0
    for b in range(count):
        try:
            x = refit()
        except HCDEError:
            x = None
        if x is None:
            failures += 1
        else:
            samples.append(x)
        if progress is not None:
            progress(b + 1, count)
    ci, values = None, None
    if samples:
        values = np.array(samples)
        lo, hi = np.percentile(values, [2.5, 97.5], axis=0)
        ci = {n: (float(lo[j]), float(hi[j])) for j, n in enumerate(names)}
    note = f"; bootstrap: {len(samples)} of {count} refits"
    if failures:
        note += f" ({failures} failed)"
    return ci, values, note


def _check_identifiable(kind: str, names) -> None:
    if len(set(names)) != len(names):
        raise ConfigError(f"a constant is named twice in {', '.join(names)}")
    bases = {}
    for n in names:
        bases.setdefault(split_key(n)[1], []).append(n)
    scale = [b for b in ("shear_modulus", "relative_permittivity", "field_unit") if b in bases]
    if kind == "voltage_stroke" and len(scale) > 1:
        raise ConfigError(
            f"{', '.join(scale)}: voltage-stroke data depend on them only through "
            "sqrt(mu/eps) (field_unit); fit one of them (the permittivity given, "
            "shear_modulus gives the mu that sets sqrt(mu/eps))")
    if kind == "stroke_force" and "relative_permittivity" in bases:
        raise ConfigError("relative_permittivity: stroke-force data (voltage off) do not "
                          "depend on the permittivity")
    # exact degeneracies of the normalised model: voltage-stroke data see H sqrt(mu/eps)
    # only, stroke-force data mu H only (field_unit alone is realised by mu)
    if kind == "voltage_stroke" and "thickness" in bases and scale:
        raise ConfigError(
            f"thickness, {', '.join(scale)}: voltage-stroke data depend on them only through "
            "the voltage unit H sqrt(mu/eps); fit one of them")
    if kind == "stroke_force":
        pair = [b for b in ("thickness", "shear_modulus", "field_unit") if b in bases]
        if len(pair) > 1:
            raise ConfigError(
                f"{', '.join(pair)}: stroke-force data (voltage off) depend on them only "
                "through the force unit mu A H (and do not see the permittivity that "
                "field_unit would change with shear_modulus fitted); fit one of them")
    for keys in bases.values():
        scopes = {split_key(k)[0] for k in keys}
        if len(keys) > 1 and (scopes & {"", "membrane"}):
            raise ConfigError(
                f"{', '.join(keys)}: overlapping constants (an unscoped key sets both "
                "membranes); fit either the unscoped key or the top./bottom. ones")
    if len(scale) == 3:
        raise ConfigError("give at most two of shear_modulus, relative_permittivity, field_unit")
    if len(set(names)) != len(names):
        raise ConfigError(f"a constant is named twice in {', '.join(names)}")


def _interval_verdict(names, ci95, stderr, status: str, message: str) -> tuple[str, str]:
    """("not_identifiable", why) when an interval is not finite or spans zero: a constant
    whose sign the data do not fix is not determined by them, whatever the optimiser says."""
    for name in names:
        lo, hi = ci95[name]
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return "not_identifiable", (f"the 95 % interval of {name} is not finite (standard "
                                        f"error {stderr[name]!r}): the data do not determine it")
        if lo <= 0.0 <= hi:
            unit = SI_UNITS[KEY_KINDS[split_key(name)[1]]]
            unit = "" if unit == "1" else f" {unit}"
            return "not_identifiable", (f"the 95 % interval of {name}, [{lo:.6g}, {hi:.6g}]"
                                        f"{unit}, spans zero: the data do not determine it")
    return status, message


def _correlation_note(names, cov) -> str:
    """A hint naming the most correlated pair of constants, if nearly degenerate."""
    if len(names) < 2 or not np.all(np.isfinite(cov)):
        return ""
    sd = np.sqrt(np.diag(cov))
    if np.any(sd == 0):
        return ""
    corr = cov / np.outer(sd, sd)
    np.fill_diagonal(corr, 0.0)
    i, j = np.unravel_index(int(np.argmax(np.abs(corr))), corr.shape)
    if abs(corr[i, j]) < 0.99:
        return ""
    return (f" (the correlation of {names[i]} and {names[j]} is {corr[i, j]:.4f}: these data "
            "hardly tell them apart; fix one of them)")




def fit(data: MeasuredData, design: ActuatorDesign | None = None, parameters=("field_unit",),
        *, initial: dict | None = None, sigma: dict | None = None, bootstrap: int = 0,
        seed: int = 0, steps: int = DEFAULT_STEPS, max_nfev: int = 200, force_at: str = "stroke",
        throw: bool = True, progress=None, model: ModelAtData | None = None) -> FitResult:
    """Fit design constants to measured data by least squares (see the module docstring).

    Parameters
    ----------
    data : hcde.io.data.MeasuredData
        Bench data (voltage [V], stroke [m], force [N]).
    design : ActuatorDesign, optional
        The known design; the fitted constants start from its values (default
        Table 1).
    parameters : sequence of str or str, default ("field_unit",)
        Design-file keys to fit, e.g. ``("shear_modulus",)`` (or one comma-separated
        string).
    initial : dict, optional
        Starting values overriding the design's: SI numbers, strings with units
        ("14 kPa") or pint Quantities.
    sigma : dict, optional
        Scale of each data set's residuals [its SI unit] (``"stroke"`` [m],
        ``"force"`` / ``"force_v"`` [N]); default as in the module docstring.
    bootstrap : int, default 0
        Number of case-resampled refits for percentile intervals (0: none).
    seed : int, default 0
        Seed of the bootstrap's random generator.
    steps : int, default 120
        RK4 steps per membrane.
    max_nfev : int, default 200
        Model evaluations allowed to the optimiser (per pass).
    force_at : str, default "stroke"
        Joint data only: "stroke" models each force at the row's measured stroke
        (the punch held where the stroke was read), "voltage" at the model's free
        stroke at the row's voltage (stroke readings with errors of their own); see
        the module docstring.
    throw : bool, default True
        Raise on a failed fit instead of returning a :class:`FitResult` whose
        ``status`` says why.
    progress : callable, optional
        Called as ``progress(done, total)`` after each bootstrap refit.
    model : ModelAtData, optional
        Reuse the solved states of earlier fits (repeated fits of similar data, e.g.
        a simulation study).

    Returns
    -------
    FitResult
        The fitted constants with their intervals, the residuals and the fitted
        design.

    Raises
    ------
    hcde.errors.ConfigError
        If the data, the keys, the starting values or an option are invalid, or the
        constants cannot be identified from the data (e.g. mu and eps from
        voltage-stroke data alone).
    hcde.errors.FoldPassed
        With ``throw``, if data voltages stay above the model's maximum voltage at
        the optimum.
    hcde.errors.NotConverged
        With ``throw``, if the optimiser does not converge.
    hcde.errors.SolverError
        With ``throw``, if the fit fails otherwise (the model cannot be solved, the
        constants are not identifiable, no interval).

    Examples
    --------
    Blocking forces of the Table 1 actuator with mu = 15 kPa, and the fit of mu:

    >>> import numpy as np
    >>> from hcde import Actuator, table1_design
    >>> from hcde.fitting.static import fit
    >>> from hcde.io.data import MeasuredData
    >>> from hcde.protocols.bench import blocking_force
    >>> strokes = np.linspace(0.2e-3, 0.8e-3, 4)                                # [m]
    >>> forces = blocking_force(Actuator(table1_design(shear_modulus=15e3)), strokes)  # [N]
    >>> result = fit(MeasuredData(stroke=strokes, force=forces), parameters=["shear_modulus"])
    >>> result.status, round(result.values["shear_modulus"])                    # [Pa]
    ('ok', 15000)
    """
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    # lazy: scipy's submodules cost at import, and only this path needs it
    from scipy.optimize import least_squares

    # lazy: scipy's submodules cost at import, and only this path needs it
    from scipy.special import stdtrit

    if not isinstance(data, MeasuredData):
        raise ConfigError(f"data must be MeasuredData (see hcde.io.data.read_data), got "
                          f"{type(data).__name__}")
    design = design if design is not None else table1_design()
    if isinstance(parameters, str):
        parameters = tuple(p.strip() for p in parameters.split(",") if p.strip())
    names = tuple(parameters)
    if not names:
        raise ConfigError("give at least one constant to fit, e.g. shear_modulus")
    _check_identifiable(data.kind, names)
    limits.check("bootstrap", bootstrap)
    start = {n: design_value(design, n) for n in names}
    for n, v in (initial or {}).items():
        if n not in names:
            raise ConfigError(f"initial value for {n!r}, which is not fitted ({', '.join(names)})")
        start[n] = as_si(v, KEY_KINDS[split_key(n)[1]], f"initial {n}")  # SI, "14 kPa", Quantity
    base = apply_parameters(design, start)  # validates the keys and values
    scale = np.array([abs(start[n]) if start[n] != 0 else 1.0 for n in names])
    z0 = np.array([start[n] for n in names]) / scale
    bounds = np.array([parameter_bounds(n, s) for n, s in zip(names, scale, strict=True)]).T
    if np.any(z0 <= bounds[0]) or np.any(z0 > bounds[1]):
        raise ConfigError(f"initial values out of range: {start}")
    if force_at not in ("stroke", "voltage"):
        raise ConfigError(f'force_at must be "stroke" or "voltage", got {force_at!r}')
    datasets = KIND_DATASETS[data.kind]
    if data.kind == "joint" and force_at == "voltage":
        datasets = ("stroke", "force_v")
    measured = {k: getattr(data, DATASETS[k][1]) for k in datasets}
    n = sum(len(v) for v in measured.values())
    p = len(names)
    model = model if model is not None else ModelAtData(steps=steps)

    def design_of(z):
        return apply_parameters(base, dict(zip(names, z * scale, strict=True)))

    def predictions(z):
        try:
            d = design_of(z)
        except ConfigError:
            return None
        return model.predict(d, data, datasets)

    def weighted(pred, w, index=None):
        parts = []
        for k in datasets:
            y = measured[k]
            if pred is None:
                r = np.full(len(y), FAILED_RESIDUAL)
            else:
                r = (pred[k][0] - y) / w[k]
                r = np.where(np.isfinite(r), r, FAILED_RESIDUAL)
            parts.append(r if index is None else r[index[k]])
        return np.concatenate(parts)

    def solve(z_start, w, index=None, nfev=max_nfev):
        return least_squares(lambda z: weighted(predictions(z), w, index), z_start,
                             bounds=bounds, method="trf", diff_step=1e-6, x_scale=1.0,
                             ftol=1e-10, xtol=1e-10, gtol=1e-10, max_nfev=nfev)

    # weights: fixed sigma, or data scale then (joint) re-estimated from the residuals
    unknown = set(sigma or {}) - set(datasets)
    if unknown:
        raise ConfigError(f"sigma: no data set {', '.join(sorted(unknown))} in {data.kind} data "
                          f"(data sets: {', '.join(datasets)})")
    w = {}
    for k in datasets:
        given = (sigma or {}).get(k)
        if given is not None:
            given = as_si(given, "length" if k == "stroke" else "force", f"sigma[{k!r}]")
            if not given > 0:
                raise ConfigError(f"sigma[{k!r}] must be a positive number, got {given!r}")
            w[k] = float(given)
        else:
            rms = float(np.sqrt(np.mean(measured[k] ** 2)))
            w[k] = rms if rms > 0 else 1.0
    res = solve(z0, w)
    nfev = int(res.nfev)
    if len(datasets) > 1 and not all(k in (sigma or {}) for k in datasets) and res.status > 0:
        pred = predictions(res.x)
        for k in datasets:
            if k in (sigma or {}):
                continue
            r = pred[k][0] - measured[k]
            r = r[np.isfinite(r)]
            est = float(np.sqrt(np.mean(r * r))) if r.size else w[k]
            w[k] = max(est, 1e-9 * w[k])
        res = solve(res.x, w)
        nfev += int(res.nfev)
    z = res.x
    values = dict(zip(names, z * scale, strict=True))
    fitted = replace(design_of(z), name=f"{design.name}-fit")
    pred = model.predict(fitted, data, datasets)
    r_w = weighted(pred, w)
    dof = n - p

    # intervals from the Jacobian of the weighted residuals at the optimum (the optimiser's
    # forward differences, step 1e-6: relative error ~1e-5, ample for an interval)
    J = np.asarray(res.jac, dtype=float)
    # (J is d r / d z, z = value / scale: its conditioning is that of the relative changes)
    ss = float(r_w @ r_w)
    status, message = "ok", "converged: " + res.message.rstrip(".")
    cov = np.full((p, p), math.nan)
    if dof > 0:
        s2 = ss / dof
        u, sv, vt = np.linalg.svd(J, full_matrices=False)
        if sv.size and sv[-1] > _MIN_SV_RATIO * sv[0]:
            cov = s2 * (vt.T / sv**2) @ vt * np.outer(scale, scale)
        if np.all(np.isfinite(cov)) and p > 1:
            sd = np.sqrt(np.abs(np.diag(cov)))
            with np.errstate(invalid="ignore", divide="ignore"):
                corr = cov / np.outer(sd, sd)
            np.fill_diagonal(corr, 0.0)
            if not np.all(np.isfinite(corr)) or np.max(np.abs(corr)) > _MAX_CORRELATION:
                i, j = np.unravel_index(int(np.nanargmax(np.abs(corr))), corr.shape)
                status = "not_identifiable"
                message = (f"the data do not determine the constants independently (the "
                           f"correlation of {names[i]} and {names[j]} is {corr[i, j]:.8f}); "
                           "fix one of them")
        elif not np.all(np.isfinite(cov)):
            status = "not_identifiable"
            weak = names[int(np.argmax(np.abs(vt[-1])))] if sv.size else names[0]
            message = (f"the data do not determine the constants independently (Jacobian "
                       f"singular, weakest direction mostly {weak})")
    stderr_arr = np.sqrt(np.abs(np.diag(cov)))
    tq = float(stdtrit(dof, 0.975)) if dof > 0 else math.nan
    stderr = dict(zip(names, stderr_arr, strict=True))
    ci95 = {nme: (values[nme] - tq * stderr[nme], values[nme] + tq * stderr[nme])
            for nme in names}
    if status == "ok" and dof > 0:
        status, message = _interval_verdict(names, ci95, stderr, status, message)
    if dof <= 0:
        status = "no_interval"
        message += (f"; {n} points for {p} constants (0 degrees of freedom): the residuals "
                    "cannot estimate the scatter, no interval")

    # residual table
    rows = []
    for k in datasets:
        x_col, y_col, unit = DATASETS[k]
        model_vals, flags = pred[k]
        for i in range(len(measured[k])):
            row = {"dataset": k, "line": int(data.lines[i]),
                   "voltage [V]": data.voltage[i] if data.voltage is not None else math.nan,
                   "stroke [m]": data.stroke[i] if data.stroke is not None else math.nan,
                   "force [N]": data.force[i] if data.force is not None else math.nan,
                   "quantity": y_col, "unit": unit,
                   "measured": measured[k][i], "model": model_vals[i],
                   "residual": model_vals[i] - measured[k][i],
                   "weighted_residual": (model_vals[i] - measured[k][i]) / w[k],
                   "flag": flags[i] or "ok"}
            rows.append(row)
    residuals = pd.DataFrame(rows)
    rms_by = {}
    for k in datasets:
        r = residuals.loc[residuals["dataset"] == k, "residual"].to_numpy(dtype=float)
        rms_by[k] = float(np.sqrt(np.mean(r * r))) if np.all(np.isfinite(r)) else math.nan
    rms = rms_by[datasets[0]] if len(datasets) == 1 else float(np.sqrt(ss / n))

    vmax = vkind = None
    flags_all = [f for k in datasets for f in pred[k][1]]
    n_beyond = sum(f == "beyond_max_voltage" for f in flags_all)
    n_failed = sum(bool(f) and f != "beyond_max_voltage" for f in flags_all)
    if n_beyond:
        try:
            vmax = model.max_voltage(fitted)
            vkind = model.max_voltage_kind(fitted)
        except HCDEError:
            vmax = vkind = None
    if res.status <= 0:
        status, message = "not_converged", f"least squares stopped: {res.message.rstrip('.')}"
        message += _correlation_note(names, cov)
    if n_failed:
        status = "model_failed"
        first = next(f for f in flags_all if f and f != "beyond_max_voltage")
        message = f"the model fails at {n_failed} data point(s) of the fitted design: {first}"
    if n_beyond:
        status = "beyond_max_voltage"
        v_text = f"{vmax:.6g} V" if vmax is not None else "?"
        if vkind in (None, "max_voltage"):
            message = (f"{n_beyond} data voltage(s) lie above the maximum voltage {v_text} of "
                       "the fitted design (snap-through): the model has no free stroke there")
        else:
            message = (f"{n_beyond} data voltage(s) lie above {v_text}, where the stable "
                       f"voltage branch of the fitted design ends ({vkind.replace('_', ' ')}: "
                       "the voltage still rises there, not a snap-through): the model has no "
                       "free stroke there")

    # bootstrap
    ci_boot, boot_values = None, None
    if bootstrap and status in ("ok",):
        rng = np.random.default_rng(seed)

        def refit():
            index = {k: rng.integers(0, len(measured[k]), len(measured[k])) for k in datasets}
            rb = solve(z, w, index)
            return rb.x * scale if rb.status > 0 else None

        ci_boot, boot_values, note = bootstrap_intervals(refit, names, bootstrap, progress)
        message += note

    result = FitResult(
        status=status, message=message, names=names,
        values={k: float(v) for k, v in values.items()},
        ci95={k: (float(a), float(b)) for k, (a, b) in ci95.items()},
        stderr={k: float(v) for k, v in stderr.items()},
        initial={k: float(v) for k, v in start.items()},
        rms_residual=rms, rms_by_dataset=rms_by, sigma=dict(w), covariance=cov,
        residuals=residuals, design=fitted, data=data, n_points=n, dof=dof, nfev=nfev,
        ci95_bootstrap=ci_boot, bootstrap_values=boot_values, max_voltage=vmax,
        max_voltage_kind=vkind,
    )
    if throw and status != "ok":
        if status == "beyond_max_voltage":
            raise FoldPassed(f"fit: {message}", limit=vmax, limit_name="max_voltage")
        if status == "not_converged":
            raise NotConverged(f"fit: {message}")
        raise SolverError(f"fit: {message}")
    return result


# --- curves of a fitted design, for the report -----------------------------------------------


def model_curves(design: ActuatorDesign, data: MeasuredData | None = None, *, datasets=None,
                 points: int = 60, steps: int = DEFAULT_STEPS) -> dict:
    """Dense model curves of a design over the range of the data (pandas DataFrames, SI).

    ``"stroke"``: the voltage branch from rest through the maximum voltage
    (columns ``stroke [m]``, ``voltage [V]``, ``stable``); ``"force"``: the
    voltage-off punch path to 1.1 x the largest data stroke (``stroke [m]``,
    ``force [N]``); ``"force_v"``: the protocol at voltages up to the largest
    data voltage or the maximum voltage (``voltage [V]``, ``force [N]``,
    ``stroke [m]``). Without data, all three over their whole range.

    Parameters
    ----------
    design : ActuatorDesign
        The (fitted) design.
    data : hcde.io.data.MeasuredData, optional
        The data whose range the curves cover.
    datasets : sequence of str, optional
        The curves: "stroke", "force", "force_v" (default: those of the data's kind,
        or all three without data).
    points : int, default 60
        Points per curve.
    steps : int, default 120
        RK4 steps per membrane.

    Returns
    -------
    dict of str to pandas.DataFrame
        One table per curve, SI columns.

    Raises
    ------
    hcde.errors.HCDEError
        If the model cannot be solved along a curve.
    """
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    act = Actuator(design, steps=steps)
    if datasets is not None:
        kinds = tuple(datasets)
    else:
        kinds = KIND_DATASETS[data.kind] if data is not None else ("stroke", "force", "force_v")
    out = {}
    h0 = act.rest().top_apex_height
    for k in kinds:
        if k == "stroke":
            path = voltage_path(act, points=points)
            out[k] = pd.DataFrame({"stroke [m]": path.array("apical_displacement"),
                                   "voltage [V]": path.array("voltage"),
                                   "stable": [s.stable for s in path.states]})
        elif k == "force":
            d_max = 0.5 * h0 if data is None else 1.1 * float(np.max(data.stroke))
            d_max = min(max(d_max, 1e-3 * h0), 0.95 * h0)
            path = punch_path(act, to_displacement=d_max, points=points)
            out[k] = pd.DataFrame({"stroke [m]": path.array("apical_displacement"),
                                   "force [N]": path.array("force")})
        else:
            fold = act.max_voltage()
            v_top = fold.state.voltage if fold is not None else 5e3
            if data is not None:
                v_top = min(v_top * (1 - 1e-9), 1.05 * float(np.max(data.voltage)))
            exp = experiment(act, voltages=np.linspace(0.0, v_top, points))
            frame = exp.frame
            out[k] = pd.DataFrame({"voltage [V]": frame["voltage [V]"],
                                   "force [N]": frame["blocking_force [N]"],
                                   "stroke [m]": frame["stroke [m]"]})
    return out


__all__ = [
    "DATASETS",
    "FIT_KEYS",
    "FitResult",
    "ModelAtData",
    "apply_parameters",
    "design_value",
    "fit",
    "jsonable",
    "model_curves",
]
