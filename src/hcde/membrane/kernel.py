"""Compiled integration of the axisymmetric membrane equations.

State y = (r, z, theta, l1, V) along the reference radius R, all normalised
(lengths by the undeformed radius A, stresses by mu, pressure by mu H / A):

    r'     = l1 cos(theta)
    z'     = -l1 sin(theta)
    theta' = l1 l2 p / s1 - s2 sin(theta) / (s1 R)
    l1'    = [s2 cos(theta) - s1 - (ds1/dl2) (l1 cos(theta) - l2)] / (R ds1/dl1)
    V'     = pi r^2 l1 sin(theta)

with l2 = r / R. Classic RK4 on a fixed grid: a fixed grid keeps the discrete
map smooth in its parameters, so that its Jacobians (exact, from the
tangent-linear of the scheme in :func:`tangent_impl`, or finite differences in
:func:`shoot_impl`) are clean and Newton converges quadratically. The grid is graded quadratically from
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

from hcde.materials import kernels as MK
from hcde.materials.kernels import builtin_derivs as material_derivs
from hcde.materials.kernels import builtin_derivs3 as material_derivs3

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


#: the rows of the state that enter the right-hand side (r, theta, l1): the only ones a
#: stage of the schemes needs (z and V are integrated, never read)
_STAGE_ROWS = (0, 2, 3)

@njit(cache=True, error_model="numpy")
def _rhs(mp, R, r, z, th, l1, p, e2, dy, fields):
    # reciprocals in place of divisions (the chain of stages is latency-bound); the same
    # expressions as in _rhs_tl, so that both give the same state to the last bit
    i_R = 1.0 / R
    l2 = r * i_R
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
    i_s1 = 1.0 / s1
    i_s11 = 1.0 / s11
    c = math.cos(th)
    sn = math.sin(th)
    dy[0] = l1 * c
    dy[1] = -l1 * sn
    dy[2] = (l1 * l2 * p - s2 * sn * i_R) * i_s1
    dy[3] = (s2 * c - s1 - s12 * (l1 * c - l2)) * (i_R * i_s11)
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
        for j in _STAGE_ROWS:
            yt[j] = y[j] + 0.5 * h * k1[j]
        st = _rhs(mp, R + 0.5 * h, yt[0], yt[1], yt[2], yt[3], p, e2, k2, fields)
        if st != OK:
            return st
        for j in _STAGE_ROWS:
            yt[j] = y[j] + 0.5 * h * k2[j]
        st = _rhs(mp, R + 0.5 * h, yt[0], yt[1], yt[2], yt[3], p, e2, k3, fields)
        if st != OK:
            return st
        for j in _STAGE_ROWS:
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
def shoot_impl(mp, kind, x, n, want, central, out, jac, A, b, c):
    """One shot at parameters x = (s, p, e2, B) and its finite-difference Jacobian.

    ``want`` lists the parameter indices (0..3) to differentiate; column j of
    ``jac`` (5 x len(want)) holds d(r, z, theta, l1, V)(R = 1) / d x[want[j]].
    The grid topology (number of doubling steps) is frozen at the base point
    so that the map stays smooth in B. (A, b, c) is the scheme's tableau (empty: RK4).
    """
    empty = np.empty((0, 6))
    if kind == PUNCH and not (0.0 < x[3] < 1.0):
        for j in range(N_OUT):
            out[j] = np.nan
        return BAD_START
    ngeo = geometric_start_steps(kind, x[3], n)
    st = _integrate_scheme(mp, kind, x[0], x[1], x[2], x[3], n, ngeo, A, b, c, out, empty)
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
        st = _integrate_scheme(mp, kind, xp[0], xp[1], xp[2], xp[3], n, ngeo, A, b, c, tmp, empty)
        if st != OK:
            return st
        if central:
            xp[w] = x[w] - d
            st = _integrate_scheme(
                mp, kind, xp[0], xp[1], xp[2], xp[3], n, ngeo, A, b, c, tmp2, empty
            )
            if st != OK:
                return st
            for q in range(5):
                jac[q, j] = (tmp[q] - tmp2[q]) / (2.0 * d)
        else:
            for q in range(5):
                jac[q, j] = (tmp[q] - out[q]) / d
    return OK


# --- exact Jacobians: the tangent-linear of the discrete map -------------------------------
#
# The derivative of a shot with respect to its start parameters is carried beside the
# state through every RK4 stage (forward-mode differentiation of the scheme itself, not of
# the ODE), so it is the derivative of the discrete map to round-off: Newton on the
# discrete equations stays quadratic, and the slopes dp/dV are those of the computed
# characteristic. The state is computed by the same expressions as integrate_impl, so a
# shot with a Jacobian returns the same out values, bit for bit, as one without.

@njit(cache=True, error_model="numpy")
def grid_node_dB(kind, B, n, ngeo, i):
    """dR/dB of node i of the grid (zero for the apex grid), with the topology ngeo frozen."""
    if kind == APEX:
        return 0.0
    if i <= ngeo:
        return 2.0**i
    u = (i - ngeo) / n
    return 2.0**ngeo * (1.0 - u * u)


#: columns of the partial-derivative matrix of the right-hand side (see _rhs_tl)
_DR, _DTH, _DL1, _DP, _DE2, _DRR = 0, 1, 2, 3, 4, 5


@njit(cache=True, error_model="numpy")
def _rhs_tl(mp, R, r, z, th, l1, p, e2, dy, A, fields):
    """:func:`_rhs` and its partial derivatives A[i, :] = d dy[i] / d(r, theta, l1, p, e2, R).

    z and V do not enter the right-hand side. ``fields`` receives (s1, s2, s11, l2, s12,
    s22, ds11/dl1, ds11/dl2) for the extremes and their derivatives. (Measured: the
    matrix, applied to the tangent columns by :func:`_apply_tl`, is faster than the
    same products written out here.)
    """
    i_R = 1.0 / R
    l2 = r * i_R
    w1, w2, w11, w12, w22, w111, w112, w122 = material_derivs3(l1, l2, mp)
    s1 = w1 - e2 * l1 * l2 * l2
    s2 = w2 - e2 * l1 * l1 * l2
    s11 = w11 - e2 * l2 * l2
    s12 = w12 - 2.0 * e2 * l1 * l2
    s22 = w22 - e2 * l1 * l1
    s111 = w111  # d s11 / d l1
    s112 = w112 - 2.0 * e2 * l2  # d s11 / d l2 = d s12 / d l1
    s122 = w122 - 2.0 * e2 * l1  # d s12 / d l2
    fields[0] = s1
    fields[1] = s2
    fields[2] = s11
    fields[3] = l2
    fields[4] = s12
    fields[5] = s22
    fields[6] = s111
    fields[7] = s112
    if not (math.isfinite(w1) and math.isfinite(w11) and math.isfinite(w12)):
        return STRETCH_LIMIT
    if s11 <= 0.0:
        return MATERIAL_INSTABILITY
    if s1 <= 0.0:
        return LOSS_OF_TENSION
    i_s1 = 1.0 / s1
    i_s11 = 1.0 / s11
    c = math.cos(th)
    sn = math.sin(th)
    dy[0] = l1 * c
    dy[1] = -l1 * sn
    dy[2] = (l1 * l2 * p - s2 * sn * i_R) * i_s1
    dy[3] = (s2 * c - s1 - s12 * (l1 * c - l2)) * (i_R * i_s11)
    dy[4] = math.pi * r * r * l1 * sn
    pr = math.pi * r
    # the entries that are zero whatever the state are neither written nor read (_apply_tl)
    A[0, _DTH] = -l1 * sn
    A[0, _DL1] = c
    A[1, _DTH] = -l1 * c
    A[1, _DL1] = -sn
    A[4, _DR] = 2.0 * pr * l1 * sn
    A[4, _DTH] = pr * r * l1 * c
    A[4, _DL1] = pr * r * sn
    # theta' = t(l1, l2, theta, p, e2, R): l2 = r/R is first taken as independent, then
    # chained: d/dr = (1/R) d/dl2, and d/dR gains -(l2/R) d/dl2
    t = dy[2]
    t_s1 = -t * i_s1
    t_s2 = -sn * i_s1 * i_R
    t_l1 = l2 * p * i_s1 + t_s1 * s11 + t_s2 * s12
    t_l2 = l1 * p * i_s1 + t_s1 * s12 + t_s2 * s22
    A[2, _DR] = t_l2 * i_R
    A[2, _DTH] = -s2 * c * i_s1 * i_R
    A[2, _DL1] = t_l1
    A[2, _DP] = l1 * l2 * i_s1
    A[2, _DE2] = -(t_s1 * l1 * l2 * l2 + t_s2 * l1 * l1 * l2)
    A[2, _DRR] = -(t_s2 * s2 + t_l2 * l2) * i_R  # explicit s2 sn / (s1 R^2), then the chain
    # l1' = u = numerator / (R s11)
    u = dy[3]
    q = l1 * c - l2
    u_n = i_R * i_s11
    u_s11 = -u * i_s11
    n_l1 = -s11 - q * s112  # the explicit -s12 c cancels c ds2/dl1 = c s12
    n_l2 = c * s22 - q * s122  # the explicit +s12 cancels -ds1/dl2
    n_e2 = l1 * l2 * l2 - c * l1 * l1 * l2 + 2.0 * q * l1 * l2
    u_l2 = u_n * n_l2 + u_s11 * s112
    A[3, _DR] = u_l2 * i_R
    A[3, _DTH] = u_n * (s12 * l1 - s2) * sn
    A[3, _DL1] = u_n * n_l1 + u_s11 * s111
    A[3, _DE2] = u_n * n_e2 - u_s11 * l2 * l2
    A[3, _DRR] = -(u + u_l2 * l2) * i_R
    return OK


@njit(cache=True, error_model="numpy")
def _apply_tl(A, Y, dp, de2, dR, Kt):
    """Kt[:, c] = A (dr, dtheta, dl1, dp, de2, dR) for each tangent column c.

    Only the entries of A that can be nonzero enter (z and V enter no right-hand side,
    r' and z' depend on theta and l1 alone, V' on r, theta, l1, l1' not on p): 18
    products in place of 30, in the same order, so the sums have the same values (a
    structurally zero derivative may come out as -0.0 where the dropped +0 terms made it 0.0).
    """
    for c in range(Y.shape[1]):
        a = Y[0, c]
        b = Y[2, c]
        d = Y[3, c]
        Kt[0, c] = A[0, 1] * b + A[0, 2] * d
        Kt[1, c] = A[1, 1] * b + A[1, 2] * d
        Kt[2, c] = (A[2, 0] * a + A[2, 1] * b + A[2, 2] * d + A[2, 3] * dp[c]
                    + A[2, 4] * de2[c] + A[2, 5] * dR[c])
        Kt[3, c] = (A[3, 0] * a + A[3, 1] * b + A[3, 2] * d + A[3, 4] * de2[c]
                    + A[3, 5] * dR[c])
        Kt[4, c] = A[4, 0] * a + A[4, 1] * b + A[4, 2] * d


@njit(cache=True, error_model="numpy")
def _apex_series_tl(mp, R, l0, p, e2, y, D):
    """:func:`_apex_series` and D[i, :] = d y[i] / d(l0, p, e2), term by term."""
    w1, _, w11, w12, _, w111, w112, w122 = material_derivs3(l0, l0, mp)
    s0 = w1 - e2 * l0**3
    alpha = w11 - e2 * l0 * l0
    beta = w12 - 2.0 * e2 * l0 * l0
    if not (math.isfinite(s0) and math.isfinite(alpha)):
        return STRETCH_LIMIT
    if alpha <= 0.0:
        return MATERIAL_INSTABILITY
    if s0 <= 0.0:
        return LOSS_OF_TENSION
    # along l1 = l2 = l0 the total derivative of W_a is W_a1 + W_a2
    dl0 = np.array([1.0, 0.0, 0.0])
    ds0 = np.array([w11 + w12 - 3.0 * e2 * l0 * l0, 0.0, -(l0**3)])
    dalpha = np.array([w111 + w112 - 2.0 * e2 * l0, 0.0, -l0 * l0])
    dbeta = np.array([w112 + w122 - 4.0 * e2 * l0, 0.0, -2.0 * l0 * l0])
    k = l0 * l0 * p / (2.0 * s0)
    dk = np.array([l0 * p / s0, l0 * l0 / (2.0 * s0), 0.0]) - (k / s0) * ds0
    g = (3.0 * beta - alpha) * l0 * k * k / 6.0 - s0 * k * k / 2.0
    dg = ((3.0 * dbeta - dalpha) * l0 * k * k / 6.0
          + (3.0 * beta - alpha) * (dl0 * k * k + 2.0 * l0 * k * dk) / 6.0
          - ds0 * k * k / 2.0 - s0 * k * dk)
    a = 3.0 / (8.0 * alpha) * g
    da = 3.0 / (8.0 * alpha) * dg - (a / alpha) * dalpha
    b = a / 3.0 - l0 * k * k / 6.0
    db = da / 3.0 - (dl0 * k * k + 2.0 * l0 * k * dk) / 6.0
    sig1 = alpha * a + beta * b
    sig2 = beta * a + alpha * b
    dsig = (dalpha + dbeta) * (a + b) + (alpha + beta) * (da + db)  # d(sig1 + sig2)
    ssum = sig1 + sig2
    c = (2.0 * k * (a + b) / l0 + k**3 / 6.0 - k * ssum / s0) / 4.0
    dc = (2.0 * dk * (a + b) / l0 + 2.0 * k * (da + db) / l0 - 2.0 * k * (a + b) / (l0 * l0) * dl0
          + 0.5 * k * k * dk - dk * ssum / s0 - k * dsig / s0 + k * ssum / (s0 * s0) * ds0) / 4.0
    R2 = R * R
    y[0] = l0 * R + b * R2 * R
    y[1] = -(l0 * k * R2 / 2.0 + (a * k + l0 * (c - k**3 / 6.0)) * R2 * R2 / 4.0)
    y[2] = k * R + c * R2 * R
    y[3] = l0 + a * R2
    y[4] = math.pi * l0**3 * k * R2 * R2 / 4.0
    d1 = -(R2 / 2.0 * (dl0 * k + l0 * dk)
           + R2 * R2 / 4.0 * (da * k + a * dk + dl0 * (c - k**3 / 6.0)
                              + l0 * (dc - 0.5 * k * k * dk)))
    d4 = math.pi * R2 * R2 / 4.0 * (3.0 * l0 * l0 * k * dl0 + l0**3 * dk)
    for j in range(3):
        D[0, j] = dl0[j] * R + db[j] * R2 * R
        D[1, j] = d1[j]
        D[2, j] = dk[j] * R + dc[j] * R2 * R
        D[3, j] = dl0[j] + da[j] * R2
        D[4, j] = d4[j]
    return OK


@njit(cache=True, error_model="numpy")
def _node_field_tangent(fields, l1, e2, R, Y, dR, de2, ext, dext):
    """Derivatives of the node's fields (s1, s2, s11, l1 l2, l1, l2) for the extremes.

    ``ext`` flags (6 booleans) which extreme was set at this node; its row of
    ``dext`` receives the derivative (an extreme over nodes is differentiable where
    the extreme node does not change, which is where Newton needs it).
    """
    s11 = fields[2]
    l2 = fields[3]
    s12 = fields[4]
    s22 = fields[5]
    s111 = fields[6]
    s112 = fields[7]
    for c in range(Y.shape[1]):
        dl1 = Y[3, c]
        dl2 = (Y[0, c] - l2 * dR[c]) / R
        if ext[0]:
            dext[0, c] = s11 * dl1 + s12 * dl2 - l1 * l2 * l2 * de2[c]
        if ext[1]:
            dext[1, c] = s12 * dl1 + s22 * dl2 - l1 * l1 * l2 * de2[c]
        if ext[2]:
            dext[2, c] = s111 * dl1 + s112 * dl2 - l2 * l2 * de2[c]
        if ext[3]:
            dext[3, c] = l2 * dl1 + l1 * dl2
        if ext[4]:
            dext[4, c] = dl1
        if ext[5]:
            dext[5, c] = dl2


@njit(cache=True, error_model="numpy")
def tangent_impl(mp, kind, x, n, want, out, jac):
    """One shot at x = (s, p, e2, B) with its exact Jacobian (the discrete map's derivative).

    Column j of ``jac`` holds d out / d x[want[j]]: rows 0..4 are (r, z, theta, l1, V)
    at R = 1; if ``jac`` has N_OUT rows, rows 5.. are the derivatives of the extremes,
    taken at the node where each extreme lies. The grid topology (number of doubling
    steps) is that of the base point, as in :func:`shoot_impl`.
    """
    for j in range(N_OUT):
        out[j] = np.nan
    s = x[0]
    p = x[1]
    e2 = x[2]
    B = x[3]
    if not (s > 0.0 and math.isfinite(p) and math.isfinite(e2)):
        return BAD_START
    if kind == PUNCH and not (0.0 < B < 1.0):
        return BAD_START
    m = want.size
    ds = np.zeros(m)
    dp = np.zeros(m)
    de2 = np.zeros(m)
    dB = np.zeros(m)
    for c in range(m):
        w = want[c]
        if w == 0:
            ds[c] = 1.0
        elif w == 1:
            dp[c] = 1.0
        elif w == 2:
            de2[c] = 1.0
        else:
            dB[c] = 1.0
    ngeo = geometric_start_steps(kind, B, n)
    y = np.empty(5)
    yt = np.empty(5)
    k1 = np.empty(5)
    k2 = np.empty(5)
    k3 = np.empty(5)
    k4 = np.empty(5)
    Y = np.zeros((5, m))
    Yt = np.empty((5, m))
    K1 = np.empty((5, m))
    K2 = np.empty((5, m))
    K3 = np.empty((5, m))
    K4 = np.empty((5, m))
    dR = np.empty(m)
    dRm = np.empty(m)
    dRn = np.empty(m)
    dh = np.empty(m)
    fields = np.empty(8)
    A = np.empty((5, 6))
    want_ext = jac.shape[0] >= N_OUT
    ext = np.zeros(6, dtype=np.bool_)
    dext = np.zeros((6, m))
    R = grid_node(kind, B, n, ngeo, 0)
    gB = grid_node_dB(kind, B, n, ngeo, 0)
    for c in range(m):
        dR[c] = gB * dB[c]
    if kind == APEX:
        D = np.empty((5, 3))
        st = _apex_series_tl(mp, R, s, p, e2, y, D)
        if st != OK:
            return st
        for i in range(5):
            for c in range(m):
                Y[i, c] = D[i, 0] * ds[c] + D[i, 1] * dp[c] + D[i, 2] * de2[c]
    else:
        y[0] = s * B
        y[1] = 0.0
        y[2] = 0.0
        y[3] = s
        y[4] = 0.0
        for c in range(m):
            Y[0, c] = B * ds[c] + s * dB[c]
            Y[3, c] = ds[c]
    min_s1 = np.inf
    min_s2 = np.inf
    min_s11 = np.inf
    max_areal = 0.0
    max_l1 = 0.0
    max_l2 = 0.0
    last = node_count(kind, n, ngeo) - 1
    for i in range(last + 1):
        st = _rhs_tl(mp, R, y[0], y[1], y[2], y[3], p, e2, k1, A, fields)
        ext[0] = fields[0] < min_s1
        ext[1] = fields[1] < min_s2
        ext[2] = fields[2] < min_s11
        ext[3] = y[3] * fields[3] > max_areal
        ext[4] = y[3] > max_l1
        ext[5] = fields[3] > max_l2
        if ext[0]:
            min_s1 = fields[0]
        if ext[1]:
            min_s2 = fields[1]
        if ext[2]:
            min_s11 = fields[2]
        if ext[3]:
            max_areal = y[3] * fields[3]
        if ext[4]:
            max_l1 = y[3]
        if ext[5]:
            max_l2 = fields[3]
        if want_ext:
            _node_field_tangent(fields, y[3], e2, R, Y, dR, de2, ext, dext)
        if st != OK:
            return st
        if i == last:
            break
        Rn = grid_node(kind, B, n, ngeo, i + 1)
        gB = grid_node_dB(kind, B, n, ngeo, i + 1)
        h = Rn - R
        for c in range(m):
            dRn[c] = gB * dB[c]
            dh[c] = dRn[c] - dR[c]
            dRm[c] = dR[c] + 0.5 * dh[c]
        _apply_tl(A, Y, dp, de2, dR, K1)
        # only r, theta and l1 enter the right-hand side: z and V of a stage are never read
        for j in _STAGE_ROWS:
            yt[j] = y[j] + 0.5 * h * k1[j]
            for c in range(m):
                Yt[j, c] = Y[j, c] + 0.5 * (dh[c] * k1[j] + h * K1[j, c])
        st = _rhs_tl(mp, R + 0.5 * h, yt[0], yt[1], yt[2], yt[3], p, e2, k2, A, fields)
        if st != OK:
            return st
        _apply_tl(A, Yt, dp, de2, dRm, K2)
        for j in _STAGE_ROWS:
            yt[j] = y[j] + 0.5 * h * k2[j]
            for c in range(m):
                Yt[j, c] = Y[j, c] + 0.5 * (dh[c] * k2[j] + h * K2[j, c])
        st = _rhs_tl(mp, R + 0.5 * h, yt[0], yt[1], yt[2], yt[3], p, e2, k3, A, fields)
        if st != OK:
            return st
        _apply_tl(A, Yt, dp, de2, dRm, K3)
        for j in _STAGE_ROWS:
            yt[j] = y[j] + h * k3[j]
            for c in range(m):
                Yt[j, c] = Y[j, c] + dh[c] * k3[j] + h * K3[j, c]
        st = _rhs_tl(mp, Rn, yt[0], yt[1], yt[2], yt[3], p, e2, k4, A, fields)
        if st != OK:
            return st
        _apply_tl(A, Yt, dp, de2, dRn, K4)
        for j in range(5):
            incr = k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]
            for c in range(m):
                Y[j, c] += (dh[c] * incr
                            + h * (K1[j, c] + 2.0 * K2[j, c] + 2.0 * K3[j, c] + K4[j, c])) / 6.0
            y[j] += h * incr / 6.0
        R = Rn
        for c in range(m):
            dR[c] = dRn[c]
        if not (math.isfinite(y[0]) and math.isfinite(y[2]) and math.isfinite(y[3])):
            return NOT_FINITE
        if y[0] <= 0.0 or y[3] <= 0.0:
            return NOT_FINITE
    for j in range(5):
        out[j] = y[j]
        for c in range(m):
            jac[j, c] = Y[j, c]
    out[MIN_S1] = min_s1
    out[MIN_S2] = min_s2
    out[MIN_S11] = min_s11
    out[MAX_AREAL] = max_areal
    out[MAX_L1] = max_l1
    out[MAX_L2] = max_l2
    if want_ext:
        for j in range(6):
            for c in range(m):
                jac[5 + j, c] = dext[j, c]
    return OK


# --- a higher-order scheme on the same grids -------------------------------------------------
#
# Butcher's explicit sixth-order, seven-stage Runge-Kutta method (Butcher 1964). On the
# graded grid it reaches 1e-8 in every converged quantity with 30 steps (210 evaluations of
# the right-hand side against the default RK4's 480; a free membrane needs only 12 to 20,
# benchmarks/bench_steps.py), and keeps the map smooth in its parameters (a fixed grid).
# The tableau is passed in as arrays, so that one generic pair of kernels (state; state
# and tangent) serves any explicit tableau.

RK6_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 2.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 12.0, 1.0 / 3.0, -1.0 / 12.0, 0.0, 0.0, 0.0, 0.0],
    [-1.0 / 16.0, 9.0 / 8.0, -3.0 / 16.0, -3.0 / 8.0, 0.0, 0.0, 0.0],
    [0.0, 9.0 / 8.0, -3.0 / 8.0, -3.0 / 4.0, 1.0 / 2.0, 0.0, 0.0],
    [9.0 / 44.0, -9.0 / 11.0, 63.0 / 44.0, 18.0 / 11.0, 0.0, -16.0 / 11.0, 0.0],
])
RK6_B = np.array([11.0 / 120.0, 0.0, 27.0 / 40.0, 27.0 / 40.0, -4.0 / 15.0, -4.0 / 15.0,
                  11.0 / 120.0])
RK6_C = np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 1.0 / 2.0, 1.0 / 2.0, 1.0])
#: no tableau: the hand-written classic RK4 of integrate_impl and tangent_impl
RK4_TABLEAU = (np.zeros((0, 0)), np.zeros(0), np.zeros(0))
#: integration schemes by name: (A, b, c) of an explicit Runge-Kutta tableau
SCHEMES = {"rk4": RK4_TABLEAU, "rk6": (RK6_A, RK6_B, RK6_C)}


@njit(cache=True, error_model="numpy")
def integrate_tab_impl(mp, kind, s, p, e2, B, n, ngeo, A, b, c, out, prof):
    """:func:`integrate_impl` with the explicit Runge-Kutta tableau (A, b, c)."""
    ns = b.size
    y = np.empty(5)
    yt = np.empty(5)
    k = np.empty((ns, 5))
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
        st = _rhs(mp, R, y[0], y[1], y[2], y[3], p, e2, k[0], fields)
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
        for a in range(1, ns):
            for j in range(5):
                acc = 0.0
                for q in range(a):
                    acc += A[a, q] * k[q, j]
                yt[j] = y[j] + h * acc
            st = _rhs(mp, R + c[a] * h, yt[0], yt[1], yt[2], yt[3], p, e2, k[a], fields)
            if st != OK:
                return st
        for j in range(5):
            acc = 0.0
            for a in range(ns):
                acc += b[a] * k[a, j]
            y[j] += h * acc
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
def tangent_tab_impl(mp, kind, x, n, want, A, b, c, out, jac):
    """:func:`tangent_impl` with the explicit Runge-Kutta tableau (A, b, c)."""
    for j in range(N_OUT):
        out[j] = np.nan
    s = x[0]
    p = x[1]
    e2 = x[2]
    B = x[3]
    if not (s > 0.0 and math.isfinite(p) and math.isfinite(e2)):
        return BAD_START
    if kind == PUNCH and not (0.0 < B < 1.0):
        return BAD_START
    m = want.size
    ns = b.size
    ds = np.zeros(m)
    dp = np.zeros(m)
    de2 = np.zeros(m)
    dB = np.zeros(m)
    for q in range(m):
        w = want[q]
        if w == 0:
            ds[q] = 1.0
        elif w == 1:
            dp[q] = 1.0
        elif w == 2:
            de2[q] = 1.0
        else:
            dB[q] = 1.0
    ngeo = geometric_start_steps(kind, B, n)
    y = np.empty(5)
    yt = np.empty(5)
    k = np.empty((ns, 5))
    Y = np.zeros((5, m))
    Yt = np.empty((5, m))
    Kt = np.empty((ns, 5, m))
    Am = np.empty((5, 6))
    dR = np.empty(m)
    dRs = np.empty(m)
    dRn = np.empty(m)
    dh = np.empty(m)
    fields = np.empty(8)
    want_ext = jac.shape[0] >= N_OUT
    ext = np.zeros(6, dtype=np.bool_)
    dext = np.zeros((6, m))
    R = grid_node(kind, B, n, ngeo, 0)
    gB = grid_node_dB(kind, B, n, ngeo, 0)
    for q in range(m):
        dR[q] = gB * dB[q]
    if kind == APEX:
        D = np.empty((5, 3))
        st = _apex_series_tl(mp, R, s, p, e2, y, D)
        if st != OK:
            return st
        for i in range(5):
            for q in range(m):
                Y[i, q] = D[i, 0] * ds[q] + D[i, 1] * dp[q] + D[i, 2] * de2[q]
    else:
        y[0] = s * B
        y[1] = 0.0
        y[2] = 0.0
        y[3] = s
        y[4] = 0.0
        for q in range(m):
            Y[0, q] = B * ds[q] + s * dB[q]
            Y[3, q] = ds[q]
    min_s1 = np.inf
    min_s2 = np.inf
    min_s11 = np.inf
    max_areal = 0.0
    max_l1 = 0.0
    max_l2 = 0.0
    last = node_count(kind, n, ngeo) - 1
    for i in range(last + 1):
        st = _rhs_tl(mp, R, y[0], y[1], y[2], y[3], p, e2, k[0], Am, fields)
        ext[0] = fields[0] < min_s1
        ext[1] = fields[1] < min_s2
        ext[2] = fields[2] < min_s11
        ext[3] = y[3] * fields[3] > max_areal
        ext[4] = y[3] > max_l1
        ext[5] = fields[3] > max_l2
        if ext[0]:
            min_s1 = fields[0]
        if ext[1]:
            min_s2 = fields[1]
        if ext[2]:
            min_s11 = fields[2]
        if ext[3]:
            max_areal = y[3] * fields[3]
        if ext[4]:
            max_l1 = y[3]
        if ext[5]:
            max_l2 = fields[3]
        if want_ext:
            _node_field_tangent(fields, y[3], e2, R, Y, dR, de2, ext, dext)
        if st != OK:
            return st
        if i == last:
            break
        Rn = grid_node(kind, B, n, ngeo, i + 1)
        gB = grid_node_dB(kind, B, n, ngeo, i + 1)
        h = Rn - R
        for q in range(m):
            dRn[q] = gB * dB[q]
            dh[q] = dRn[q] - dR[q]
        _apply_tl(Am, Y, dp, de2, dR, Kt[0])
        for a in range(1, ns):
            for j in range(5):
                acc = 0.0
                for r in range(a):
                    acc += A[a, r] * k[r, j]
                yt[j] = y[j] + h * acc
                for q in range(m):
                    dacc = 0.0
                    for r in range(a):
                        dacc += A[a, r] * Kt[r, j, q]
                    Yt[j, q] = Y[j, q] + dh[q] * acc + h * dacc
            for q in range(m):
                dRs[q] = dR[q] + c[a] * dh[q]
            st = _rhs_tl(mp, R + c[a] * h, yt[0], yt[1], yt[2], yt[3], p, e2, k[a], Am, fields)
            if st != OK:
                return st
            _apply_tl(Am, Yt, dp, de2, dRs, Kt[a])
        for j in range(5):
            acc = 0.0
            for a in range(ns):
                acc += b[a] * k[a, j]
            for q in range(m):
                dacc = 0.0
                for a in range(ns):
                    dacc += b[a] * Kt[a, j, q]
                Y[j, q] += dh[q] * acc + h * dacc
            y[j] += h * acc
        R = Rn
        for q in range(m):
            dR[q] = dRn[q]
        if not (math.isfinite(y[0]) and math.isfinite(y[2]) and math.isfinite(y[3])):
            return NOT_FINITE
        if y[0] <= 0.0 or y[3] <= 0.0:
            return NOT_FINITE
    for j in range(5):
        out[j] = y[j]
        for q in range(m):
            jac[j, q] = Y[j, q]
    out[MIN_S1] = min_s1
    out[MIN_S2] = min_s2
    out[MIN_S11] = min_s11
    out[MAX_AREAL] = max_areal
    out[MAX_L1] = max_l1
    out[MAX_L2] = max_l2
    if want_ext:
        for j in range(6):
            for q in range(m):
                jac[5 + j, q] = dext[j, q]
    return OK


@njit(cache=True, error_model="numpy")
def _integrate_scheme(mp, kind, s, p, e2, B, n, ngeo, A, b, c, out, prof):
    if b.size == 0:
        return integrate_impl(mp, kind, s, p, e2, B, n, ngeo, out, prof)
    return integrate_tab_impl(mp, kind, s, p, e2, B, n, ngeo, A, b, c, out, prof)


def start_steps(kind, B, n) -> int:
    """:func:`geometric_start_steps` from Python without a compiled call (0 for a bad B)."""
    if kind != PUNCH or not (0.0 < B < 1.0):
        return 0
    return geometric_start_steps.py_func(kind, B, n)


#: the right-hand side and the apex series, public for alternative schemes (benchmarks)
rhs = _rhs
apex_series = _apex_series


def _first_four(derivs3):
    """A four-valued law (W1, W2, W11, W12) from an eight-valued one, for the plain kernels."""

    @njit(error_model="numpy")
    def derivs(l1, l2, mp):
        v = derivs3(l1, l2, mp)
        return v[0], v[1], v[2], v[3]

    return derivs


def law_values(derivs, mp) -> int:
    """Number of values (4 or 8) that a user's compiled law returns."""
    return len(derivs(1.2, 1.1, mp))


def _clone_kernels(four, three, suffix=None):
    """The kernels rebuilt from their code with the law ``four`` (and ``three``) bound.

    ``material_derivs`` (and ``material_derivs3``) are bound in a private namespace,
    so one source serves every material. Without third derivatives (``three`` None)
    only the state kernels are built. With a ``suffix`` the clones get their own
    qualified names and are cached on disk like the module's functions (the built-in
    laws: compiled once per law, not on every start); a user's law is compiled in
    each process.
    """
    namespace = dict(globals())
    namespace["material_derivs"] = four
    namespace["material_derivs3"] = three
    names = ["_rhs", "_apex_series", "integrate_impl", "integrate_tab_impl", "_integrate_scheme",
             "shoot_impl"]
    if three is not None:
        names += ["_rhs_tl", "_apex_series_tl", "tangent_impl", "tangent_tab_impl"]
    for name in names:
        py = globals()[name].py_func
        clone = types.FunctionType(py.__code__, namespace, name, py.__defaults__, py.__closure__)
        if suffix is None:
            namespace[name] = njit(clone, error_model="numpy")
        else:
            clone.__qualname__ = f"{name}__{suffix}"  # its own cache file
            namespace[name] = njit(clone, cache=True, error_model="numpy")
    return {
        "integrate": namespace["integrate_impl"],
        "integrate_tab": namespace["integrate_tab_impl"],
        "shoot": namespace["shoot_impl"],
        "tangent": namespace["tangent_impl"] if three is not None else None,
        "tangent_tab": namespace["tangent_tab_impl"] if three is not None else None,
    }


def _specialise(derivs, mp):
    """The kernels for a user's compiled law.

    A law that returns four values has no third derivatives: its shots take their
    Jacobians by finite differences. A law that returns eight (W1, W2, W11, W12,
    W22, W111, W112, W122) gets the exact Jacobians.
    """
    if law_values(derivs, mp) == 8:
        return _clone_kernels(_first_four(derivs), derivs)
    return _clone_kernels(derivs, None)


#: the built-in laws by code: (four values, eight values, suffix of the cached kernels).
#: One set of kernels per law, not one that dispatches on the law at every evaluation:
#: the dispatch costs a third of an exact shot (measured: 49 -> 32 us, 2 columns).
_LAWS = {
    MK.NEO_HOOKEAN: (MK.neo_hookean_derivs, MK.neo_hookean_derivs3, "neo_hookean"),
    MK.GENT: (MK.gent_derivs, MK.gent_derivs3, "gent"),
    MK.MOONEY_RIVLIN: (MK.mooney_rivlin_derivs, MK.mooney_rivlin_derivs3, "mooney_rivlin"),
    MK.OGDEN: (MK.ogden_derivs, MK.ogden_derivs3, "ogden"),
}
_BUILTIN: dict = {}
_SPECIALISED: dict = {}


def _kernels_for(derivs, mp):
    if derivs is None:
        code = int(mp[0])
        if code not in _BUILTIN:
            four, three, suffix = _LAWS[code]
            _BUILTIN[code] = _clone_kernels(four, three, suffix)
        return _BUILTIN[code]
    if derivs not in _SPECIALISED:
        _SPECIALISED[derivs] = _specialise(derivs, mp)
    return _SPECIALISED[derivs]


def law_kernels(derivs, mp) -> dict:
    """The compiled kernels of a law (None: the built-in law coded in ``mp[0]``), with
    ``"suffix"``: the name under which clones of them are cached on disk, or None for a
    user's law (compiled in each process)."""
    fns = dict(_kernels_for(derivs, mp))
    fns["suffix"] = _LAWS[int(mp[0])][2] if derivs is None else None
    return fns


def has_exact_jacobian(derivs, mp) -> bool:
    """Whether shots of this law (None: the built-in laws) get exact Jacobians."""
    return _kernels_for(derivs, mp)["tangent"] is not None


def _tableau(scheme):
    try:
        return SCHEMES[scheme]
    except KeyError:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}") from None


def integrate(derivs, mp, kind, s, p, e2, B, n, ngeo, out, prof, *, scheme="rk4"):
    """Run :func:`integrate_impl` (or, for ``scheme`` "rk6", :func:`integrate_tab_impl`)
    for the built-in laws (derivs None) or a user's law."""
    fns = _kernels_for(derivs, mp)
    if scheme == "rk4":
        return fns["integrate"](mp, kind, s, p, e2, B, n, ngeo, out, prof)
    A, b, c = _tableau(scheme)
    return fns["integrate_tab"](mp, kind, s, p, e2, B, n, ngeo, A, b, c, out, prof)


def shoot(derivs, mp, kind, x, n, want, central, out, jac, *, exact=False, scheme="rk4"):
    """One shot and its Jacobian ``jac`` (5 x len(want), or N_OUT x len(want) with the extremes).

    With ``exact`` the Jacobian is exact for the discrete map (:func:`tangent_impl`)
    whenever the law has third derivatives (every built-in law; a user's law that
    returns eight values); ``central`` then has no effect. Otherwise (the default,
    as before ``exact`` existed) it comes from forward (or, with ``central``,
    central) differences (:func:`shoot_impl`), and the rows of the extremes, if
    asked for, are NaN. ``scheme`` names the integration
    scheme (see :data:`SCHEMES`).
    """
    fns = _kernels_for(derivs, mp)
    A, b, c = _tableau(scheme)
    if exact and fns["tangent"] is not None and want.size:
        if scheme == "rk4":
            return fns["tangent"](mp, kind, x, n, want, out, jac)
        return fns["tangent_tab"](mp, kind, x, n, want, A, b, c, out, jac)
    if jac.shape[0] > 5:
        jac[5:] = np.nan
    return fns["shoot"](mp, kind, x, n, want, central, out, jac[:5] if jac.shape[0] > 5 else jac,
                        A, b, c)
