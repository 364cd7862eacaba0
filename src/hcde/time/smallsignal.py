r"""The quasi-static small signal about a biased equilibrium, and its Ritz mode.

About a free state at voltage Phi0 (squared normalised field e2), the pair's
equilibrium F(st, p, sb; e2) = 0 (clamps of both membranes, fixed fluid volume)
has the tangent

    J_x dx/de2 = -dF/de2,        x = (st, p, sb),

one linear solve of the same bordered system whose null space gives the
stability slopes. Along it the stroke (apical displacement of the top
membrane, downward) changes by dX/de2, so the static gain is
dX/dPhi = dX/de2 * 2 Phi / U^2 with U = H sqrt(mu/eps) the voltage unit.

**The mode.** The same tangent, applied to both membranes' profiles (central
differences of the profiles along it, at fixed reference radius R), is the
change of both shapes per unit stroke: the velocity (v_r, v_z) of every
material point per unit stroke rate. The top apex moves with v_z = -1.

**The 1-DOF model.** Restricted to this mode X (the branch q*(X) of
equilibria), the actuator's potential under voltage control is

    Pi(X; Phi) = U_s(X) - C(X) Phi^2 / 2,

U_s the stretch energy of both membranes, C the capacitance of the bottom
one, C = (eps / H) int (l1 l2)^2 dA_ref. The fluid pressure does no net work
(its volume is fixed). The generalised force conjugate to X is the electrical
driving term Q = C'(X) Phi^2 / 2, and Pi' = 0 at the bias. Linearised,

    m x'' + k x = b v,    k = Pi''(X0; Phi0),   b = dQ/dPhi = Phi0 C'(X0),

with x, v the small stroke and voltage. Since the quasi-static gain b / k must
be the branch's own dX/dPhi, k = b / (dX/dPhi); written per e2, which stays
finite at zero bias, k = (U^2 / 2) C'(X0) / (dX/de2). The tests check k
against the second difference of Pi along the branch. The kinetic energy is
m x'^2 / 2 with m the membranes' mass moving with the mode (areal density
rho H per reference area) plus the fluid's added mass (:mod:`hcde.time.fluid`).

**The viscoelastic small signal** (:class:`PairSignal`, below) linearises the history
membranes themselves about a relaxed bias: each membrane with the complex tangent of its
branches (:mod:`hcde.membrane.linear`), the pair condensed on the fluid volume moved. It
is what :func:`hcde.time.oscillator.frequency_response` uses; the mode along the branch
above remains for the checks of the elastic case (its stiffness against the potential).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import simpson

from hcde.actuator.pair import AUX
from hcde.actuator.problems import free_problem
from hcde.errors import ConfigError, SolverError
from hcde.membrane import kernel as K
from hcde.membrane.linear import DR, DS1, DZ, clamped, tangent_profile, tangent_profiles, tangent_shot
from hcde.units import quoted

#: relative step of the profiles' central differences along the tangent
PROFILE_STEP = 1e-5


@dataclass(frozen=True)
class MembraneMode:
    """One membrane at the bias and its motion per unit stroke (SI, z up from the ring plane).

    The bottom membrane lies below its ring plane (z <= 0). Arrays over the
    reference radius, apex first.
    """

    R: np.ndarray  #: reference radius [m]
    r: np.ndarray  #: radius [m]
    z: np.ndarray  #: height above the ring plane [m]
    l1: np.ndarray  #: stretches [-]
    l2: np.ndarray
    v_r: np.ndarray  #: material velocity per unit stroke rate [-]
    v_z: np.ndarray
    dln_l1: np.ndarray  #: d ln l1 / dX [1/m]
    dln_l2: np.ndarray  #: d ln l2 / dX [1/m]
    thickness: float  #: undeformed thickness H [m]

    def integral(self, values) -> float:
        """int values dA_ref [m^2 x values]: Simpson over R."""
        return float(simpson(np.asarray(values, float) * 2 * math.pi * self.R, x=self.R))

    def mass(self, density: float) -> float:
        """The membrane's mass moving with the mode, rho H int |v|^2 dA_ref [kg]."""
        return density * self.thickness * self.integral(self.v_r ** 2 + self.v_z ** 2)

    def splines(self):
        """Callables of r [m]: Z(r), and the material velocity (v_r, v_z)(r)."""
        # lazy: scipy's submodules cost at import, and only this path needs it
        from scipy.interpolate import CubicSpline

        z = CubicSpline(self.r, self.z, bc_type=((1, 0.0), "not-a-knot"))
        vr, vz = CubicSpline(self.r, self.v_r), CubicSpline(self.r, self.v_z)
        return z, (lambda r: (vr(r), vz(r)))

    def eulerian_rate(self):
        """w(r) = dZ/dX at fixed r = v_z - v_r Z'(r) [-]: the surface's vertical rate."""
        z, vel = self.splines()
        dz = z.derivative()

        def rate(r):
            vr, vz = vel(r)
            return vz - vr * dz(r)

        return rate


@dataclass(frozen=True)
class QuasiStaticMode:
    """The biased state, the branch's tangent there and the mode per unit stroke (SI)."""

    state: object  #: the biased :class:`~hcde.results.State`
    voltage: float  #: bias Phi0 [V]
    voltage_unit: float  #: U = H sqrt(mu/eps) of the active membrane [V]
    stroke_per_e2: float  #: dX/de2 [m]
    capacitance_slope: float  #: dC/dX [F/m]
    top: MembraneMode
    bottom: MembraneMode

    @property
    def static_gain(self) -> float:
        """dX/dPhi [m/V] from the tangent."""
        return self.stroke_per_e2 * 2.0 * self.voltage / self.voltage_unit ** 2

    @property
    def drive(self) -> float:
        """b = dQ/dPhi = Phi0 dC/dX [N/V]."""
        return self.voltage * self.capacitance_slope

    @property
    def stiffness(self) -> float:
        """k = (U^2/2) C'(X) / (dX/de2) [N/m]: the 1-DOF stiffness at fixed voltage."""
        return 0.5 * self.voltage_unit ** 2 * self.capacitance_slope / self.stroke_per_e2


def branch_tangent(actuator, state):
    """(tangent (dst, dp, dsb, 1) per unit e2, d stroke_n / de2, evaluation) at a free state."""
    if state.reference_contact_radius_n > 0.0:
        raise ConfigError("frequency response: the bias must be a free state (no punch)")
    prob = free_problem(actuator.pair, actuator.total_volume, curve=True)
    x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch, state.e2])
    ev = prob.jacobian(x, central=True)
    if ev.status != 0:
        raise SolverError(f"frequency response: the Jacobian at the bias failed "
                          f"({K.STATUS_MESSAGES.get(ev.status, ev.status)})")
    J = ev.J
    try:
        d = np.linalg.solve(J[:, :3], -J[:, 3])
    except np.linalg.LinAlgError:
        raise SolverError("frequency response: the bias is a fold of the voltage branch "
                          "(singular bordered system): no small-signal gain") from None
    t = np.append(d, 1.0)
    dh = float(ev.auxJ[AUX.index("top_apex_height")] @ t)
    return t, -dh, ev


def quasi_static_mode(actuator, state) -> QuasiStaticMode:
    """The small-signal tangent and the Ritz mode at the free state ``state``."""
    design, pair = actuator.design, actuator.pair
    t, dstroke_n, _ = branch_tangent(actuator, state)
    A_t, A_b = design.top.length_unit, design.bottom.length_unit
    dX = dstroke_n * A_t  # [m] per unit e2
    if not (math.isfinite(dX) and dX != 0.0):
        raise SolverError("frequency response: the stroke does not change with the voltage at the bias")
    x0 = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch, state.e2])
    # a relative step in the stretches, and at most 0.1 PROFILE_STEP in e2 (whose scale to
    # the material's instability is ~0.1)
    eps = PROFILE_STEP * min(abs(x0[0]) / max(abs(t[0]), 1e-300),
                             abs(x0[2]) / max(abs(t[2]), 1e-300), 0.1)
    profiles = []
    for sign in (1.0, -1.0):
        st, p, sb, e2 = x0 + sign * eps * t
        profiles.append((pair.top.profile(K.APEX, st, p, 0.0, 0.0),
                         pair.bottom.profile(K.APEX, sb, pair.kp * p, e2)))
    top0, bot0 = actuator.raw_profiles(state)
    modes = []
    for k, (prof0, m, A, sign) in enumerate(((top0, design.top, A_t, 1.0),
                                             (bot0, design.bottom, A_b, -1.0))):
        plus, minus = profiles[0][k], profiles[1][k]
        if plus.R.shape != prof0.R.shape or not np.array_equal(plus.R, prof0.R):
            raise SolverError("frequency response: the profiles' grids differ along the tangent")
        scale = A / (2.0 * eps * dX)  # per unit stroke [m/m]
        modes.append(MembraneMode(
            R=prof0.R * A, r=prof0.r * A, z=sign * prof0.z * A, l1=prof0.l1, l2=prof0.l2,
            v_r=(plus.r - minus.r) * scale, v_z=sign * (plus.z - minus.z) * scale,
            dln_l1=(np.log(plus.l1) - np.log(minus.l1)) / (2.0 * eps * dX),
            dln_l2=(np.log(plus.l2) - np.log(minus.l2)) / (2.0 * eps * dX),
            thickness=m.undeformed_thickness))
    top, bottom = modes
    # dC/dX of the bottom membrane, C = (eps / H) int (l1 l2)^2 dA_ref
    b = design.bottom
    dC = b.permittivity / b.undeformed_thickness * bottom.integral(
        2.0 * (bottom.l1 * bottom.l2) ** 2 * (bottom.dln_l1 + bottom.dln_l2))
    return QuasiStaticMode(state=state, voltage=state.voltage, voltage_unit=b.voltage_unit,
                           stroke_per_e2=dX, capacitance_slope=dC, top=top, bottom=bottom)


def static_gain_fd(actuator, voltage: float, *, step: float | None = None) -> float:
    """dX/dPhi [m/V] by central differences of the elastic solution at ``voltage`` [V].

    Richardson's extrapolation of the differences over ``step`` and ``step``/2 [V]
    (default 1e-3 of the bias, 1 V at zero bias, where the gain is 0): error O(step^4).
    """
    v = float(voltage)
    dv = step if step is not None else max(1e-3 * v, 1.0)
    if v - dv < 0.0:
        raise ConfigError(f"static_gain_fd: step {quoted(dv, 'voltage')} from "
                          f"{quoted(v, 'voltage')} reaches below zero volts")

    def central(h):
        up = actuator.solve(voltage=v + h).apical_displacement
        down = actuator.solve(voltage=v - h).apical_displacement
        return (up - down) / (2.0 * h)

    return (4.0 * central(0.5 * dv) - central(dv)) / 3.0


def potential_energy(actuator, state, voltage: float) -> float:
    """Pi = U_s - C Phi^2 / 2 [J] of both membranes at ``state``, under ``voltage`` [V].

    The stretch energies by Simpson over the profiles (for checks of the stiffness).
    """
    total = 0.0
    top, bottom = actuator.raw_profiles(state)
    for prof, m in ((top, actuator.design.top), (bottom, actuator.design.bottom)):
        A = m.length_unit
        W = m.material.energy(prof.l1, prof.l2)
        total += m.shear_modulus * m.undeformed_thickness * A * A * float(
            simpson(W * 2 * math.pi * prof.R, x=prof.R))
    b = actuator.design.bottom
    C = b.permittivity / b.undeformed_thickness * b.length_unit ** 2 * float(
        simpson((bottom.l1 * bottom.l2) ** 2 * 2 * math.pi * bottom.R, x=bottom.R))
    return total - 0.5 * C * float(voltage) ** 2


# --- the exact small signal of the viscoelastic pair ------------------------------------
#
# About a free state at which every viscous branch has relaxed, each membrane answers a
# perturbation exp(i w t) with the complex tangent T_eq + C(w) T_b of
# :mod:`hcde.membrane.linear` (C = sum_i g_i i w tau_i / (1 + i w tau_i) of its own
# branches). The pair is condensed on one generalised coordinate, the fluid volume q
# moved from the top bulge into the bottom one (dV_top = -dq, dV_bottom = dq): at a fixed
# q and voltage each membrane is in equilibrium under its own pressure, so the generalised
# force on q is p_top - p_bottom, and the linearised pair is
#
#     D(w) dq = B dPhi,   D = k_top + k_bottom (- w^2 M + i w Z(w) with inertia),
#
# k_j = dp_j/dV_j of each clamped membrane [Pa/m^3], B = -(dp_b/de2)|_V (2 Phi0 / U^2)
# [Pa/V], which is also dQ/dq at fixed voltage (the linearised system is symmetric:
# reciprocity). The stroke is dX = (dh_top/dV_top) dq. The quasi-static gain b / D with
# M = Z = 0 is the linearisation of the history membranes themselves (no fixed mode): the
# same pair equations as the stability slopes, with the complex tangent.


def branch_factor(omega, g, tau) -> np.ndarray:
    """C(w) = sum_i g_i i w tau_i / (1 + i w tau_i) [-] (0 without branches)."""
    w = np.atleast_1d(np.asarray(omega, float))
    g, tau = np.asarray(g, float).ravel(), np.asarray(tau, float).ravel()
    if g.size == 0:
        return np.zeros(w.shape, complex)
    x = 1j * w[:, None] * tau[None, :]
    return (g[None, :] * x / (1.0 + x)).sum(axis=1)


@dataclass(frozen=True)
class MembraneSignal:
    """One clamped membrane's small signal about the bias (SI out, its own units inside).

    ``g`` and ``tau`` are its viscous branches (G_i / mu [-], tau_i [s]), relaxed at the
    bias; ``sign`` is +1 for the top membrane (above its ring plane), -1 for the bottom.
    """

    membrane: object  #: the equilibrium branch (:class:`~hcde.membrane.model.Membrane`)
    design: object  #: its :class:`~hcde.design.MembraneDesign`
    stretch: float  #: apex stretch l0 of the bias [-]
    pressure: float  #: p / (mu H / A) of the bias, its own units [-]
    e2: float  #: squared nominal field of the bias [-]
    g: np.ndarray
    tau: np.ndarray
    sign: float

    def factor(self, omega) -> np.ndarray:
        """C(w) of the membrane's branches [-]."""
        return branch_factor(omega, self.g, self.tau)

    @property
    def glassy_factor(self) -> float:
        """C(infinity) = sum_i g_i [-]."""
        return float(np.sum(self.g))

    def clamped(self, C) -> dict:
        """The clamped membrane's slopes at each C, normalised (:func:`hcde.membrane.linear.clamped`)."""
        J, _ = tangent_shot(self.membrane, self.stretch, self.pressure, self.e2, C)
        return clamped(J)

    def response(self, C) -> dict:
        """The clamped membrane's slopes at each C (SI, complex arrays):

        ``dV_dp`` [m^3/Pa], ``dV_de2`` [m^3], ``dh_dp`` [m/Pa], ``dh_de2`` [m] (the apex
        height above the ring plane for the top, its depth below it for the bottom).
        """
        c = self.clamped(C)
        d = self.design
        P, A = d.pressure_unit, d.length_unit
        return {"dV_dp": c["dV_dp"] * A ** 3 / P, "dV_de2": c["dV_de2"] * A ** 3,
                "dh_dp": c["dh_dp"] * A / P, "dh_de2": c["dh_de2"] * A}

    def stiffness(self, C) -> np.ndarray:
        """k = dp/dV of the clamped membrane at a held field [Pa/m^3], complex."""
        return 1.0 / self.response(C)["dV_dp"]

    def profile(self, C: complex, start) -> tuple[np.ndarray, np.ndarray]:
        """(bias fields (R, r, z, theta, l1, V) at the nodes, perturbation (dr, dz, dtheta,
        ds1, dV) there) for a start (dl0, dp, de2), normalised."""
        return tangent_profile(self.membrane, self.stretch, self.pressure, self.e2, C, start)

    def start(self, C, volume: float = 0.0, e2: float = 0.0) -> np.ndarray:
        """The normalised start (dl0, dp, de2) that changes the volume by ``volume`` [m^3]
        and the squared field by ``e2`` [-], the clamp held: shape (3,) for one C, (n, 3)
        for an array of them."""
        one = np.ndim(C) == 0
        c = self.clamped(np.atleast_1d(np.asarray(C, complex)))
        dp = (volume / self.design.volume_unit - c["dV_de2"] * e2) / c["dV_dp"]
        out = np.stack([c["dl0_dp"] * dp + c["dl0_de2"] * e2, dp,
                        np.full(dp.shape, e2, complex)], axis=-1)
        return out[0] if one else out

    def stretch_rates(self, bias, u, de2: float, C):
        """(dl1, dl2) at the nodes of a perturbation u (..., n, 5) for the factor(s) C
        (stress form: dl1 from ds1)."""
        R, r, _, _, l1, _ = bias.T
        l2 = r / R
        w = self.membrane.material.derivatives(l1, l2)
        C = np.asarray(C, complex)[..., None]
        T11 = w[2] - self.e2 * l2 ** 2 + C * 4.0 / l1 ** 2
        T12 = w[3] - 2.0 * self.e2 * l1 * l2 + C * 2.0 / (l1 * l2)
        dl2 = u[..., DR] / R
        return (u[..., DS1] - T12 * dl2 + l1 * l2 ** 2 * de2) / T11, dl2

    def mode(self, C: float, volume: float, e2: float = 0.0) -> MembraneMode:
        """The membrane's motion per unit of a coordinate that changes its volume by
        ``volume`` [m^3] and its field by ``e2`` [-] (q: volume = +-1 m^3 at a held field;
        the redistribution: e2 = 1 at a held volume), at a real tangent factor C (0:
        relaxed, sum g_i: glassy)."""
        bias, u = self.profile(C, self.start(C, volume, e2))
        u = u.real
        R, r, z, _, l1, _ = bias.T
        dl1, dl2 = self.stretch_rates(bias, u, e2, C)
        dl1, dl2 = np.real(dl1).ravel(), np.real(dl2).ravel()
        A, s = self.design.length_unit, self.sign
        l2 = r / R

        def apex(first, values):
            return np.concatenate([[first], values])

        return MembraneMode(
            R=apex(0.0, R * A), r=apex(0.0, r * A), z=apex(-s * z[-1] * A, s * (z - z[-1]) * A),
            l1=apex(self.stretch, l1), l2=apex(self.stretch, l2),
            v_r=apex(0.0, u[:, DR] * A), v_z=apex(-s * u[-1, DZ] * A, s * (u[:, DZ] - u[-1, DZ]) * A),
            dln_l1=apex(dl1[0] / l1[0], dl1 / l1), dln_l2=apex(dl1[0] / l1[0], dl2 / l2),
            thickness=self.design.undeformed_thickness)


def _nodes_integral(R, values) -> complex:
    """int values 2 pi R dR over the nodes R (Simpson), the disc inside the first node at
    its value there [R^2 x values]."""
    v = np.asarray(values)
    disc = math.pi * R[0] ** 2 * v[0]
    if np.iscomplexobj(v):
        return complex(simpson(v.real * 2 * math.pi * R, x=R) + 1j * simpson(
            v.imag * 2 * math.pi * R, x=R) + disc)
    return float(simpson(v * 2 * math.pi * R, x=R) + disc)


@dataclass(frozen=True)
class PairSignal:
    """The linearised pair at a free, relaxed bias, condensed on the fluid volume q moved
    from the top bulge into the bottom one (SI; see the comment above :func:`branch_factor`)."""

    state: object  #: the biased :class:`~hcde.results.State`
    voltage: float  #: bias Phi0 [V]
    voltage_unit: float  #: U = H sqrt(mu/eps) of the bottom membrane [V]
    top: MembraneSignal
    bottom: MembraneSignal

    @property
    def capacitance(self) -> float:
        """C of the bottom membrane at the bias, (eps / H) int (l1 l2)^2 dA_ref [F]."""
        bias, _ = self.bottom.profile(0.0, (0.0, 0.0, 0.0))
        R, r, _, _, l1, _ = bias.T
        d = self.bottom.design
        return d.permittivity / d.undeformed_thickness * d.length_unit ** 2 * _nodes_integral(
            R, (l1 * r / R) ** 2)

    def characteristics(self, omega) -> dict:
        """:meth:`characteristics_at` the branch factors of the angular frequencies [rad/s]."""
        w = np.atleast_1d(np.asarray(omega, float))
        return self.characteristics_at(self.top.factor(w), self.bottom.factor(w))

    def characteristics_at(self, C_top, C_bottom) -> dict:
        """Per pair of branch factors (C_top, C_bottom) (for a frequency w, or any complex
        values, such as a time integrator's own), complex arrays (SI):

        ``k_top``, ``k_bottom`` [Pa/m^3]: dp/dV of each clamped membrane at a held field;
        ``drive`` B [Pa/V]: the force on q per volt, -(dp_b/de2)|_V 2 Phi0 / U^2 (and dQ/dq
        at a held voltage, by reciprocity); ``stroke`` [m/m^3]: dX/dq, the top apex's fall
        per volume moved; ``C_top``, ``C_bottom``: the branches' factors.
        """
        Ct = np.atleast_1d(np.asarray(C_top, complex))
        Cb = np.atleast_1d(np.asarray(C_bottom, complex))
        t, b = self.top.response(Ct), self.bottom.response(Cb)
        force_e2 = -b["dV_de2"] / b["dV_dp"]  # dp_b/de2 at a held volume [Pa]
        return {"k_top": 1.0 / t["dV_dp"], "k_bottom": 1.0 / b["dV_dp"],
                "drive": -force_e2 * 2.0 * self.voltage / self.voltage_unit ** 2,
                "stroke": t["dh_dp"] / t["dV_dp"], "C_top": Ct, "C_bottom": Cb}

    def quasi_static_gain(self, omega) -> np.ndarray:
        """dX/dPhi [m/V] without inertia or fluid: stroke B / (k_top + k_bottom), complex."""
        w = np.atleast_1d(np.asarray(omega, float))
        return self.quasi_static_gain_at(self.top.factor(w), self.bottom.factor(w))

    def quasi_static_gain_at(self, C_top, C_bottom) -> np.ndarray:
        """The quasi-static gain [m/V] at given branch factors (see :meth:`characteristics_at`)."""
        c = self.characteristics_at(C_top, C_bottom)
        return c["stroke"] * c["drive"] / (c["k_top"] + c["k_bottom"])

    def capacitance_slope(self, omega) -> np.ndarray:
        """dC/de2 of the bottom membrane at a held volume [F], per angular frequency (its
        branches' factor at each): the shape the field makes at a held volume (the
        redistribution of :meth:`redistribution_modes`), complex with branches."""
        return self.capacitance_slope_at(self.bottom.factor(np.atleast_1d(np.asarray(omega, float))))

    def capacitance_slope_at(self, C_bottom) -> np.ndarray:
        """:meth:`capacitance_slope` at given factors of the bottom's branches."""
        Cb = np.atleast_1d(np.asarray(C_bottom, complex))
        d = self.bottom.design
        bias, u = tangent_profiles(self.bottom.membrane, self.bottom.stretch,
                                   self.bottom.pressure, self.bottom.e2, Cb,
                                   self.bottom.start(Cb, 0.0, 1.0))
        dl1, dl2 = self.bottom.stretch_rates(bias, u, 1.0, Cb)
        R, r, _, _, l1, _ = bias.T
        l2 = r / R
        unit = d.permittivity / d.undeformed_thickness * d.length_unit ** 2
        return np.array([unit * _nodes_integral(R, 2.0 * (l1 * l2) ** 2 * (a / l1 + b / l2))
                         for a, b in zip(dl1, dl2)])

    def charge_per_volt(self, omega) -> np.ndarray:
        """dQ/dPhi at a held q [F]: C + Phi0 dC/dPhi, the bottom membrane's shape changing
        under the field at a held volume (complex with branches)."""
        return self.capacitance + 2.0 * self.voltage ** 2 / self.voltage_unit ** 2 \
            * self.capacitance_slope(omega)

    def redistribution(self, omega) -> dict:
        """The second coordinate, eps: the bottom membrane's shape at a held volume as the
        equilibrium at a field eps (eps = e2 in equilibrium). Its stiffness k_eps =
        U^2 C_eps / 2 [J] and drive Phi0 C_eps [C] per volt (C_eps = dC/de2 at a held
        volume; the pair's potential has no q-eps term: the stiffness is diagonal)."""
        Ce = self.capacitance_slope(omega)
        return {"k": 0.5 * self.voltage_unit ** 2 * Ce, "drive": self.voltage * Ce, "C_eps": Ce}

    def redistribution_modes(self, C_bottom: float) -> tuple[MembraneMode, MembraneMode]:
        """Both membranes' motion per unit eps (the top does not move) at a real factor."""
        top = self.top.mode(0.0, 0.0)
        return top, self.bottom.mode(C_bottom, 0.0, 1.0)

    def modes(self, C_top: float, C_bottom: float) -> tuple[MembraneMode, MembraneMode]:
        """Both membranes' motion per unit q [m^3/s] at real tangent factors (SI)."""
        return self.top.mode(C_top, -1.0), self.bottom.mode(C_bottom, 1.0)


def pair_signal(actuator, state, *, branches=None) -> PairSignal:
    """The :class:`PairSignal` of ``actuator`` about the free ``state``.

    Each membrane carries its design's viscous branches, relaxed at the bias; ``branches``
    (a sequence of :class:`~hcde.materials.branches.ViscousBranch`) puts those on both
    membranes instead.
    """
    if state.reference_contact_radius_n > 0.0:
        raise ConfigError("frequency response: the bias must be a free state (no punch)")
    design, pair = actuator.design, actuator.pair
    sides = []
    for which, mem, stretch, p, e2, sign in (
            ("top", pair.top, state.top_stretch, state.pressure_n, 0.0, 1.0),
            ("bottom", pair.bottom, state.bottom_stretch, pair.kp * state.pressure_n,
             state.e2, -1.0)):
        d = getattr(design, which)
        own = d.branches if branches is None else tuple(branches)
        g = np.array([b.shear_modulus / d.shear_modulus for b in own], float)
        tau = np.array([b.relaxation_time for b in own], float)
        sides.append(MembraneSignal(mem, d, float(stretch), float(p), float(e2), g, tau, sign))
    return PairSignal(state=state, voltage=float(state.voltage),
                      voltage_unit=design.bottom.voltage_unit, top=sides[0], bottom=sides[1])
