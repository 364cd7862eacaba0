"""Design files: TOML with units <-> :class:`~hcde.design.ActuatorDesign` (SI).

The format (key names are a contract shared with the CLI, fitting and surveys)::

    name = "my actuator"          # optional
    based_on = "table1"           # optional: take what is not given from a named set
    [membrane]                    # both membranes; [top] / [bottom] override any key
    ring_radius = "10 mm"
    prestretch = 4.0              # a/A, equal-biaxial
    thickness = "60.6 um"         # prestretched
    material = "neo-hookean"      # "gent" (jm), "mooney-rivlin" (c2_fraction, or c1 and c2),
                                  # "ogden" (shares = [...], exponents = [...]),
                                  # "yeoh" (k2 = C20 / C10, k3 = C30 / C10)
    shear_modulus = "12.5 kPa"    # or field_unit = "1.73e7 V/m" (= sqrt(mu/eps)), not both
    relative_permittivity = 4.7
    density = "960 kg/m^3"        # optional (default 960 kg/m^3; 0: no membrane inertia)
    [[membrane.branches]]         # optional viscous branches; [[top.branches]] overrides
    shear_modulus = "56.4 kPa"
    relaxation_time = "0.82 s"
    [fluid]
    apex_height = "1.78 mm"       # rest apex height h0; or volume = "563.53 mm^3", not both
    fluid = "silicone-grease"     # optional: a named fluid (hcde.materials.fluids.FLUIDS)
                                  # gives density and viscosity; keys given beside it win
    density = "1000 kg/m^3"       # optional (default 1000 kg/m^3; 0: no fluid inertia)
    viscosity = "100 Pa s"        # optional (default 1 mPa s; 0: no viscous damping)
    [history]                     # optional: before t = 0 of the time-dependent commands
    prestretched = "3 days"       # the flat prestretch held this long, then
    filled = "1 h"                # the fill held this long (default: relaxed at rest)

``material`` may also name a material set (:data:`hcde.materials.sets.MATERIAL_SETS`,
``hcde materials``): its law, constants, shear modulus and permittivity, unless given.
A viscoelastic VHB 4910 set, by its full name (``"vhb4910-hossain2012"``) or by the
name of its parameter set (:data:`hcde.time.PARAMETER_SETS`: ``"hossain2012"``,
``"wang2016"``), brings its viscous branches too (unless ``branches`` are given).

Every value must be given: a key missing from the file is an error that names
it, so that no value is taken from elsewhere unseen. A file may instead start
from a named parameter set (:data:`hcde.design.NAMED_DESIGNS`) with the
top-level key ``based_on = "table1"``: what it does not give is then taken
from that set and listed in the design's ``inherited`` (the CLI prints it).
Material constants of a law (``jm``, ``c2_fraction``, ...) keep the law's own
defaults when absent.
Every error is a one-line :class:`~hcde.errors.ConfigError` (or its subclass
:class:`~hcde.errors.UnitError`) whose message starts with the table and the
key, e.g. ``[top] thickness: must be ...``, so that a typo in a long file is
found without a traceback.
"""

from __future__ import annotations

import functools
import math
import numbers
import os
import re
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

from hcde.design import (
    EPSILON_0,
    ActuatorDesign,
    MembraneDesign,
    check_grid_tolerance,
    named_design,
    table1_design,
)
from hcde.errors import ConfigError
from hcde.io.timekeys import HISTORY_KEYS, time_fields
from hcde.io.writing import design_to_dict, dump_design  # noqa: F401 (this module's API too)
from hcde.materials import Gent, MooneyRivlin, Yeoh, make_material
from hcde.materials.branches import ViscousBranch
from hcde.materials.sets import MATERIAL_SETS, expand_material_sets, material_set
from hcde.materials.viscous_sets import PARAMETER_SETS, parameter_set
from hcde.specs import specs_from_table
from hcde.units import parse_quantity, quoted, shown_range

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: Unit kind of every numeric design-file key (membrane keys, then fluid keys).
KEY_KINDS: dict[str, str] = {
    "ring_radius": "length",
    "prestretch": "dimensionless",
    "thickness": "length",
    "shear_modulus": "pressure",
    "field_unit": "field",
    "relative_permittivity": "dimensionless",
    "jm": "dimensionless",
    "c1": "pressure",
    "c2": "pressure",
    "c2_fraction": "dimensionless",
    "k2": "dimensionless",
    "k3": "dimensionless",
    "apex_height": "length",
    "volume": "volume",
}

#: physically meaningful range [low, high] of a design value given in SI, checked where
#: designs come in (design files, override); the designs themselves only need > 0,
#: because hcde also builds normalised ones (mu = 1 Pa, eps_r = 1) internally
PHYSICAL_RANGES: dict[str, tuple[float, float, str]] = {
    "ring_radius": (1e-6, 10.0, "m"),
    "thickness": (1e-9, 0.1, "m"),
    "shear_modulus": (1.0, 1e9, "Pa"),
    "field_unit": (1e2, 1e11, "V/m"),
    "relative_permittivity": (1.0, 1e5, ""),
    "c1": (0.0, 1e9, "Pa"),
    "c2": (0.0, 1e9, "Pa"),
    "apex_height": (1e-9, 50.0, "m"),
    "volume": (1e-24, 1e3, "m^3"),
}

#: material constants each built-in law accepts in a design file
MATERIAL_CONSTANTS: dict[str, tuple[str, ...]] = {
    "neo-hookean": (),
    "gent": ("jm",),
    "mooney-rivlin": ("c2_fraction", "c1", "c2"),
    "ogden": ("shares", "exponents"),
    "yeoh": ("k2", "k3"),
}

MEMBRANE_KEYS: tuple[str, ...] = (
    "ring_radius",
    "prestretch",
    "thickness",
    "material",
    "jm",
    "c2_fraction",
    "c1",
    "c2",
    "shares",
    "exponents",
    "k2",
    "k3",
    "shear_modulus",
    "field_unit",
    "relative_permittivity",
    "density",
    "branches",
)
FLUID_KEYS: tuple[str, ...] = ("apex_height", "volume")
#: keys of [fluid] beyond the fluid's amount, and of [history]
FLUID_EXTRA_KEYS: tuple[str, ...] = ("density", "viscosity", "fluid")
BRANCH_KEYS: tuple[str, ...] = ("shear_modulus", "relaxation_time")
TOP_LEVEL_KEYS: tuple[str, ...] = ("name", "based_on", "grid_tolerance", "membrane", "top",
                                   "bottom", "fluid", "history", "spec")

#: what every membrane needs (any one key of a group), then the fluid's need
REQUIRED_MEMBRANE_KEYS: tuple[tuple[str, ...], ...] = (
    ("ring_radius",),
    ("prestretch",),
    ("thickness",),
    ("material",),
    ("shear_modulus", "field_unit", "c1", "c2"),
    ("relative_permittivity",),
)
REQUIRED_FLUID_KEYS: tuple[str, ...] = ("apex_height", "volume")

_ALL_CONSTANTS = frozenset(k for keys in MATERIAL_CONSTANTS.values() for k in keys)
# keys that set mu: a [top] table giving one of them replaces all of them from [membrane]
_MODULUS_KEYS = frozenset({"shear_modulus", "field_unit", "c1", "c2"})
# units suggested when a unit is missing, where the kind's display unit would be odd
_EXAMPLE_UNITS = {"thickness": "µm"}


@functools.lru_cache(maxsize=1)
def _table1() -> ActuatorDesign:
    return table1_design()


# --- reading -----------------------------------------------------------------------------


def read_text_file(path: Path, what: str) -> str:
    """The UTF-8 text of a configuration file; a one-line ConfigError naming it otherwise."""
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: {what} is not UTF-8 text: {exc}") from exc


def load_design(path: str | os.PathLike | None) -> ActuatorDesign:
    """Read a design file (TOML with units); ``None`` gives :func:`~hcde.design.table1_design`.

    Without a ``name`` key the design is named after the file's stem (or
    ``"table1"`` when it equals Table 1).

    Parameters
    ----------
    path : str or os.PathLike or None
        The design file, or None for Table 1.

    Returns
    -------
    ActuatorDesign
        The design, SI.

    Raises
    ------
    hcde.errors.ConfigError
        One line naming the table and key, followed by the path
        (:class:`~hcde.errors.UnitError` for a wrong or missing unit).
    """
    if path is None:
        return table1_design()
    path = Path(path)
    text = read_text_file(path, "design file")
    data = _parse_toml(text, str(path))
    try:
        return design_from_dict(data, default_name=path.stem)
    except ConfigError as exc:
        raise type(exc)(f"{exc} (in {path})") from exc


def loads_design(text: str) -> ActuatorDesign:
    """Read a design from TOML text (see :func:`load_design`).

    Parameters
    ----------
    text : str
        The TOML text of a design file.

    Returns
    -------
    ActuatorDesign
        The design, SI; named ``"design"`` without a ``name`` key (``"table1"`` when
        it equals Table 1).

    Raises
    ------
    hcde.errors.ConfigError
        For invalid TOML or an invalid design, one line naming the table and key.

    Examples
    --------
    >>> from hcde.io import loads_design
    >>> design = loads_design('''
    ... [membrane]
    ... ring_radius = "10 mm"
    ... prestretch = 4.0
    ... thickness = "60.6 um"
    ... material = "neo-hookean"
    ... shear_modulus = "15 kPa"
    ... relative_permittivity = 4.7
    ... [fluid]
    ... apex_height = "1.78 mm"
    ... ''')
    >>> design.top.shear_modulus, design.apex_height
    (15000.0, 0.00178)
    """
    return design_from_dict(_parse_toml(text, "design text"))


def _parse_toml(text: str, source: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = " ".join(str(exc).split())
        raise ConfigError(f"{source}: invalid TOML: {message}") from exc


def design_from_dict(data: Mapping, *, default_name: str = "design") -> ActuatorDesign:
    """Build a design from the parsed TOML tables (values as in a design file, with units).

    Parameters
    ----------
    data : Mapping
        The tables of a design file: ``name``, ``based_on``, ``[membrane]`` (or
        ``[top]`` and ``[bottom]``), ``[fluid]``, ``[history]``.
    default_name : str, default "design"
        Names a design without a ``name`` key, unless the design equals Table 1,
        which is then named ``"table1"`` like :func:`~hcde.design.table1_design`.

    Returns
    -------
    ActuatorDesign
        The design, SI.

    Raises
    ------
    hcde.errors.ConfigError
        One line naming the table and key of an unknown key, a missing value or a
        value out of range (:class:`~hcde.errors.UnitError` for a unit).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"design: expected a table of keys, got {type(data).__name__}")
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            raise ConfigError(
                f"{key}: unknown top-level key or table; allowed: name, based_on, "
                "grid_tolerance, [membrane], [top], [bottom], [fluid], [history], [spec]"
            )
    tables = {}
    if isinstance(data.get("fluid"), str):
        # fluid = "silicone-grease" at the top level (no [fluid] table: based_on gives the
        # fluid's amount) names the fluid, as [fluid] fluid = "..." does
        data = {**data, "fluid": {"fluid": data["fluid"]}}
    for table in ("membrane", "top", "bottom", "fluid", "history"):
        if table in data:
            if not isinstance(data[table], Mapping):
                raise ConfigError(
                    f"[{table}]: must be a table ([{table}] header with keys), got {data[table]!r}"
                )
            allowed = {"fluid": FLUID_KEYS + FLUID_EXTRA_KEYS,
                       "history": HISTORY_KEYS}.get(table, MEMBRANE_KEYS)
            _check_keys(f"[{table}]", data[table], allowed)
            tables[table] = dict(data[table])
    # material = "vhb4910-wang2012": a named set stands for its law and constants

    # where design files take viscous branches, a viscoelastic set brings its branches too
    tables = expand_material_sets(tables, branches="branches" in MEMBRANE_KEYS)

    based_on = data.get("based_on")
    if based_on is None:
        _require_complete(tables)
        inherited: dict[str, str] = {}
    else:
        tables, inherited = _inherit(tables, based_on)

    base = tables.get("membrane", {})
    top = _membrane("[top]", base, tables.get("top"))
    bottom = _membrane("[bottom]", base, tables.get("bottom"))
    fluid_table = tables.get("fluid", {})
    apex_height, volume = _fluid({k: v for k, v in fluid_table.items() if k in FLUID_KEYS})
    time_keys = time_fields(fluid_table, data.get("history", {}))

    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise ConfigError(f"name: must be a string, got {name!r}")
    try:
        design = ActuatorDesign(
            top=top, bottom=bottom, apex_height=apex_height, volume=volume, name=name or "design",
            **time_keys,
        )
    except ConfigError as exc:
        raise _wrap(exc, FLUID_KEYS, lambda key: "[fluid]", tables.get("fluid", {})) from exc
    if name is None:
        unnamed_table1 = replace(design, name=_table1().name) == _table1()
        design = replace(design, name=_table1().name if unnamed_table1 else default_name)
    spec = specs_from_table(data["spec"]) if "spec" in data else ()
    tol = data.get("grid_tolerance")
    tol = None if tol is None else check_grid_tolerance(tol)
    return replace(design, inherited=tuple(inherited.items()), spec=spec, grid_tolerance=tol)


def _side_keys(tables: dict, side: str) -> set:
    """Keys that reach the ``side`` ("top" or "bottom") membrane from [membrane] and [side]."""
    return set(tables.get("membrane", {})) | set(tables.get(side, {}))


def _missing(tables: dict) -> list[tuple[str, tuple[str, ...]]]:
    """[(table, key group)] of the required keys the tables lack ("[membrane]" if both
    membranes lack it, else "[top]" or "[bottom]"; "[fluid]" for the fluid)."""
    missing = []
    for group in REQUIRED_MEMBRANE_KEYS:
        lacking = [side for side in ("top", "bottom") if not set(group) & _side_keys(tables, side)
                   and not (group[0] == "shear_modulus" and _names_set(tables, side))]
        if len(lacking) == 2:
            missing.append(("[membrane]", group))
        elif lacking:
            missing.append((f"[{lacking[0]}]", group))
    if not set(REQUIRED_FLUID_KEYS) & set(tables.get("fluid", {})):
        missing.append(("[fluid]", REQUIRED_FLUID_KEYS))
    return missing


def _names_set(tables: dict, side: str) -> bool:
    """Whether the ``side`` membrane's material names a viscoelastic parameter set (which
    gives the shear modulus)."""
    material = tables.get(side, {}).get("material", tables.get("membrane", {}).get("material"))
    return _parameter_set(material) is not None


def _parameter_set(name):
    """The built-in viscoelastic parameter set a material name picks, or None."""

    return PARAMETER_SETS.get(name.strip().lower()) if isinstance(name, str) else None


def _branches(value, origin: str) -> tuple:
    """The viscous branches of an array of tables [[membrane.branches]]."""

    where = f"{origin} branches"
    if not isinstance(value, list) or not all(isinstance(b, Mapping) for b in value):
        raise ConfigError(f"{where}: must be an array of tables ([[membrane.branches]] with "
                          f"shear_modulus and relaxation_time), got {value!r}")
    out = []
    for i, entry in enumerate(value):
        _check_keys(f"{where}[{i}]", entry, BRANCH_KEYS)
        for key in BRANCH_KEYS:
            if key not in entry:
                raise ConfigError(f"{where}[{i}] {key}: missing")
        modulus = parse_quantity(entry["shear_modulus"], "pressure", f"{where}[{i}] shear_modulus")
        time = parse_quantity(entry["relaxation_time"], "time", f"{where}[{i}] relaxation_time")
        try:
            out.append(ViscousBranch(modulus, time))
        except ConfigError as exc:
            raise ConfigError(f"{where}[{i}]: {exc}") from exc
    return tuple(out)


def _group_text(group: tuple[str, ...]) -> str:
    """"thickness", "shear_modulus (or field_unit, c1, c2)"."""
    return group[0] + (f" (or {', '.join(group[1:])})" if len(group) > 1 else "")


def _require_complete(tables: dict) -> None:
    missing = _missing(tables)
    if missing:
        by_table: dict[str, list[str]] = {}
        for table, group in missing:
            by_table.setdefault(table, []).append(_group_text(group))
        listed = "; ".join(f"{table} {', '.join(keys)}" for table, keys in by_table.items())
        raise ConfigError(
            f"missing {listed}; give every value, or start from a named set with "
            'based_on = "table1" (its values are then listed)'
        )


def _inherit(tables: dict, based_on) -> tuple[dict, dict[str, str]]:
    """The tables completed from the named design ``based_on``, and what was taken:
    {override-style key ("shear_modulus", "bottom.thickness", "apex_height"): value text}."""
    base = design_to_dict(named_design(based_on).design)
    base_side = {"top": base.get("membrane") or base["top"],
                 "bottom": base.get("membrane") or base["bottom"]}
    tables = {k: dict(v) for k, v in tables.items()}
    inherited: dict[str, str] = {}
    for table, group in _missing(tables):
        if table == "[fluid]":
            key = next(k for k in group if k in base["fluid"])
            tables.setdefault("fluid", {})[key] = base["fluid"][key]
            inherited[key] = base["fluid"][key]
            continue
        sides = ("top", "bottom") if table == "[membrane]" else (table.strip("[]"),)
        takes = [(side, _base_entries(base_side[side], group, tables, side)) for side in sides]
        if len(sides) == 2 and takes[0][1] == takes[1][1]:
            takes = [("membrane", takes[0][1])]  # one value for both: one shared entry
        for target, entries in takes:
            tables.setdefault(target, {}).update(entries)
            prefix = "" if target == "membrane" else f"{target}."
            inherited.update({prefix + k: _shown(v) for k, v in entries.items()})
    return tables, inherited


def _base_entries(base: dict, group: tuple[str, ...], tables: dict, side: str) -> dict:
    """The entries of ``base`` that fill a missing key group; a material comes with its
    constants unless the file gives some."""
    key = next(k for k in group if k in base)
    entries = {key: base[key]}
    if key == "material":
        given = _side_keys(tables, side)
        constants = MATERIAL_CONSTANTS.get(base["material"], ())
        if not set(constants) & given:
            entries.update({k: base[k] for k in constants if k in base})
    return entries


def _shown(value) -> str:
    return value if isinstance(value, str) else repr(value)


def check_range(key: str, value: float, where: str, given=None) -> float:
    """``value`` if it lies in :data:`PHYSICAL_RANGES` of ``key``; a one-line ConfigError
    naming ``where`` (e.g. "[top] shear_modulus") and the allowed range otherwise."""
    if key not in PHYSICAL_RANGES:
        return value
    low, high, unit = PHYSICAL_RANGES[key]
    if math.isfinite(value) and low <= value <= high:
        return value
    kind = _RANGE_KINDS.get(unit)
    if kind is not None:
        rng = shown_range(low, high, kind)
        got = quoted(value, kind) if math.isfinite(value) else repr(value)
    else:
        u = f" {unit}" if unit else ""
        rng = f"[{low:g}{u}, {high:g}{u}]"
        got = f"{value!r}{u}"
    given = f" (given as {given!r})" if isinstance(given, str) else ""
    raise ConfigError(f"{where}: must be in {rng}, a physically meaningful range; got {got}{given}")


#: the kind of each SI unit of PHYSICAL_RANGES, so that a range is written in the units of
#: the text output (mm, mm^3, MV/m) rather than in metres
_RANGE_KINDS = {"m": "length", "m^3": "volume", "V/m": "field"}


def _check_keys(table: str, entries: Mapping, allowed: tuple[str, ...]) -> None:
    for key in entries:
        if key not in allowed:
            raise ConfigError(f"{table} {key}: unknown key; allowed keys: {', '.join(allowed)}")


def _canonical_material(name, where: str) -> str:
    if not isinstance(name, str):
        raise ConfigError(f'{where} material: must be a string such as "gent", got {name!r}')
    if _parameter_set(name) is not None:
        return _parameter_set(name).name
    try:
        return make_material(name).name
    except ConfigError as exc:

        head, got, tail = _strip_key(str(exc), "material").partition("; got")
        sets = f", or a named set ({', '.join(MATERIAL_SETS)}: see hcde materials)"
        raise ConfigError(f"{where} material: {head}{sets}{got}{tail}") from exc


def _membrane(table: str, base: dict, own: dict | None) -> MembraneDesign:
    """One membrane from the [membrane] keys overridden by its own [top]/[bottom] keys."""
    entries: dict[str, tuple[object, str]] = {k: (v, "[membrane]") for k, v in base.items()}
    base_material = _canonical_material(base.get("material", "neo-hookean"), "[membrane]")
    if "branches" in (own or {}):
        base = {k: v for k, v in base.items() if k != "branches"}
    if own is not None:
        if "material" in own:
            # constants of the shared law do not carry over to another law
            if _canonical_material(own["material"], table) != base_material:
                entries = {k: e for k, e in entries.items() if k not in _ALL_CONSTANTS}
        if _MODULUS_KEYS & own.keys():
            entries = {k: e for k, e in entries.items() if k not in _MODULUS_KEYS}
        entries.update({k: (v, table) for k, v in own.items()})
    fallback = table if own is not None else "[membrane]"

    def where(key: str) -> str:
        return entries[key][1] if key in entries else fallback

    def get(key: str, default: float | None = None) -> float | None:
        if key not in entries:
            return default
        value, origin = entries[key]
        number = parse_quantity(
            value, KEY_KINDS[key], f"{origin} {key}", example_unit=_EXAMPLE_UNITS.get(key)
        )
        return check_range(key, number, f"{origin} {key}", value)

    def need(key: str, also: str = "") -> float:
        # the file-level check names missing keys first; this catches what a change of
        # law drops on one side (e.g. c1/c2 of [membrane] under a [bottom] neo-hookean)
        if key not in entries:
            raise ConfigError(f"{where(key)} {key}: missing{also}; every value must be given "
                              '(or based_on = "table1")')
        return get(key)

    material_name = (
        _canonical_material(entries["material"][0], where("material"))
        if "material" in entries
        else "neo-hookean"
    )
    pset = _parameter_set(material_name)
    set_constants: dict[str, object] = {}
    if pset is not None:
        # a VHB parameter set: its equilibrium law, modulus and branches, unless given
        material_name = pset.equilibrium["hcde_law"]
        set_constants = dict(pset.equilibrium["hcde_constants"])
    for key in entries:
        if key in _ALL_CONSTANTS and key not in MATERIAL_CONSTANTS[material_name]:
            takes = ", ".join(MATERIAL_CONSTANTS[material_name]) or "no constants"
            raise ConfigError(
                f"{where(key)} {key}: not a constant of material {material_name} "
                f"(which takes {takes})"
            )

    relative_permittivity = need("relative_permittivity")
    shear_modulus = get("shear_modulus")
    if pset is not None and shear_modulus is None and "field_unit" not in entries:
        shear_modulus = pset.shear_modulus
    field_unit = get("field_unit")
    if shear_modulus is not None and field_unit is not None:
        raise ConfigError(
            f"{where('field_unit')} field_unit: give either shear_modulus or field_unit "
            "(= sqrt(shear_modulus / permittivity)), not both"
        )
    if field_unit is not None:
        if field_unit <= 0:
            raise ConfigError(f"{where('field_unit')} field_unit: must be > 0, got {field_unit!r}")
        # the same expression as MembraneDesign.with_field_unit, so that Table 1 is reproduced
        shear_modulus = field_unit**2 * (relative_permittivity * EPSILON_0)

    constants: dict[str, object] = dict(set_constants)
    if material_name == "gent" and "jm" in entries:
        constants["jm"] = get("jm")
    elif material_name == "mooney-rivlin":
        shear_modulus, constants = _mooney_rivlin(entries, get, where, shear_modulus)
    elif material_name == "ogden":
        for key in ("shares", "exponents"):
            if key in entries:
                constants[key] = _number_list(*entries[key], key)
    elif material_name == "yeoh":
        constants.update({key: get(key) for key in ("k2", "k3") if key in entries})
    try:
        material = make_material(material_name, **constants)
    except ConfigError as exc:
        raise _wrap(exc, MEMBRANE_KEYS, where, entries, default_key="material") from exc

    if shear_modulus is None:
        need("shear_modulus", " (or field_unit)")
    geometry = {key: need(key) for key in ("ring_radius", "prestretch", "thickness")}
    extra: dict[str, object] = {}
    if "branches" in entries:
        extra["branches"] = _branches(*entries["branches"])
    elif pset is not None:
        extra["branches"] = pset.branches
    if "density" in entries:
        value, origin = entries["density"]
        extra["density"] = parse_quantity(value, "density", f"{origin} density")
    try:
        return MembraneDesign(
            **geometry,
            material=material,
            shear_modulus=shear_modulus,
            relative_permittivity=relative_permittivity,
            **extra,
        )
    except ConfigError as exc:
        raise _wrap(exc, MEMBRANE_KEYS, where, entries) from exc


def _mooney_rivlin(entries, get, where, shear_modulus):
    """(mu, constants) of a Mooney-Rivlin membrane given by c2_fraction or by c1 and c2."""
    given = [k for k in ("c1", "c2") if k in entries]
    if not given:
        given_fraction = "c2_fraction" in entries
        return shear_modulus, ({"c2_fraction": get("c2_fraction")} if given_fraction else {})
    if "c2_fraction" in entries:
        raise ConfigError(
            f"{where('c2_fraction')} c2_fraction: give either c2_fraction or c1 and c2, not both"
        )
    if len(given) == 1:
        missing = "c2" if given == ["c1"] else "c1"
        raise ConfigError(
            f"{where(given[0])} {given[0]}: give both c1 and c2 ({missing} is missing)"
        )
    c1, c2 = get("c1"), get("c2")
    if c1 < 0 or c2 < 0 or c1 + c2 <= 0:
        raise ConfigError(
            f"{where('c1')} c1: c1 and c2 must be >= 0 with c1 + c2 > 0; got c1 = {c1!r} Pa, "
            f"c2 = {c2!r} Pa"
        )
    mu = 2.0 * (c1 + c2)
    if shear_modulus is not None:
        if abs(mu - shear_modulus) > 1e-9 * abs(shear_modulus):
            key = "field_unit" if "field_unit" in entries else "shear_modulus"
            raise ConfigError(
                f"{where('c1')} c1: 2 (c1 + c2) = {mu!r} Pa differs from the shear modulus "
                f"{shear_modulus!r} Pa given by {where(key)} {key}; give only one of them"
            )
        mu = shear_modulus
    return mu, {"c2_fraction": min(1.0, 2.0 * c2 / mu)}


def _number_list(value, origin: str, key: str) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise ConfigError(
            f"{origin} {key}: must be an array of numbers such as [1.0], got {value!r}"
        )
    return tuple(
        parse_quantity(v, "dimensionless", f"{origin} {key}[{i}]") for i, v in enumerate(value)
    )


def _fluid(table: dict) -> tuple[float | None, float | None]:
    if "apex_height" in table and "volume" in table:
        raise ConfigError("[fluid] volume: give exactly one of apex_height or volume, not both")
    for key in ("volume", "apex_height"):
        if key in table:
            where = f"[fluid] {key}"
            value = check_range(key, parse_quantity(table[key], KEY_KINDS[key], where), where,
                                table[key])
            return (None, value) if key == "volume" else (value, None)
    raise ConfigError("[fluid] apex_height: missing (or volume); every value must be given")


def _strip_key(message: str, key: str) -> str:
    """'thickness must be ...' -> 'must be ...' (the key is already in the prefix)."""
    message = " ".join(message.split())
    for sep in (" ", ": "):
        if message.startswith(key + sep) and message[len(key) + len(sep) :].startswith("must"):
            return message[len(key) + len(sep) :]
    return message


def _wrap(exc: ConfigError, keys, where, entries, *, default_key: str | None = None):
    """A copy of a dataclass/material error prefixed by the table and key it is about."""
    message = str(exc)
    if message.startswith("["):  # already names its table
        return type(exc)(message)
    found = [
        (m.start(), key) for key in keys if (m := re.search(rf"\b{re.escape(key)}\b", message))
    ]
    key = min(found)[1] if found else default_key
    if key is None:
        return type(exc)(f"{where('')} {' '.join(message.split())}".strip())
    text = _strip_key(message, key)
    raw = entries.get(key)
    if isinstance(raw, tuple):
        raw = raw[0]
    if isinstance(raw, str):
        text += f" (given as {raw!r})"
    return type(exc)(f"{where(key)} {key}: {text}")


# --- overriding one key ------------------------------------------------------------------


def _allowed_override_keys() -> str:
    membrane = [k for k in KEY_KINDS if k not in FLUID_KEYS]
    prefixed = [f"{side}.{k}" for side in ("top", "bottom") for k in membrane]
    return ", ".join([*KEY_KINDS, *prefixed])


def _set_membrane_key(
    membrane: MembraneDesign, key: str, value: float, side: str
) -> MembraneDesign:
    material = membrane.material
    if key in ("ring_radius", "prestretch", "thickness", "shear_modulus", "relative_permittivity"):
        # relative_permittivity keeps mu (not sqrt(mu/eps)): mu is the elastomer's property
        return replace(membrane, **{key: value})
    if key == "field_unit":
        return membrane.with_field_unit(value)
    if key == "jm":
        if not isinstance(material, Gent):
            raise ConfigError(
                f"jm: applies to material gent only; the {side} membrane is {material.name}"
            )
        return replace(membrane, material=replace(material, jm=value))
    if key in ("k2", "k3"):
        if not isinstance(material, Yeoh):
            raise ConfigError(
                f"{key}: applies to material yeoh only; the {side} membrane is {material.name}"
            )
        return replace(membrane, material=replace(material, **{key: value}))
    if key in ("c2_fraction", "c1", "c2"):
        if not isinstance(material, MooneyRivlin):
            raise ConfigError(
                f"{key}: applies to material mooney-rivlin only; the {side} membrane is "
                f"{material.name}"
            )
        if key == "c2_fraction":
            return replace(membrane, material=replace(material, c2_fraction=value))
        mu, fraction = membrane.shear_modulus, material.c2_fraction
        c1, c2 = 0.5 * (1.0 - fraction) * mu, 0.5 * fraction * mu
        c1, c2 = (value, c2) if key == "c1" else (c1, value)
        if c1 < 0 or c2 < 0 or c1 + c2 <= 0:
            raise ConfigError(f"{key}: c1 and c2 must be >= 0 with c1 + c2 > 0; got {value!r} Pa")
        mu = 2.0 * (c1 + c2)
        return replace(
            membrane, shear_modulus=mu, material=replace(material, c2_fraction=2.0 * c2 / mu)
        )
    raise AssertionError(key)  # pragma: no cover - guarded by override()


def override(design: ActuatorDesign, key: str, value_si: float) -> ActuatorDesign:
    """A copy of a design with one design-file key set to a value in SI.

    Membrane keys (``"shear_modulus"``, ``"prestretch"``, ``"jm"``, ...) apply to
    both membranes, or to one with the prefix ``"top."`` or ``"bottom."``
    (``"bottom.prestretch"``). ``"apex_height"`` [m] and ``"volume"`` [m^3] set
    the fluid and clear the other one. ``"field_unit"`` [V/m] sets mu at fixed
    permittivity; ``"relative_permittivity"`` keeps mu. ``"c1"`` / ``"c2"`` [Pa]
    change one Mooney-Rivlin constant and keep the other.

    Parameters
    ----------
    design : ActuatorDesign
        The design to change.
    key : str
        A key of :data:`KEY_KINDS`, optionally prefixed ``"top."`` or ``"bottom."``.
    value_si : float
        The value in the SI unit of the key's kind (see :data:`KEY_KINDS`).

    Returns
    -------
    ActuatorDesign
        The changed design (checked again).

    Raises
    ------
    hcde.errors.ConfigError
        For an unknown key, a value that is not a finite number, or a value out of
        the key's range.
    """
    if not isinstance(key, str):
        raise ConfigError(f"override key must be a string, got {key!r}")
    scope, _, name = key.strip().rpartition(".")
    if scope not in ("", "top", "bottom", "membrane") or name not in KEY_KINDS:
        raise ConfigError(f"{key}: unknown design key; allowed: {_allowed_override_keys()}")
    if isinstance(value_si, bool) or not isinstance(value_si, numbers.Real):
        raise ConfigError(f"{key}: expected a number in SI units, got {value_si!r}")
    value = float(value_si)
    if not math.isfinite(value):
        raise ConfigError(f"{key}: must be a finite number, got {value_si!r}")
    check_range(name, value, key)
    try:
        if name in FLUID_KEYS:
            if scope:
                raise ConfigError(f"{key}: {name} is a fluid key and takes no membrane prefix")
            if name == "apex_height":
                return replace(design, apex_height=value, volume=None)
            return replace(design, apex_height=None, volume=value)
        top, bottom = design.top, design.bottom
        if scope in ("", "membrane", "top"):
            top = _set_membrane_key(top, name, value, "top")
        if scope in ("", "membrane", "bottom"):
            bottom = _set_membrane_key(bottom, name, value, "bottom")
        return replace(design, top=top, bottom=bottom)
    except ConfigError as exc:
        message = " ".join(str(exc).split())
        if message.startswith(f"{key}:"):
            raise
        if message.startswith(f"{name}: "):
            message = message[len(name) + 2 :]
        elif message.startswith(f"{name} must"):
            message = message[len(name) + 1 :]
        raise type(exc)(f"{key}: {message}") from exc


def with_material_set(design: ActuatorDesign, key: str, name: str, *,
                      branches: bool = True) -> ActuatorDesign:
    """A copy of a design with a membrane's material replaced by a named material set.

    The set (``hcde materials``) gives the law and its constants, ``shear_modulus`` and
    ``relative_permittivity``; with ``branches`` a viscoelastic set also gives its viscous
    branches (an elastic set, none). The geometry (ring radius, prestretch, thickness) and
    the fluid are kept.

    Parameters
    ----------
    design : ActuatorDesign
        The design to change.
    key : str
        ``"material"`` (both membranes), ``"top.material"`` or ``"bottom.material"``.
    name : str
        A key of :data:`hcde.materials.sets.MATERIAL_SETS`, e.g. ``"vhb4910-wang2016"``.
    branches : bool, default True
        Whether a viscoelastic set brings its viscous branches.

    Returns
    -------
    ActuatorDesign
        The changed design (checked again).

    Raises
    ------
    hcde.errors.ConfigError
        For a key other than those, or an unknown set (the message lists the known ones).
    """
    scope, _, base = str(key).strip().rpartition(".")
    if base != "material" or scope not in ("", "membrane", "top", "bottom"):
        raise ConfigError(f"{key}: not a material key; give material, top.material or "
                          "bottom.material")
    named = material_set(name)
    extra = ()
    if branches and named.viscoelastic is not None:
        extra = tuple(parameter_set(named.viscoelastic).branches)

    def changed(membrane: MembraneDesign) -> MembraneDesign:
        return replace(membrane, material=named.material(), shear_modulus=named.shear_modulus,
                       relative_permittivity=named.relative_permittivity, branches=extra)

    top = changed(design.top) if scope != "bottom" else design.top
    bottom = changed(design.bottom) if scope != "top" else design.bottom
    return replace(design, top=top, bottom=bottom)
