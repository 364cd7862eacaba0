r"""From a design and a bias voltage to the linear model and its frequency response.

The model (:class:`ResponseModel`) is the pair linearised about the free, relaxed bias
(:func:`hcde.time.smallsignal.pair_signal`: each membrane's history with its complex
tangent), with the inertia of the membranes and of the fluid and the fluid's impedance,
in a Rayleigh-Ritz basis of two coordinates:

* q, the fluid volume moved from the top bulge into the bottom one (both membranes'
  shapes at their volumes, at a held field), and
* eps, the active membrane's shape at a held volume: its equilibrium at the field eps
  (eps = e2, the squared nominal field, in equilibrium). Under a field the active
  membrane's material slides outwards at a held volume; through a viscous fluid that takes
  time, and the fluid's shear there dissipates more than the volume's transfer does.

The two shapes hold the quasi-static response to any volume and voltage exactly, so the
quasi-static gain is the linearisation itself. The pair's potential has no q-eps term:

    D(w) x = b Phi,  x = (q, eps),  D = K - w^2 M + i w Z(w),
    K = diag(k_top + k_bottom, U^2 C_eps / 2),   b = (B, Phi0 C_eps),

k_j = dp_j/dV_j of each clamped membrane, B = -(dp_b/de2)|_V (2 Phi0 / U^2), C_eps =
dC/de2 at a held volume, M the membranes' mass matrix (areal density rho H per reference
area) and Z the fluid's impedance matrix (:mod:`hcde.time.impedance`: damping and added
mass from the unsteady Stokes flow in the deformed lens). The stroke is X = X_q q. The
charge is Q = C Phi + b . x (reciprocity: the linear system is symmetric), so with a
source of resistance R_s in series (Phi_source = Phi + i w R_s Q)

    X / Phi_source = X_q (D^-1 b)_q / (1 + i w R_s (C + b . D^-1 b)).

The modes (the membranes' motion per unit q and per unit eps, for M and Z) have the tangent
of their glassy branches (or of the equilibrium branch alone, without branches): inertia
and the fluid matter at tens to hundreds of hertz, where w tau >> 1 for the published VHB
branches. Without inertia (densities 0) the gain is the quasi-static linearisation.

Densities and the viscosity come from the arguments, else from the design
(``density`` of each membrane, ``fluid_density``, ``fluid_viscosity``). A density of 0
turns that inertia off; with the fluid's density 0 its flow, and so its damping, are not
modelled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from hcde import limits
from hcde.errors import ConfigError
from hcde.time.impedance import THIN_LAYER, ImpedanceMatrix, fluid_impedances
from hcde.time.lens import Lens, tangential_from_material
from hcde.time.response import (
    SCAN_DENSITY,
    FrequencyResponse,
    crossing,
    half_power_width,
    peak,
    scan,
)
from hcde.time.smallsignal import PairSignal, pair_signal, static_gain_fd
from hcde.time.stokes import DEFAULT_MESH
from hcde.units import as_si, quoted

#: [kg/m^3], VHB 4910 (the default of ``[membrane] density``)
DEFAULT_MEMBRANE_DENSITY = 960.0
#: [kg/m^3], water-like (the default of ``[fluid] density``)
DEFAULT_FLUID_DENSITY = 1000.0
#: [Pa s], water at room temperature (the default of ``[fluid] viscosity``)
DEFAULT_FLUID_VISCOSITY = 1e-3
HALF_POWER = 1.0 / math.sqrt(2.0)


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
            pick(membrane_density, (m, "density"), default=DEFAULT_MEMBRANE_DENSITY))
    out["fluid_density"] = _nonnegative("fluid density", pick(
        fluid_density, (design, "fluid_density"), default=DEFAULT_FLUID_DENSITY))
    out["fluid_viscosity"] = _nonnegative("fluid viscosity", pick(
        fluid_viscosity, (design, "fluid_viscosity"), default=DEFAULT_FLUID_VISCOSITY))
    return out


def cross_mass(a, b, density: float) -> float:
    """rho H int v_a . v_b dA_ref of one membrane's two modes [kg per unit^2]."""
    return density * a.thickness * a.integral(a.v_r * b.v_r + a.v_z * b.v_z)


@dataclass
class ResponseModel:
    """The linear model of :mod:`hcde.time.oscillator` at one bias (SI).

    The coordinates are q [m^3] and eps [-]: the mass matrix in kg/m^6 x m^2, ...;
    :meth:`summary` gives the q-mode's per unit stroke.
    """

    signal: PairSignal
    mass_matrix: np.ndarray  #: M of both membranes, (2, 2) [kg per unit q, eps]
    fluid: ImpedanceMatrix | None  #: Z(w) (2, 2), None: the fluid's flow not modelled
    resistance: float = 0.0  #: R_s, the source's series resistance [ohm]
    mode_factors: tuple = (0.0, 0.0)  #: the tangent factors C of the modes (top, bottom)
    mode_stroke: float = math.nan  #: X_q of the mode, dX/dq [m/m^3]
    scan_band: tuple = (1e-3, 1e3)  #: the angular frequencies searched for the peak [rad/s]
    details: dict = field(default_factory=dict)

    @property
    def membrane_mass(self) -> float:
        """M_qq of both membranes [kg/m^4]."""
        return float(self.mass_matrix[0, 0])

    # --- the model ----------------------------------------------------------------------
    def _parts(self, omega, *, inertia: bool = True):
        """(X_q b_q-response numerator pieces): x = D^-1 b per w, the stroke per q, and the
        circuit's factor."""
        w = np.atleast_1d(np.asarray(omega, float))
        c = self.signal.characteristics(w)
        r = self.signal.redistribution(w)
        D = np.zeros((w.size, 2, 2), complex)
        D[:, 0, 0] = c["k_top"] + c["k_bottom"]
        D[:, 1, 1] = r["k"]
        if inertia:
            D = D - (w * w)[:, None, None] * self.mass_matrix[None]
        if self.fluid is not None:
            Z = self.fluid(w)
            D = D + 1j * w[:, None, None] * (Z if inertia else Z.real)
        b = np.stack([c["drive"], r["drive"]], axis=1)  # (n, 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = _solve2(D, b)
        den = np.ones(w.size, complex)
        if self.resistance > 0.0:
            den = 1.0 + 1j * w * self.resistance * (self.signal.capacitance
                                                     + np.sum(b * x, axis=1))
        return c["stroke"], x, den, D

    def gain(self, omega) -> np.ndarray:
        """X / Phi_source [m/V], complex (inf at an undamped resonance)."""
        stroke, x, den, _ = self._parts(omega)
        with np.errstate(divide="ignore", invalid="ignore"):
            return stroke * x[:, 0] / den

    def gain_without_inertia(self, omega) -> np.ndarray:
        """The same without the membranes' and the fluid's mass (the fluid's damping kept)."""
        stroke, x, den, _ = self._parts(omega, inertia=False)
        return stroke * x[:, 0] / den

    def quasi_static_gain(self, omega) -> np.ndarray:
        """The linearised history membranes alone: no inertia, no fluid, no source [m/V]."""
        return self.signal.quasi_static_gain(omega)

    def dynamic_stiffness(self, omega) -> np.ndarray:
        """D(w), (len(w), 2, 2), complex."""
        return self._parts(omega)[3]

    def phase(self, omega) -> np.ndarray:
        """[deg], continuous, negative when the stroke lags (past an undamped resonance
        -180, not +180)."""
        w = np.atleast_1d(np.asarray(omega, float))
        if w.size == 0:
            return np.zeros(0)
        if self.undamped:
            # a real gain that changes sign at the resonance: the stroke then lags by 180
            g = self.gain(w)
            return np.where(np.real(g) >= 0, 0.0, -180.0)
        # unwrapped along a fine grid from where the phase is ~0, so that sparse frequencies
        # past a resonance keep their lag (-180, not +180)
        pos = w[w > 0]
        if pos.size == 0:
            return np.zeros(w.size)
        lo = min(pos.min(), self.scan_band[0])
        grid = np.unique(np.concatenate([np.geomspace(lo, pos.max(), max(
            50, int(SCAN_DENSITY * math.log10(pos.max() / lo)))), pos]))
        ph = np.degrees(np.unwrap(np.angle(self.gain(grid))))
        out = np.interp(w, grid, ph)
        out[w == 0] = 0.0
        return out

    # --- what follows from the gain -----------------------------------------------------
    @property
    def static_gain(self) -> float:
        """G(0) [m/V] (the relaxed quasi-static gain)."""
        return float(self.quasi_static_gain([0.0])[0].real)

    @property
    def glassy_gain(self) -> float:
        """The quasi-static gain of the glassy membranes (every branch frozen) [m/V]."""
        s = self.signal
        t = s.top.response(np.array([s.top.glassy_factor]))
        b = s.bottom.response(np.array([s.bottom.glassy_factor]))
        k = 1.0 / t["dV_dp"] + 1.0 / b["dV_dp"]
        drive = (b["dV_de2"] / b["dV_dp"]) * 2.0 * s.voltage / s.voltage_unit ** 2
        return float((t["dh_dp"] / t["dV_dp"] * drive / k)[0].real)

    @property
    def total_mass(self) -> float:
        """M_qq + the fluid's high-frequency added mass of q [kg/m^4] (0 without inertia)."""
        if self.fluid is None:
            return self.membrane_mass
        return self.membrane_mass + float(self.fluid.high_frequency_mass(self.scan_band[1])[0, 0])

    @property
    def undamped(self) -> bool:
        no_fluid = self.fluid is None or self.fluid.viscosity == 0.0
        s = self.signal
        return no_fluid and s.top.g.size == 0 and s.bottom.g.size == 0 and self.resistance == 0

    def natural_frequency(self) -> float | None:
        """sqrt(Re k(mode) / total mass) [rad/s] with the mode's tangent; None without mass."""
        m = self.total_mass
        if not m > 0.0:
            return None
        s = self.signal
        k = (s.top.stiffness(np.array([self.mode_factors[0]]))
             + s.bottom.stiffness(np.array([self.mode_factors[1]])))[0].real
        return math.sqrt(k / m) if k > 0 else None

    def _scan(self):
        if "scan" not in self.__dict__:
            self.__dict__["scan"] = scan(self.gain, *self.scan_band)
        return self.__dict__["scan"]

    def _memo(self, name, compute):
        if name not in self.__dict__:
            self.__dict__[name] = compute()
        return self.__dict__[name]

    def resonance(self) -> float | None:
        """The peak of |G| where the inertia amplifies it [rad/s]; None for an overdamped
        response (or without inertia). Undamped: the natural frequency."""
        return self._memo("_resonance", self._find_resonance)

    def _find_resonance(self):
        if self.total_mass == 0.0 or self.signal.voltage == 0.0:
            return None
        if self.undamped:
            return self.natural_frequency()
        w, g = self._scan()
        return peak(self.gain, w, g, without_inertia=self.gain_without_inertia)

    def bandwidth(self) -> float | None:
        """The lowest angular frequency where |G| falls to G(0) / sqrt(2) [rad/s], or None."""
        if self.signal.voltage == 0.0:
            return None
        w, g = self._scan()
        return self._memo("_bandwidth", lambda: crossing(
            self.gain, w, g, HALF_POWER * abs(self.static_gain), w[0], 1, False))

    def quality_factor(self) -> float | None:
        """w_r / (w_2 - w_1) at |G(w_r)| / sqrt(2), from the model's own damping (the
        fluid's, the branches', the source's); None without a resolved peak."""
        wr = self.resonance()
        if wr is None or self.undamped:
            return None
        w, g = self._scan()
        return self._memo("_quality", lambda: half_power_width(self.gain, w, g, wr))

    def summary(self) -> dict:
        """The scalar results, SI (the mass, stiffness and damping per unit stroke)."""
        wr, wb, q = self.resonance(), self.bandwidth(), self.quality_factor()
        wn = self.natural_frequency()
        s = self.signal
        c0 = s.characteristics([0.0])
        xq0 = float(c0["stroke"][0].real)  # dX/dq, relaxed [m/m^3]
        xq = self.mode_stroke
        k_rel = float((c0["k_top"] + c0["k_bottom"])[0].real)
        w_ref = wr if wr is not None else wn
        fluid_mass = damping = creeping = 0.0
        extra = {}
        if self.fluid is not None:
            fq = self.fluid.a
            fluid_mass = float(fq.added_mass([w_ref or 0.0])[0]) / xq ** 2
            damping = float(fq.damping([w_ref or 0.0])[0]) / xq ** 2
            creeping = fq.creeping_damping / xq ** 2
            k_eps = float(np.real(s.redistribution([0.0])["k"][0]))
            c_eps = float(self.fluid.creeping_damping[1, 1])
            extra = {"redistribution_time": c_eps / k_eps if k_eps > 0 else None,
                     "redistribution_coupling": float(self.fluid.creeping_damping[0, 1] / math.sqrt(
                         self.fluid.creeping_damping[0, 0] * c_eps)) if c_eps > 0 else None}
        U, A = s.voltage_unit, s.top.design.length_unit
        glassy = self.glassy_gain
        out = {
            "static_gain": self.static_gain,
            "static_gain_normalized": self.static_gain * U / A,
            "glassy_gain": glassy,
            "glassy_gain_normalized": glassy * U / A,
            "resonance_frequency": None if wr is None else wr / (2 * math.pi),
            "natural_frequency": None if wn is None else wn / (2 * math.pi),
            "bandwidth_3db": None if wb is None else wb / (2 * math.pi),
            "quality_factor": q,
            "effective_mass": self.total_mass / xq ** 2,
            "membrane_mass": self.membrane_mass / xq ** 2,
            "fluid_mass": fluid_mass,
            "stiffness": k_rel / xq0 ** 2,
            "glassy_stiffness": float(np.real(
                s.top.stiffness(np.array([s.top.glassy_factor]))[0]
                + s.bottom.stiffness(np.array([s.bottom.glassy_factor]))[0])) / xq ** 2,
            "drive": float(c0["drive"][0].real) / xq0,
            "damping": damping,
            "creeping_damping": creeping,
            "source_resistance": self.resistance,
            "electrical_time_constant": self.resistance * s.capacitance,
            "capacitance": s.capacitance,
            "relaxation_times": sorted({float(t) for m in (s.top, s.bottom) for t in m.tau}),
            **extra,
        }
        return out


def _solve2(D, b):
    """x = D^-1 b for stacks of 2 x 2 systems (Cramer)."""
    det = D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0]
    x0 = (b[:, 0] * D[:, 1, 1] - D[:, 0, 1] * b[:, 1]) / det
    x1 = (D[:, 0, 0] * b[:, 1] - D[:, 1, 0] * b[:, 0]) / det
    return np.stack([x0, x1], axis=1)


def _motion(top, bottom):
    """(top_rate, bottom_rate, top_tangential, bottom_tangential) of two membranes' modes."""
    return (top.eulerian_rate(), bottom.eulerian_rate(),
            tangential_from_material(top.r, top.z, top.v_r, top.v_z),
            tangential_from_material(bottom.r, bottom.z, bottom.v_r, bottom.v_z))


def _scaled_sum(a, b, s):
    """The mode a + s b of one membrane (same nodes)."""
    return replace(a, v_r=a.v_r + s * b.v_r, v_z=a.v_z + s * b.v_z,
                   dln_l1=a.dln_l1 + s * b.dln_l1, dln_l2=a.dln_l2 + s * b.dln_l2)


def _fluid_model(q_modes, e_modes, consts, omega_max, mesh, thin_layer):
    """The fluid's impedance matrix of the two coordinates."""
    (tq, bq), (te, be) = q_modes, e_modes
    lens = Lens(tq.r, tq.z, bq.r, bq.z)
    vq = tq.integral(tq.v_r ** 2 + tq.v_z ** 2) + bq.integral(bq.v_r ** 2 + bq.v_z ** 2)
    ve = be.integral(be.v_r ** 2 + be.v_z ** 2)
    scale = math.sqrt(vq / ve) if ve > 0 else 1.0
    motions = [_motion(tq, bq), _motion(te, be),
               _motion(_scaled_sum(tq, te, scale), _scaled_sum(bq, be, scale))]
    fa, fb, fc = fluid_impedances(lens, motions, density=consts["fluid_density"],
                                  viscosity=consts["fluid_viscosity"], omega_max=omega_max,
                                  mesh=mesh, thin_layer=thin_layer)
    return ImpedanceMatrix(fa, fb, fc, scale)


def build_model(actuator, bias, *, membrane_density=None, fluid_density=None,
                fluid_viscosity=None, branches: Sequence | None = None,
                mesh: tuple[int, int] = DEFAULT_MESH, source_resistance: float = 0.0,
                omega_max: float | None = None, thin_layer: float = THIN_LAYER, state=None
                ) -> tuple[ResponseModel, list]:
    """(ResponseModel, messages) of the actuator biased at ``bias`` [V, or "2 kV"].

    ``branches``: viscous branches (:class:`~hcde.materials.branches.ViscousBranch`) for
    both membranes in place of the design's own. ``omega_max`` [rad/s]: the highest
    frequency of interest (the fluid's exact solves reach it; default from the mode's
    natural frequency). ``source_resistance`` [ohm]: in series with the voltage source.
    """
    voltage = as_si(bias, "voltage", "bias")
    R_s = _nonnegative("source resistance", source_resistance)
    consts = material_constants(actuator.design, membrane_density=membrane_density,
                                fluid_density=fluid_density, fluid_viscosity=fluid_viscosity)
    if state is None:
        state = actuator.solve(voltage=voltage)
    signal = pair_signal(actuator, state, branches=branches)
    messages = []
    k0 = signal.characteristics([0.0])
    k_rel = float((k0["k_top"] + k0["k_bottom"])[0].real)
    if not k_rel > 0.0:
        raise ConfigError(f"frequency response: the bias {quoted(voltage, 'voltage')} is not a "
                          "stable state "
                          f"(stiffness {k_rel:.4g} Pa/m^3)")
    factors = (signal.top.glassy_factor, signal.bottom.glassy_factor)
    modes = signal.modes(*factors)
    e_modes = signal.redistribution_modes(factors[1])
    rho_t, rho_b = consts["top_density"], consts["bottom_density"]
    m_top = modes[0].mass(rho_t)
    m_bot = modes[1].mass(rho_b)
    mass = np.array([[m_top + m_bot, cross_mass(modes[1], e_modes[1], rho_b)],
                     [cross_mass(modes[1], e_modes[1], rho_b), e_modes[1].mass(rho_b)]])
    xq = -float(modes[0].v_z[0])  # the top apex falls by X_q per unit q
    details = {"constants": consts, "membrane_mass_top": m_top / xq ** 2,
               "membrane_mass_bottom": m_bot / xq ** 2, "mode_stroke": xq,
               "mode_tangent_factors": list(factors)}
    rho = consts["fluid_density"]
    fluid = None
    k_mode = float((signal.top.stiffness(np.array([factors[0]]))
                    + signal.bottom.stiffness(np.array([factors[1]])))[0].real)
    if rho > 0.0:
        m_guess = m_top + m_bot + rho * actuator.total_volume * actuator.design.top.volume_unit \
            * xq ** 2
        wn_guess = math.sqrt(k_mode / m_guess)
        top = max(omega_max or 0.0, 300.0 * wn_guess)
        fluid = _fluid_model(modes, e_modes, consts, top, mesh, thin_layer)
        fq = fluid.a
        details["fluid"] = {"density": rho, "viscosity": consts["fluid_viscosity"],
                            "name": getattr(actuator.design, "fluid", None),
                            "creeping_damping": fq.creeping_damping / xq ** 2,
                            "creeping_added_mass": fq.creeping_mass / xq ** 2,
                            "thin_layer_from": None if not math.isfinite(fq.switch)
                            else fq.switch / (2 * math.pi),
                            **fq.details}
    elif consts["fluid_viscosity"] > 0.0:
        messages.append("fluid density 0: the fluid's flow, and its viscous damping, are not "
                        "modelled")
    m_total = m_top + m_bot + (0.0 if fluid is None else float(fluid.high_frequency_mass(1.0)[0, 0]))
    wn = math.sqrt(k_mode / m_total) if m_total > 0 else None
    taus = [float(t) for m in (signal.top, signal.bottom) for t in m.tau]
    lows = [1e-3] + ([1e-4 * wn] if wn else []) + [1e-3 / t for t in taus]
    highs = [1e3] + ([100.0 * wn] if wn else []) + [1e3 / t for t in taus]
    if omega_max:
        highs.append(10.0 * omega_max)
    if fluid is not None and not math.isfinite(fluid.a.switch):
        highs = [min(h, top) for h in highs]  # the exact solves' reach
    model = ResponseModel(signal, mass, fluid, R_s, factors, xq,
                          (min(lows), max(highs)), details)
    if voltage == 0.0:
        messages.append("zero bias: the stroke goes with the square of the voltage, so the "
                        "small-signal gain is 0 at every frequency")
    if model.undamped and model.total_mass > 0.0:
        messages.append("undamped model (no fluid viscosity, no viscous branches, no source "
                        "resistance): |gain| is infinite at the resonance and the quality "
                        "factor is not defined")
    return model, messages


def branches_message(design, branches, name: str) -> str:
    """What ``--viscoelastic NAME`` replaced: the design's own branches, per membrane."""
    def listed(m):
        if not m.branches:
            return "none"
        return ", ".join(f"({b.shear_modulus:g} Pa, {b.relaxation_time:g} s)" for b in m.branches)

    return (f"--viscoelastic {name}: {len(branches)} branches on both membranes in place of "
            f"the design's (top: {listed(design.top)}; bottom: {listed(design.bottom)})")


def frequency_response(actuator, bias, frequencies, *, membrane_density=None, fluid_density=None,
                       fluid_viscosity=None, branches: Sequence | None = None,
                       mesh: tuple[int, int] = DEFAULT_MESH, finite_differences: bool = True,
                       source_resistance: float = 0.0, thin_layer: float = THIN_LAYER
                       ) -> FrequencyResponse:
    """The small-signal stroke per volt about the free, relaxed state at ``bias`` [V].

    Parameters
    ----------
    actuator : Actuator
        Its design's viscous branches are those of the membranes (relaxed at the bias).
    bias : float or str
        Bias voltage [V] (or text with a unit).
    frequencies : array_like
        [Hz], >= 0.
    membrane_density, fluid_density : float, optional
        [kg/m^3]; see :func:`material_constants`. 0 turns that inertia off.
    fluid_viscosity : float, optional
        [Pa s]; 0: no damping by the fluid.
    branches : sequence of ViscousBranch, optional
        Branches for both membranes in place of the design's.
    mesh : (int, int)
        Columns and layers of the lens mesh (before its wall grading).
    finite_differences : bool
        Also compute the static gain by finite differences of the elastic solution.
    source_resistance : float
        [ohm], the voltage source's series resistance (0: an ideal source).
    thin_layer : float
        delta / H below which the fluid's thin-layer form replaces the exact solves.
    """
    f = np.atleast_1d(np.asarray(frequencies, float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ConfigError("frequencies must be finite numbers >= 0 Hz")
    limits.check("frequencies", f.size, "frequencies (how many)")
    model, messages = build_model(
        actuator, bias, membrane_density=membrane_density, fluid_density=fluid_density,
        fluid_viscosity=fluid_viscosity, branches=branches, mesh=mesh,
        source_resistance=source_resistance,
        omega_max=2 * math.pi * float(f.max()) if f.size else None, thin_layer=thin_layer)
    v = model.signal.voltage
    fd = static_gain_fd(actuator, v) if finite_differences and v > 0 else None
    d = model.details
    return FrequencyResponse(
        bias=v, frequency=f, gain=model.gain(2 * math.pi * f), oscillator=model,
        static_gain_fd=fd, membrane_mass=d["membrane_mass_top"] + d["membrane_mass_bottom"],
        fluid_mass=model.summary()["fluid_mass"], details=d, messages=messages)


#: the former name of :func:`build_model` (returns the model, its details, the messages and
#: the pair's small signal)
def build_oscillator(actuator, bias, **options):
    """(model, details, messages, pair signal) of :func:`build_model`."""
    model, messages = build_model(actuator, bias, **options)
    return model, model.details, messages, model.signal


__all__ = ["DEFAULT_FLUID_DENSITY", "DEFAULT_FLUID_VISCOSITY", "DEFAULT_MEMBRANE_DENSITY",
           "ResponseModel", "branches_message", "build_model", "build_oscillator",
           "frequency_response", "material_constants"]
