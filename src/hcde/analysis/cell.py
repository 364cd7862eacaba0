"""A Braille cell of one dot design: does it fit, does it travel, does it hold?

The cell is the specification's layout (:mod:`hcde.specs`: 2 columns x 3 rows at the dot
pitch) with the design as every dot: each dot its own actuator (its own fluid), the top
membrane the raised dot, the voltage on the active membrane pulling it down by the dot
height. The report (:func:`cell_report`) says

- whether the footprints fit: each dot's top ring against the dot pitch and the
  standard's base, its active ring under the dot or, beside it, within the cell's area,
  and whether a membrane bulges outside its ring (it would reach its neighbour);
- the voltage and the peak true field per dot at full travel (the state of the voltage
  branch from rest at the dot height), against the maximum voltage;
- the holding force (the punch held at the dot height, voltage off) against the
  specification's least force, with the margin;
- what would close the gap, from the model's scaling. In the normalised units of the
  physics notes the state of a pair depends only on the prestretches, h0 / A, the ratios
  of the two membranes' units and the laws' dimensionless constants; the force unit is
  mu A H of the top, the voltage unit H sqrt(mu / eps) and the field unit sqrt(mu / eps)
  of the bottom. Multiplying the shear modulus of both membranes by g therefore
  multiplies the holding force by g and the voltage and field by sqrt(g); multiplying
  both thicknesses by g multiplies the force and the voltage by g and leaves the field.
  Each route is checked by solving the scaled design.
"""

from __future__ import annotations

import math
from dataclasses import replace

from hcde import limits
from hcde.errors import ConfigError, HCDEError, StrokeNotReached
from hcde.results import overhanging
from hcde.units import quoted

#: thickness / ring radius above which a scaled membrane is no longer thin: the membrane
#: model (no bending) would not hold there, so the route is reported, not solved
THIN = 0.1


def _twin(out: dict, key: str, value: float, unit: float) -> None:
    out[key] = value
    out[key + "_normalized"] = value / unit if math.isfinite(value) else math.nan


def footprint(design, spec, rest, full) -> dict:
    """Whether the dot's rings fit the cell.

    The top ring must lie within the dot pitch and no membrane may bulge outside its ring
    (it would reach its neighbour); the active ring may lie under its dot or, beside it,
    within the cell's area.

    Parameters
    ----------
    design : ActuatorDesign
        The dot's design: its top ring is the dot, its bottom (active) ring the one that
        pulls it down.
    spec : hcde.specs.BrailleSpec
        The cell's specification: its dot pitch, base diameter, cell and line pitches.
    rest : State
        The rest state, checked for a membrane that bulges outside its ring.
    full : State or None
        The state at full travel (the dot height), checked likewise; None where the dot
        does not travel its height.

    Returns
    -------
    dict
        The ring diameters ``top_ring_diameter`` and ``active_ring_diameter``,
        ``base_diameter``, ``dot_pitch`` and the clearances ``top_clearance`` and
        ``active_clearance_under_dot`` (pitch - ring diameter) [m]; ``active_area`` (the
        six active rings') and ``cell_area`` (cell pitch x line pitch) [m^2]; the checks
        ``top_fits_pitch``, ``base_matches`` (the top ring's diameter within 1 % of the
        base), ``active_fits_under_dot`` and ``active_area_fits_cell`` (necessary, not
        sufficient); ``overhang_at_rest`` and ``overhang_at_full_height`` (the membranes,
        "top" or "bottom", that bulge outside their ring); ``fits`` (the top ring within
        the pitch, no overhang, and the active ring under the dot or within the cell's
        area). Each length has a ``_normalized`` twin / A, each area / A^2, A the top
        membrane's length unit.
    """
    a_t, a_b = design.top.ring_radius, design.bottom.ring_radius
    cell_area = spec.cell_pitch * spec.line_pitch
    wide_rest = overhanging(rest.top_out, rest.bottom_out)
    wide_full = () if full is None else overhanging(full.top_out, full.bottom_out)
    out = {
        "top_ring_diameter": 2 * a_t, "active_ring_diameter": 2 * a_b,
        "base_diameter": spec.base_diameter, "dot_pitch": spec.dot_pitch,
        "top_clearance": spec.dot_pitch - 2 * a_t,
        "top_fits_pitch": 2 * a_t <= spec.dot_pitch,
        "base_matches": abs(2 * a_t - spec.base_diameter) <= 0.01 * spec.base_diameter,
        "active_clearance_under_dot": spec.dot_pitch - 2 * a_b,
        "active_fits_under_dot": 2 * a_b <= spec.dot_pitch,
        # necessary, not sufficient: the six active rings' area within the cell's own
        "active_area": spec.dots * math.pi * a_b * a_b, "cell_area": cell_area,
        "active_area_fits_cell": spec.dots * math.pi * a_b * a_b <= cell_area,
        "overhang_at_rest": list(wide_rest), "overhang_at_full_height": list(wide_full),
    }
    out["fits"] = bool(out["top_fits_pitch"] and not wide_rest and not wide_full
                       and (out["active_fits_under_dot"] or out["active_area_fits_cell"]))
    unit = design.top.length_unit
    for key in ("top_ring_diameter", "active_ring_diameter", "base_diameter", "dot_pitch",
                "top_clearance", "active_clearance_under_dot"):
        out[key + "_normalized"] = out[key] / unit
    for key in ("active_area", "cell_area"):
        out[key + "_normalized"] = out[key] / unit**2
    return out


def _scaled(design, *, modulus: float = 1.0, thickness: float = 1.0):
    top, bottom = design.top, design.bottom
    return replace(design,
                   top=replace(top, shear_modulus=top.shear_modulus * modulus,
                               thickness=top.thickness * thickness),
                   bottom=replace(bottom, shear_modulus=bottom.shear_modulus * modulus,
                                  thickness=bottom.thickness * thickness))


def _route(actuator_of, design, spec, g_mu: float, g_h: float, predicted: dict) -> dict:
    """A scaled design: its constants, the predicted and the solved force, voltage, field."""
    top, bottom = design.top, design.bottom
    out = {"modulus_factor": g_mu, "thickness_factor": g_h,
           "top_shear_modulus": top.shear_modulus * g_mu,
           "bottom_shear_modulus": bottom.shear_modulus * g_mu,
           "top_thickness": top.thickness * g_h, "bottom_thickness": bottom.thickness * g_h,
           "predicted_holding_force": predicted["force"],
           "predicted_voltage": predicted["voltage"],
           "predicted_peak_true_field": predicted["field"]}
    thick = g_h * max(top.thickness / top.ring_radius, bottom.thickness / bottom.ring_radius)
    if thick > THIN:
        out["checked"] = False
        out["why_not_checked"] = (f"a membrane would be {thick:.3g} of its ring radius thick: "
                                  f"no longer thin (above {THIN:g}), where the membrane model "
                                  "does not hold")
        return out
    scaled = _scaled(design, modulus=g_mu, thickness=g_h)
    act = actuator_of(scaled)
    try:
        full = act.solve(stroke=spec.dot_height)
        held = act.solve(punch_displacement=spec.dot_height)
    except (HCDEError, ConfigError) as exc:
        out["checked"] = False
        out["why_not_checked"] = " ".join(str(exc).split())
        return out
    out.update(checked=True, holding_force=held.force, voltage=full.voltage,
               peak_true_field=full.max_true_field)
    return out


def close_the_gap(actuator_of, design, spec, force: float, voltage: float, field: float, *,
                  breakdown_field: float | None = None) -> dict:
    """The scaled membranes that would bring the holding force to the requirement.

    The modulus, the thickness or both, with the voltage and field each then needs,
    predicted by scaling and checked by solving (see the module docstring).

    Parameters
    ----------
    actuator_of : callable
        ``actuator_of(design)`` -> an Actuator of a scaled design, solved to check a route.
    design : ActuatorDesign
        The dot's design, whose membranes are scaled.
    spec : hcde.specs.BrailleSpec
        The cell's specification: its least holding force and its dot height (the stroke
        and the punch displacement each route is solved at).
    force : float
        The design's holding force at the dot height, voltage off [N].
    voltage : float
        The voltage at full travel [V] (NaN where the dot does not travel its height).
    field : float
        The peak true field at full travel [V/m] (NaN where the dot does not travel its
        height).
    breakdown_field : float, optional
        Breakdown field [V/m]: with it (and a finite field), a third route, the modulus
        scaled as far as the field allows and the rest of the factor in thickness, which
        needs the least voltage.

    Returns
    -------
    dict
        ``factor`` (least holding force / ``force`` [-]) and ``needed`` (the factor above
        1); when needed, the routes ``modulus`` (both shear moduli x factor),
        ``thickness`` (both thicknesses x factor) and, with ``breakdown_field`` and a
        finite field, ``field_limited``. Each route holds its factors, the scaled shear moduli [Pa] and
        thicknesses [m], the predicted holding force [N], voltage [V] and peak true field
        [V/m], and ``checked``: True with the solved ``holding_force``, ``voltage`` and
        ``peak_true_field``, or False with ``why_not_checked`` (a membrane no longer thin,
        above :data:`THIN`, or a solve that failed).
    """
    g = spec.min_holding_force / force
    out = {"factor": g}
    if g <= 1.0:
        out["needed"] = False
        return out
    out["needed"] = True
    out["modulus"] = _route(actuator_of, design, spec, g, 1.0, {
        "force": g * force, "voltage": math.sqrt(g) * voltage, "field": math.sqrt(g) * field})
    out["thickness"] = _route(actuator_of, design, spec, 1.0, g, {
        "force": g * force, "voltage": g * voltage, "field": field})
    if breakdown_field is not None and math.isfinite(field) and field > 0:
        # the modulus as far as the field allows, the rest in thickness: the least voltage
        g_mu = min(g, (breakdown_field / field) ** 2)
        g_h = g / g_mu
        out["field_limited"] = _route(actuator_of, design, spec, g_mu, g_h, {
            "force": g * force, "voltage": math.sqrt(g_mu) * g_h * voltage,
            "field": math.sqrt(g_mu) * field})
    return out


def cell_report(act, spec, *, breakdown_field: float | None = None,
                actuator_of=None) -> dict:
    """The report of ``hcde cell``: a 2 x 3 cell of the actuator's dot against ``spec``.

    Parameters
    ----------
    act : hcde.Actuator
        The dot: its top membrane is the raised dot.
    spec : hcde.specs.BrailleSpec
        The cell's specification.
    breakdown_field : float, optional
        Breakdown field [V/m]: the field per dot is checked against it, and the gap is
        also closed with the field at that limit.
    actuator_of : callable, optional
        ``actuator_of(design)`` -> an Actuator of a scaled design (default: the same
        class with the same steps).

    Returns
    -------
    dict
        ``design``, ``spec`` (with its sources), ``dots`` (each dot's row, column and
        centre), ``footprint``, ``per_dot`` (the state at full travel; with the maximum
        voltage its ``snap_through_margin`` 1 - V / V_max and ``fold_margin``
        V_max / V - 1), ``holding`` (the
        force against the requirement) and ``to_close_the_gap``; SI with ``_normalized``
        twins. ``meets`` is True only when the cell fits, every dot travels its height
        with a stable state, and holds the least force.
    """
    if breakdown_field is not None:  # a limit of the field: > 0 (0 would divide the routes)
        breakdown_field = limits.check("breakdown_field", breakdown_field, "breakdown_field")
    design = act.design
    top, bottom = design.top, design.bottom
    if actuator_of is None:
        def actuator_of(d):
            return type(act)(d, steps=act.steps)
    rest = act.rest()
    if not spec.dot_height < rest.top_apex_height:
        raise ConfigError(f"the dot stands {quoted(rest.top_apex_height, 'length')} high at rest, "
                          f"not above the specification's dot height "
                          f"{quoted(spec.dot_height, 'length')}: it cannot "
                          "travel that far down and stay above its ring")
    per_dot: dict = {}
    _twin(per_dot, "stroke", spec.dot_height, top.length_unit)
    _twin(per_dot, "rest_apex_height", rest.top_apex_height, top.length_unit)
    full = None
    try:
        full = act.solve(stroke=spec.dot_height)
    except StrokeNotReached as exc:
        per_dot.update(reaches=False, why=" ".join(str(exc).split()))
        _twin(per_dot, "largest_stroke", exc.largest_stroke, top.length_unit)
        _twin(per_dot, "voltage", math.nan, bottom.voltage_unit)
        _twin(per_dot, "peak_true_field", math.nan, bottom.field_unit)
    else:
        per_dot.update(reaches=True, verdict=full.verdict, message=full.message)
        _twin(per_dot, "voltage", full.voltage, bottom.voltage_unit)
        _twin(per_dot, "peak_true_field", full.max_true_field, bottom.field_unit)
    fold = act.max_voltage()
    if fold is not None:
        _twin(per_dot, "max_voltage", fold.state.voltage, bottom.voltage_unit)
        # the snap-through margin, 1 - V / V_max (the explorer's and hcde's one
        # definition: how far the voltage is below the maximum), and the optimiser's
        # fold margin, V_max / V - 1 (how far the maximum is above the voltage)
        per_dot["snap_through_margin"] = (1.0 - per_dot["voltage"] / fold.state.voltage
                                          if per_dot["reaches"] else math.nan)
        per_dot["fold_margin"] = (fold.state.voltage / per_dot["voltage"] - 1.0
                                  if per_dot["reaches"] else math.nan)
    if breakdown_field is not None:
        per_dot["breakdown_field"] = breakdown_field
        per_dot["field_ok"] = bool(per_dot["reaches"]
                                   and per_dot["peak_true_field"] <= breakdown_field)
    held = act.solve(punch_displacement=spec.dot_height)
    holding: dict = {"verdict": held.verdict}
    _twin(holding, "force", held.force, top.force_unit)
    _twin(holding, "required", spec.min_holding_force, top.force_unit)
    holding["margin"] = held.force / spec.min_holding_force - 1.0
    holding["shortfall_factor"] = spec.min_holding_force / held.force
    holding["meets"] = held.force >= spec.min_holding_force
    dots = [{"dot": i + 1, "row": r, "column": c, "x": x, "y": y}
            for i, (r, c, x, y) in enumerate(spec.dot_positions())]
    fits = footprint(design, spec, rest, full)
    gap = close_the_gap(actuator_of, design, spec, held.force, per_dot["voltage"],
                        per_dot["peak_true_field"], breakdown_field=breakdown_field)
    travels = bool(per_dot["reaches"] and per_dot.get("verdict") == "ok")
    return {
        "design": design.name, "spec": spec.describe(), "dots": dots, "footprint": fits,
        "per_dot": per_dot, "holding": holding, "to_close_the_gap": gap,
        "meets": bool(fits["fits"] and travels and holding["meets"]
                      and per_dot.get("field_ok", True)),
    }


def cell_lines(report: dict) -> list[str]:
    """The cell report in words, a line each (what ``hcde cell`` prints).

    Parameters
    ----------
    report : dict
        A report of :func:`cell_report`.

    Returns
    -------
    list of str
        The lines, without line ends: the cell and its specification, the footprint, any
        overhang, the voltage and peak field per dot at full travel (or why the dot does
        not travel its height), the field against the breakdown field when given, the
        holding force against the requirement, each route that would close the gap, and
        whether the cell meets the specification (lengths in mm, voltages in kV, fields
        in MV/m, forces in mN).
    """
    spec, fp, dot, hold = report["spec"], report["footprint"], report["per_dot"], report["holding"]
    mm = 1e3
    lines = [f"{report['design']}: a {spec['columns']} x {spec['rows']} {spec['kind']} cell "
             f"({spec['name']}: dot {spec['dot_height'] * mm:g} mm high on a "
             f"{spec['base_diameter'] * mm:g} mm base, pitch {spec['dot_pitch'] * mm:g} mm, "
             f"cells {spec['cell_pitch'] * mm:g} mm apart)"]
    yes = {True: "fits", False: "does not fit"}
    lines.append(f"  footprint: top ring {fp['top_ring_diameter'] * mm:.3g} mm across "
                 f"{yes[fp['top_fits_pitch']]} the {fp['dot_pitch'] * mm:g} mm pitch"
                 + ("" if fp["base_matches"] else
                    f" (the standard base is {fp['base_diameter'] * mm:g} mm)")
                 + f"; active ring {fp['active_ring_diameter'] * mm:.3g} mm "
                 + ("fits under its dot" if fp["active_fits_under_dot"] else
                    "does not fit under its dot" + (
                        ", but six fit the cell's area beside it" if fp["active_area_fits_cell"]
                        else ", nor do six fit the cell's area")))
    for when, key in (("at rest", "overhang_at_rest"), ("at full travel", "overhang_at_full_height")):
        if fp[key]:
            lines.append(f"  overhang {when}: the {' and '.join(fp[key])} membrane bulges outside "
                         "its ring, toward the neighbouring dot")
    if dot["reaches"]:
        lines.append(f"  per dot at full travel ({dot['stroke'] * mm:g} mm): "
                     f"{dot['voltage'] / 1e3:.4g} kV, peak true field "
                     f"{dot['peak_true_field'] / 1e6:.4g} MV/m, verdict {dot['verdict']}"
                     + (f", {100 * dot['snap_through_margin']:.1f} % below the maximum "
                        "voltage "
                        f"{dot['max_voltage'] / 1e3:.4g} kV" if "max_voltage" in dot else ""))
    else:
        lines.append(f"  per dot: does not travel {dot['stroke'] * mm:g} mm: {dot['why']}")
    if "field_ok" in dot:
        lines.append(f"  field against {dot['breakdown_field'] / 1e6:g} MV/m: "
                     + ("within" if dot["field_ok"] else "above or not reached"))
    verdict = "meets" if hold["meets"] else "falls short of"
    lines.append(f"  holding force {hold['force'] * 1e3:.4g} mN {verdict} the required "
                 f"{hold['required'] * 1e3:g} mN (margin {100 * hold['margin']:+.1f} %"
                 + ("" if hold["meets"] else f": {hold['shortfall_factor']:.3g} times too weak")
                 + ")")
    gap = report["to_close_the_gap"]
    if gap.get("needed"):
        g = gap["factor"]
        for key, words in (("modulus", f"the shear modulus of both membranes x {g:.3g}"),
                           ("thickness", f"the thickness of both membranes x {g:.3g}"),
                           ("field_limited", "the modulus as far as the field allows, the "
                                             "rest in thickness")):
            route = gap.get(key)
            if route is None:
                continue
            text = (f"  to close the gap, {words} (mu {route['top_shear_modulus'] / 1e3:.4g} / "
                    f"{route['bottom_shear_modulus'] / 1e3:.4g} kPa, thickness "
                    f"{route['top_thickness'] * 1e6:.4g} / {route['bottom_thickness'] * 1e6:.4g} "
                    f"um)")
            if math.isfinite(route["predicted_voltage"]):
                text += (f": {route['predicted_voltage'] / 1e3:.4g} kV and "
                         f"{route['predicted_peak_true_field'] / 1e6:.4g} MV/m")
            if route.get("checked"):
                text += (f"; solved: {route['holding_force'] * 1e3:.4g} mN at "
                         f"{route['voltage'] / 1e3:.4g} kV")
            else:
                text += f"; not solved: {route['why_not_checked']}"
            lines.append(text)
    lines.append(f"  the cell {'meets' if report['meets'] else 'does not meet'} the "
                 "specification")
    return lines


__all__ = ["THIN", "cell_lines", "cell_report", "close_the_gap", "footprint"]
