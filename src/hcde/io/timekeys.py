"""The time-dependent keys of a design file: ``[fluid] fluid``, ``density``,
``viscosity`` and the ``[history]`` table (read by :mod:`hcde.io.config`)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from hcde.errors import ConfigError
from hcde.materials.fluids import fluid as named_fluid
from hcde.units import parse_quantity

#: physically meaningful ranges of the fluid's properties [low, high] (SI)
FLUID_RANGES: dict[str, tuple[float, float, str]] = {
    "density": (0.0, 3e4, "kg/m^3"),
    "viscosity": (0.0, 1e7, "Pa s"),
}
#: keys of the [history] table
HISTORY_KEYS: tuple[str, ...] = ("prestretched", "filled")


def time_fields(fluid: dict, history) -> dict:
    """ActuatorDesign keywords of [fluid] fluid, density and viscosity, and of the
    [history] table."""
    out = {}
    if "fluid" in fluid:
        try:
            named = named_fluid(fluid["fluid"])
        except ConfigError as exc:
            raise ConfigError(f"[fluid] {exc}") from None
        out.update(fluid=named.name, fluid_density=named.density,
                   fluid_viscosity=named.viscosity)
    for key, kind in (("density", "density"), ("viscosity", "viscosity")):
        if key not in fluid:
            continue
        value = parse_quantity(fluid[key], kind, f"[fluid] {key}")
        low, high, unit = FLUID_RANGES[key]
        if not low <= value <= high:
            raise ConfigError(f"[fluid] {key}: must be in [{low:g}, {high:g}] {unit}, got "
                              f"{fluid[key]!r}")
        out[f"fluid_{key}"] = value
    if not isinstance(history, Mapping):
        raise ConfigError(f"[history]: must be a table, got {history!r}")
    for key in HISTORY_KEYS:
        if key in history:
            value = parse_quantity(history[key], "time", f"[history] {key}")
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"[history] {key}: must be a finite time >= 0, got "
                                  f"{history[key]!r}")
            out[key] = value
    return out


__all__ = ["FLUID_RANGES", "HISTORY_KEYS", "time_fields"]
