"""Compiled integration of the axisymmetric membrane equations.

State y = (r, z, theta, l1, V) along the reference radius R, all normalised
(lengths by the undeformed radius A, stresses by mu, pressure by mu H / A):

    r'     = l1 cos(theta)
    z'     = -l1 sin(theta)
    theta' = l1 l2 p / s1 - s2 sin(theta) / (s1 R)
    l1'    = [s2 cos(theta) - s1 - (ds1/dl2) (l1 cos(theta) - l2)] / (R ds1/dl1)
    V'     = pi r^2 l1 sin(theta)

with l2 = r / R. Classic RK4 on a fixed grid: a fixed grid keeps the discrete
map smooth in its parameters, so that finite-difference Jacobians are clean
and Newton converges quadratically. The grid is graded quadratically from
the start (see :func:`grid_node`); a punch start at a contact radius B
smaller than the first step begins with steps that double from B. An apex
start uses the series of the solution to O(R^4) at R0 = 1/n^2.

Starts:
    APEX  (kind 0): s = apex stretch l0; symmetric apex at R = 0.
    PUNCH (kind 1): s = stretch lc of the flat, equi-biaxial contact disc
                    R < B; the free part starts at R = B with theta = 0.

Status codes returned by the kernels are listed in STATUS_MESSAGES.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from hcde.materials.kernels import builtin_derivs as material_derivs

APEX = 0
PUNCH = 1

OK = 0
STRETCH_LIMIT = 1
MATERIAL_INSTABILITY = 2
LOSS_OF_TENSION = 3
NOT_FINITE = 4
BAD_START = 5

STATUS_MESSAGES = {
    OK: "ok",
    STRETCH_LIMIT: "the material reached its stretch limit",
    MATERIAL_INSTABILITY: "ds1/dl1 <= 0: electromechanical instability of the material",
    LOSS_OF_TENSION: "longitudinal stress s1 <= 0: the membrane loses tension (wrinkling)",
    NOT_FINITE: "the integration produced a non-finite value",
    BAD_START: "the start values are out of range (stretch <= 0 or contact radius outside (0, 1))",
}

#: number of values in a shot's output: the state at R = 1 and the extremes along R
N_OUT = 11
#: indices into the output vector
R_END, Z_END, THETA_END, L1_END, V_END = 0, 1, 2, 3, 4
MIN_S1, MIN_S2, MIN_S11, MAX_AREAL, MAX_L1, MAX_L2 = 5, 6, 7, 8, 9, 10


@njit(cache=True, error_model="numpy")
def geometric_start_steps(kind, B, n):
    """Number of doubling steps that precede the graded grid of a punch start.

    The first graded step is (1 - B)/n^2; a contact radius B below that makes
    the start stiff (the 1/R terms), so the grid first doubles from B.
    """
    if kind != PUNCH:
        return 0
    h = 1.0 / (n * n)
    if B >= h:
        return 0
    return int(math.ceil(math.log(h / B) / math.log(2.0)))


@njit(cache=True, error_model="numpy")
def node_count(kind, n, ngeo):
    """Number of grid nodes (start included) for n graded steps."""
    if kind == APEX:
        return n
    return n + ngeo + 1


@njit(cache=True, error_model="numpy")
def grid_node(kind, B, n, ngeo, i):
    """Reference radius R of node i of the grid (0 <= i < node_count).

    Quadratic grading R = Rs + (1 - Rs) (j/n)^2 makes the steps h/R <= 2/j near
    the start, which keeps RK4 fourth order despite the 1/R terms (a uniform
    grid from the apex is only second order). The apex grid starts at
    R = 1/n^2, where the O(R^4) series is far below the RK4 error.
    """
    if kind == APEX:
        u = (i + 1.0) / n
        return u * u
    if i <= ngeo:
        return B * 2.0**i
    rg = B * 2.0**ngeo
    u = (i - ngeo) / n
    return rg + (1.0 - rg) * u * u


@njit(cache=True, error_model="numpy")
def _rhs(mp, R, r, z, th, l1, p, e2, dy, fields):
    l2 = r / R
    w1, w2, w11, w12 = material_derivs(l1, l2, mp)
    s1 = w1 - e2 * l1 * l2 * l2
    s2 = w2 - e2 * l1 * l1 * l2
    s11 = w11 - e2 * l2 * l2
    s12 = w12 - 2.0 * e2 * l1 * l2
    fields[0] = s1
    fields[1] = s2
    fields[2] = s11
    fields[3] = l2
    if not (math.isfinite(w1) and math.isfinite(w11) and math.isfinite(w12)):
        return STRETCH_LIMIT
    if s11 <= 0.0:
        return MATERIAL_INSTABILITY
    if s1 <= 0.0:
        return LOSS_OF_TENSION
    c = math.cos(th)
    sn = math.sin(th)
    dy[0] = l1 * c
    dy[1] = -l1 * sn
    dy[2] = l1 * l2 * p / s1 - s2 * sn / (s1 * R)
    dy[3] = (s2 * c - s1 - s12 * (l1 * c - l2)) / (R * s11)
    dy[4] = math.pi * r * r * l1 * sn
    return OK


@njit(cache=True, error_model="numpy")
def _apex_series(mp, R, l0, p, e2, y):
    """The solution near the apex to O(R^4) in l1, r, z and O(R^5) in theta."""
    w1, _, w11, w12 = material_derivs(l0, l0, mp)
    s0 = w1 - e2 * l0**3
    alpha = w11 - e2 * l0 * l0
    beta = w12 - 2.0 * e2 * l0 * l0
    if not (math.isfinite(s0) and math.isfinite(alpha)):
        return STRETCH_LIMIT
    if alpha <= 0.0:
        return MATERIAL_INSTABILITY
    if s0 <= 0.0:
        return LOSS_OF_TENSION
    k = l0 * l0 * p / (2.0 * s0)
    a = 3.0 / (8.0 * alpha) * ((3.0 * beta - alpha) * l0 * k * k / 6.0 - s0 * k * k / 2.0)
    b = a / 3.0 - l0 * k * k / 6.0
    sig1 = alpha * a + beta * b
    sig2 = beta * a + alpha * b
    c = (2.0 * k * (a + b) / l0 + k**3 / 6.0 - k * (sig1 + sig2) / s0) / 4.0
    R2 = R * R
    y[0] = l0 * R + b * R2 * R
    y[1] = -(l0 * k * R2 / 2.0 + (a * k + l0 * (c - k**3 / 6.0)) * R2 * R2 / 4.0)
    y[2] = k * R + c * R2 * R
    y[3] = l0 + a * R2
    y[4] = math.pi * l0**3 * k * R2 * R2 / 4.0
    return OK


@njit(cache=True, error_model="numpy")
def integrate_impl(mp, kind, s, p, e2, B, n, ngeo, out, prof):
    """Integrate from the start to R = 1; fill ``out`` (N_OUT values); return a status.

    ``prof`` is either an empty array or one of shape (node_count, 6) that
    receives (R, r, z, theta, l1, V) at every node.
    """
    y = np.empty(5)
    yt = np.empty(5)
    k1 = np.empty(5)
    k2 = np.empty(5)
    k3 = np.empty(5)
    k4 = np.empty(5)
    fields = np.empty(4)
    for j in range(N_OUT):
        out[j] = np.nan
    if not (s > 0.0 and math.isfinite(p) and math.isfinite(e2)):
        return BAD_START
    R = grid_node(kind, B, n, ngeo, 0)
    if kind == APEX:
        st = _apex_series(mp, R, s, p, e2, y)
        if st != OK:
            return st
    else:
        if not (0.0 < B < 1.0):
            return BAD_START
        y[0] = s * B
        y[1] = 0.0
        y[2] = 0.0
        y[3] = s
        y[4] = 0.0
    min_s1 = np.inf
    min_s2 = np.inf
    min_s11 = np.inf
    max_areal = 0.0
    max_l1 = 0.0
    max_l2 = 0.0
    store = prof.shape[0] > 0
    last = node_count(kind, n, ngeo) - 1
    for i in range(last + 1):
        st = _rhs(mp, R, y[0], y[1], y[2], y[3], p, e2, k1, fields)
        # fields at the node, for the extremes (the last node is evaluated too)
        if fields[0] < min_s1:
            min_s1 = fields[0]
        if fields[1] < min_s2:
            min_s2 = fields[1]
        if fields[2] < min_s11:
            min_s11 = fields[2]
        if y[3] * fields[3] > max_areal:
            max_areal = y[3] * fields[3]
        if y[3] > max_l1:
            max_l1 = y[3]
        if fields[3] > max_l2:
            max_l2 = fields[3]
        if store:
            prof[i, 0] = R
            for j in range(5):
                prof[i, j + 1] = y[j]
        if st != OK:
            return st
        if i == last:
            break
        Rn = grid_node(kind, B, n, ngeo, i + 1)
        h = Rn - R
        for j in range(5):
            yt[j] = y[j] + 0.5 * h * k1[j]
        st = _rhs(mp, R + 0.5 * h, yt[0], yt[1], yt[2], yt[3], p, e2, k2, fields)
        if st != OK:
            return st
        for j in range(5):
            yt[j] = y[j] + 0.5 * h * k2[j]
        st = _rhs(mp, R + 0.5 * h, yt[0], yt[1], yt[2], yt[3], p, e2, k3, fields)
        if st != OK:
            return st
        for j in range(5):
            yt[j] = y[j] + h * k3[j]
        st = _rhs(mp, Rn, yt[0], yt[1], yt[2], yt[3], p, e2, k4, fields)
        if st != OK:
            return st
        for j in range(5):
            y[j] += h * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) / 6.0
        R = Rn
        if not (math.isfinite(y[0]) and math.isfinite(y[2]) and math.isfinite(y[3])):
            return NOT_FINITE
        if y[0] <= 0.0 or y[3] <= 0.0:
            return NOT_FINITE
    for j in range(5):
        out[j] = y[j]
    out[MIN_S1] = min_s1
    out[MIN_S2] = min_s2
    out[MIN_S11] = min_s11
    out[MAX_AREAL] = max_areal
    out[MAX_L1] = max_l1
    out[MAX_L2] = max_l2
    return OK


@njit(cache=True, error_model="numpy")
def shoot_impl(mp, kind, x, n, want, central, out, jac):
    """One shot at parameters x = (s, p, e2, B) and its finite-difference Jacobian.

    ``want`` lists the parameter indices (0..3) to differentiate; column j of
    ``jac`` (5 x len(want)) holds d(r, z, theta, l1, V)(R = 1) / d x[want[j]].
    The grid topology (number of doubling steps) is frozen at the base point
    so that the map stays smooth in B.
    """
    empty = np.empty((0, 6))
    if kind == PUNCH and not (0.0 < x[3] < 1.0):
        for j in range(N_OUT):
            out[j] = np.nan
        return BAD_START
    ngeo = geometric_start_steps(kind, x[3], n)
    st = integrate_impl(mp, kind, x[0], x[1], x[2], x[3], n, ngeo, out, empty)
    if st != OK:
        return st
    tmp = np.empty(N_OUT)
    tmp2 = np.empty(N_OUT)
    xp = x.copy()
    for j in range(want.size):
        w = want[j]
        if w == 0:
            d = 1e-7 * x[0]
        elif w == 1:
            d = 1e-7 * (abs(x[1]) + 1e-2)
        elif w == 2:
            d = 1e-7 * (abs(x[2]) + 1e-2)
        else:
            d = 1e-7 * x[3]
        if central:
            d *= 50.0  # central differences: error O(d^2), so a larger step avoids round-off
        for q in range(4):
            xp[q] = x[q]
        xp[w] = x[w] + d
        st = integrate_impl(mp, kind, xp[0], xp[1], xp[2], xp[3], n, ngeo, tmp, empty)
        if st != OK:
            return st
        if central:
            xp[w] = x[w] - d
            st = integrate_impl(
                mp, kind, xp[0], xp[1], xp[2], xp[3], n, ngeo, tmp2, empty
            )
            if st != OK:
                return st
            for q in range(5):
                jac[q, j] = (tmp[q] - tmp2[q]) / (2.0 * d)
        else:
            for q in range(5):
                jac[q, j] = (tmp[q] - out[q]) / d
    return OK


def _specialise(derivs):
    """Compile the kernels anew with a user's ``derivs`` in place of the built-in dispatch.

    The functions are rebuilt from their code with ``material_derivs`` bound to
    ``derivs`` in a private namespace, so one source serves every material and
    the built-in kernels stay cacheable.
    """
    namespace = dict(globals())
    namespace["material_derivs"] = derivs
    for name in ("_rhs", "_apex_series", "integrate_impl", "shoot_impl"):
        py = globals()[name].py_func
        clone = types.FunctionType(py.__code__, namespace, name, py.__defaults__, py.__closure__)
        namespace[name] = njit(clone, error_model="numpy")
    return namespace["integrate_impl"], namespace["shoot_impl"]


_SPECIALISED: dict = {}


def _kernels_for(derivs):
    if derivs not in _SPECIALISED:
        _SPECIALISED[derivs] = _specialise(derivs)
    return _SPECIALISED[derivs]


def integrate(derivs, mp, kind, s, p, e2, B, n, ngeo, out, prof):
    """Run :func:`integrate_impl` for the built-in laws (derivs None) or a user's law."""
    fn = integrate_impl if derivs is None else _kernels_for(derivs)[0]
    return fn(mp, kind, s, p, e2, B, n, ngeo, out, prof)


def shoot(derivs, mp, kind, x, n, want, central, out, jac):
    """Run :func:`shoot_impl` like :func:`integrate`."""
    fn = shoot_impl if derivs is None else _kernels_for(derivs)[1]
    return fn(mp, kind, x, n, want, central, out, jac)
