r"""Internal variables on a fixed material grid, read at any reference radius R.

The internal variables belong to material points, so they live on a grid in
R that does not move: the shooting grid of a punch start moves with the
contact radius B (and with every finite-difference perturbation of B), and
B changes in time. A shot therefore reads the frozen field A, and its
derivative dA/dR, at its own nodes and RK4 stage points from this grid by
piecewise-cubic Hermite interpolation with spline slopes
(:func:`spline_slopes`, :func:`hermite_eval`): C^1 in R, so a shot stays
smooth in B and Newton keeps its clean finite-difference Jacobians.

Why dA/dR: with A depending on R the membrane is inhomogeneous, and the
meridian equilibrium d(s1)/dR = (s2 cos(theta) - s1)/R gains the explicit
R-derivative of s1 at fixed stretches. Since the branch stress is linear in
A, that derivative is the branch stress with dA/dR in place of A
(:func:`hcde.materials.viscous.branch_terms` called with dA/dR), and

    l1' = [s2 cos(theta) - s1 - (ds1/dl2)(l1 cos(theta) - l2) - R (ds1/dR)|_l] / (R ds1/dl1).

After a step's equilibrium, the stretches at the history points come from the
shot's profile by cubic Hermite interpolation of r and l1 with their
derivatives (:func:`hermite_eval` again), and a(t + dt) = A + c u(l) there.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hcde.errors import ConfigError


def spline_slopes(R, Y):
    """dY/dR at the nodes of a not-a-knot cubic spline through (R, Y) along the last axis.

    Parameters
    ----------
    R : ndarray, shape (m,)
        Increasing reference radii [-], m >= 4 (fewer: the slopes of the
        polynomial through the points).
    Y : ndarray, shape (..., m)
        Values at the nodes.

    Returns
    -------
    ndarray, same shape as ``Y``
    """
    R = np.asarray(R, float)
    Y = np.asarray(Y, float)
    if R.ndim != 1 or R.size < 2 or np.any(np.diff(R) <= 0):
        raise ConfigError("history grid radii must be increasing, at least two of them")
    if R.size < 4:
        deg = R.size - 1
        coef = np.polynomial.polynomial.polyfit(R, Y.reshape(-1, R.size).T, deg)
        d = np.polynomial.polynomial.polyval(R, np.polynomial.polynomial.polyder(coef))
        return np.asarray(d).reshape(Y.shape)
    from scipy.interpolate import CubicSpline  # lazy: ~0.5 s at import, for history grids only

    return CubicSpline(R, Y, axis=-1, bc_type="not-a-knot")(R, 1)


@njit(cache=True, error_model="numpy")
def hermite_eval(Rh, Y, dY, R, out, dout):
    """Cubic Hermite interpolation of every row of ``Y`` at one radius R.

    Parameters
    ----------
    Rh : ndarray, shape (m,)
        Increasing grid radii.
    Y, dY : ndarray, shape (p, m)
        Values and slopes d/dR at the grid (for internal variables, reshape
        (n_branches, 3, m) to (3 n_branches, m)).
    R : float
        Where to evaluate; outside [Rh[0], Rh[-1]] the end cubic is extended.
    out, dout : ndarray, shape (p,)
        Receive the values and their R-derivatives.
    """
    m = Rh.size
    lo = 0
    hi = m - 1
    while hi - lo > 1:  # bisection for the interval
        mid = (lo + hi) // 2
        if Rh[mid] <= R:
            lo = mid
        else:
            hi = mid
    h = Rh[hi] - Rh[lo]
    s = (R - Rh[lo]) / h
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    d00 = (6 * s2 - 6 * s) / h
    d10 = 3 * s2 - 4 * s + 1
    d01 = (-6 * s2 + 6 * s) / h
    d11 = 3 * s2 - 2 * s
    for q in range(Y.shape[0]):
        out[q] = h00 * Y[q, lo] + h10 * h * dY[q, lo] + h01 * Y[q, hi] + h11 * h * dY[q, hi]
        dout[q] = d00 * Y[q, lo] + d10 * dY[q, lo] + d01 * Y[q, hi] + d11 * dY[q, hi]


@njit(cache=True, error_model="numpy")
def hermite_eval_many(Rh, Y, dY, R):
    """:func:`hermite_eval` at every radius of ``R`` (shape (n,)): values and slopes, shape (p, n) each."""
    p = Y.shape[0]
    vals = np.empty((p, R.size))
    ders = np.empty((p, R.size))
    o = np.empty(p)
    d = np.empty(p)
    for j in range(R.size):
        hermite_eval(Rh, Y, dY, R[j], o, d)
        vals[:, j] = o
        ders[:, j] = d
    return vals, ders


def rk4_stage_radii(nodes):
    """The radii at which an RK4 shot evaluates the law: its nodes and the midpoints of its steps.

    Stages 2 and 3 of a step share the midpoint radius (at different trial
    stretches), so a frozen field needs 2 n - 1 values for n nodes.

    Parameters
    ----------
    nodes : ndarray, shape (n,)
        Increasing node radii of the shot.

    Returns
    -------
    ndarray, shape (2 n - 1,)
        nodes[0], mid[0], nodes[1], mid[1], ..., nodes[-1].
    """
    nodes = np.asarray(nodes, float)
    out = np.empty(2 * nodes.size - 1)
    out[0::2] = nodes
    out[1::2] = 0.5 * (nodes[:-1] + nodes[1:])
    return out
