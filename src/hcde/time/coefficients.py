r"""The coefficients of the dynamic drive's motion (:mod:`hcde.time.dynamics`): the mass
and the fluid's damping of x = (q, eps) from the small-signal model, at a reference state or
along the static branch, and the inertia's and the fluid's generalised force with its
energy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde import limits
from hcde.errors import ConfigError, HCDEError
from hcde.membrane import kernel as K
from hcde.time.creep import ViscoelasticActuator
from hcde.time.oscillator import build_model

#: error weight of the stroke volume: a fraction of the reference state's own q
Q_SCALE_FLOOR = 1e-3
#: fit band of the fluid's states around the natural frequency (decades either side)
FIT_DECADES = 2.0


@dataclass(frozen=True)
class CoefficientTable:
    """M, C0 and the A_k (on the rates shared by every state) along the static branch:
    their q-q entries at states of stroke volume q [m^3], the rest from the reference.

    Each matrix is diag(s, 1) X_ref diag(s, 1) with s = sqrt(a(q) / a_ref), a its q-q
    entry: the q coordinate's mass, damping and added masses are the states' own, the eps
    coordinate's stay the reference's, and positive semi-definite stays so (the fluid's
    states stay passive) whatever a(q) >= 0 is. The eps entries depend on the shape's
    field, which the static branch ties to q: along q they would give a shape that has
    already taken its field (a step's first milliseconds, at q ~ 0) the field-free shape's
    inertia, some times lighter. Between states, log(a + floor) is blended by
    w = 10 t^3 - 15 t^4 + 6 t^5 (t the fraction of the interval): the fluid's damping grows
    by tens near the maximum voltage, nearly exponentially in q, and the blend has two
    continuous derivatives (the inertia's dM/dq term and its rate have no jumps, which the
    steps' error control would see at each state crossed). Outside the states' range: the
    nearest end's, slopes 0.
    """

    q: np.ndarray  #: (N,) increasing [m^3]
    qq: np.ndarray  #: (N, P) the q-q entries of M, C0, A_1..A_K at each state
    reference: np.ndarray  #: (P, 2, 2) the matrices at the reference state
    voltages: tuple  #: of the states [V]

    def at(self, q: float) -> tuple[np.ndarray, np.ndarray]:
        """(matrices (P, 2, 2), their slopes d/dq) at q."""
        qs, qq = self.q, self.qq
        top = np.max(qq, axis=0)
        floor = np.where(top > 0.0, 1e-12 * top, 1.0)  # a column of zeros stays 0
        logs = np.log(np.maximum(qq, 0.0) + floor)
        if q <= qs[0] or q >= qs[-1]:
            i = 0 if q <= qs[0] else -1
            L, dL = logs[i], np.zeros(qq.shape[1])
        else:
            i = int(np.searchsorted(qs, q)) - 1
            dq = qs[i + 1] - qs[i]
            t = (q - qs[i]) / dq
            w = t * t * t * (10.0 + t * (6.0 * t - 15.0))
            dw = 30.0 * t * t * (1.0 - t) ** 2 / dq
            L = logs[i] + w * (logs[i + 1] - logs[i])
            dL = dw * (logs[i + 1] - logs[i])
        a = np.where(top > 0.0, np.maximum(np.exp(L) - floor, 0.0), 0.0)
        da = np.where(top > 0.0, (a + floor) * dL, 0.0)
        ref = self.reference
        a_ref = ref[:, 0, 0]
        have = a_ref > 0.0
        sc = np.where(have, np.sqrt(np.maximum(a, 0.0) / np.where(have, a_ref, 1.0)), 0.0)
        dsc = np.where(have & (a > 0.0), da / (2.0 * np.sqrt(np.maximum(a, 1e-300)
                                                           * np.where(have, a_ref, 1.0))), 0.0)
        X = ref.copy()
        X[:, 0, 0] = a
        X[:, 0, 1] = X[:, 1, 0] = sc * ref[:, 0, 1]
        dX = np.zeros_like(ref)
        dX[:, 0, 0] = da
        dX[:, 0, 1] = dX[:, 1, 0] = dsc * ref[:, 0, 1]
        return X, dX


@dataclass(frozen=True)
class DynamicModel:
    """The coefficients of the motion of x = (q, eps) (SI, per unit q [m^3] and eps [-]):
    at the reference state, and, with a ``table``, along the static branch."""

    mass: np.ndarray  #: M (2, 2)
    damping: np.ndarray  #: C0 (2, 2)
    masses: tuple  #: A_k (2, 2) each
    rates: tuple  #: nu_k [1/s]
    resistance: float  #: R [ohm]
    natural_frequency: float  #: of q at the reference [rad/s]
    scales: tuple  #: (q, eps) of the reference state: the error weights
    reference: dict = field(default_factory=dict)  #: voltage, modes, fluid, realisation
    #: the coefficients along the static branch, on ``rates`` (None: the reference's at
    #: every state)
    table: CoefficientTable | None = None

    @property
    def states(self) -> int:
        return len(self.masses)

    def coefficients(self, q: float):
        """(M, dM/dq, C0, A (K, 2, 2), dA/dq) at the stroke volume q [m^3]."""
        K = len(self.rates)
        if self.table is None:
            A = np.array(self.masses, float).reshape(K, 2, 2)
            return self.mass, ZERO2, self.damping, A, np.zeros_like(A)
        X, dX = self.table.at(q)
        return X[0], dX[0], X[1], X[2:], dX[2:]


ZERO2 = np.zeros((2, 2))
#: states of the coefficients' table along the static branch (1: the reference alone)
COEFFICIENT_STATES = 5
#: the table reaches this multiple of the largest voltage's static q (a step's swing goes
#: to about twice its static stroke), within 0.98 of the maximum voltage
SWING = 2.0


def _coefficients_at(act, voltage, band, consts, source_resistance):
    """(M, C0, {rate: A}) of the small-signal model at the relaxed state of ``voltage``,
    the fluid realised on ``band`` (the rates of one band are the same for every state)."""
    model, _ = build_model(act, voltage, source_resistance=source_resistance, **consts)
    M = np.array(model.mass_matrix, float)
    C0, masses = np.zeros((2, 2)), {}
    if model.fluid is not None:
        if model.fluid.viscosity > 0.0:
            r = model.fluid.realization(*band)
            C0, M = np.asarray(r.damping, float), M + r.mass
            masses = {float(nu): np.asarray(A, float) for A, nu in zip(r.masses, r.rates)}
        else:
            M = M + model.fluid.high_frequency_mass(band[1])
    return M, C0, masses


def _stroke_volume(act, state, rest) -> float:
    """q of a state: the bottom bulge's volume less its rest volume [m^3]."""
    return float(state.bottom_out[K.V_END] - rest.bottom_out[K.V_END]) \
        * act.design.bottom.volume_unit


def _table_voltages(va, reference_voltage, top_voltage, states):
    """Voltages of the table's states: evenly spaced in q from rest to SWING times the
    static q of ``top_voltage`` (within 0.98 of the relaxed maximum), the reference's
    among them."""
    act = va.elastic
    rest = act.rest()
    fold = va.relaxed_max_voltage()
    cap = 0.98 * fold.state.voltage if fold is not None else top_voltage
    scan_v = np.linspace(0.0, cap, 41)
    scan_q = []
    for V in scan_v:
        try:
            scan_q.append(_stroke_volume(act, act.solve(voltage=float(V)), rest))
        except HCDEError:
            break
    scan_v, scan_q = scan_v[:len(scan_q)], np.maximum.accumulate(np.array(scan_q))
    q_top = min(SWING * float(np.interp(min(top_voltage, cap), scan_v, scan_q)), scan_q[-1])
    volts = list(np.interp(np.linspace(0.0, q_top, states), scan_q, scan_v))
    q_ref = float(np.interp(reference_voltage, scan_v, scan_q))
    # the reference a state of its own: its coefficients exactly the small signal's
    near = int(np.argmin([abs(float(np.interp(v, scan_v, scan_q)) - q_ref) for v in volts]))
    volts[near] = float(reference_voltage)
    return sorted(set(float(v) for v in volts))


def dynamic_model(va: ViscoelasticActuator, reference_voltage: float, *, membrane_density=None,
                  fluid_density=None, fluid_viscosity=None, source_resistance: float = 0.0,
                  states: int = COEFFICIENT_STATES, top_voltage: float | None = None
                  ) -> DynamicModel:
    """The coefficients at the relaxed state of ``reference_voltage`` [V] (the modes' glassy
    tangent), from the small-signal model of :func:`hcde.time.oscillator.build_model`, and
    with ``states`` > 1 a :class:`CoefficientTable` of that many states along the static
    branch, from rest to SWING times the static q of ``top_voltage`` [V] (default the
    reference), the fluid realised on the reference's band at each."""
    states = limits.check("coefficient_states", states)
    act = va.elastic
    model, _ = build_model(act, reference_voltage, membrane_density=membrane_density,
                           fluid_density=fluid_density, fluid_viscosity=fluid_viscosity,
                           source_resistance=source_resistance)
    wn = model.natural_frequency()
    if wn is None:
        raise ConfigError("drive --dynamic: no inertia (membrane and fluid densities 0): use "
                          "the quasi-static drive")
    C0, masses, rates, err = np.zeros((2, 2)), (), (), 0.0
    M = np.array(model.mass_matrix, float)
    fluid = {}
    band = None
    if model.fluid is not None:
        band = (wn * 10 ** -FIT_DECADES, min(wn * 10 ** FIT_DECADES, model.fluid.reach))
        if model.fluid.viscosity > 0.0:
            r = model.fluid.realization(*band)
            C0, masses, rates, err = r.damping, r.masses, r.rates, r.error
            M = M + r.mass
        else:
            M = M + model.fluid.high_frequency_mass(band[1])
        fluid = {"density": model.fluid.density, "viscosity": model.fluid.viscosity,
                 "realization_error": err, "realization_band": [b / (2 * math.pi) for b in band],
                 "states": len(masses)}
    xq = model.mode_stroke
    stroke = float(np.real(model.quasi_static_gain([0.0])[0])) * reference_voltage
    q_scale = max(abs(stroke / xq), Q_SCALE_FLOOR * act.total_volume * act.design.top.volume_unit)
    e_scale = max((reference_voltage / act.design.bottom.voltage_unit) ** 2, 1e-6)
    ref = {"voltage": float(reference_voltage), "mode_stroke": xq,
           "effective_mass": (M[0, 0] + float(sum(A[0, 0] for A in masses))) / xq ** 2,
           "membrane_mass": model.membrane_mass / xq ** 2,
           "creeping_damping": float(C0[0, 0]) / xq ** 2, "fluid": fluid,
           "natural_frequency": wn / (2 * math.pi)}
    masses = tuple(np.asarray(A, float) for A in masses)
    table = None
    if states > 1:
        consts = {"membrane_density": membrane_density, "fluid_density": fluid_density,
                  "fluid_viscosity": fluid_viscosity}
        top = reference_voltage if top_voltage is None else float(top_voltage)
        volts = _table_voltages(va, reference_voltage, top, states)
        rest = act.rest()
        rows = [(_stroke_volume(act, act.solve(voltage=V), rest) if V > 0.0 else 0.0,
                 *(_coefficients_at(act, V, band, consts, source_resistance)
                   if V != reference_voltage else
                   (M, np.asarray(C0, float), dict(zip(map(float, rates), masses)))))
                for V in volts]
        # every state on the union of the rates (a rate a state's fit left out: A = 0)
        rates = tuple(sorted({nu for row in rows for nu in row[3]}))
        masses = tuple(dict(zip(map(float, r.rates), r.masses)).get(nu, ZERO2)
                       for nu in rates) if masses else tuple(ZERO2 for _ in rates)
        own = np.array([M, np.asarray(C0, float), *masses])
        qq = np.array([[Mi[0, 0], Ci[0, 0], *(Ai.get(nu, ZERO2)[0, 0] for nu in rates)]
                       for _, Mi, Ci, Ai in rows])
        table = CoefficientTable(np.array([row[0] for row in rows]), qq, own, tuple(volts))
        nus = np.array(rates, float)
        # each state's damping of q at the reference's natural frequency: Re Z(wn)
        resonant = qq[:, 1] + (qq[:, 2:] * nus * wn ** 2 / (nus ** 2 + wn ** 2)).sum(1)
        ref["coefficient_states"] = [{"voltage": V, "stroke_volume": float(q),
                                      "effective_mass": float(row[0]) / xq ** 2,
                                      "damping": float(c) / xq ** 2}
                                     for V, q, row, c in zip(volts, table.q, qq, resonant)]
    return DynamicModel(M, np.asarray(C0, float), masses, tuple(rates), float(source_resistance),
                        wn, (q_scale, e_scale), ref, table)


def motion_force(coefficients, nu, v, acc, z) -> np.ndarray:
    """The inertia's and the fluid's generalised force on x = (q, eps) [N per unit x].

    ``coefficients`` = (M, dM/dq, C0, A, dA/dq) at the state (:meth:`DynamicModel.coefficients`),
    v = x', acc = x'', z (K, 2) the fluid's states (z_k' = nu_k (v - z_k)). Lagrange's
    equations of T = v.M(q)v/2 give M acc + (dM/dq) v v_q - (v.dM/dq v / 2, 0); the
    fluid's states add C0 v + sum_k nu_k A_k (v - z_k) and, their energy z.A(q)z/2 moving
    with q, (sum_k z_k.dA_k/dq z_k / 2, 0). Then v . force is exactly
    d/dt (T + sum_k z_k.A_k z_k / 2) + v.C0 v + sum_k nu_k (v - z_k).A_k (v - z_k): the
    kinetic energy's change and the fluid's dissipation, however the coefficients vary.
    """
    M, dM, C0, A, dA = coefficients
    out = M @ acc + v[0] * (dM @ v) + C0 @ v + np.einsum("k,kij,kj->i", nu, A, v[None] - z)
    out[0] += 0.5 * (float(np.einsum("ki,kij,kj->", z, dA, z)) - float(v @ dM @ v))
    return out


def kinetic_energy(coefficients, v, z) -> float:
    """v.M v / 2 + sum_k z_k.A_k z_k / 2 [J] at the coefficients of the state."""
    M, _, _, A, _ = coefficients
    return 0.5 * float(v @ M @ v) + 0.5 * float(np.einsum("ki,kij,kj->", z, A, z))


__all__ = ["COEFFICIENT_STATES", "FIT_DECADES", "SWING", "CoefficientTable", "DynamicModel",
           "dynamic_model", "kinetic_energy", "motion_force"]
