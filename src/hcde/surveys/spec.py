"""The survey file: a base design, the parameters to vary, the metrics, the sampling.

A survey file is TOML with units (the key names are a contract)::

    design = "design.toml"          # base design, relative to this file; Table 1 if absent
    name = "prestretch vs fluid"    # optional
    steps = 120                     # optional: RK4 steps per membrane

    [parameters]                    # design-file keys (hcde.io.config.override)
    prestretch = { from = 3.0, to = 5.0, points = 5 }
    apex_height = { from = "1 mm", to = "2 mm", points = 4 }
    bottom.prestretch = { values = [3.5, 4.0] }     # one membrane ("top." / "bottom.")
    material = { values = ["neo-hookean", "gent"] } # built-in laws, default constants

    [sampling]                      # optional; grid by default
    method = "grid"                 # or "latin-hypercube", "random" (then samples = N)
    samples = 50
    seed = 0

    [metrics]                       # name = { options }; see hcde.surveys.metrics.KINDS
    free_stroke = { voltage = "3 kV" }
    max_voltage = {}
    blocking_force = { voltage = "3 kV" }          # or { stroke = "0.5 mm" }
    stroke_2kV = { kind = "free_stroke", voltage = "2 kV" }

    [optimize]                      # read by hcde optimize (hcde.surveys.optimize)
    objective = "free_stroke"
    max_voltage = "4 kV"

A parameter is a range ``{ from, to, points }`` (``spacing = "log"`` for
geometric spacing; ``points`` is needed for a grid, ignored by the samplers)
or a list ``{ values = [...] }``. On a grid every combination is a point, in
C order over the parameters as listed; the samplers draw ``samples`` points
in the box (uniform, or log-uniform with ``spacing = "log"``; lists are
sampled by index). Every error is a one-line :class:`~hcde.errors.ConfigError`
naming the table and key.
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hcde import __version__, limits
from hcde.design import ActuatorDesign, table1_design
from hcde.errors import ConfigError
from hcde.io.config import (
    FLUID_KEYS,
    KEY_KINDS,
    design_from_dict,
    dump_design,
    load_design,
    override,
    read_text_file,
)
from hcde.materials import make_material
from hcde.surveys.metrics import parse_metrics
from hcde.surveys.problem import problem_from_survey
from hcde.units import SI_UNITS, parse_quantity

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

TOP_LEVEL_KEYS = ("design", "name", "steps", "parameters", "sampling", "metrics", "optimize")
SAMPLING_METHODS = ("grid", "latin-hypercube", "random")
SAMPLING_KEYS = ("method", "samples", "seed")
PARAMETER_KEYS = ("from", "to", "points", "values", "spacing")
SCOPES = ("top", "bottom", "membrane")
#: the non-numeric parameter: a built-in material law by name (default constants)
MATERIAL_KEY = "material"
#: the largest survey (points of a grid or samples) and RK4 resolution a file may ask for
MAX_POINTS = 1_000_000
MAX_STEPS = 100_000


def parameter_kind(name: str) -> str:
    """Unit kind of a parameter name (``"bottom.prestretch"`` -> ``"dimensionless"``)."""
    scope, _, key = name.rpartition(".")
    if key == MATERIAL_KEY and scope in ("", *SCOPES):
        return "text"
    if scope not in ("", *SCOPES) or key not in KEY_KINDS:
        allowed = ", ".join([*KEY_KINDS, MATERIAL_KEY])
        raise ConfigError(
            f"[parameters] {name}: unknown design key; allowed: {allowed}, each also with a "
            "'top.' or 'bottom.' prefix for one membrane"
        )
    if scope and key in FLUID_KEYS:
        raise ConfigError(f"[parameters] {name}: {key} is a fluid key and takes no membrane prefix")
    return KEY_KINDS[key]


def unit_of(kind: str) -> str:
    """SI unit text of a kind ("1" for pure numbers, "" for text)."""
    return "" if kind == "text" else SI_UNITS[kind]


@dataclass(frozen=True)
class Parameter:
    """One varied design key: a grid of values and the box it spans (SI).

    Parameters
    ----------
    name : str
        Design-file key as in the survey file, e.g. "bottom.prestretch".
    kind : str
        Unit kind (:data:`hcde.io.config.KEY_KINDS`), or "text" for ``material``.
    values : tuple
        Grid values (SI floats, or material names).
    low : float, optional
        Lower end of the box (SI); None for text.
    high : float, optional
        Upper end of the box (SI).
    spacing : str, default "linear"
        "linear" or "log".
    discrete : bool, default False
        True for a values list (sampled by index).
    """

    name: str  #: design-file key as in the survey file, e.g. "bottom.prestretch"
    kind: str  #: unit kind (hcde.io.config.KEY_KINDS), or "text" for material
    values: tuple  #: grid values (SI floats, or material names)
    low: float | None = None  #: lower end of the box (SI); None for text
    high: float | None = None  #: upper end of the box (SI)
    spacing: str = "linear"  #: "linear" or "log"
    discrete: bool = False  #: True for a values list (sampled by index)

    @property
    def units(self) -> str:
        """The SI unit of the parameter's values ("" for text and pure numbers)."""
        return unit_of(self.kind)

    @property
    def continuous(self) -> bool:
        """A numeric parameter with a box: the optimiser may vary it continuously."""
        return self.kind != "text" and self.low is not None and self.high > self.low

    def sample(self, u: np.ndarray) -> list:
        """Values at unit-cube coordinates, as a sampler draws them.

        Parameters
        ----------
        u : numpy.ndarray
            Coordinates in [0, 1).

        Returns
        -------
        list
            SI floats in the box (geometric for log spacing), or the listed values by
            index for a values list or text.
        """
        if self.discrete or self.kind == "text":
            idx = np.minimum((u * len(self.values)).astype(int), len(self.values) - 1)
            return [self.values[i] for i in idx]
        return [float(v) for v in self.from_unit(u)]

    def from_unit(self, u):
        """Map [0, 1] to the box [low, high] (geometric for log spacing).

        Parameters
        ----------
        u : float or array_like
            Unit coordinates.

        Returns
        -------
        float or numpy.ndarray
            Values in the box [SI].
        """
        u = np.asarray(u, float)
        if self.spacing == "log":
            return self.low * (self.high / self.low) ** u
        return self.low + (self.high - self.low) * u

    def to_unit(self, value):
        """Inverse of :meth:`from_unit`: values in the box to unit coordinates.

        Parameters
        ----------
        value : float or array_like
            Values [SI].

        Returns
        -------
        float or numpy.ndarray
            Unit coordinates (0 at ``low``, 1 at ``high``).
        """
        value = np.asarray(value, float)
        if self.spacing == "log":
            return np.log(value / self.low) / math.log(self.high / self.low)
        return (value - self.low) / (self.high - self.low)


@dataclass(frozen=True)
class Sampling:
    """How the points of a survey are chosen: a grid or a sampler.

    Parameters
    ----------
    method : str, default "grid"
        "grid", "latin-hypercube" or "random".
    samples : int, optional
        Number of points of a sampler.
    seed : int, default 0
        Seed of the sampler (numpy PCG64).
    """

    method: str = "grid"  #: "grid", "latin-hypercube" or "random"
    samples: int | None = None  #: number of points of a sampler
    seed: int = 0  #: seed of the sampler (numpy PCG64)


@dataclass(frozen=True)
class Survey:
    """A parsed survey: base design, parameters, sampling, metrics, optimiser options.

    Read from a survey file by :func:`load_survey` or :func:`loads_survey`.

    Parameters
    ----------
    design : ActuatorDesign
        The base design.
    parameters : tuple of Parameter
        The varied design keys.
    metrics : tuple of hcde.surveys.metrics.MetricSpec
        What to compute at each point.
    sampling : Sampling, optional
        Grid (default) or sampler.
    name : str, default "survey"
        Name of the survey.
    steps : int, optional
        RK4 steps per membrane (None: the core's default).
    optimize : Mapping, optional
        The raw ``[optimize]`` table (read by ``hcde optimize``).
    source : str, default ""
        The file it was read from (messages only).
    """

    design: ActuatorDesign
    parameters: tuple[Parameter, ...]
    metrics: tuple  #: tuple of hcde.surveys.metrics.MetricSpec
    sampling: Sampling = field(default_factory=Sampling)
    name: str = "survey"
    steps: int | None = None  #: RK4 steps per membrane (None: the core's default)
    optimize: Mapping = field(default_factory=dict)  #: raw [optimize] table (hcde optimize)
    source: str = ""  #: the file it was read from (messages only)

    @property
    def is_grid(self) -> bool:
        """True when the points are a grid (every combination of the parameters' values)."""
        return self.sampling.method == "grid"

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of values per parameter on a grid, or ``(samples,)`` for a sampler."""
        if self.is_grid:
            return tuple(len(p.values) for p in self.parameters)
        return (self.sampling.samples,)

    @property
    def n_points(self) -> int:
        """Number of points of the survey."""
        return int(np.prod(self.shape)) if self.parameters else 1

    def points(self) -> list[dict]:
        """Parameter values of every point, in index order (deterministic).

        Returns
        -------
        list of dict
            One ``{key: value}`` per point (SI, or material names); ``[{}]`` without
            parameters.
        """
        if not self.parameters:
            return [{}]
        if self.is_grid:
            out = []
            for idx in np.ndindex(*self.shape):
                out.append({p.name: p.values[i] for p, i in zip(self.parameters, idx, strict=True)})
            return out
        u = unit_samples(self.sampling, len(self.parameters))
        columns = [p.sample(u[:, j]) for j, p in enumerate(self.parameters)]
        return [
            {p.name: col[i] for p, col in zip(self.parameters, columns, strict=True)}
            for i in range(self.sampling.samples)
        ]

    def design_at(self, values: Mapping) -> ActuatorDesign:
        """The base design with one point's parameter values applied.

        Parameters
        ----------
        values : Mapping
            Design-file keys and their values (SI), e.g. one entry of :meth:`points`.

        Returns
        -------
        ActuatorDesign
            The design of that point.

        Raises
        ------
        hcde.errors.ConfigError
            If a value is out of range for the design.
        """
        return apply_parameters(self.design, values)

    def with_metrics(self, metrics) -> Survey:
        """The same survey with other metrics.

        Parameters
        ----------
        metrics : iterable of hcde.surveys.metrics.MetricSpec
            The new metrics.

        Returns
        -------
        Survey
            A copy with ``metrics`` replaced.
        """

        return replace(self, metrics=tuple(metrics))

    def fingerprint(self) -> str:
        """A hash of everything that decides the numbers (design, points, metrics, steps).

        Returns
        -------
        str
            16 hex digits; a checkpoint is resumed only under the same fingerprint.
        """

        payload = {
            "hcde": __version__,
            "design": design_identity(self.design),
            "parameters": [[p.name, p.kind] for p in self.parameters],
            "points": [[_exact(v) for v in point.values()] for point in self.points()],
            "metrics": [m.identity() for m in self.metrics],
            "steps": self.steps,
        }
        text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _exact(value):
    return repr(float(value)) if isinstance(value, numbers.Real) else str(value)


def design_identity(design: ActuatorDesign) -> str:
    """Text that identifies a design exactly (its TOML when it can be written, else repr)."""

    try:
        return dump_design(design)
    except ConfigError:
        return repr(design)


def unit_samples(sampling: Sampling, dims: int) -> np.ndarray:
    """``samples`` x ``dims`` points in [0, 1): Latin hypercube or plain random, seeded."""
    rng = np.random.default_rng(sampling.seed)
    n = sampling.samples
    if sampling.method == "random":
        return rng.random((n, dims))
    # Latin hypercube: one point in each of the n strata of every axis
    u = np.empty((n, dims))
    for j in range(dims):
        u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    return u


def apply_parameters(design: ActuatorDesign, values: Mapping) -> ActuatorDesign:
    """``design`` with each ``name -> value`` (SI, or a material name) applied.

    Materials are applied first, so that ``jm`` of a Gent point lands on the new law;
    then the unscoped keys (both membranes), then the ``top.`` / ``bottom.`` ones, so
    that ``bottom.prestretch`` wins over ``prestretch`` whatever the order in the file.
    """

    def rank(item):
        scope, _, key = item[0].rpartition(".")
        return (key != MATERIAL_KEY, scope not in ("", "membrane"))

    items = sorted(values.items(), key=rank)
    for name, value in items:
        scope, _, key = name.rpartition(".")
        if key == MATERIAL_KEY:
            material = make_material(value)
            top, bottom = design.top, design.bottom
            if scope in ("", "membrane", "top"):
                top = replace(top, material=material)
            if scope in ("", "membrane", "bottom"):
                bottom = replace(bottom, material=material)
            design = replace(design, top=top, bottom=bottom)
        else:
            design = override(design, name, value)
    return design


# --- reading ---------------------------------------------------------------------------------


def load_survey(path: str | os.PathLike) -> Survey:
    """Read a survey file (see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The survey file; a relative ``design`` path in it is taken from its folder.

    Returns
    -------
    Survey
        The parsed survey, named after the file's stem unless it has a ``name``.

    Raises
    ------
    hcde.errors.ConfigError
        One line naming the file, the table and the key.
    """

    path = Path(path)
    text = read_text_file(path, "survey file")
    try:
        return loads_survey(text, base_dir=path.parent, source=str(path), default_name=path.stem)
    except ConfigError as exc:
        message = str(exc)
        if not message.startswith(str(path)):
            message = f"{path}: {message}"
        raise type(exc)(message) from exc


def loads_survey(text: str, *, base_dir: str | os.PathLike = ".", source: str = "survey text",
                 default_name: str = "survey") -> Survey:
    """Read a survey from TOML text (see the module docstring).

    Parameters
    ----------
    text : str
        The TOML text of a survey file.
    base_dir : str or os.PathLike, default "."
        Where a relative ``design`` path is taken from.
    source : str, default "survey text"
        Names the text in messages.
    default_name : str, default "survey"
        Name of a survey without a ``name`` key.

    Returns
    -------
    Survey
        The parsed survey.

    Raises
    ------
    hcde.errors.ConfigError
        For invalid TOML, or one line naming the table and key.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"invalid TOML: {' '.join(str(exc).split())}") from exc
    return survey_from_dict(data, base_dir=base_dir, source=source, default_name=default_name)


def survey_from_dict(data: Mapping, *, base_dir: str | os.PathLike = ".", source: str = "",
                     default_name: str = "survey") -> Survey:

    for key in data:
        if key not in TOP_LEVEL_KEYS:
            raise ConfigError(
                f"{key}: unknown top-level key or table; allowed: {', '.join(TOP_LEVEL_KEYS)}"
            )
    design = _design(data.get("design"), Path(base_dir))
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise ConfigError(f"name: must be a string, got {name!r}")
    steps = data.get("steps")
    if steps is not None:
        limits.check("steps", steps)
    parameters = _parameters(_table(data, "parameters"))
    sampling = _sampling(_table(data, "sampling"))
    if sampling.method == "grid":
        for p in parameters:
            if not p.values:
                raise ConfigError(
                    f"[parameters] {p.name}: a grid needs points (or values); add points = N"
                )
    if sampling.method == "grid":
        size = math.prod(len(p.values) for p in parameters)
        if size > MAX_POINTS:
            raise ConfigError(f"[parameters]: the grid has {size} points, more than "
                              f"{MAX_POINTS}; use fewer points or a sampler")
    _check_material_keys(design, parameters)
    metrics_table = _table(data, "metrics")
    if not metrics_table:
        raise ConfigError("[metrics]: no metric given; e.g. free_stroke = { voltage = \"3 kV\" }")
    metrics = parse_metrics(metrics_table)
    optimize = _table(data, "optimize")
    survey = Survey(design=design, parameters=parameters, metrics=metrics, sampling=sampling,
                    name=name, steps=steps, optimize=optimize, source=source)
    # check the optimiser's table now, so that a typo fails before a long survey
    if optimize:

        problem_from_survey(survey)
    return survey


def _check_material_keys(design: ActuatorDesign, parameters) -> None:
    """A material constant (jm, c2_fraction) must fit the base material when no material
    is varied: otherwise every point would fail the same way."""
    if any(p.kind == "text" for p in parameters):
        return
    for p in parameters:
        if p.name.rpartition(".")[2] in ("jm", "c2_fraction"):
            value = p.values[0] if p.values else p.low
            try:
                override(design, p.name, value)
            except ConfigError as exc:
                raise ConfigError(f"[parameters] {p.name}: {' '.join(str(exc).split())}") from exc


def _table(data: Mapping, name: str) -> dict:
    table = data.get(name, {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"[{name}]: must be a table, got {table!r}")
    return dict(table)


def _design(value, base_dir: Path) -> ActuatorDesign:
    if value is None:
        return table1_design()
    if isinstance(value, Mapping):
        try:
            return design_from_dict(value, default_name="design")
        except ConfigError as exc:
            raise type(exc)(f"[design] {exc}") from exc
    if not isinstance(value, str):
        raise ConfigError(f"design: must be a path to a design file or a table, got {value!r}")
    path = Path(value)
    if not path.is_absolute():
        path = base_dir / path
    if not path.exists():
        raise ConfigError(f"design: design file {value!r} not found (looked for {path})")
    return load_design(path)


def _flatten_parameters(table: Mapping) -> list[tuple[str, Mapping]]:
    """[(name, spec)]: dotted keys (bottom.prestretch) arrive as nested tables."""
    out = []
    for key, value in table.items():
        if not isinstance(value, Mapping):
            raise ConfigError(
                f"[parameters] {key}: must be a table such as {{ from = 3.0, to = 5.0, points = 5 }}"
                f" or {{ values = [...] }}, got {value!r}"
            )
        if key in SCOPES and value and all(isinstance(v, Mapping) for v in value.values()) \
                and not (set(value) & set(PARAMETER_KEYS)):
            for sub, spec in value.items():
                out.append((f"{key}.{sub}", spec))
        else:
            out.append((key, value))
    return out


def _parameters(table: Mapping) -> tuple[Parameter, ...]:
    params = []
    seen = set()
    for name, spec in _flatten_parameters(table):
        if name in seen:
            raise ConfigError(f"[parameters] {name}: given twice")
        seen.add(name)
        params.append(_parameter(name, spec))
    return tuple(params)


def _parameter(name: str, spec: Mapping) -> Parameter:
    kind = parameter_kind(name)
    where = f"[parameters] {name}"
    for key in spec:
        if key not in PARAMETER_KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}; allowed: {', '.join(PARAMETER_KEYS)}")
    spacing = spec.get("spacing", "linear")
    if not isinstance(spacing, str) or spacing not in ("linear", "log"):
        raise ConfigError(f"{where}: spacing must be \"linear\" or \"log\", got {spacing!r}")
    if "values" in spec:
        extra = [k for k in ("from", "to", "points") if k in spec]
        if extra:
            raise ConfigError(f"{where}: give either values or from/to/points, not both")
        raw = spec["values"]
        if not isinstance(raw, list) or not raw:
            raise ConfigError(f"{where}: values must be a non-empty array, got {raw!r}")
        if kind == "text":

            values = []
            for v in raw:
                if not isinstance(v, str):
                    raise ConfigError(f"{where}: material names must be strings, got {v!r}")
                try:
                    values.append(make_material(v).name)
                except ConfigError as exc:
                    raise ConfigError(f"{where}: {exc}") from exc
            low = high = None
        else:
            values = [parse_quantity(v, kind, f"{where} values[{i}]") for i, v in enumerate(raw)]
            low, high = min(values), max(values)
        if len(set(values)) != len(values):
            raise ConfigError(f"{where}: values must be distinct, got {raw!r}")
        if spacing == "log" and kind != "text" and low <= 0:
            raise ConfigError(f"{where}: log spacing needs positive values")
        return Parameter(name, kind, tuple(values), low, high, spacing, discrete=True)
    if kind == "text":
        raise ConfigError(f"{where}: a material is given by values = [\"neo-hookean\", ...]")
    for key in ("from", "to"):
        if key not in spec:
            raise ConfigError(f"{where}: missing {key!r}; give from, to and points, or values")
    low = parse_quantity(spec["from"], kind, f"{where} from")
    high = parse_quantity(spec["to"], kind, f"{where} to")
    if not high > low:
        raise ConfigError(f"{where}: 'to' must be above 'from', got {spec['from']!r} to "
                          f"{spec['to']!r}")
    if spacing == "log" and low <= 0:
        raise ConfigError(f"{where}: log spacing needs from > 0")
    values: tuple = ()
    if "points" in spec:
        points = spec["points"]
        if isinstance(points, bool) or not isinstance(points, int) or not 1 <= points <= MAX_POINTS:
            raise ConfigError(f"{where}: points must be an integer in [1, {MAX_POINTS}], got "
                              f"{points!r}")
        if points == 1:
            values = (low,)
        elif spacing == "log":
            values = tuple(float(v) for v in np.geomspace(low, high, points))
        else:
            values = tuple(float(v) for v in np.linspace(low, high, points))
        # the ends exactly as written, the others to 15 digits (1.6 mm, not 1.5999999999999999)
        if points > 1:
            values = (low, *(float(f"{v:.15g}") for v in values[1:-1]), high)
    return Parameter(name, kind, values, low, high, spacing, discrete=False)


def _sampling(table: Mapping) -> Sampling:
    for key in table:
        if key not in SAMPLING_KEYS:
            raise ConfigError(f"[sampling] {key}: unknown key; allowed: {', '.join(SAMPLING_KEYS)}")
    method = table.get("method", "grid")
    if not isinstance(method, str) or method not in SAMPLING_METHODS:
        raise ConfigError(f"[sampling] method: must be one of {', '.join(SAMPLING_METHODS)}; "
                          f"got {method!r}")
    samples = table.get("samples")
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"[sampling] seed: must be an integer >= 0, got {seed!r}")
    if method == "grid":
        if samples is not None:
            raise ConfigError("[sampling] samples: applies to latin-hypercube and random only")
        return Sampling("grid", None, seed)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_POINTS:
        raise ConfigError(f"[sampling] samples: method {method} needs samples = N (an integer "
                          f"in [1, {MAX_POINTS}]), got {samples!r}")
    return Sampling(method, samples, seed)
