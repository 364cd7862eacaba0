r"""Nonlinear dynamics in time: the membranes' and the fluid's inertia, the fluid's damping,
the viscous branches and the source, on two Rayleigh-Ritz coordinates.

The coordinates are those of :mod:`hcde.time.oscillator`: q, the fluid volume moved from
the top bulge into the bottom one, and eps, the active membrane's shape at a held volume
(its equilibrium at a field eps; eps = e2 in equilibrium). At every instant the top
membrane is in equilibrium at its volume V_t0 - q and the bottom one at its volume
V_b0 + q under the field eps, each under its own pressure, with the branches' history
frozen over the step (the elastic problem of a time step of :mod:`hcde.time.creep`): the
family of these shapes is the nonlinear quasi-static mode. Their potential under the true
voltage Phi, Pi = U_s - C Phi^2 / 2, gives the generalised forces exactly,

    F_q = p_top - p_bottom - (U^2 eps - Phi^2) C_V / 2,    F_eps = -(U^2 eps - Phi^2) C_eps / 2,

C the bottom membrane's capacitance, C_V = dC/dV_b at a held eps (= -(2 / U^2)
dp_bottom/deps at a held volume: Maxwell's relation of its own potential) and C_eps =
dC/deps at a held volume (a difference of two solves). The motion is

    M x'' + C0 x' + sum_k A_k nu_k (x' - z_k) = F(x),   z_k' = nu_k (x' - z_k),

x = (q, eps), M the membranes' mass matrix plus the fluid's high-frequency added mass, and
(C0, A_k, nu_k) the fluid's impedance matrix realised as states
(:meth:`hcde.time.impedance.ImpedanceMatrix.realization`, fitted over two decades either
side of the natural frequency). The coefficients are those of the small-signal modes (the
glassy tangent, as in :mod:`hcde.time.oscillator`) at states along the static branch,
followed in q (:class:`hcde.time.coefficients.CoefficientTable`: the fluid's damping of q
grows ~70-fold from rest to 0.98 of the maximum voltage), or at one reference state (the
waveform's largest voltage, or a sine's offset). With M = M(q) the motion is Lagrange's
(:func:`hcde.time.coefficients.motion_force`); the membranes' forces are exact at every
amplitude. With a source of resistance R in series, Q' = (V_source - Phi) / R with
Q = C Phi.

Time stepping: variable-step BDF2 (backward Euler to start), the same formula for x, x',
z_k, Q and the branches' internal variables (:func:`hcde.time.stepper.bdf2_frozen`), each
step a Newton iteration in x (and Phi with a resistance) around the membranes' own solves,
error control on x and x'.

Energy: the source's work int V_source dQ equals the kinetic energy (x'.M(q) x'/2 and
z_k.A_k(q) z_k/2), the stored energy (the membranes' stretch and branch energies and the
electrostatic Q Phi / 2, :class:`hcde.time.drive.Energies`) and the energy dissipated (the
fluid's, the branches', the resistor's, and at a jump of an ideal source what the jump
costs, C V^2 / 2). :class:`DynamicResult` reports each term and their balance.

A dynamic snap-through is the motion passing the barrier: the force on q turns from
restoring to driving (F_q from < 0 to > 0) where the pair is unstable (d F_q / dq > 0)
while the stroke grows, or the motion running, stroke growing, into the end of the family
of shapes: a named end of the branch (the material's electromechanical limit, a loss of
tension, a stretch limit) or the active membrane's volume limit at its field (at a held
field its volume has a maximum, past which its apex thins without bound; near the
maximum voltage this comes before any barrier), or running into such an end, stroke
growing or not, while the active membrane holds more fluid than it can hold in
equilibrium under the applied voltage (no shape of its volume balances the true field:
its electromechanical runaway; with water a step to 0.99 of the maximum voltage ends so
after two swings of its shape). The run then ends there (:data:`END_CAUSES_DYNAMIC`).

The coordinate eps may go negative: the fluid's damping couples the two coordinates, and
a fast transfer of the volume drags the shape past its field-free one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from hcde import limits
from hcde.actuator.ends import crossed_branch_end
from hcde.errors import ConfigError, HCDEError, SolverError
from hcde.materials.viscous import relaxed_target
from hcde.membrane import kernel as K
from hcde.time import stepper
from hcde.time.checks import END_CAUSES, OK, SNAP_THROUGH, SNAPPED
from hcde.time.coefficients import (
    COEFFICIENT_STATES,
    DynamicModel,
    dynamic_model,
    kinetic_energy,
    motion_force,
)
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import Energies, drive

#: settling band: the dynamic stroke within this fraction of the quasi-static one
SETTLING_BAND = 0.02
#: Newton's step tolerance, relative to the reference state's (q, eps): the membranes'
#: solves carry noise of ~1e-11 (normalised), which the forces take to ~1e-9 of x
NEWTON_TOL = 1e-8
#: the smallest Newton correction (relative to the scales) Broyden's update of the stiffness
#: is carried to the next steps from: the solves' noise over it stays below ~1e-4 of it
LEARN_FLOOR = 1e-6


@dataclass
class _Point:
    """One solved instant: x = (q, eps), Phi, both membranes ((start stretch, normalised
    pressure, field), kernel outputs), the pressures [Pa], the capacitance [F], its
    slopes, the generalised forces, the stretches at the history grid."""

    t: float
    x: np.ndarray
    phi: float
    top: tuple
    bottom: tuple
    p_top: float
    p_bottom: float
    capacitance: float
    lq: np.ndarray
    force: np.ndarray = None  #: (F_q, F_eps)
    slopes: tuple = (0.0, 0.0)  #: (C_V [F/m^3], C_eps [F])
    e2: float = 0.0  #: the true squared nominal field, (Phi / U)^2 [-]
    act: object = None

    @property
    def q(self) -> float:
        return float(self.x[0])

    @property
    def charge(self) -> float:
        return self.capacitance * self.phi


class _Membranes:
    """Each membrane of the pair with a frozen history at its own volume.

    Without viscous branches the equilibrium branch's own membranes solve (compiled Newton,
    exact Jacobians); the history membranes give the stretches at the history grid, for the
    charge and the energies."""

    def __init__(self, va: ViscoelasticActuator, energies: Energies):
        self.va = va
        self.energies = energies
        d = va.design
        rest = va.rest()
        self.V_top0 = float(rest.top_out[K.V_END]) * d.top.volume_unit
        self.V_bot0 = float(rest.bottom_out[K.V_END]) * d.bottom.volume_unit
        self.guess = [(rest.top_stretch, rest.pressure_n),
                      (rest.bottom_stretch, va.elastic.pair.kp * rest.pressure_n)]
        self.units = [(d.top.volume_unit, d.top.pressure_unit),
                      (d.bottom.volume_unit, d.bottom.pressure_unit)]
        self.vu = d.bottom.voltage_unit
        self.elastic = None if va.n_branches else va.elastic.pair
        self.eps_scale = 1e-3

    def _solvers(self, pair):
        p = self.elastic if self.elastic is not None else pair
        return p.top, p.bottom

    def _one(self, mem, j, V, field, guess):
        vol_u, p_u = self.units[j]
        st = mem.free_state(volume=V / vol_u, e2=field, guess=guess)
        return (st.apex_stretch, st.pressure, field), st.out, st.pressure * p_u

    def capacitance(self, pair, bottom) -> tuple[float, np.ndarray]:
        """(C [F], its stretches at the history grid) of the bottom membrane's shape."""
        lq = pair.bottom.stretches(K.APEX, *bottom)
        # Energies.charge's sum over the bottom's half, without building both halves
        return float(np.sum(self.energies.charge_w * (lq[0] * lq[1]) ** 2)), lq

    def solve(self, pair, t: float, x, phi: float, *, guess=None) -> _Point:
        """Both membranes at x = (q, eps) and the generalised forces under the voltage Phi
        (the stretches at the history grid come with :meth:`with_stretches`)."""
        q, eps = float(x[0]), float(x[1])
        g = guess or self.guess
        top_m, bot_m = self._solvers(pair)
        top = self._one(top_m, 0, self.V_top0 - q, 0.0, g[0])
        bot = self._one(bot_m, 1, self.V_bot0 + q, eps, g[1])
        U2 = self.vu ** 2
        # along the family at a held volume: (ds, dp) per deps from the bottom's own shot
        # slopes, the clamp and the volume held. C_V = -(2/U^2) dp_b/deps (Maxwell); C and
        # C_eps from the capacitances of the shapes a little either side along it
        s_, p_, e_ = bot[0]
        sh = bot_m.shot(K.APEX, s_, p_, e_, 0.0, (0, 1, 2))
        jr, jv = sh.jac[K.R_END], sh.jac[K.V_END]
        det = jr[0] * jv[1] - jv[0] * jr[1]
        ds_de = -(jr[2] * jv[1] - jv[2] * jr[1]) / det
        dp_de = -(jr[0] * jv[2] - jv[0] * jr[2]) / det
        C_V = -2.0 / U2 * dp_de * self.units[1][1]
        de = 1e-4 * max(eps, self.eps_scale)
        C_hi = self.capacitance(pair, (s_ + de * ds_de, p_ + de * dp_de, e_ + de))[0]
        C_lo = self.capacitance(pair, (s_ - de * ds_de, p_ - de * dp_de, e_ - de))[0]
        C, C_eps = 0.5 * (C_hi + C_lo), (C_hi - C_lo) / (2 * de)  # both O(de^2)
        mismatch = 0.5 * (U2 * eps - phi * phi)
        force = np.array([top[2] - bot[2] - mismatch * C_V, -mismatch * C_eps])
        return _Point(t, np.array([q, float(x[1])]), phi, (top[0], top[1]), (bot[0], bot[1]),
                      top[2], bot[2], C, None, force, (C_V, C_eps), (phi / self.vu) ** 2)

    def with_stretches(self, pair, point: _Point) -> _Point:
        """The point with both membranes' stretches at the history grid (2, 2 m)."""
        point.lq = np.concatenate([pair.top.stretches(K.APEX, *point.top[0]),
                                   pair.bottom.stretches(K.APEX, *point.bottom[0])], axis=1)
        return point

    def stiffness(self, pair, point: _Point) -> float:
        """d(p_top - p_bottom)/dq at a held field [Pa/m^3] (the membranes' own slopes)."""
        k = 0.0
        for j, (mem, (x, _)) in enumerate(zip(self._solvers(pair), (point.top, point.bottom))):
            vol_u, p_u = self.units[j]
            k += mem.stiffness(K.APEX, x[0], x[1], x[2]) * p_u / vol_u
        return -k


#: why a dynamic run ends early, and what it means
END_CAUSES_DYNAMIC = {
    "loss_of_tension": "a membrane loses tension (s1 or s2 reaches 0)",
    "material_instability": "ds1/dl1 falls to 0.01 mu: the material's electromechanical limit",
    "stretch_limit": "a membrane reaches the stretch limit of its material",
    "membranes_touch": "the top membrane dips down onto the bottom one",
    "volume_limit": ("the active membrane holds no more fluid at its field: at a held voltage "
                     "its volume has a maximum, past which its apex thins without bound"),
    "no_equilibrium": "a membrane's equilibrium at its volume was not found",
}
#: a named end of the branch -> the failure status it gives an output time
END_STATUS = {"loss_of_tension": "loss_of_tension", "material_instability": "material_instability",
              "stretch_limit": "locking", "membranes_touch": "membranes_touch"}


def _true_field(point: _Point, field_unit: float) -> float:
    """The largest true field of the bottom membrane under the voltage Phi [V/m]: Phi / H
    times its largest areal stretch (the shape is that of the field eps)."""
    return math.sqrt(point.e2) * point.bottom[1][K.MAX_AREAL] * field_unit


def _end_of(point: _Point, pair, breakdown_field, stretch_limit, field_unit) -> str | None:
    """The failure a point shows (None: every margin holds): a named end of the branch
    (:func:`hcde.actuator.ends.crossed_branch_end`, the same ends as the quasi-static runs),
    then the rupture and breakdown margins from the kernel's extremes."""
    t_out, b_out = point.top[1], point.bottom[1]
    x = (point.top[0][0], point.top[0][1], point.bottom[0][0], point.bottom[0][2])
    crossed = crossed_branch_end(SimpleNamespace(pair=pair), x, t_out, b_out)
    if crossed is not None:
        return crossed
    if stretch_limit is not None and max(t_out[K.MAX_L1], t_out[K.MAX_L2], b_out[K.MAX_L1],
                                         b_out[K.MAX_L2]) >= stretch_limit:
        return "rupture"
    if breakdown_field is not None:
        e = _true_field(point, field_unit)
        if e >= breakdown_field:
            return "breakdown"
    return None


@dataclass
class DynamicResult:
    """A dynamic drive (SI); the outputs of :class:`hcde.time.drive.DriveResult` and more.

    Attributes
    ----------
    time, voltage, apical_displacement, pressure, max_true_field : ndarray
        At each output time [s], [V] (the source), [m], [Pa] (under the top membrane),
        [V/m]; NaN after the run ended.
    membrane_voltage, bottom_pressure, stroke_rate : ndarray
        Phi [V] (the source's less the resistor's drop), the pressure on the bottom
        membrane [Pa], dX/dt [m/s].
    redistribution_voltage : ndarray
        U sqrt(eps) [V]: the voltage whose equilibrium shape (at its volume) the active
        membrane has; it lags Phi where the fluid resists the redistribution. Negative
        (-U sqrt(-eps)) where the fluid's drag has pushed the shape beyond the field-free
        one, to the other side.
    static_displacement : ndarray
        The quasi-static drive's stroke at the same times [m] (the branches' history
        included), the course the motion settles on.
    status : list of str
        ``"ok"``, a failure kind, or ``"snapped"`` after a dynamic snap-through.
    peak_stroke : float
        The largest stroke of the run [m] (over its steps).
    static_stroke : float or None
        The quasi-static stroke at the end [m] (None when it snapped).
    overshoot : float or None
        (peak_stroke - static_stroke) / static_stroke, 0 when the motion never passes it.
    settling_time : float or None
        The last time the stroke is outside SETTLING_BAND of the quasi-static course [s]
        (0 if never; None if it has not settled by the end, or snapped).
    snap_through_time, snap_through_voltage : float or None
        Where the motion passes the barrier [s], [V].
    end_cause : str or None
        Why the run ended early (a named end), None when it reached its end.
    energy : dict
        The terms of the balance [J] and its relative error.
    """

    time: np.ndarray
    voltage: np.ndarray
    membrane_voltage: np.ndarray
    redistribution_voltage: np.ndarray
    apical_displacement: np.ndarray
    pressure: np.ndarray
    bottom_pressure: np.ndarray
    stroke_rate: np.ndarray
    max_true_field: np.ndarray
    static_displacement: np.ndarray
    status: list
    first_failure: dict | None
    peak_stroke: float
    static_stroke: float | None
    overshoot: float | None
    settling_time: float | None
    snap_through_time: float | None
    snap_through_voltage: float | None
    end_cause: str | None
    energy: dict
    model: DynamicModel
    steps: int
    rejected: int
    step_time: np.ndarray = field(repr=False, default=None)
    step_displacement: np.ndarray = field(repr=False, default=None)
    message: str = ""

    def columns(self) -> dict:
        """Labelled columns for a CSV."""
        return {"time [s]": self.time, "voltage [V]": self.voltage,
                "membrane_voltage [V]": self.membrane_voltage,
                "redistribution_voltage [V]": self.redistribution_voltage,
                "apical_displacement [m]": self.apical_displacement,
                "static_displacement [m]": self.static_displacement,
                "stroke_rate [m/s]": self.stroke_rate, "pressure [Pa]": self.pressure,
                "bottom_pressure [Pa]": self.bottom_pressure,
                "max_true_field [V/m]": self.max_true_field, "status": self.status}


def _bdf(y, h, hist):
    """(Y, beta) of y_{n+1} = Y + beta y'_{n+1}: BDF2 over the last two steps, backward
    Euler when there is one."""
    if len(hist) < 2:
        return hist[-1][1][y], h
    (t1, s1), (t0, s0) = hist[-1], hist[-2]
    w = h / (t1 - t0)
    return ((1 + w) ** 2 * s1[y] - w * w * s0[y]) / (1 + 2 * w), h * (1 + w) / (1 + 2 * w)


class _Run:
    """The time stepping of :func:`dynamic_drive` (its state and its steps).

    A state y: x = (q, eps), v = x', z (n_k, 2) the fluid's states, Q the charge, a the
    branches' history."""

    def __init__(self, va, waveform, model: DynamicModel, rtol, breakdown_field, stretch_limit):
        self.va, self.waveform, self.model, self.rtol = va, waveform, model, rtol
        self.energies = Energies(va)
        self.mem = _Membranes(va, self.energies)
        self.mem.eps_scale = model.scales[1]
        self.limits = (breakdown_field, stretch_limit, va.design.bottom.field_unit)
        self.nu = np.array(model.rates, float)
        self.R = model.resistance
        a0 = va.initial_history()
        pair0 = va.frozen_pair(a0)
        V0 = float(waveform.voltage(0.0))
        p0 = self.mem.with_stretches(pair0, self.mem.solve(pair0, 0.0, np.zeros(2), 0.0))
        p0.act = pair0
        self.hist = [(0.0, {"x": np.zeros(2), "v": np.zeros(2), "z": np.zeros((self.nu.size, 2)),
                            "Q": 0.0, "a": a0})]
        self.points = [p0]
        self.diss = {"fluid": [0.0], "branches": [0.0], "resistor": [0.0]}
        self.work = [0.0]
        self.jump = {"work": 0.0, "stored": 0.0}
        if self.R == 0.0 and V0 != 0.0:
            # an ideal source's jump at t = 0+: the shapes cannot jump (eps = 0 still), the
            # charge C V does, at the cost C V^2 / 2
            pj = self.mem.with_stretches(pair0, self.mem.solve(pair0, 0.0, np.zeros(2), V0))
            pj.act = pair0
            self.jump["work"] = V0 * pj.charge
            self.jump["stored"] = self.stored(pj, a0) - self.stored(p0, a0)
            self.points[0] = pj
            self.hist[0][1]["Q"] = pj.charge
        self.stored0 = self.stored(self.points[0], a0)
        #: error weight of the charge: the rest capacitance at the reference voltage [C]
        self.Q_scale = p0.capacitance * max(abs(model.reference.get("voltage", 0.0)), 1.0)
        self.F_prev = float(self.points[0].force[0])
        self.snap = None
        self.rejected = 0
        self.kq = None  # the membranes' stiffness in q at the last accepted step [Pa/m^3]
        self.k_eps = None  # and in eps [J]
        self.K = None  # -dF/dx learnt by the Newton iterations (2, 2)
        self.K_trial = None  # as the last solved step left it, kept if the step is accepted

    def stored(self, point, a) -> float:
        return self.energies.stored(point.lq, a, point.phi)

    def rates(self, point, y) -> tuple[float, float, float]:
        """Dissipated power of the fluid, the branches and the resistor [W]."""
        v, z = y["v"], y["z"]
        _, _, C0, A, _ = self.model.coefficients(point.q)
        d = v[None] - z
        fl = float(v @ C0 @ v) + float(np.einsum("k,ki,kij,kj->", self.nu, d, A, d))
        br = self.energies.dissipation_rate(point.lq, y["a"]) if self.va.n_branches else 0.0
        res = ((float(self.waveform.voltage(point.t)) - point.phi) ** 2 / self.R
               if self.R > 0 else 0.0)
        return fl, br, res

    def _frozen(self, h: float, tn: float):
        tau = self.va.tau
        _, y = self.hist[-1]
        if not tau.size:
            return None
        if len(self.hist) < 2:
            return stepper.be_frozen(y["a"], h, tau, tn)
        return stepper.bdf2_frozen(y["a"], self.hist[-2][1]["a"], h,
                                   self.hist[-1][0] - self.hist[-2][0], tau, tn)

    def _residual(self, pair, tn, Vs, coef, x, phi, guess):
        """(r (2,), r_circuit, point, v, z): the motion's and the circuit's residuals
        (``guess``: the membranes' (stretch, pressure) to start their solves from)."""
        Yx, Yv, Yz, YQ, beta = coef
        nu, R = self.nu, self.R
        pt = self.mem.solve(pair, tn, x, phi, guess=guess)
        v = (x - Yx) / beta
        z = (Yz + beta * nu[:, None] * v[None]) / (1 + beta * nu[:, None])
        acc = (v - Yv) / beta
        r = motion_force(self.model.coefficients(float(x[0])), nu, v, acc, z) - pt.force
        rc = (pt.charge - YQ - beta * (Vs - phi) / R) if R > 0 else 0.0
        return r, rc, pt, v, z

    def _inertia(self, beta, q):
        """The motion's Jacobian in x less the stiffness: inertia and damping of the step
        at the stroke volume q (inertia M / beta^2 rules it at the steps the motion takes;
        the coefficients' slopes in q are left to Broyden's updates)."""
        M, _, C0, A, _ = self.model.coefficients(q)
        nu = self.nu
        Cb = C0 + np.einsum("k,kij->ij", nu / (1 + beta * nu), A)
        return M / beta ** 2 + Cb / beta

    def _stiffness(self, pair, point):
        """-dF/dx as the steps have learnt it (Broyden's updates carried from step to step),
        or at the start the last point's own slopes without the coupling of q and eps."""
        if self.K is None:
            if self.kq is None:
                self.kq = self.mem.stiffness(pair, point)
                self.k_eps = self._k_eps(point)
            self.K = np.diag([-self.kq, self.k_eps])
        return self.K

    def _k_eps(self, point) -> float:
        """-dF_eps/deps ~ U^2 C_eps / 2 at the point [J]."""
        return 0.5 * self.mem.vu ** 2 * max(point.slopes[1], 0.0)

    def solve(self, h: float):
        """(point, new state) at t + h; raises HCDEError where the membranes or Newton fail."""
        t, y = self.hist[-1]
        tn = t + h
        Vs = float(self.waveform.voltage(tn))
        fr = self._frozen(h, tn)
        pair = self.va.frozen_pair(fr.offset if fr is not None else y["a"])
        Yx, beta = _bdf("x", h, self.hist)
        coef = (Yx, _bdf("v", h, self.hist)[0], _bdf("z", h, self.hist)[0],
                _bdf("Q", h, self.hist)[0], beta)
        scales = np.array(self.model.scales)
        last = self.points[-1]
        guess = [last.top[0][:2], last.bottom[0][:2]]
        if len(self.hist) >= 3:
            ts = [s_[0] for s_ in self.hist[-3:]]
            x = _lagrange(ts, [s_[1]["x"] for s_ in self.hist[-3:]], tn)
            # the membranes' unknowns on the same quadratic as x: their Newton starts within
            # the predictor's error (~1e-5), a shot or two from their answer
            for j, side in enumerate(("top", "bottom")):
                g = _lagrange(ts, [np.array(getattr(p_, side)[0][:2]) for p_ in self.points[-3:]],
                              tn)
                if g[0] > 1e-3:
                    guess[j] = (float(g[0]), float(g[1]))
        else:
            x = y["x"] + h * y["v"]
        phi = Vs if self.R == 0 else self.points[-1].phi
        base = self._inertia(beta, float(x[0]))
        K = self._stiffness(pair, self.points[-1]).copy()
        J = base + K
        r_prev = dx_prev = None
        for _ in range(25):
            r, rc, pt, v, z = self._residual(pair, tn, Vs, coef, x, phi, guess)
            guess = [pt.top[0][:2], pt.bottom[0][:2]]
            if r_prev is not None:  # Broyden's update of the stale Jacobian
                dr = r - r_prev
                update = np.outer(dr - J @ dx_prev, dx_prev) / float(dx_prev @ dx_prev)
                J = J + update
                # a correction near the solves' noise would teach the next steps that noise
                if np.max(np.abs(dx_prev) / scales) > LEARN_FLOOR:
                    K = K + update
            if self.R > 0:
                dphi = 1e-6 * max(abs(phi), 1.0)
                rp, rcp, *_ = self._residual(pair, tn, Vs, coef, x, phi + dphi, guess)
                Jf = np.zeros((3, 3))
                Jf[:2, :2] = J
                Jf[:2, 2] = (rp - r) / dphi
                Jf[2, 2] = (rcp - rc) / dphi
                Jf[2, :2] = phi * np.array(pt.slopes)  # dQ/dx = Phi (C_V, C_eps)
                dx = np.linalg.solve(Jf, -np.concatenate([r, [rc]]))
                # converged: the point just solved stands, no solve at a corrected x
                if np.all(np.abs(dx[:2]) < NEWTON_TOL * scales) and abs(dx[2]) < NEWTON_TOL * max(
                        abs(phi), 1.0):
                    break
                # no Broyden update here: Phi moves too, so r's change is not x's alone
                x, phi = x + dx[:2], phi + dx[2]
            else:
                dx = _solve2(J, r)
                if np.all(np.abs(dx) < NEWTON_TOL * scales):
                    break
                x = x + dx
                r_prev, dx_prev = r, dx
        else:
            self.K = None  # start again from the membranes' own slopes
            raise SolverError("drive --dynamic: Newton did not converge in a time step")
        self.K_trial = K
        pt.act = pair
        self.mem.with_stretches(pair, pt)
        a_new = fr.complete(relaxed_target(pt.lq[0], pt.lq[1])) if fr is not None else y["a"]
        return pt, {"x": x, "v": v, "z": z, "Q": pt.charge, "a": a_new}

    def error(self, y_new: dict, tn: float) -> float:
        """The weighted local error of x and x' (and the charge Q behind a resistance)
        against the quadratic through the last three points (0 before there are three)."""
        if len(self.hist) < 3:
            return 0.0
        ts = [s[0] for s in self.hist[-3:]]
        frac = (tn - ts[-1]) / (tn - ts[0])
        sc = np.array(self.model.scales)
        err = 0.0
        checks = [("x", sc), ("v", sc * self.model.natural_frequency)]
        if self.R > 0:  # the charge too: the resistor's loss follows from Phi's course
            checks.append(("Q", self.Q_scale))
        for key, scale in checks:
            pred = _lagrange(ts, [s[1][key] for s in self.hist[-3:]], tn)
            err = max(err, float(np.max(frac * np.abs(y_new[key] - pred) / (self.rtol * scale))))
        return err

    def accept(self, pt, y_new, h) -> str | None:
        """Record a step; the named end it reaches, if any."""
        t, y_old = self.hist[-1]
        F = float(pt.force[0])
        kq = self.mem.stiffness(pt.act, pt)
        # the barrier: the force on q turns from restoring to driving where the pair is
        # unstable (its stiffness k_top + k_bottom < 0: kq > 0), the stroke growing
        if self.snap is None and self.F_prev < 0.0 <= F and y_new["v"][0] > 0.0 and kq > 0.0:
            self.snap = t + h * (-self.F_prev) / (F - self.F_prev)
        self.F_prev = F
        old, new = self.rates(self.points[-1], y_old), self.rates(pt, y_new)
        for k, key in enumerate(("fluid", "branches")):
            self.diss[key].append(self.diss[key][-1] + 0.5 * h * (old[k] + new[k]))
        V_old, V_new = float(self.waveform.voltage(t)), float(self.waveform.voltage(t + h))
        dQ = pt.charge - self.points[-1].charge
        self.work.append(self.work[-1] + 0.5 * (V_old + V_new) * dQ)
        # the resistor's loss int (V - Phi) dQ, on the same quadrature in Q as the work
        drop = 0.5 * ((V_old - self.points[-1].phi) + (V_new - pt.phi)) if self.R > 0 else 0.0
        self.diss["resistor"].append(self.diss["resistor"][-1] + drop * dQ)
        self.hist.append((t + h, y_new))
        if len(self.hist) > 3:
            self.hist.pop(0)
        self.points.append(pt)
        self.kq = kq
        self.k_eps = self._k_eps(pt)
        self.K = self.K_trial
        failure = _end_of(pt, pt.act, *self.limits)
        return failure if failure in END_STATUS else None

    def beyond_holding(self) -> bool:
        """Whether the active membrane, at the last accepted step, holds more fluid than it
        can in equilibrium under the applied voltage Phi (its volume limit at the field
        Phi / U): no shape of that volume balances the field, so its apex thins without
        bound once its shape follows the field (the electromechanical runaway)."""
        p = self.points[-1]
        bot_m = self.mem._solvers(p.act)[1]
        vol_u = self.mem.units[1][0]
        try:
            bot_m.free_state(volume=(self.mem.V_bot0 + p.q) / vol_u, e2=p.e2, guess=p.bottom[0][:2])
        except HCDEError:
            return True
        return False

    def energy(self) -> dict:
        """The terms of the energy balance [J] and its relative error."""
        y, p = self.hist[-1][1], self.points[-1]
        kinetic = kinetic_energy(self.model.coefficients(p.q), y["v"], y["z"])
        stored = self.stored(p, y["a"]) - self.stored0 + self.jump["stored"]
        diss = {k: val[-1] for k, val in self.diss.items()}
        jump_loss = self.jump["work"] - self.jump["stored"]
        W = self.work[-1] + self.jump["work"]
        balance = W - kinetic - stored - sum(diss.values()) - jump_loss
        return {"source_work": W, "kinetic": kinetic, "stored_change": stored,
                "dissipated_fluid": diss["fluid"], "dissipated_branches": diss["branches"],
                "dissipated_resistor": diss["resistor"], "source_jump_loss": jump_loss,
                "balance_error": balance / max(abs(W), 1e-300)}


def dynamic_drive(va: ViscoelasticActuator, waveform, times=None, *, points: int = 200,
                  membrane_density=None, fluid_density=None, fluid_viscosity=None,
                  source_resistance: float = 0.0, rtol: float = 1e-4,
                  breakdown_field: float | None = None, stretch_limit: float | None = None,
                  static=None, model: DynamicModel | None = None,
                  coefficient_states: int = COEFFICIENT_STATES,
                  max_steps: int = 200_000) -> DynamicResult:
    """Drive ``va`` from its rest (t = 0-) by ``waveform`` with inertia (module docstring).

    Parameters
    ----------
    va : ViscoelasticActuator
        The design (with or without viscous branches).
    waveform : a waveform of :mod:`hcde.time.loads`
        The source's voltage [V] against time [s].
    times : array_like, optional
        Output times [s], increasing, > 0 (default ``points`` evenly over the waveform).
    membrane_density, fluid_density, fluid_viscosity : float, optional
        [kg/m^3], [Pa s]; the design's by default.
    source_resistance : float
        R [ohm] of the source, in series (0: ideal).
    rtol : float
        Local tolerance on q and q' (relative to the reference state's q and to it times
        the natural frequency).
    breakdown_field, stretch_limit : float, optional
        For the failure status [V/m], [-].
    static : callable, optional
        ``static(times) -> stroke [m]`` of the quasi-static course (for the overshoot and
        the settling); default :func:`quasi_static_course`.
    model : DynamicModel, optional
        The coefficients (default :func:`dynamic_model` at the reference voltage).
    coefficient_states : int
        States along the static branch at which the mass and the fluid's damping are
        tabulated, from rest to twice the static stroke volume of the waveform's largest
        voltage (1: the reference state's everywhere).
    max_steps : int
        Safety limit on the accepted and rejected steps.

    Each accepted step is reported to :func:`hcde.time.stepper.watching` (a progress bar),
    as the quasi-static integrations report theirs.
    """
    T = float(waveform.duration)
    if times is None:
        times = np.linspace(0.0, T, limits.check("time_points", points, "points") + 1)[1:]
    times = limits.check_times(times)
    if times[-1] > T * (1 + 1e-12):
        raise ConfigError(f"times: must be in (0, {T:g}] s (the waveform's duration), got "
                          f"{times[-1]:g} s")
    rtol = limits.check("rtol", rtol)
    R = float(source_resistance)
    if not (math.isfinite(R) and R >= 0):
        raise ConfigError(f"source resistance must be >= 0 ohm, got {source_resistance!r}")
    coefficient_states = limits.check("coefficient_states", coefficient_states)
    if model is None:
        model = dynamic_model(va, reference_voltage(va, waveform),
                              membrane_density=membrane_density, fluid_density=fluid_density,
                              fluid_viscosity=fluid_viscosity, source_resistance=R,
                              states=coefficient_states, top_voltage=_largest_voltage(waveform))
    run = _Run(va, waveform, model, rtol, breakdown_field, stretch_limit)
    t = 0.0
    h = min(1.0 / (50.0 * model.natural_frequency), T / 50.0)
    end, end_message = None, ""
    stepper.tell_watchers(0.0, 0.0, T)
    while t < T * (1 - 1e-12):
        if len(run.points) + run.rejected > max_steps:
            raise SolverError(f"drive --dynamic: more than {max_steps} steps at t = {t:g} s")
        h = min(h, T - t, T / 20.0)
        try:
            pt, y_new = run.solve(h)
        except HCDEError as exc:
            run.rejected += 1
            if h < 1e-9 * T:
                end = _cause(exc, run)
                end_message = f"{END_CAUSES_DYNAMIC[end]} ({exc})"
                break
            h *= 0.5
            continue
        err = run.error(y_new, t + h)
        if err > 1.0:
            run.rejected += 1
            h *= max(0.2, 0.9 * err ** (-1.0 / 3.0))
            continue
        failure = run.accept(pt, y_new, h)
        t += h
        stepper.tell_watchers(0.0, t, T)
        if failure is not None:
            end, end_message = failure, f"the motion reached a named end of the branch: " \
                f"{END_CAUSES_DYNAMIC[failure]}"
            break
        h *= min(2.0, max(0.2, 0.9 * err ** (-1.0 / 3.0))) if err > 0 else 2.0
    if end is not None and run.snap is None and (
            run.hist[-1][1]["v"][0] > 0.0 or run.beyond_holding()):
        # the stroke still growing into the end, or the active membrane holding more fluid
        # than it can at the applied voltage when its shape runs out: a snap-through
        run.snap = run.hist[-1][0]
    return _result(va, waveform, times, run.points, model, run.energy(), run.snap, end,
                   end_message, len(run.points) - 1, run.rejected, static, breakdown_field,
                   stretch_limit)


def _solve2(J, r):
    """-J^-1 r of a 2 x 2 system (numpy's solve costs ~20 times more at this size)."""
    det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    if det == 0.0 or not math.isfinite(det):
        raise SolverError("drive --dynamic: singular Newton matrix in a time step")
    return np.array([J[0, 1] * r[1] - J[1, 1] * r[0], J[1, 0] * r[0] - J[0, 0] * r[1]]) / det


def _lagrange(ts, ys, t):
    out = 0.0
    for i, (ti, yi) in enumerate(zip(ts, ys)):
        w = 1.0
        for j, tj in enumerate(ts):
            if j != i:
                w *= (t - tj) / (ti - tj)
        out += w * yi
    return out


def _cause(exc: BaseException, run) -> str:
    """The end a failed solve means: the kernel's typed error, or, for the active membrane
    under a field whose inflation stops, its volume limit."""
    for cls, name in END_CAUSES.items():
        if isinstance(exc, cls) or isinstance(exc.__cause__, cls):
            return name
    if "inflation stops" in str(exc) and run.points[-1].phi != 0.0:
        return "volume_limit"
    return "no_equilibrium"


def _result(va, waveform, times, pts, model, energy, snap, end, end_message, n_steps, n_rej,
            static, breakdown_field, stretch_limit) -> DynamicResult:
    d = va.design
    A = d.top.length_unit
    rest = va.rest()
    h0 = rest.normalized("top_apex_height") * A
    ts = np.array([p.t for p in pts])
    x = np.array([h0 - (-float(p.top[1][K.Z_END])) * A for p in pts])
    vs = np.gradient(x, ts) if ts.size > 2 else np.zeros_like(x)
    fu = d.bottom.field_unit
    E = np.array([_true_field(p, fu) for p in pts])
    U = d.bottom.voltage_unit
    cols = {"x": x, "v": vs, "pt": np.array([p.p_top for p in pts]),
            "pb": np.array([p.p_bottom for p in pts]), "phi": np.array([p.phi for p in pts]),
            "E": E, "eps": np.array([U * math.copysign(math.sqrt(abs(p.x[1])), p.x[1])
                             for p in pts])}
    t_end = ts[-1]
    inside = times <= t_end * (1 + 1e-12)
    out = {}
    for k, col in cols.items():
        vals = np.full(times.size, np.nan)
        vals[inside] = np.interp(times[inside], ts, col)
        out[k] = vals
    status = []
    kinds = [(p.t, _end_of(p, p.act, breakdown_field, stretch_limit, fu)) for p in pts]
    first = None
    for tk, kind in kinds:
        if kind is not None:
            first = {"kind": kind, "time": tk}
            break
    if first is not None:
        first["kind"] = END_STATUS.get(first["kind"], first["kind"])
    if snap is not None and (first is None or first["time"] > snap):
        first = {"kind": SNAP_THROUGH, "time": snap}
    for te in times:
        if te > t_end * (1 + 1e-12) or (snap is not None and te >= snap):
            status.append(SNAPPED)
            continue
        j = int(np.searchsorted(ts, te))
        j = min(j, len(kinds) - 1)
        kind = kinds[j][1]
        status.append(OK if kind is None else END_STATUS.get(kind, kind))
    if static is None:
        static = quasi_static_course(va, waveform)
    qs = static(times)
    peak = float(np.nanmax(x))
    static_end = settling = overshoot = None
    if snap is None and end is None:
        static_end = float(qs[-1])
        overshoot = max(0.0, (peak - static_end) / static_end) if static_end > 0 else None
        # settled: from the step after the last one outside the band around the course
        off = np.abs(x[1:] - static(ts[1:])) > SETTLING_BAND * abs(static_end)
        outside = np.nonzero(off)[0]
        if outside.size == 0:
            settling = 0.0
        elif outside[-1] + 1 < off.size:
            settling = float(ts[1:][outside[-1] + 1])
    sv = None if snap is None else float(waveform.voltage(snap))
    return DynamicResult(
        time=times, voltage=np.asarray(waveform.voltage(times), float),
        membrane_voltage=out["phi"], redistribution_voltage=out["eps"],
        apical_displacement=out["x"], pressure=out["pt"],
        bottom_pressure=out["pb"], stroke_rate=out["v"], max_true_field=out["E"],
        static_displacement=np.asarray(qs, float), status=status, first_failure=first,
        peak_stroke=peak, static_stroke=static_end, overshoot=overshoot, settling_time=settling,
        snap_through_time=snap, snap_through_voltage=sv, end_cause=end, energy=energy,
        model=model, steps=n_steps, rejected=n_rej, step_time=ts, step_displacement=x,
        message=end_message or ("dynamic snap-through" if snap is not None else
                                "reached the last output time"))


def _largest_voltage(waveform) -> float:
    ts = np.linspace(0.0, float(waveform.duration), 401)
    return float(np.max(np.abs(waveform.voltage(ts))))


def reference_voltage(va: ViscoelasticActuator, waveform) -> float:
    """The voltage of the coefficients' reference state: a sine's offset, else the
    waveform's largest voltage, kept below 0.98 of the relaxed maximum (where the relaxed
    state exists)."""
    if getattr(waveform, "name", "") == "sine":
        v = abs(float(waveform.offset))
    else:
        v = _largest_voltage(waveform)
    fold = va.relaxed_max_voltage()
    if fold is not None:
        v = min(v, 0.98 * fold.state.voltage)
    return v


def quasi_static_course(va: ViscoelasticActuator, waveform):
    """``static(times) -> stroke [m]``: the quasi-static drive of the same waveform (the
    branches' history included; the elastic states of V(t) without branches)."""
    if va.n_branches:
        res = drive(va, waveform, points=200, checks_on=False)
        tq, xq = res.time, res.apical_displacement

        def course(times):
            return np.interp(np.asarray(times, float), np.concatenate([[0.0], tq]),
                             np.concatenate([[xq[0]], xq]))
        return course
    act = va.elastic
    ts = np.linspace(0.0, float(waveform.duration), 201)[1:]
    xs = []
    for V in np.asarray(waveform.voltage(ts), float):
        try:
            xs.append(act.solve(voltage=float(V)).apical_displacement)
        except HCDEError:
            xs.append(math.nan)
    xs = np.array(xs)

    def course(times):
        return np.interp(np.asarray(times, float), np.concatenate([[0.0], ts]),
                         np.concatenate([[xs[0]], xs]))
    return course


__all__ = ["COEFFICIENT_STATES", "END_CAUSES_DYNAMIC", "SETTLING_BAND", "DynamicModel",
           "DynamicResult", "dynamic_drive", "dynamic_model", "quasi_static_course",
           "reference_voltage"]
