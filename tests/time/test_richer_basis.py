"""Does a richer Rayleigh-Ritz basis change the damping of the Table 1 lens?

The product's basis has two coordinates: q (the volume moved) and eps (the active
membrane's shape at a held volume). Here a third one is added, built the same way: e_t, the
passive (top) membrane's shape at a held volume, its equilibrium under a fictitious field
(its material slides in its plane as the active one's does under eps). Its stiffness follows
from the same Maxwell relation as eps's, k = U_t^2 / 2 dC_t/de_t with C_t the top's own
(fictitious) capacitance; the relation is checked on eps against the product. It has no
drive (no real field on the top) and no static response, so the static gain is unchanged;
it moves the top apex, so it enters the stroke. The mass and the fluid's impedance are 3 x 3,
the latter from the impedances of the three motions and their pairwise sums.

The finding (docs/frequency-response.md): at 100 Pa s the third coordinate changes the step's
overshoot by about half a point (30.7 % -> 31.1 % at half the maximum voltage), so the
overshoot the issue's check forbids is not an artefact of the two-coordinate basis.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hcde.actuator import Actuator
from hcde.design import table1_design
from hcde.time.impedance import fluid_impedances
from hcde.time.lens import Lens, tangential_from_material
from hcde.time.oscillator import build_model, cross_mass, material_constants
from hcde.time.smallsignal import pair_signal
from hcde.time.stokes import DEFAULT_MESH

ETA = 100.0  # [Pa s]


def motion(top, bottom):
    return (top.eulerian_rate(), bottom.eulerian_rate(),
            tangential_from_material(top.r, top.z, top.v_r, top.v_z),
            tangential_from_material(bottom.r, bottom.z, bottom.v_r, bottom.v_z))


def combined(a, b, s):
    return replace(a, v_r=a.v_r + s * b.v_r, v_z=a.v_z + s * b.v_z,
                   dln_l1=a.dln_l1 + s * b.dln_l1, dln_l2=a.dln_l2 + s * b.dln_l2)


def capacitance_slope(mode, d):
    """dC/de along a mode of one membrane [F per unit of its coordinate]."""
    unit = d.permittivity / d.undeformed_thickness
    return unit * mode.integral(2.0 * (mode.l1 * mode.l2) ** 2 * (mode.dln_l1 + mode.dln_l2))


class Basis:
    """The linear model on q, eps and e_t (Table 1, elastic: every tangent factor 0)."""

    def __init__(self, voltage: float, viscosity: float):
        act = Actuator(table1_design())
        sig = pair_signal(act, act.solve(voltage=voltage))
        consts = material_constants(act.design, fluid_density=1000.0, fluid_viscosity=viscosity)
        q = sig.modes(0.0, 0.0)
        e = sig.redistribution_modes(0.0)
        et = (sig.top.mode(0.0, 0.0, 1.0), sig.bottom.mode(0.0, 0.0))
        self.modes = [q, e, et]
        top, bot = act.design.top, act.design.bottom
        c = sig.characteristics([0.0])
        red = sig.redistribution([0.0])
        self.k_eps_check = 0.5 * bot.voltage_unit ** 2 * capacitance_slope(e[1], bot) \
            / float(red["k"][0].real)
        self.K = np.diag([float((c["k_top"] + c["k_bottom"])[0].real), float(red["k"][0].real),
                          0.5 * top.voltage_unit ** 2 * capacitance_slope(et[0], top)])
        self.b = np.array([float(c["drive"][0].real), float(red["drive"][0].real), 0.0])
        self.stroke = np.array([-float(q[0].v_z[0]), 0.0, -float(et[0].v_z[0])])
        rho = (consts["top_density"], consts["bottom_density"])
        self.M = np.array([[sum(cross_mass(a, b, r) for a, b, r in zip(mi, mj, rho))
                            for mj in self.modes] for mi in self.modes])
        self.product, _ = build_model(act, voltage, fluid_density=1000.0,
                                      fluid_viscosity=viscosity)

        def size(m):
            return math.sqrt(sum(x.integral(x.v_r ** 2 + x.v_z ** 2) for x in m))

        self.scale = [1.0, size(q) / size(e), size(q) / size(et)]
        self.pairs = [(0, 1), (0, 2), (1, 2)]
        motions = [motion(*m) for m in self.modes]
        for i, j in self.pairs:
            s = self.scale[j] / self.scale[i]
            mi, mj = self.modes[i], self.modes[j]
            motions.append(motion(combined(mi[0], mj[0], s), combined(mi[1], mj[1], s)))
        wn = self.product.natural_frequency()
        lens = Lens(q[0].r, q[0].z, q[1].r, q[1].z)
        self.fluid = fluid_impedances(lens, motions, density=1000.0, viscosity=viscosity,
                                      omega_max=300.0 * wn, mesh=DEFAULT_MESH)
        self.reach = 0.99 * min(f.reach for f in self.fluid)

    def Z(self, w):
        out = np.zeros((w.size, 3, 3), complex)
        diag = [self.fluid[k](w) for k in range(3)]
        for k in range(3):
            out[:, k, k] = diag[k]
        for n, (i, j) in enumerate(self.pairs):
            s = self.scale[j] / self.scale[i]
            out[:, i, j] = out[:, j, i] = (self.fluid[3 + n](w) - diag[i] - s * s * diag[j]) \
                / (2 * s)
        return out

    def gain(self, w, n: int):
        """X / Phi [m/V] on the first n coordinates."""
        D = self.K[None, :n, :n] - (w * w)[:, None, None] * self.M[None, :n, :n] \
            + 1j * w[:, None, None] * self.Z(w)[:, :n, :n]
        rhs = np.broadcast_to(self.b[:n], (w.size, n))[..., None]
        return np.linalg.solve(D, rhs)[..., 0] @ self.stroke[:n]

    def step_overshoot(self, n: int, duration: float = 0.1) -> float:
        """max x(t) / x_static - 1 of a step, x(t) = (2/pi) int Re G sin(w t) / w dw."""
        w = np.geomspace(2 * math.pi * 1e-3, self.reach, 80_000)
        g = self.gain(w, n).real
        g0 = float(self.gain(np.array([1e-9]), n).real[0])
        ts = np.linspace(1e-4, duration, 1000)
        xs = np.array([np.trapezoid(g * np.sin(w * t) / w, w) for t in ts]) * 2 / math.pi
        return float(xs.max() / g0 - 1.0)


@pytest.fixture(scope="module")
def half():
    act = Actuator(table1_design())
    return Basis(0.5 * act.max_voltage().state.voltage, ETA)


@pytest.mark.slow
def test_the_two_coordinates_rebuilt_here_are_the_products(half):
    assert half.k_eps_check == pytest.approx(1.0, abs=1e-5)  # the stiffness's Maxwell relation
    w = 2 * math.pi * np.geomspace(1.0, 3000.0, 200)
    w = w[w < half.reach]
    np.testing.assert_allclose(half.gain(w, 2), half.product.gain(w), rtol=1e-9)
    # the third coordinate has no static response
    assert half.gain(np.array([1e-9]), 3)[0] == pytest.approx(half.gain(np.array([1e-9]), 2)[0],
                                                              rel=1e-9)


@pytest.mark.slow
def test_a_third_coordinate_leaves_the_overshoot_at_100_pas(half):
    two, three = half.step_overshoot(2), half.step_overshoot(3)
    # 0.307 and 0.311 seen; the time integration of the two coordinates gives 0.309
    assert 0.28 < two < 0.34
    assert abs(three - two) < 0.02
    w = 2 * math.pi * np.geomspace(1.0, 3000.0, 3000)
    w = w[w < half.reach]
    g0 = abs(half.gain(np.array([1e-9]), 2)[0])
    peaks = [float(np.max(np.abs(half.gain(w, n)))) / g0 for n in (2, 3)]
    assert peaks[0] == pytest.approx(1.534, rel=0.01)  # the resonant peak over the static gain
    assert abs(peaks[1] / peaks[0] - 1.0) < 0.03  # 1.5 % seen
