"""From a design and a bias voltage to the 1-DOF model and its frequency response.

:func:`build_oscillator` computes, once per bias, the quasi-static mode, the
membranes' and the fluid's mass moving with it, the stiffness and drive, the
fluid's viscous damping and the viscous branches' glassy stiffnesses;
:func:`frequency_response` then evaluates the gain at any frequencies (one
complex division each).

Densities and the fluid's viscosity come from the arguments, else from the
design (``density`` of each membrane, ``fluid_density``, ``fluid_viscosity``,
where a design carries them), else from the defaults below. A density of 0
turns that inertia off; with the fluid's density 0 its flow, and the viscous
damping computed from it, are not modelled.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from hcde import limits
from hcde.errors import ConfigError
from hcde.time.fluid import DEFAULT_MESH, Lens, potential_flow
from hcde.time.response import FrequencyResponse, Oscillator
from hcde.time.smallsignal import QuasiStaticMode, quasi_static_mode, static_gain_fd
from hcde.units import as_si

#: [kg/m^3], VHB 4910 (the issue's default for ``[membrane] density``)
DEFAULT_MEMBRANE_DENSITY = 960.0
#: [kg/m^3], water-like (``[fluid] density``)
DEFAULT_FLUID_DENSITY = 1000.0
#: [Pa s], water at room temperature (``[fluid] viscosity``)
DEFAULT_FLUID_VISCOSITY = 1e-3
#: Stokes-layer thickness / lens thickness above which the layer estimate is flagged
THIN_LAYER = 0.1

#: a hook for the viscous branches: pairs (k_glassy [N/m], tau [s]), or a callable of the
#: :class:`QuasiStaticMode` that returns them (for example :func:`ritz_branches`)
Branches = Sequence[tuple[float, float]] | Callable[[QuasiStaticMode], Sequence[tuple[float, float]]]


def _nonnegative(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v >= 0.0):
        raise ConfigError(f"{name} must be finite and >= 0, got {value!r}")
    return v


def material_constants(design, *, membrane_density=None, fluid_density=None,
                       fluid_viscosity=None) -> dict:
    """Densities [kg/m^3] of the top and bottom membranes and of the fluid, and its viscosity
    [Pa s]: arguments first, then the design's own values, then the defaults."""
    def pick(arg, *candidates, default):
        if arg is not None:
            return arg
        for obj, name in candidates:
            v = getattr(obj, name, None)
            if v is not None:
                return v
        return default

    out = {}
    for where in ("top", "bottom"):
        m = getattr(design, where)
        out[where + "_density"] = _nonnegative(
            f"{where} membrane density",
            pick(membrane_density, (m, "density"), (design, "membrane_density"),
                 default=DEFAULT_MEMBRANE_DENSITY))
    out["fluid_density"] = _nonnegative("fluid density", pick(
        fluid_density, (design, "fluid_density"), default=DEFAULT_FLUID_DENSITY))
    out["fluid_viscosity"] = _nonnegative("fluid viscosity", pick(
        fluid_viscosity, (design, "fluid_viscosity"), default=DEFAULT_FLUID_VISCOSITY))
    return out


def ritz_branches(viscous_branches) -> Callable[[QuasiStaticMode], list[tuple[float, float]]]:
    """The branches hook for viscous branches (G_i [Pa], tau_i [s]) on both membranes.

    Each branch, relaxed at the bias, stiffens the fixed mode by
    k_glassy,i = sum over the membranes of 4 G_i H int (e1^2 + e2^2 + e1 e2) dA_ref
    (:meth:`~hcde.time.smallsignal.MembraneMode.branch_stiffness`): an upper
    bound of the glassy stiffness, since the mode does not adapt to the
    branches. ``viscous_branches`` holds :class:`~hcde.time.ViscousBranch`
    objects or (G, tau) pairs.
    """
    pairs = []
    for b in viscous_branches:
        g, tau = (b.shear_modulus, b.relaxation_time) if hasattr(b, "shear_modulus") else b
        pairs.append((float(g), float(tau)))

    def hook(mode: QuasiStaticMode):
        return [(mode.top.branch_stiffness(g) + mode.bottom.branch_stiffness(g), tau)
                for g, tau in pairs]

    return hook


def build_oscillator(actuator, bias, *, membrane_density=None, fluid_density=None,
                     fluid_viscosity=None, branches: Branches | None = None,
                     mesh: tuple[int, int] = DEFAULT_MESH, state=None):
    """(Oscillator, details, messages) of the actuator biased at ``bias`` [V, or "2 kV"].

    ``branches``: the viscous branches' (k_glassy [N/m], tau [s]) pairs, or a callable of
    the :class:`~hcde.time.smallsignal.QuasiStaticMode` that gives them; None or empty
    for the elastic actuator. ``mesh``: (columns, layers) of the lens mesh.
    """

    voltage = as_si(bias, "voltage", "bias")
    consts = material_constants(actuator.design, membrane_density=membrane_density,
                                fluid_density=fluid_density, fluid_viscosity=fluid_viscosity)
    if state is None:
        state = actuator.solve(voltage=voltage)
    mode = quasi_static_mode(actuator, state)
    m_top = mode.top.mass(consts["top_density"])
    m_bot = mode.bottom.mass(consts["bottom_density"])
    messages = []
    details = {"constants": consts, "membrane_mass_top": m_top, "membrane_mass_bottom": m_bot,
               "static_gain_tangent": mode.static_gain}
    rho, mu = consts["fluid_density"], consts["fluid_viscosity"]
    m_f = c_bulk = s_bl = 0.0
    flow = None
    if rho > 0.0:
        lens = Lens(mode.top.r, mode.top.z, mode.bottom.r, mode.bottom.z)
        _, v_top = mode.top.splines()
        _, v_bot = mode.bottom.splines()
        flow = potential_flow(lens, mode.top.eulerian_rate(), mode.bottom.eulerian_rate(),
                              density=rho, viscosity=mu, top_velocity=v_top,
                              bottom_velocity=v_bot, columns=mesh[0], layers=mesh[1])
        m_f, c_bulk = flow.added_mass, flow.bulk_damping
        s_bl = math.sqrt(0.5 * rho * mu) * flow.slip_integral
        details.update(fluid_volume_meshed=flow.volume, fluid_flux_imbalance=flow.flux_imbalance,
                       fluid_mesh=list(mesh), fluid_dofs=flow.dofs, fluid_bulk_damping=c_bulk,
                       fluid_slip_integral=flow.slip_integral)
    elif mu > 0.0:
        messages.append("fluid density 0: the fluid's flow, and its viscous damping, are not "
                        "modelled")
    if branches is None:
        pairs = ()
    elif callable(branches):
        pairs = tuple(branches(mode))
    else:
        pairs = tuple(branches)
    if mode.stiffness <= 0.0:
        raise ConfigError(f"frequency response: the bias {voltage:g} V is not a stable state "
                          f"(stiffness {mode.stiffness:.4g} N/m)")
    osc = Oscillator(mass=m_top + m_bot + m_f, stiffness=mode.stiffness, drive=mode.drive,
                     damping=c_bulk, boundary_layer=s_bl, branches=pairs)
    details.update(fluid_added_mass=m_f)
    if voltage == 0.0:
        messages.append("zero bias: the stroke goes with the square of the voltage, so the "
                        "small-signal gain is 0 at every frequency")
    if osc.undamped and osc.mass > 0.0:
        messages.append("undamped model (no fluid viscosity, no viscous branches): |gain| is "
                        "infinite at the resonance sqrt(k/m) and the quality factor is not "
                        "defined")
    wr = osc.resonance()
    if flow is not None and mu > 0.0 and wr is not None:
        delta = math.sqrt(2.0 * mu / rho / wr)
        thickness = float(mode.top.z[0] - mode.bottom.z[0])
        details["stokes_layer_at_resonance"] = delta
        if delta > THIN_LAYER * thickness:
            messages.append(f"the Stokes layer at the resonance ({delta:.3g} m) is not thin "
                            f"against the lens ({thickness:.3g} m): the viscous damping estimate "
                            "is outside its range")
    return osc, details, messages, mode


def frequency_response(actuator, bias, frequencies, *, membrane_density=None, fluid_density=None,
                       fluid_viscosity=None, branches: Branches | None = None,
                       mesh: tuple[int, int] = DEFAULT_MESH, finite_differences: bool = True
                       ) -> FrequencyResponse:
    """The small-signal stroke per volt about the free state at ``bias`` [V].

    Parameters
    ----------
    actuator : Actuator
    bias : float or str
        Bias voltage [V] (or text with a unit).
    frequencies : array_like
        [Hz], >= 0.
    membrane_density, fluid_density : float, optional
        [kg/m^3]; see :func:`material_constants`. 0 turns that inertia off.
    fluid_viscosity : float, optional
        [Pa s]; 0 turns the fluid's damping off.
    branches : optional
        The viscous branches hook (:data:`Branches`, e.g. :func:`ritz_branches`).
    mesh : (int, int)
        Columns and layers of the lens mesh.
    finite_differences : bool
        Also compute the static gain by finite differences of the elastic solution.
    """

    f = np.atleast_1d(np.asarray(frequencies, float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ConfigError("frequencies must be finite numbers >= 0 Hz")
    limits.check("frequencies", f.size, "frequencies (how many)")
    osc, details, messages, mode = build_oscillator(
        actuator, bias, membrane_density=membrane_density, fluid_density=fluid_density,
        fluid_viscosity=fluid_viscosity, branches=branches, mesh=mesh)
    fd = static_gain_fd(actuator, mode.voltage) if finite_differences and mode.voltage > 0 else None
    return FrequencyResponse(
        bias=mode.voltage, frequency=f, gain=osc.gain(2 * math.pi * f), oscillator=osc,
        static_gain_fd=fd, membrane_mass=details["membrane_mass_top"] + details["membrane_mass_bottom"],
        fluid_mass=details["fluid_added_mass"], details=details, messages=messages)
