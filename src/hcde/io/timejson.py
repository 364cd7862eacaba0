"""The normalised twins of the time commands' JSON (``creep``, ``relax``, ``drive``,
``drive --dynamic``, ``snap-map``; the explorer's ``/api/creep``), by the convention of
``hcde solve --json``."""

from __future__ import annotations

from hcde.io.output import with_normalized_twins


def _voltage(d):
    return d.bottom.voltage_unit


def _length(d):
    return d.top.length_unit


def _energy(d):
    return d.top.force_unit * d.top.length_unit


#: the keys of the time commands' JSON that have a normalised twin, with their unit as a
#: function of the design, the units of ``hcde solve --json`` (hcde.results.unit_scales):
#: voltages H sqrt(mu/eps) of the bottom membrane, lengths A, pressure mu H / A, force mu A H
#: and the field sqrt(mu/eps) of the bottom one; energies mu A^2 H as ``hcde experiment``'s
#: work. Times, rates and frequencies have none: the normalisation of the quasi-static
#: equations has no time scale; ratios (overshoot, balance errors) are already pure numbers.
TIME_NORMALIZED_UNITS = {
    **{key: _voltage for key in ("voltage", "membrane_voltage", "amplitude", "offset", "to",
                                 "start", "snap_through_voltage", "relaxed_max_voltage",
                                 "glassy_max_voltage")},
    **{key: _length for key in ("apical_displacement", "static_displacement",
                                "top_apex_height", "rest_top_apex_height", "punch_displacement",
                                "punch_height", "contact_radius", "peak_stroke",
                                "static_stroke")},
    "pressure": lambda d: d.top.pressure_unit,
    "force": lambda d: d.top.force_unit,
    "max_true_field": lambda d: d.bottom.field_unit,
    **{key: _energy for key in ("electrical_work", "stored_energy_change", "dissipation",
                                "min_step_dissipation", "dissipation_per_cycle", "source_work",
                                "kinetic", "stored_change", "dissipated_fluid",
                                "dissipated_branches", "dissipated_resistor",
                                "source_jump_loss")},
}


def time_json(out: dict, design) -> dict:
    """A time command's JSON with the normalised twins of :data:`TIME_NORMALIZED_UNITS`,
    the convention of ``hcde solve --json`` (the states it holds have theirs already)."""
    return with_normalized_twins(out, design, TIME_NORMALIZED_UNITS, nested=True)
