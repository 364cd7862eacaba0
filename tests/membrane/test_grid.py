"""Internal variables on a fixed material grid: interpolation orders, and the inhomogeneous l1' line."""

import numpy as np
import pytest

from hcde.materials import viscous as L
from hcde.materials.kernels import neo_hookean_derivs
from hcde.membrane.grid import hermite_eval, hermite_eval_many, rk4_stage_radii, spline_slopes


def test_hermite_with_spline_slopes_is_fourth_order_and_its_slope_third():
    q = np.linspace(0.0, 1.0, 997)
    errs, derrs, ms = [], [], np.array([11, 21, 41, 81])
    for m in ms:
        R = np.linspace(0.0, 1.0, m) ** 2  # graded like the shooting grid
        Y = np.vstack([np.cos(3 * R), np.exp(R)])
        v, d = hermite_eval_many(R, Y, spline_slopes(R, Y), q)
        errs.append(np.abs(v - np.vstack([np.cos(3 * q), np.exp(q)])).max())
        derrs.append(np.abs(d - np.vstack([-3 * np.sin(3 * q), np.exp(q)])).max())
    assert np.polyfit(np.log(ms), np.log(errs), 1)[0] == pytest.approx(-4.0, abs=0.3)
    assert np.polyfit(np.log(ms), np.log(derrs), 1)[0] == pytest.approx(-3.0, abs=0.3)


def test_hermite_reproduces_cubics_and_the_stage_radii():
    R = np.array([0.0, 0.1, 0.35, 0.6, 1.0])
    Y = (2 * R**3 - R + 0.5)[None]
    v, d = hermite_eval_many(R, Y, spline_slopes(R, Y), np.array([0.05, 0.5, 0.99]))
    x = np.array([0.05, 0.5, 0.99])
    np.testing.assert_allclose(v[0], 2 * x**3 - x + 0.5, rtol=1e-13)
    np.testing.assert_allclose(d[0], 6 * x**2 - 1, rtol=1e-12)
    np.testing.assert_allclose(rk4_stage_radii([0.0, 0.2, 1.0]), [0.0, 0.1, 0.2, 0.6, 1.0])


# A flat disc (theta = 0, no pressure) whose branches carry an R-dependent history A(R): the
# meridian balance (R s1)' = s2 must hold along the solution. The l1' line of the elastic kernel,
# without the explicit term R ds1/dR|_l, violates it.
G = np.array([1.5])


def _history(m):
    R = np.linspace(0.0, 1.0, m)
    a1, a2 = 1.0 + 0.4 * R**2, 1.0 - 0.25 * R**2
    A = np.stack([a1, a2, 1.0 / (a1 * a2)])[None]  # (1, 3, m)
    Y = A.reshape(3, m)
    return R, Y, spline_slopes(R, Y)


def _stresses(R, l1, l2, hist):
    Rh, Y, dY = hist
    A = np.empty(3)
    dA = np.empty(3)
    hermite_eval(Rh, Y, dY, R, A, dA)
    w1, w2, w11, w12 = neo_hookean_derivs(l1, l2, np.zeros(2))
    b = L.branch_terms(l1, l2, A[0], A[1], A[2], G[0])
    dR = L.branch_terms(l1, l2, dA[0], dA[1], dA[2], G[0])[0]  # linear in A: ds1/dR at fixed l
    return w1 + b[0], w2 + b[1], w11 + b[2], w12 + b[3], dR


def _rhs(R, y, hist, explicit):
    r, l1, _ = y
    l2 = r / R
    s1, s2, s11, s12, ds1_dR = _stresses(R, l1, l2, hist)
    extra = R * ds1_dR if explicit else 0.0
    return np.array([l1, (s2 - s1 - s12 * (l1 - l2) - extra) / (R * s11), s2])


def _balance_residual(n, explicit, hist):
    """|R s1 - R0 s1(R0) - int_R0^R s2| at R = 1, the integral carried along by the RK4 shot."""
    R0 = 1e-6
    Rs = R0 + (1.0 - R0) * (np.arange(n + 1) / n) ** 2  # graded as in the kernel
    y = np.array([2.0 * R0, 2.0, 0.0])  # centre stretch 2, equibiaxial there
    for Ra, Rb in zip(Rs[:-1], Rs[1:]):
        h = Rb - Ra
        k1 = _rhs(Ra, y, hist, explicit)
        k2 = _rhs(Ra + h / 2, y + h / 2 * k1, hist, explicit)
        k3 = _rhs(Ra + h / 2, y + h / 2 * k2, hist, explicit)
        k4 = _rhs(Rb, y + h * k3, hist, explicit)
        y = y + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    s1_start = _stresses(R0, 2.0, 2.0, hist)[0]
    return abs(1.0 * _stresses(1.0, y[1], y[0], hist)[0] - R0 * s1_start - y[2])


def test_inhomogeneous_history_needs_the_explicit_term_in_the_l1_line():
    hist = _history(41)
    ns = np.array([40, 80, 160])
    residuals = [_balance_residual(int(n), True, hist) for n in ns]
    assert residuals[-1] < 1e-8
    assert np.polyfit(np.log(ns), np.log(residuals), 1)[0] == pytest.approx(-4.0, abs=0.4)
    assert _balance_residual(160, False, hist) > 1e-2  # the elastic l1' line misses the balance
