"""The constants a fit adjusts: design-file keys, their values in a design, their bounds.

A constant is named by its design-file key (``shear_modulus``, ``relative_permittivity``,
``field_unit``, ``jm``, ``prestretch``, ``apex_height``, or any other key of
:func:`hcde.io.config.override`), with a ``top.`` / ``bottom.`` prefix for one membrane.
"""

from __future__ import annotations

import math

from hcde.design import EPSILON_0, ActuatorDesign
from hcde.errors import ConfigError
from hcde.io.config import KEY_KINDS, override
from hcde.materials import Gent, MooneyRivlin
from hcde.units import DISPLAY_UNITS, TEXT_UNITS, parse_quantity, quoted

#: the constants a bench fit is usually after (any key of hcde.io.config.override works)
FIT_KEYS = ("shear_modulus", "relative_permittivity", "field_unit", "jm", "prestretch",
            "apex_height")


# open lower bounds (the value must stay above) and closed upper bounds of the keys
LOWER_BOUNDS = {"prestretch": 1.0}


UPPER_BOUNDS = {"c2_fraction": 1.0, "prestretch": 50.0}


def split_key(key: str) -> tuple[str, str]:
    scope, _, name = key.strip().rpartition(".")
    return scope, name


def _membrane_value(membrane, name: str, key: str) -> float:
    if name in ("ring_radius", "prestretch", "thickness", "shear_modulus",
                "relative_permittivity", "field_unit"):
        return float(getattr(membrane, name))
    material = membrane.material
    if name == "jm":
        if not isinstance(material, Gent):
            raise ConfigError(f"{key}: applies to material gent only; the design's material is "
                              f'{material.name} (set material = "gent" in the design file)')
        return float(material.jm)
    if name == "c2_fraction":
        if not isinstance(material, MooneyRivlin):
            raise ConfigError(f"{key}: applies to material mooney-rivlin only; the design's "
                              f"material is {material.name}")
        return float(material.c2_fraction)
    if name in ("c1", "c2"):
        if not isinstance(material, MooneyRivlin):
            raise ConfigError(f"{key}: applies to material mooney-rivlin only")
        f = material.c2_fraction
        return 0.5 * membrane.shear_modulus * (f if name == "c2" else 1.0 - f)
    raise ConfigError(f"{key}: not a constant hcde can fit; use one of {', '.join(FIT_KEYS)}")


def design_value(design: ActuatorDesign, key: str) -> float:
    """The SI value of a design-file key in a design (both membranes must agree).

    Parameters
    ----------
    design : ActuatorDesign
        The design.
    key : str
        A design-file key, e.g. "shear_modulus", "apex_height" or "top.jm".

    Returns
    -------
    float
        Its value in SI (the unit of :data:`hcde.io.config.KEY_KINDS`).

    Raises
    ------
    hcde.errors.ConfigError
        If the key is unknown, not a constant hcde can fit, given by the other fluid
        key, or different between the membranes without a ``top.``/``bottom.`` prefix.
    """
    scope, name = split_key(key)
    if name not in KEY_KINDS or scope not in ("", "membrane", "top", "bottom"):
        override(design, key, 1.0)  # raises the one-line error listing the allowed keys
    if name in ("apex_height", "volume"):
        value = getattr(design, name)
        if value is None:
            other = "volume" if name == "apex_height" else "apex_height"
            raise ConfigError(f"{key}: the design gives the fluid by its {other}; fit {other}")
        return float(value)
    sides = ("top", "bottom") if scope in ("", "membrane") else (scope,)
    values = [_membrane_value(getattr(design, s), name, key) for s in sides]
    if len(values) == 2 and values[0] != values[1]:
        kind = KEY_KINDS[name]
        top, bottom = ((quoted(v, kind) if kind in TEXT_UNITS else f"{v:g}") for v in values)
        raise ConfigError(f"{key}: differs between the membranes ({top} top, {bottom} bottom); "
                          f"fit top.{name} and/or bottom.{name}")
    return values[0]


def apply_parameters(design: ActuatorDesign, values: dict[str, float]) -> ActuatorDesign:
    """A design with each key of ``values`` set by :func:`~hcde.io.config.override`.

    Order: ``relative_permittivity``, ``shear_modulus``, ``field_unit``, then the
    rest as given. ``field_unit`` sets mu at fixed eps, except when
    ``shear_modulus`` of the same membranes is also given: then it sets eps =
    mu / field_unit^2.

    Parameters
    ----------
    design : ActuatorDesign
        The design to change.
    values : dict of str to float
        Design-file keys (e.g. "shear_modulus", "top.jm") and their values, SI.

    Returns
    -------
    ActuatorDesign
        The changed design.

    Raises
    ------
    hcde.errors.ConfigError
        If a key is unknown, a value out of range, or more than two of
        ``shear_modulus``, ``relative_permittivity`` and ``field_unit`` are given.
    """
    rank = {"relative_permittivity": 0, "shear_modulus": 1, "field_unit": 2}
    items = sorted(values.items(), key=lambda kv: rank.get(split_key(kv[0])[1], 3))
    given = {(split_key(k)[0] or "membrane", split_key(k)[1]) for k in values}
    for key, value in items:
        scope, name = split_key(key)
        scope = scope or "membrane"
        if name == "field_unit" and (scope, "shear_modulus") in given:
            if (scope, "relative_permittivity") in given:
                raise ConfigError(f"{key}: give at most two of shear_modulus, "
                                  "relative_permittivity and field_unit")
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{key}: must be > 0, got {value!r}")
            prefix = "" if scope == "membrane" else f"{scope}."
            mu = design_value(design, f"{prefix}shear_modulus")
            design = override(design, f"{prefix}relative_permittivity",
                              mu / (value * value * EPSILON_0))
        else:
            design = override(design, key, float(value))
    return design


def parameter_bounds(name: str, scale: float) -> tuple[float, float]:
    base = split_key(name)[1]
    low = LOWER_BOUNDS.get(base, 0.0)
    high = UPPER_BOUNDS.get(base, math.inf)
    lo = (low + 1e-6 * max(abs(scale), 1e-300)) / scale if scale > 0 else -math.inf
    hi = high / scale if scale > 0 else math.inf
    return lo, hi



#: the unit kind of a viscous branch's parameters (``branch_1.shear_modulus``, ...)
BRANCH_KINDS = {"shear_modulus": "pressure", "relaxation_time": "time"}


def parameter_rows(names, values: dict, ci95: dict) -> list[tuple[str, str, str]]:
    """(name, value with its 95 % interval, unit) texts of fitted constants, for a table.

    Each value is shown in the display unit of its kind (kPa, kV, mm, s: those of
    :func:`hcde.units.format_quantity`); a constant whose kind is not known, in SI.
    """
    rows = []
    for name in names:
        key = split_key(name)[1]
        kind = KEY_KINDS.get(key) or BRANCH_KINDS.get(key, "dimensionless")
        unit = DISPLAY_UNITS[kind]
        factor = 1.0 if unit == "1" else parse_quantity(f"1 {unit}", kind, name)
        value = values.get(name, math.nan) / factor
        low, high = ci95.get(name, (math.nan, math.nan))
        rows.append((name, f"{value:.5g} [{low / factor:.4g}, {high / factor:.4g}]",
                     "" if unit == "1" else unit))
    return rows
