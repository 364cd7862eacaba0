"""The loads of :meth:`hcde.Actuator.solve`: units, ranges, and which problem they pose.

A voltage and at most one punch load (contact radius, reference contact radius, punch
displacement or force), each an SI number, a string with units ("2.5 kV", "0.5 mm",
"20 mN"), a pint Quantity, or with ``normalized`` a normalised number, are checked
against their ranges here and handed to the free branch or the punch. A stroke alone
(the apical displacement of the free actuator, its voltage the unknown) goes to the
voltage branch at that displacement (:mod:`hcde.actuator.strokes`).
"""

from __future__ import annotations

import math

from hcde.actuator.strokes import stroke_state
from hcde.errors import ConfigError
from hcde.results import State
from hcde.units import as_si, quoted, shown_range

#: the loads of :meth:`hcde.Actuator.solve` and the kind of quantity each takes (the
#: options of ``hcde solve`` and the query keys of the explorer)
LOAD_KINDS = {"voltage": "voltage", "contact_radius": "length",
              "reference_contact_radius": "length", "punch_displacement": "length",
              "force": "force", "stroke": "length"}

#: the largest stroke asked for, in top ring radii: an apical displacement beyond a few
#: ring radii is refused at once, before the voltage branch is traced toward it
STROKE_RING_RADII = 3.0


def stroke_limit(design) -> float:
    """The largest stroke [m] :meth:`hcde.Actuator.solve` traces toward:
    :data:`STROKE_RING_RADII` top ring radii (no branch of a thin membrane goes further).

    Parameters
    ----------
    design : ActuatorDesign
        The design, whose top ring radius sets the limit.

    Returns
    -------
    float
        The limit [m].
    """
    return STROKE_RING_RADII * design.top.ring_radius


def finite(name: str, value, *, low: float | None = None, low_open: bool = False) -> float:
    """``value`` as a finite float, >= ``low`` (> with ``low_open``), or a ConfigError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    if low is not None and (v < low or (low_open and v == low)):
        sign = ">" if low_open else ">="
        raise ConfigError(f"{name} must be {sign} {low:g}, got {v:g}")
    return v


def _range(low: float, high: float, top, normalized: bool) -> str:
    """[low, high) of normalised lengths, in A or in the text unit (mm)."""
    if normalized:
        return f"[{low:g}, {high:.6g}) A"
    return shown_range(low * top.length_unit, high * top.length_unit, "length", high_open=True)


def _got(value: float, top, normalized: bool) -> str:
    return f"{value:g} A" if normalized else quoted(value, "length")


def check_prestretch(design) -> None:
    """Refuse a design whose membrane is prestretched at or beyond its stretch limit.

    Raises
    ------
    hcde.errors.ConfigError
        Naming the membrane, its prestretch and its material's constants.
    """
    d = design
    for where, m in (("top", d.top), ("bottom", d.bottom)):
        margin = float(m.material.stretch_margin(m.prestretch, m.prestretch))
        if not margin > 0.0:
            consts = ", ".join(f"{k} = {v}" for k, v in m.material.describe().items()
                               if k != "material")
            raise ConfigError(
                f"[{where}] prestretch: {m.prestretch:g} is at or beyond the stretch limit of "
                f"{m.material.name} ({consts}) (stretch margin {margin:.3g})")


def solve_load(act, *, voltage=0.0, contact_radius=None, reference_contact_radius=None,
               punch_displacement=None, force=None, stroke=None,
               normalized: bool = False) -> State:
    """The equilibrium of :meth:`hcde.Actuator.solve` under these loads (see there)."""
    if stroke is not None:
        return _stroke_load(act, stroke, voltage=voltage, normalized=normalized,
                            others=[k for k, v in (
                                ("contact_radius", contact_radius),
                                ("reference_contact_radius", reference_contact_radius),
                                ("punch_displacement", punch_displacement),
                                ("force", force)) if v is not None])
    if not normalized:
        # SI numbers, strings with units ("2 kV") and pint Quantities alike
        voltage = as_si(voltage, "voltage", "voltage")
        contact_radius, reference_contact_radius, punch_displacement = (
            None if v is None else as_si(v, "length", k) for k, v in (
                ("contact_radius", contact_radius),
                ("reference_contact_radius", reference_contact_radius),
                ("punch_displacement", punch_displacement)))
        force = None if force is None else as_si(force, "force", "force")
    punch = {k: v for k, v in (("contact_radius", contact_radius),
                               ("reference_contact_radius", reference_contact_radius),
                               ("punch_displacement", punch_displacement),
                               ("force", force)) if v is not None}
    if len(punch) > 1:
        raise ConfigError(f"give at most one punch load, got {', '.join(punch)}")
    e2 = act.e2_of(voltage, normalized=normalized)
    top = act.design.top
    if not punch:
        return act.solve_voltage(e2)
    (key, value), = punch.items()
    if key == "force":
        f = finite("force", value, low=0.0)
        return act.solve_punch(e2, force=f if normalized else f / top.force_unit)
    v = finite(key, value)
    vn = v if normalized else v / top.length_unit
    if key == "punch_displacement":
        h0 = act.rest().normalized("top_apex_height")
        if not 0.0 <= vn < h0:
            raise ConfigError(f"punch_displacement must be in "
                              f"{_range(0.0, h0, top, normalized)} (the rest apex height), "
                              f"got {_got(v, top, normalized)}")
        return act.solve_punch(e2, height=h0 - vn)
    limit = act.pair.top.prestretch if key == "contact_radius" else 1.0
    if not 0.0 <= vn < limit:
        raise ConfigError(f"{key} must be in {_range(0.0, limit, top, normalized)} "
                          f"(inside the ring), got {_got(v, top, normalized)}")
    if key == "contact_radius":
        return act.solve_punch(e2, contact=vn)
    return act.solve_punch(e2, B=vn)


def _stroke_load(act, stroke, *, voltage, normalized: bool, others) -> State:
    """The state of a stroke: free, its voltage the unknown."""
    if others:
        raise ConfigError(f"stroke: the free actuator's apical displacement; give no punch load "
                          f"with it, got {', '.join(others)}")
    if voltage is not None and (voltage if normalized else as_si(voltage, "voltage",
                                                                  "voltage")) != 0.0:
        raise ConfigError("stroke: the voltage is what a stroke solves for; give either voltage "
                          "or stroke")
    v = finite("stroke", stroke if normalized else as_si(stroke, "length", "stroke"))
    vn = v if normalized else v / act.design.top.length_unit
    unit = "A" if normalized else "mm"
    if not vn > 0.0:
        raise ConfigError(f"stroke must be > 0 {unit} (the apical displacement of the free "
                          f"actuator, downward), got {_got(v, act.design.top, normalized)}")
    top = act.design.top
    high = stroke_limit(act.design)
    if vn > high / top.length_unit:
        rng = (f"(0, {high / top.length_unit:.4g}] A" if normalized
               else shown_range(0.0, float(f"{high:.4g}"), "length", low_open=True))
        raise ConfigError(f"stroke: must be a length in {rng} "
                          f"({STROKE_RING_RADII:g} top ring radii), got {_got(v, top, normalized)}")
    return stroke_state(act, vn)


__all__ = ["LOAD_KINDS", "STROKE_RING_RADII", "check_prestretch", "finite", "solve_load",
           "stroke_limit"]
