r"""Nonlinear dynamics in time: the membranes' and the fluid's inertia, the fluid's damping,
the viscous branches and the source, on one Rayleigh-Ritz coordinate.

The coordinate is q, the fluid volume moved from the top bulge into the bottom one
(:mod:`hcde.time.smallsignal`). At every instant each membrane is in equilibrium at its own
volume (top V_t0 - q, bottom V_b0 + q), under its own pressure, with its field and its
branches' history frozen over the step (the elastic problem of a time step, as in
:mod:`hcde.time.creep`): the family of these shapes is the nonlinear quasi-static mode, and
the generalised force on q is p_top(q) - p_bottom(q; Phi, history) exactly. The motion is

    M q'' + c0 q' + sum_k a_k nu_k (q' - z_k) = p_top - p_bottom,   z_k' = nu_k (q' - z_k),

M the membranes' mass moving with the mode plus the fluid's high-frequency added mass,
and (c0, a_k, nu_k) the fluid's impedance realised as states
(:meth:`hcde.time.impedance.FluidImpedance.realization`, fitted over two decades either
side of the natural frequency). The coefficients are those of the small-signal mode at a
reference state (the waveform's largest voltage, or a sine's offset; the glassy tangent,
as in :mod:`hcde.time.oscillator`): an approximation where the motion is large (the mass
changes by some per cent along a stroke), exact in the stiffness at every amplitude. With a
source of resistance R in series, Q' = (V_source - Phi) / R with Q the bottom membrane's
charge at its shape.

Time stepping: variable-step BDF2 (backward Euler to start), the same formula for q, q',
z_k, Q and the branches' internal variables (:func:`hcde.time.stepper.bdf2_frozen`), each
step one Newton iteration in q (and Phi with a resistance) around the membranes' own
solves, error control on q and q'.

Energy: the source's work int V_source dQ equals the kinetic energy (M q'^2/2 and
a_k z_k^2/2), the stored energy (the membranes' stretch and branch energies and the
electrostatic Q Phi / 2, :class:`hcde.time.drive.Energies`) and the energy dissipated (the
fluid's, the branches', the resistor's, and at a jump of an ideal source, what the jump
costs). :class:`DynamicResult` reports each term and their balance.

A dynamic snap-through is the motion passing the barrier: the generalised force turns
from restoring to driving (p_top - p_bottom from < 0 to > 0) where the pair is unstable
(k_top + k_bottom < 0) while the stroke grows, or the
motion running, stroke growing, into the end of the family of shapes: a named end of the
branch (the material's electromechanical limit, a loss of tension, a stretch limit) or the
active membrane's volume limit at its field (at a held voltage its volume has a maximum,
past which the apex thins without bound; near the maximum voltage this comes before any
barrier). The run then ends there (:data:`END_CAUSES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from hcde.actuator.ends import crossed_branch_end
from hcde.errors import ConfigError, HCDEError, SolverError
from hcde.materials.viscous import relaxed_target
from hcde.membrane import kernel as K
from hcde.time import stepper
from hcde.time.checks import END_CAUSES, OK, SNAP_THROUGH, SNAPPED
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import Energies, drive
from hcde.time.oscillator import build_model

#: error weight of the stroke volume: a fraction of the reference state's own q
Q_SCALE_FLOOR = 1e-3
#: settling band: the dynamic stroke within this fraction of the quasi-static one
SETTLING_BAND = 0.02
#: fit band of the fluid's states around the natural frequency (decades either side)
FIT_DECADES = 2.0


@dataclass(frozen=True)
class DynamicModel:
    """The constant coefficients of the motion of q (SI, per unit q [m^3])."""

    mass: float  #: M [kg/m^4]
    damping: float  #: c0 [Pa s/m^3]
    masses: tuple  #: a_k [kg/m^4]
    rates: tuple  #: nu_k [1/s]
    resistance: float  #: R [ohm]
    natural_frequency: float  #: sqrt(k / M) at the reference [rad/s]
    q_scale: float  #: the reference state's q [m^3]
    reference: dict = field(default_factory=dict)  #: voltage, mode, fluid, realisation

    @property
    def states(self) -> int:
        return len(self.masses)


def dynamic_model(va: ViscoelasticActuator, reference_voltage: float, *, membrane_density=None,
                  fluid_density=None, fluid_viscosity=None, source_resistance: float = 0.0
                  ) -> DynamicModel:
    """The coefficients at the relaxed state of ``reference_voltage`` [V] (the mode's glassy
    tangent), from the small-signal model of :func:`hcde.time.oscillator.build_model`."""
    act = va.elastic
    model, _ = build_model(act, reference_voltage, membrane_density=membrane_density,
                           fluid_density=fluid_density, fluid_viscosity=fluid_viscosity,
                           source_resistance=source_resistance)
    wn = model.natural_frequency()
    if wn is None:
        raise ConfigError("drive --dynamic: no inertia (membrane and fluid densities 0): use "
                          "the quasi-static drive")
    c0, masses, rates, err = 0.0, (), (), 0.0
    m_inf = model.membrane_mass
    fluid = {}
    if model.fluid is not None:
        band = (wn * 10 ** -FIT_DECADES, min(wn * 10 ** FIT_DECADES, model.fluid.reach))
        if model.fluid.viscosity > 0.0:
            r = model.fluid.realization(*band)
            c0, masses, rates, err = r.damping, r.masses, r.rates, r.error
            m_inf += r.mass
        else:
            m_inf += model.fluid.creeping_mass
        fluid = {"density": model.fluid.density, "viscosity": model.fluid.viscosity,
                 "realization_error": err, "realization_band": [b / (2 * math.pi) for b in band],
                 "states": len(masses)}
    xq = model.mode_stroke
    stroke = float(np.real(model.quasi_static_gain([0.0])[0])) * reference_voltage
    q_scale = max(abs(stroke / xq), Q_SCALE_FLOOR * act.total_volume * act.design.top.volume_unit)
    ref = {"voltage": float(reference_voltage), "mode_stroke": xq,
           "effective_mass": (m_inf + float(sum(masses))) / xq ** 2,
           "membrane_mass": model.membrane_mass / xq ** 2,
           "creeping_damping": c0 / xq ** 2, "fluid": fluid,
           "natural_frequency": wn / (2 * math.pi)}
    return DynamicModel(m_inf, c0, tuple(masses), tuple(rates), float(source_resistance), wn,
                        q_scale, ref)


@dataclass
class _Point:
    """One solved instant: q, Phi, both membranes (start stretch, normalised pressure, kernel
    outputs, stretches at the history grid), the pressures [Pa] and the charge [C]."""

    t: float
    q: float
    phi: float
    top: tuple
    bottom: tuple
    p_top: float
    p_bottom: float
    charge: float
    lq: np.ndarray
    act: object = None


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

    def _solvers(self, pair):
        p = self.elastic if self.elastic is not None else pair
        return p.top, p.bottom

    def solve(self, pair, t: float, q: float, phi: float, *, guess=None,
              charge: bool = True) -> _Point:
        """Both membranes at (q, Phi); with ``charge`` their stretches at the history grid
        and the bottom's charge too (else the charge is NaN)."""
        e2 = (phi / self.vu) ** 2
        out = []
        for j, (mem, V, field_e2) in enumerate(zip(self._solvers(pair),
                                                   (self.V_top0 - q, self.V_bot0 + q),
                                                   (0.0, e2))):
            vol_u, p_u = self.units[j]
            g = (guess or self.guess)[j]
            st = mem.free_state(volume=V / vol_u, e2=field_e2, guess=g)
            out.append(((st.apex_stretch, st.pressure, field_e2), st.out, st.pressure * p_u))
        point = _Point(t, q, phi, (out[0][0], out[0][1]), (out[1][0], out[1][1]), out[0][2],
                       out[1][2], math.nan, None)
        return self.with_charge(pair, point) if charge else point

    def with_charge(self, pair, point: _Point) -> _Point:
        """The point with its stretches at the history grid and its charge."""
        lq = np.concatenate([pair.top.stretches(K.APEX, *point.top[0]),
                             pair.bottom.stretches(K.APEX, *point.bottom[0])], axis=1)
        point.lq = lq
        point.charge = self.energies.charge(lq, point.phi)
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
        e = math.sqrt(max(point.bottom[0][2], 0.0)) * b_out[K.MAX_AREAL] * field_unit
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
    """The time stepping of :func:`dynamic_drive` (its state and its steps)."""

    def __init__(self, va, waveform, model: DynamicModel, rtol, breakdown_field, stretch_limit):
        self.va, self.waveform, self.model, self.rtol = va, waveform, model, rtol
        self.energies = Energies(va)
        self.mem = _Membranes(va, self.energies)
        self.limits = (breakdown_field, stretch_limit, va.design.bottom.field_unit)
        self.a_k, self.nu_k = np.array(model.masses), np.array(model.rates)
        self.R = model.resistance
        a0 = va.initial_history()
        pair0 = va.frozen_pair(a0)
        p0 = self.mem.solve(pair0, 0.0, 0.0, 0.0)
        p0.act = pair0
        self.hist = [(0.0, {"q": 0.0, "v": 0.0, "z": np.zeros(self.a_k.size), "Q": p0.charge,
                            "a": a0})]
        self.points = [p0]
        self.diss = {"fluid": [0.0], "branches": [0.0], "resistor": [0.0]}
        self.work = [0.0]
        self.jump = {"work": 0.0, "stored": 0.0}
        # an ideal source's jump at t = 0+: the instantaneous response at q = 0, frozen history
        V0 = float(waveform.voltage(0.0))
        if self.R == 0.0 and V0 != 0.0:
            pj = self.mem.solve(pair0, 0.0, 0.0, V0)
            pj.act = pair0
            self.jump["work"] = V0 * (pj.charge - p0.charge)
            self.jump["stored"] = self.stored(pj, a0) - self.stored(p0, a0)
            self.points[0] = pj
            self.hist[0][1]["Q"] = pj.charge
        self.stored0 = self.stored(self.points[0], a0)
        self.F_prev = self.points[0].p_top - self.points[0].p_bottom
        self.snap = None
        self.rejected = 0
        self.kq = None  # the membranes' stiffness at the last accepted step [Pa/m^3]

    def stored(self, point, a) -> float:
        return self.energies.stored(point.lq, a, point.phi)

    def rates(self, point, y) -> tuple[float, float, float]:
        """Dissipated power of the fluid, the branches and the resistor [W]."""
        a_k, nu_k = self.a_k, self.nu_k
        fl = self.model.damping * y["v"] ** 2 + float(np.sum(a_k * nu_k * (y["v"] - y["z"]) ** 2))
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

    def _residual(self, pair, tn, Vs, coef, q, phi):
        """(r1, r2, point, v, z): the motion's and the circuit's residuals at (q, Phi)."""
        Yq, Yv, Yz, YQ, beta = coef
        M, c0, a_k, nu_k, R = self.model.mass, self.model.damping, self.a_k, self.nu_k, self.R
        last = self.points[-1]
        pt = self.mem.solve(pair, tn, q, phi, guess=[last.top[0][:2], last.bottom[0][:2]],
                            charge=R > 0)
        v = (q - Yq) / beta
        z = (Yz + beta * nu_k * v) / (1 + beta * nu_k)
        acc = (v - Yv) / beta
        r1 = M * acc + c0 * v + float(np.sum(a_k * nu_k * (v - z))) - (pt.p_top - pt.p_bottom)
        r2 = (pt.charge - YQ - beta * (Vs - phi) / R) if R > 0 else 0.0
        return r1, r2, pt, v, z

    def solve(self, h: float):
        """(point, new state, frozen history) at t + h; raises HCDEError where the
        membranes or Newton fail."""
        t, y = self.hist[-1]
        tn = t + h
        Vs = float(self.waveform.voltage(tn))
        fr = self._frozen(h, tn)
        pair = self.va.frozen_pair(fr.offset if fr is not None else y["a"])
        Yq, beta = _bdf("q", h, self.hist)
        coef = (Yq, _bdf("v", h, self.hist)[0], _bdf("z", h, self.hist)[0],
                _bdf("Q", h, self.hist)[0], beta)
        M, c0, a_k, nu_k, R = self.model.mass, self.model.damping, self.a_k, self.nu_k, self.R
        q_sc = self.model.q_scale
        # predictor: the quadratic through the last three points (the velocity's line before)
        if len(self.hist) >= 3:
            ts = [s_[0] for s_ in self.hist[-3:]]
            q = _lagrange(ts, [s_[1]["q"] for s_ in self.hist[-3:]], tn)
        else:
            q = y["q"] + h * y["v"]
        phi = Vs if R == 0 else self.points[-1].phi
        # Newton with the membranes' stiffness of the last step: inertia, M / beta^2, rules the
        # derivative at the steps the motion takes (w beta << 1), so the slope need not be new
        kq = self.kq if self.kq is not None else self.mem.stiffness(pair, self.points[-1])
        dr1dq = M / beta ** 2 + (c0 + float(np.sum(a_k * nu_k / (1 + beta * nu_k)))) / beta - kq
        for _ in range(20):
            r1, r2, pt, v, z = self._residual(pair, tn, Vs, coef, q, phi)
            if R > 0:
                dphi = 1e-6 * max(abs(phi), 1.0)
                r1p, r2p, *_ = self._residual(pair, tn, Vs, coef, q, phi + dphi)
                dq = 1e-7 * q_sc
                _, r2q, *_ = self._residual(pair, tn, Vs, coef, q + dq, phi)
                J = np.array([[dr1dq, (r1p - r1) / dphi], [(r2q - r2) / dq, (r2p - r2) / dphi]])
                dx = np.linalg.solve(J, -np.array([r1, r2]))
                q, phi = q + dx[0], phi + dx[1]
                done = abs(dx[0]) < 1e-10 * q_sc and abs(dx[1]) < 1e-9 * max(abs(phi), 1.0)
            else:
                dx = -r1 / dr1dq
                q += dx
                done = abs(dx) < 1e-10 * q_sc
            if done:
                break
        else:
            raise SolverError("drive --dynamic: Newton did not converge in a time step")
        r1, r2, pt, v, z = self._residual(pair, tn, Vs, coef, q, phi)
        if not math.isfinite(pt.charge):
            self.mem.with_charge(pair, pt)
        pt.act = pair
        a_new = fr.complete(relaxed_target(pt.lq[0], pt.lq[1])) if fr is not None else y["a"]
        return pt, {"q": q, "v": v, "z": z, "Q": pt.charge, "a": a_new}

    def error(self, y_new: dict, tn: float) -> float:
        """The weighted local error of q and q' against the quadratic through the last three
        points (0 before there are three)."""
        if len(self.hist) < 3:
            return 0.0
        ts = [s[0] for s in self.hist[-3:]]
        err = 0.0
        frac = (tn - ts[-1]) / (tn - ts[0])
        for key, sc in (("q", self.model.q_scale),
                        ("v", self.model.q_scale * self.model.natural_frequency)):
            pred = _lagrange(ts, [s[1][key] for s in self.hist[-3:]], tn)
            err = max(err, frac * abs(y_new[key] - pred) / (self.rtol * sc))
        return err

    def accept(self, pt, y_new, h) -> str | None:
        """Record a step; the named end it reaches, if any."""
        t, y_old = self.hist[-1]
        F = pt.p_top - pt.p_bottom
        kq = self.mem.stiffness(pt.act, pt)
        # the barrier: the force turns from restoring to driving where the pair is unstable
        # (its stiffness k_top + k_bottom < 0: -kq), the stroke growing
        if self.snap is None and self.F_prev < 0.0 <= F and y_new["v"] > 0.0 and kq > 0.0:
            self.snap = t + h * (-self.F_prev) / (F - self.F_prev)
        self.F_prev = F
        old, new = self.rates(self.points[-1], y_old), self.rates(pt, y_new)
        for k, key in enumerate(("fluid", "branches", "resistor")):
            self.diss[key].append(self.diss[key][-1] + 0.5 * h * (old[k] + new[k]))
        V_old, V_new = float(self.waveform.voltage(t)), float(self.waveform.voltage(t + h))
        self.work.append(self.work[-1] + 0.5 * (V_old + V_new) * (pt.charge - self.points[-1].charge))
        self.hist.append((t + h, y_new))
        if len(self.hist) > 3:
            self.hist.pop(0)
        self.points.append(pt)
        self.kq = kq
        failure = _end_of(pt, pt.act, *self.limits)
        return failure if failure in END_STATUS else None

    def energy(self) -> dict:
        """The terms of the energy balance [J] and its relative error."""
        y, p = self.hist[-1][1], self.points[-1]
        M, a_k = self.model.mass, self.a_k
        kinetic = 0.5 * M * y["v"] ** 2 + float(np.sum(0.5 * a_k * y["z"] ** 2))
        stored = self.stored(p, y["a"]) - self.stored0 + self.jump["stored"]
        diss = {k: v[-1] for k, v in self.diss.items()}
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
                  static=None, progress=None, model: DynamicModel | None = None,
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
    progress : optional
        A progress bar (``update(dt)`` with the simulated time).
    model : DynamicModel, optional
        The coefficients (default :func:`dynamic_model` at the reference voltage).
    max_steps : int
        Safety limit on the accepted and rejected steps.
    """
    T = float(waveform.duration)
    if times is None:
        times = np.linspace(0.0, T, max(int(points), 2) + 1)[1:]
    times = np.asarray(times, float).ravel()
    if times.size == 0 or np.any(np.diff(times) <= 0) or times[0] <= 0 or times[-1] > T * (1 + 1e-12):
        raise ConfigError(f"drive --dynamic: times must be increasing, in (0, {T:g}] s")
    if not (math.isfinite(rtol) and 0 < rtol < 1):
        raise ConfigError(f"rtol must be in (0, 1), got {rtol!r}")
    R = float(source_resistance)
    if not (math.isfinite(R) and R >= 0):
        raise ConfigError(f"source resistance must be >= 0 ohm, got {source_resistance!r}")
    if model is None:
        model = dynamic_model(va, reference_voltage(va, waveform),
                              membrane_density=membrane_density, fluid_density=fluid_density,
                              fluid_viscosity=fluid_viscosity, source_resistance=R)
    run = _Run(va, waveform, model, rtol, breakdown_field, stretch_limit)
    t = 0.0
    h = min(1.0 / (50.0 * model.natural_frequency), T / 50.0)
    end, end_message = None, ""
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
        if progress is not None:
            progress.update(h)
        if failure is not None:
            end, end_message = failure, f"the motion reached a named end of the branch: " \
                f"{END_CAUSES_DYNAMIC[failure]}"
            break
        h *= min(2.0, max(0.2, 0.9 * err ** (-1.0 / 3.0))) if err > 0 else 2.0
    if end is not None and run.snap is None and run.hist[-1][1]["v"] > 0.0:
        run.snap = run.hist[-1][0]  # the stroke still growing into the end: a snap-through
    return _result(va, waveform, times, run.points, model, run.energy(), run.snap, end,
                   end_message, len(run.points) - 1, run.rejected, static, breakdown_field,
                   stretch_limit)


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
    E = np.array([math.sqrt(max(p.bottom[0][2], 0.0)) * p.bottom[1][K.MAX_AREAL] * fu for p in pts])
    cols = {"x": x, "v": vs, "pt": np.array([p.p_top for p in pts]),
            "pb": np.array([p.p_bottom for p in pts]), "phi": np.array([p.phi for p in pts]),
            "E": E}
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
        membrane_voltage=out["phi"], apical_displacement=out["x"], pressure=out["pt"],
        bottom_pressure=out["pb"], stroke_rate=out["v"], max_true_field=out["E"],
        static_displacement=np.asarray(qs, float), status=status, first_failure=first,
        peak_stroke=peak, static_stroke=static_end, overshoot=overshoot, settling_time=settling,
        snap_through_time=snap, snap_through_voltage=sv, end_cause=end, energy=energy,
        model=model, steps=n_steps, rejected=n_rej, step_time=ts, step_displacement=x,
        message=end_message or ("dynamic snap-through" if snap is not None else
                                "reached the last output time"))


def reference_voltage(va: ViscoelasticActuator, waveform) -> float:
    """The voltage of the coefficients' reference state: a sine's offset, else the
    waveform's largest voltage, kept below 0.98 of the relaxed maximum (where the relaxed
    state exists)."""
    if getattr(waveform, "name", "") == "sine":
        v = abs(float(waveform.offset))
    else:
        ts = np.linspace(0.0, float(waveform.duration), 401)
        v = float(np.max(np.abs(waveform.voltage(ts))))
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


__all__ = ["DynamicModel", "DynamicResult", "dynamic_drive", "dynamic_model",
           "quasi_static_course", "reference_voltage"]
