"""Design files written: :class:`~hcde.design.ActuatorDesign` (SI) -> TOML with units.

:func:`dump_design` writes a file that :func:`hcde.io.config.load_design` reads back to
the same design.
"""

from __future__ import annotations

import json
import math
import numbers

from hcde.design import ActuatorDesign, MembraneDesign
from hcde.errors import ConfigError
from hcde.io.timekeys import HISTORY_KEYS
from hcde.materials import MATERIALS
from hcde.units import SI_UNITS, format_quantity, parse_quantity

# densities not written by dump_design when they are the defaults (a design without them)
_DEFAULT_MEMBRANE_DENSITY = MembraneDesign.__dataclass_fields__["density"].default
_DEFAULT_FLUID_DENSITY = ActuatorDesign.__dataclass_fields__["fluid_density"].default
_DEFAULT_FLUID_VISCOSITY = ActuatorDesign.__dataclass_fields__["fluid_viscosity"].default
# units written by dump_design (format_quantity's display units otherwise)
_DUMP_UNITS = {"thickness": "µm"}


def _exact_text(value: float, kind: str, unit: str | None = None) -> str:
    """Text with a unit that parses back to exactly ``value`` (SI units if needed)."""
    text = format_quantity(value, kind, unit)
    if parse_quantity(text, kind, "value") != value:
        text = format_quantity(value, kind, SI_UNITS[kind])
    return text


def _membrane_dict(membrane: MembraneDesign, table: str) -> dict:
    material = membrane.material
    if type(material) not in MATERIALS.values():
        raise ConfigError(
            f"{table} material: a {type(material).__name__} cannot be written to a design file "
            "(only the built-in laws: " + ", ".join(MATERIALS) + ")"
        )
    out: dict[str, object] = {
        "ring_radius": _exact_text(membrane.ring_radius, "length"),
        "prestretch": float(membrane.prestretch),
        "thickness": _exact_text(membrane.thickness, "length", _DUMP_UNITS["thickness"]),
        "material": material.name,
    }
    for key, value in material.describe().items():
        if key != "material":
            out[key] = [float(v) for v in value] if isinstance(value, list) else float(value)
    out["shear_modulus"] = _exact_text(membrane.shear_modulus, "pressure")
    out["relative_permittivity"] = float(membrane.relative_permittivity)
    if membrane.density != _DEFAULT_MEMBRANE_DENSITY:
        out["density"] = _exact_text(membrane.density, "density")
    if membrane.branches:
        out["branches"] = [{"shear_modulus": _exact_text(b.shear_modulus, "pressure"),
                            "relaxation_time": _exact_text(b.relaxation_time, "time")}
                           for b in membrane.branches]
    return out


def design_to_dict(design: ActuatorDesign) -> dict:
    """The design as design-file tables: strings with units, pure numbers as floats.

    A membrane's viscous branches are a list of tables under ``"branches"``;
    densities other than the defaults are written. Every value reads back to
    exactly the same float.

    Parameters
    ----------
    design : ActuatorDesign
        The design; only the built-in material laws can be written.

    Returns
    -------
    dict
        ``{"name", "membrane"}`` when both membranes are equal, else ``{"name",
        "top", "bottom"}``, then ``"fluid"`` and, if set, ``"history"``.

    Raises
    ------
    hcde.errors.ConfigError
        For a material law that a design file cannot name (a custom law).
    """
    out: dict[str, object] = {"name": design.name}
    if design.grid_tolerance is not None:
        out["grid_tolerance"] = float(design.grid_tolerance)
    if design.identical:
        out["membrane"] = _membrane_dict(design.top, "[membrane]")
    else:
        out["top"] = _membrane_dict(design.top, "[top]")
        out["bottom"] = _membrane_dict(design.bottom, "[bottom]")
    if design.volume is not None:
        out["fluid"] = {"volume": _exact_text(design.volume, "volume")}
    else:
        out["fluid"] = {"apex_height": _exact_text(design.apex_height, "length")}
    if design.fluid is not None:
        out["fluid"]["fluid"] = design.fluid
    if design.fluid_density != _DEFAULT_FLUID_DENSITY or design.fluid is not None:
        out["fluid"]["density"] = _exact_text(design.fluid_density, "density")
    if design.fluid_viscosity != _DEFAULT_FLUID_VISCOSITY or design.fluid is not None:
        out["fluid"]["viscosity"] = _exact_text(design.fluid_viscosity, "viscosity")
    history = {k: _exact_text(getattr(design, k), "time") for k in HISTORY_KEYS
               if getattr(design, k) is not None}
    if history:
        out["history"] = history
    if design.spec:
        out["spec"] = dict(design.spec)
    return out


def _toml_value(value) -> str:
    if isinstance(value, str):
        # a JSON string is a TOML basic string, except that TOML also wants DEL escaped
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Real):
        number = float(value)
        if not math.isfinite(number):
            raise ConfigError(f"cannot write the non-finite number {value!r} to a design file")
        return repr(number)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ConfigError(f"cannot write {type(value).__name__} {value!r} to a design file")


def dump_design(design: ActuatorDesign) -> str:
    """TOML text of a design, with units, that :func:`loads_design` reads back to an equal one.

    Parameters
    ----------
    design : ActuatorDesign
        The design; only the built-in material laws can be written.

    Returns
    -------
    str
        The text of a design file.

    Raises
    ------
    hcde.errors.ConfigError
        For a material law that a design file cannot name (a custom law).
    """
    tables = design_to_dict(design)
    lines = [
        "# hcde actuator design (read with hcde.io.load_design)",
        f"name = {_toml_value(tables.pop('name'))}",
    ]
    if "grid_tolerance" in tables:
        lines.append(f"grid_tolerance = {_toml_value(tables.pop('grid_tolerance'))}")
    for table, entries in tables.items():
        lines += ["", f"[{table}]"]
        arrays = {k: v for k, v in entries.items() if isinstance(v, list) and v
                  and all(isinstance(e, dict) for e in v)}
        lines += [f"{key} = {_toml_value(value)}" for key, value in entries.items()
                  if key not in arrays]
        # arrays of tables ([[membrane.branches]]) after the table's own keys
        for key, items in arrays.items():
            for item in items:
                lines += ["", f"[[{table}.{key}]]"]
                lines += [f"{k} = {_toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


__all__ = ["design_to_dict", "dump_design"]
