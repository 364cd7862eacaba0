r"""Compiled integration of the axisymmetric membrane equations: the one kernel source.

State y = (r, z, theta, l1, V) along the reference radius R, all normalised
(lengths by the undeformed radius A, stresses by mu, pressure by mu H / A):

    r'     = l1 cos(theta)
    z'     = -l1 sin(theta)
    theta' = l1 l2 p / s1 - s2 sin(theta) / (s1 R)
    l1'    = [s2 cos(theta) - s1 - (ds1/dl2) (l1 cos(theta) - l2) - R dS1/dR|_l] / (R ds1/dl1)
    V'     = pi r^2 l1 sin(theta)

with l2 = r / R and s_k = dW/dl_k - e2 (Maxwell terms), e2 the squared nominal
field. How the stresses at a point are obtained is the one difference between
the two membranes:

* elastic: the law alone (dS1/dR|_l = 0);
* with a frozen viscous history: the law plus the branch stresses of the
  modulus-weighted frozen field G_k = sum_i g_i A_ik(R),

      s_k += l_k G_k - l3^2 G_3 / l_k,  ds1/dl1, ds1/dl2 likewise at fixed G,

  with G and dG/dR read from a fixed material grid Rh by cubic Hermite
  interpolation at every node and stage point (:mod:`hcde.membrane.grid`), and
  dS1/dR|_l the branch stress with dG/dR in place of G (the stress is linear in
  G). With G = 0 every added term is an exact 0.0: the history kernel returns
  the elastic kernel's outputs bit for bit.

Schemes (:data:`hcde.membrane.shotgrid.SCHEMES`): explicit Runge-Kutta tableaus on a fixed grid, bound
into the compiled code as constants (the stages unrolled): classic RK4, and
Butcher's sixth-order, seven-stage method (Butcher 1964; 1e-8 in every
converged quantity with 30 steps, 210 evaluations of the right-hand side against
the default RK4's 480). A fixed grid keeps the discrete map smooth in its
parameters, so that its Jacobians are clean and Newton converges quadratically:
exact ones, from the tangent-linear of the scheme (forward-mode differentiation
of the discrete map itself, carried beside the state through every stage), or
finite differences of the map. The grid is graded quadratically from the start
(see :func:`grid_node`); a punch start at a contact radius B smaller than the
first step begins with steps that double from B.

Starts:
    APEX    (kind 0): s = apex stretch l0; symmetric apex at R = 0, started at
                      R0 = 1/n^2 from the series of the solution to O(R^4) (with
                      the branch stresses, and the O(R^2) part of the history
                      fitted through its first two grid points, in the coefficients).
    PUNCH   (kind 1): s = stretch lc of the flat, equi-biaxial contact disc
                      R < B; the free part starts at R = B with theta = 0.
    CONTACT (kind 2, history only): the contact disc integrated from R = 0 (no
                      pressure on it, theta = 0) with the centre stretch s, then
                      the free part from R = B: a history that varies along R
                      makes the disc non-uniform.

Variants, all compiled from the functions below by :func:`clone_kernels`, which
binds their module-level names in a private namespace: the law
(``material_derivs``, ``material_derivs3``), the scheme's tableau
(:func:`hcde.membrane.shotgrid.scheme_constants`), the membrane (``HISTORY``) and the tangent columns
(``TANGENT``). The flags are compile-time constants: numba prunes the branches
they guard, so a variant carries no code of the others. Each variant's entry
points are :func:`_march` (a shot: "integrate"; with TANGENT, "tangent") and
:func:`_shoot_fd` (a shot with its finite-difference Jacobian, "shoot").

Status codes returned by the kernels are listed in :data:`STATUS_MESSAGES`.
"""

from __future__ import annotations

import hashlib
import math
import types
from pathlib import Path

import numpy as np
from numba import njit

from hcde.materials import kernels as MK
from hcde.materials.kernels import builtin_derivs as material_derivs
from hcde.materials.kernels import builtin_derivs3 as material_derivs3
from hcde.membrane import extremes as X
from hcde.membrane import shotgrid
from hcde.membrane.shotgrid import (
    APEX,
    CONTACT,
    PUNCH,  # noqa: F401 (a kind of shot: callers name the kinds K.APEX, K.PUNCH, K.CONTACT)
    disc_steps,
    geometric_start_steps,
    grid_node,
    grid_node_dB,
    node_count,
    scheme_constants,
    start_steps,
    tableau,
)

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


# the names bound in each compiled variant by clone_kernels (these defaults: the built-in
# laws, elastic, no tangent columns, for rhs and apex_series below)
TANGENT = False
#: with TANGENT, also the derivatives of the extremes (a jac of N_OUT rows): a variant of
#: its own, since only a shot asked for them needs them (its code is a third of the
#: tangent's compile time)
EXTREME_DERIVATIVES = False
HISTORY = False
INTEGRATE = None  # the variant's own state kernel, for the finite differences
#: the scheme's tableau (see shotgrid.scheme_constants)
STAGE_C = STAGE_FACTOR = STAGE_A = STAGE_ONE = WEIGHTS = DENOMINATOR = NSTAGES = None
#: every stage after the first adds one earlier stage only (RK4): the general row sum is
#: pruned from the compiled march
SINGLE_TERM_STAGES = False

#: the rows of the state that enter the right-hand side (r, theta, l1): the only ones a
#: stage needs (z and V are integrated, never read)
_STAGE_ROWS = (0, 2, 3)
#: placeholders for the arrays a variant does not use (frozen into the code, never read)
_NO_PROFILE = np.empty((0, 6))
_NO_JAC = np.empty((0, 0))


# --- the grid (hcde.membrane.shotgrid), compiled twins that the kernels inline ----------------

def _inline(fn):
    """The compiled twin of ``fn``, inlined where a kernel calls it."""
    return njit(fn, inline="always", error_model="numpy")


_disc_steps = _inline(disc_steps)
_geometric_start_steps = _inline(geometric_start_steps)
_node_count = _inline(node_count)
_grid_node = _inline(grid_node)
_grid_node_dB = _inline(grid_node_dB)


# --- the stresses of a frozen history ---------------------------------------------------------

@njit(error_model="numpy", inline="always")
def _read(Rh, G, dG, R, lo):
    """Cubic Hermite of the three rows of G (and of their R-derivative) at R.

    ``lo`` is the interval to start the search from; returns it with the six values.
    A read at a grid point (the default grid's nodes and midpoints) takes the
    stored values.
    """
    m = Rh.size
    if lo > m - 2:
        lo = m - 2
    if lo < 0:
        lo = 0
    while lo > 0 and Rh[lo] > R:
        lo -= 1
    while lo < m - 2 and Rh[lo + 1] <= R:
        lo += 1
    hi = lo + 1
    h = Rh[hi] - Rh[lo]
    if abs(R - Rh[lo]) <= 1e-13 * h:
        return lo, G[0, lo], G[1, lo], G[2, lo], dG[0, lo], dG[1, lo], dG[2, lo]
    if abs(R - Rh[hi]) <= 1e-13 * h:
        return lo, G[0, hi], G[1, hi], G[2, hi], dG[0, hi], dG[1, hi], dG[2, hi]
    s = (R - Rh[lo]) / h
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = (s3 - 2 * s2 + s) * h
    h01 = -2 * s3 + 3 * s2
    h11 = (s3 - s2) * h
    d00 = (6 * s2 - 6 * s) / h
    d10 = 3 * s2 - 4 * s + 1
    d01 = -d00
    d11 = 3 * s2 - 2 * s
    v0 = h00 * G[0, lo] + h10 * dG[0, lo] + h01 * G[0, hi] + h11 * dG[0, hi]
    v1 = h00 * G[1, lo] + h10 * dG[1, lo] + h01 * G[1, hi] + h11 * dG[1, hi]
    v2 = h00 * G[2, lo] + h10 * dG[2, lo] + h01 * G[2, hi] + h11 * dG[2, hi]
    e0 = d00 * G[0, lo] + d10 * dG[0, lo] + d01 * G[0, hi] + d11 * dG[0, hi]
    e1 = d00 * G[1, lo] + d10 * dG[1, lo] + d01 * G[1, hi] + d11 * dG[1, hi]
    e2 = d00 * G[2, lo] + d10 * dG[2, lo] + d01 * G[2, hi] + d11 * dG[2, hi]
    return lo, v0, v1, v2, e0, e1, e2


@njit(error_model="numpy", inline="always")
def _branch(l1, l2, A1, A2, A3):
    """Branch terms (s1, s2, ds1/dl1, ds1/dl2) / mu of the modulus-weighted field
    (A1, A2, A3) = sum_i g_i A_i (the stress is linear in A)."""
    i1 = 1.0 / l1
    i2 = 1.0 / l2
    q = A3 * i1 * i1 * i2 * i2
    return l1 * A1 - q * i1, l2 * A2 - q * i2, A1 + 3.0 * q * i1 * i1, 2.0 * q * i1 * i2


@njit(error_model="numpy", inline="always")
def _hermite_step(Rq, R0, y0, f0, R1, y1, f1, j):
    """Cubic Hermite of component j on the step [R0, R1] at Rq."""
    h = R1 - R0
    s = (Rq - R0) / h
    s2 = s * s
    s3 = s2 * s
    return ((2 * s3 - 3 * s2 + 1) * y0[j] + (s3 - 2 * s2 + s) * h * f0[j]
            + (-2 * s3 + 3 * s2) * y1[j] + (s3 - s2) * h * f1[j])


# --- the right-hand side, the apex series, the march ------------------------------------------

#: columns of the partial-derivative matrix of the right-hand side (see _rhs)
_DR, _DTH, _DL1, _DP, _DE2, _DRR = 0, 1, 2, 3, 4, 5


@njit(error_model="numpy")
def _rhs(mp, R, r, th, l1, p, e2, k, a, fields, A, hist, lo):
    """The right-hand side dy = k[a] at (R, r, theta, l1); returns (status, search interval).

    ``fields`` receives (s1, s2, s11, l2) for the extremes; with TANGENT also
    (s12, s22, ds11/dl1, ds11/dl2), and A[i, :] = d dy[i] / d(r, theta, l1, p, e2, R)
    (z and V do not enter the right-hand side; the entries that are zero whatever
    the state are neither written nor read, see :func:`_apply_tl`). ``hist`` is
    (Rh, G, dG, lq) with HISTORY, else empty; ``lo`` the grid interval of the last read.
    """
    # reciprocals in place of divisions: the chain of stages is latency-bound
    i_R = 1.0 / R
    l2 = r * i_R
    if TANGENT:
        w1, w2, w11, w12, w22, w111, w112, w122 = material_derivs3(l1, l2, mp)
    else:
        w1, w2, w11, w12 = material_derivs(l1, l2, mp)
    s1 = w1 - e2 * l1 * l2 * l2
    s2 = w2 - e2 * l1 * l1 * l2
    s11 = w11 - e2 * l2 * l2
    s12 = w12 - 2.0 * e2 * l1 * l2
    if HISTORY:
        Rh, G, dG, _ = hist
        dS1 = 0.0
        if G.shape[1] > 1:
            lo, a1, a2, a3, d1, d2, d3 = _read(Rh, G, dG, R, lo)
            b1, b2, b11, b12 = _branch(l1, l2, a1, a2, a3)
            s1 += b1
            s2 += b2
            s11 += b11
            s12 += b12
            dS1 = l1 * d1 - (d3 / (l1 * l1 * l2 * l2)) / l1
    fields[0] = s1
    fields[1] = s2
    fields[2] = s11
    fields[3] = l2
    if TANGENT:
        s22 = w22 - e2 * l1 * l1
        s111 = w111  # d s11 / d l1
        s112 = w112 - 2.0 * e2 * l2  # d s11 / d l2 = d s12 / d l1
        s122 = w122 - 2.0 * e2 * l1  # d s12 / d l2
        fields[4] = s12
        fields[5] = s22
        fields[6] = s111
        fields[7] = s112
    if not (math.isfinite(w1) and math.isfinite(w11) and math.isfinite(w12)):
        return STRETCH_LIMIT, lo
    if s11 <= 0.0:
        return MATERIAL_INSTABILITY, lo
    if s1 <= 0.0:
        return LOSS_OF_TENSION, lo
    i_s1 = 1.0 / s1
    i_s11 = 1.0 / s11
    c = math.cos(th)
    sn = math.sin(th)
    k[a, 0] = l1 * c
    k[a, 1] = -l1 * sn
    k[a, 2] = (l1 * l2 * p - s2 * sn * i_R) * i_s1
    if HISTORY:
        k[a, 3] = (s2 * c - s1 - s12 * (l1 * c - l2) - R * dS1) * (i_R * i_s11)
    else:
        k[a, 3] = (s2 * c - s1 - s12 * (l1 * c - l2)) * (i_R * i_s11)
    k[a, 4] = math.pi * r * r * l1 * sn
    if TANGENT:
        pr = math.pi * r
        A[0, _DTH] = -l1 * sn
        A[0, _DL1] = c
        A[1, _DTH] = -l1 * c
        A[1, _DL1] = -sn
        A[4, _DR] = 2.0 * pr * l1 * sn
        A[4, _DTH] = pr * r * l1 * c
        A[4, _DL1] = pr * r * sn
        # theta' = t(l1, l2, theta, p, e2, R): l2 = r/R is first taken as independent, then
        # chained: d/dr = (1/R) d/dl2, and d/dR gains -(l2/R) d/dl2
        t = k[a, 2]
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
        u = k[a, 3]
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
    return OK, lo


@njit(error_model="numpy", inline="always")
def _apply_tl(A, Y, dp, de2, dR, Kt, stage):
    """Kt[stage, :, c] = A (dr, dtheta, dl1, dp, de2, dR) for each tangent column c.

    Only the entries of A that can be nonzero enter (z and V enter no right-hand side,
    r' and z' depend on theta and l1 alone, V' on r, theta, l1, l1' not on p): 18
    products in place of 30, in the same order, so the sums have the same values (a
    structurally zero derivative may come out as -0.0 where the dropped +0 terms made it 0.0).
    (Measured: the matrix, applied here, is faster than the same products written out in
    the right-hand side.)
    """
    for c in range(Y.shape[1]):
        a = Y[0, c]
        b = Y[2, c]
        d = Y[3, c]
        Kt[stage, 0, c] = A[0, 1] * b + A[0, 2] * d
        Kt[stage, 1, c] = A[1, 1] * b + A[1, 2] * d
        Kt[stage, 2, c] = (A[2, 0] * a + A[2, 1] * b + A[2, 2] * d + A[2, 3] * dp[c]
                    + A[2, 4] * de2[c] + A[2, 5] * dR[c])
        Kt[stage, 3, c] = (A[3, 0] * a + A[3, 1] * b + A[3, 2] * d + A[3, 4] * de2[c]
                    + A[3, 5] * dR[c])
        Kt[stage, 4, c] = A[4, 0] * a + A[4, 1] * b + A[4, 2] * d


@njit(error_model="numpy")
def _apex_series(mp, R, l0, p, e2, y, D, hist):
    """The solution near the apex to O(R^4) in l1, r, z and O(R^5) in theta, into y.

    With TANGENT, D[i, :] = d y[i] / d(l0, p, e2), term by term. With HISTORY the
    branch stresses of the field at the apex enter s0, alpha, beta, and those of its
    O(R^2) part (G = G0 + G2 R^2 through the first two grid points), m_k, the R^2
    coefficients: a (8 alpha / 3) gains m2 - 3 m1, and sig_k gains m_k. At the apex
    G_1 = G_2 by symmetry; their mean is taken.
    """
    if TANGENT:
        w1, _, w11, w12, _, w111, w112, w122 = material_derivs3(l0, l0, mp)
    else:
        w1, _, w11, w12 = material_derivs(l0, l0, mp)
    s0 = w1 - e2 * l0**3
    alpha = w11 - e2 * l0 * l0
    beta = w12 - 2.0 * e2 * l0 * l0
    if HISTORY:
        Rh, G, _, _ = hist
        m1 = 0.0
        m2 = 0.0
        if G.shape[1] > 1:
            r0 = Rh[0] * Rh[0]
            d = Rh[1] * Rh[1] - r0
            A2_1 = (G[0, 1] - G[0, 0]) / d
            A2_2 = (G[1, 1] - G[1, 0]) / d
            A2_3 = (G[2, 1] - G[2, 0]) / d
            A0_12 = 0.5 * ((G[0, 0] - A2_1 * r0) + (G[1, 0] - A2_2 * r0))
            A0_3 = G[2, 0] - A2_3 * r0
            b1, _, b11, b12 = _branch(l0, l0, A0_12, A0_12, A0_3)
            s0 += b1
            alpha += b11
            beta += b12
            m1, m2, _, _ = _branch(l0, l0, A2_1, A2_2, A2_3)
    if not (math.isfinite(s0) and math.isfinite(alpha)):
        return STRETCH_LIMIT
    if alpha <= 0.0:
        return MATERIAL_INSTABILITY
    if s0 <= 0.0:
        return LOSS_OF_TENSION
    k = l0 * l0 * p / (2.0 * s0)
    g = (3.0 * beta - alpha) * l0 * k * k / 6.0 - s0 * k * k / 2.0
    if HISTORY:
        g = g + (m2 - 3.0 * m1)
    a = 3.0 / (8.0 * alpha) * g
    b = a / 3.0 - l0 * k * k / 6.0
    sig1 = alpha * a + beta * b
    sig2 = beta * a + alpha * b
    if HISTORY:
        sig1 = sig1 + m1
        sig2 = sig2 + m2
    ssum = sig1 + sig2
    c = (2.0 * k * (a + b) / l0 + k**3 / 6.0 - k * ssum / s0) / 4.0
    R2 = R * R
    y[0] = l0 * R + b * R2 * R
    y[1] = -(l0 * k * R2 / 2.0 + (a * k + l0 * (c - k**3 / 6.0)) * R2 * R2 / 4.0)
    y[2] = k * R + c * R2 * R
    y[3] = l0 + a * R2
    y[4] = math.pi * l0**3 * k * R2 * R2 / 4.0
    if TANGENT:
        # the derivatives in each direction j = l0, p, e2; along l1 = l2 = l0 the total
        # derivative of W_a is W_a1 + W_a2
        for j in range(3):
            dl0 = 1.0 if j == 0 else 0.0
            ds0 = w11 + w12 - 3.0 * e2 * l0 * l0 if j == 0 else (-(l0**3) if j == 2 else 0.0)
            dalpha = w111 + w112 - 2.0 * e2 * l0 if j == 0 else (-l0 * l0 if j == 2 else 0.0)
            dbeta = w112 + w122 - 4.0 * e2 * l0 if j == 0 else (-2.0 * l0 * l0 if j == 2 else 0.0)
            dk0 = l0 * p / s0 if j == 0 else (l0 * l0 / (2.0 * s0) if j == 1 else 0.0)
            dk = dk0 - (k / s0) * ds0
            dg = ((3.0 * dbeta - dalpha) * l0 * k * k / 6.0
                  + (3.0 * beta - alpha) * (dl0 * k * k + 2.0 * l0 * k * dk) / 6.0
                  - ds0 * k * k / 2.0 - s0 * k * dk)
            da = 3.0 / (8.0 * alpha) * dg - (a / alpha) * dalpha
            db = da / 3.0 - (dl0 * k * k + 2.0 * l0 * k * dk) / 6.0
            dsig = (dalpha + dbeta) * (a + b) + (alpha + beta) * (da + db)  # d(sig1 + sig2)
            dc = (2.0 * dk * (a + b) / l0 + 2.0 * k * (da + db) / l0
                  - 2.0 * k * (a + b) / (l0 * l0) * dl0 + 0.5 * k * k * dk - dk * ssum / s0
                  - k * dsig / s0 + k * ssum / (s0 * s0) * ds0) / 4.0
            D[0, j] = dl0 * R + db * R2 * R
            D[1, j] = -(R2 / 2.0 * (dl0 * k + l0 * dk)
                        + R2 * R2 / 4.0 * (da * k + a * dk + dl0 * (c - k**3 / 6.0)
                                           + l0 * (dc - 0.5 * k * k * dk)))
            D[2, j] = dk * R + dc * R2 * R
            D[3, j] = dl0 + da * R2
            D[4, j] = math.pi * R2 * R2 / 4.0 * (3.0 * l0 * l0 * k * dl0 + l0**3 * dk)
    return OK


@njit(error_model="numpy")
def _march(mp, kind, s, p, e2, B, n, ngeo, out, prof, want=None, jac=None, hist=None):
    """Integrate from the start to R = 1; fill ``out``; return a status.

    ``out`` receives the state at R = 1 and the extremes (N_OUT values; a history
    shot's ``out`` of N_OUT + 1 also the deformed contact radius b = r(B)), NaN on
    failure; an extreme inside the grid is the least value of the piecewise cubic through
    the nodes (continuous in the grid: :mod:`hcde.membrane.extremes`), at an end of
    the grid that node's value; ``prof`` is empty or of shape (node_count, 6) and receives (R, r, z,
    theta, l1, V) at every node. With TANGENT, column c of ``jac`` receives
    d out / d (s, p, e2, B)[want[c]]: rows 0..4 for the state at R = 1, rows 5.. (if
    ``jac`` has N_OUT rows) for the extremes (their exact derivatives); the
    grid topology ``ngeo`` is frozen. With HISTORY, ``hist`` = (Rh, G, dG, lq): the
    history grid, the modulus-weighted frozen field and its R-derivative there ((3, m),
    or (3, 0): no branches), and lq (empty, or (2, m)) that receives the stretches
    (l1, l2) at the grid points, from the cubic Hermite of r and l1 on each step.
    """
    ns = NSTAGES
    for j in range(out.size):
        out[j] = np.nan
    if not (s > 0.0 and math.isfinite(p) and math.isfinite(e2)):
        return BAD_START
    if kind != APEX and not (0.0 < B < 1.0):
        return BAD_START
    y = np.empty(5)
    yt = np.empty(5)
    k = np.empty((ns, 5))
    fields = np.empty(8 if TANGENT else 4)
    if TANGENT:
        m = want.size
        seeds = np.zeros((4, m))  # d(s, p, e2, B) of each column
        for c in range(m):
            w = want[c]
            seeds[0 if w == 0 else (1 if w == 1 else (2 if w == 2 else 3)), c] = 1.0
        ds = seeds[0]
        dp = seeds[1]
        de2 = seeds[2]
        dB = seeds[3]
        cols = np.empty((4, m))  # dR/dx at the node, the stage, the next node; dh
        dR = cols[0]
        dRs = cols[1]
        dRn = cols[2]
        dh = cols[3]
        Y = np.zeros((5, m))
        Yt = np.empty((5, m))
        Kt = np.empty((ns, 5, m))
        Am = np.empty((5, 6))
        D = np.empty((5, 3))
        want_ext = jac.shape[0] >= N_OUT
        if EXTREME_DERIVATIVES and want_ext:
            df = np.zeros((X.N_EXTREMES, m))  # this node's values' derivatives
            dxs = np.zeros((X.N_EXTREMES, X.N_DTRACK, m))
    else:
        Am = _NO_JAC
        D = _NO_JAC
    lo = 0
    first_stage = np.int64(0)  # not a literal 0: one specialisation of _rhs for all stages
    R = _grid_node(kind, B, n, ngeo, 0)
    if TANGENT:
        gB = _grid_node_dB(kind, B, n, ngeo, 0)
        for c in range(m):
            dR[c] = gB * dB[c]
    if kind == APEX or (HISTORY and kind == CONTACT):
        st = _apex_series(mp, R, s, p if kind == APEX else 0.0, e2, y, D, hist)
        if st != OK:
            return st
        if TANGENT:
            for i in range(5):
                for c in range(m):
                    Y[i, c] = D[i, 0] * ds[c] + D[i, 1] * dp[c] + D[i, 2] * de2[c]
    else:
        y[0] = s * B
        y[1] = 0.0
        y[2] = 0.0
        y[3] = s
        y[4] = 0.0
        if TANGENT:
            for c in range(m):
                Y[0, c] = B * ds[c] + s * dB[c]
                Y[3, c] = ds[c]
    if HISTORY:
        Rh, G, dG, lq = hist
        # the disc of a CONTACT start: no pressure on it (the punch carries it), theta = 0
        n_disc = _disc_steps(n) - 1 if kind == CONTACT else -1
        b_edge = s * B
        want_l = lq.shape[0] > 0
        yp = np.empty(5)
        kp = np.empty(5)
        iq = 0
        mq = Rh.size
        Rp = R
    # the extremes along the grid, continuous in it (hcde.membrane.extremes)
    xs = np.empty((X.N_EXTREMES, X.N_TRACK))
    fl = np.empty((X.N_EXTREMES, X.N_FLAGS), np.bool_)
    fv = np.empty(X.N_EXTREMES)
    X.start(xs, fl)
    store = prof.shape[0] > 0
    last = _node_count(kind, n, ngeo) - 1
    for i in range(last + 1):
        pn = p
        if HISTORY:
            if i < n_disc:
                pn = 0.0
            if i == n_disc:
                b_edge = y[0]
        st, lo = _rhs(mp, R, y[0], y[2], y[3], pn, e2, k, first_stage, fields, Am, hist, lo)
        # fields at the node, for the extremes (the last node is evaluated too)
        X.node_values(fields, y[3], fv)
        X.track(xs, fl, fv, R)
        if TANGENT:
            if EXTREME_DERIVATIVES and want_ext:
                X.node_derivatives(fields, y[3], e2, R, Y, dR, de2, df)
                X.track_derivatives(fl, df, dR, dxs)
        if store:
            prof[i, 0] = R
            for j in range(5):
                prof[i, j + 1] = y[j]
        if st != OK:
            return st
        if HISTORY:
            if want_l:
                # history points up to this node: the start value before the first node,
                # else the cubic Hermite of r and l1 on the step just taken
                while iq < mq and (Rh[iq] <= R * (1.0 + 1e-13) or (i == last and iq < mq)):
                    Rq = Rh[iq]
                    if i == 0 or Rq <= Rp:
                        lq[0, iq] = y[3]
                        lq[1, iq] = y[0] / R
                    else:
                        rq = _hermite_step(Rq, Rp, yp, kp, R, y, k[0], 0)
                        lq[0, iq] = _hermite_step(Rq, Rp, yp, kp, R, y, k[0], 3)
                        lq[1, iq] = rq / Rq
                    iq += 1
                Rp = R
                for j in range(5):
                    yp[j] = y[j]
                    kp[j] = k[0, j]
        if i == last:
            break
        Rn = _grid_node(kind, B, n, ngeo, i + 1)
        h = Rn - R
        if TANGENT:
            gB = _grid_node_dB(kind, B, n, ngeo, i + 1)
            for c in range(m):
                dRn[c] = gB * dB[c]
                dh[c] = dRn[c] - dR[c]
            _apply_tl(Am, Y, dp, de2, dR, Kt, 0)
        # the stages, unrolled: a row is (c, factor, a_0 .. a_{a-1}) for stage a
        # the stages. A row's sum skips the tableau's zeros and starts from its first term
        # (not 0.0 + it), in the order of the tableau; it runs over the whole row (a fixed
        # count: unrolled), or is the one term of a row that has one (classic RK4's rows:
        # no loop in the tangent's columns)
        for a in range(1, ns):
            if st == OK:
                fa = STAGE_FACTOR[a]
                fh = fa * h
                one = STAGE_ONE[a]
                for j in _STAGE_ROWS:
                    if SINGLE_TERM_STAGES:
                        acc = STAGE_A[a, one] * k[one, j]
                    elif one >= 0:
                        acc = STAGE_A[a, one] * k[one, j]
                    else:
                        acc = 0.0
                        first = True
                        for q in range(ns):
                            w = STAGE_A[a, q]
                            if w != 0.0:
                                if first:
                                    acc = w * k[q, j]
                                    first = False
                                else:
                                    acc += w * k[q, j]
                    yt[j] = y[j] + fh * acc
                    if TANGENT:
                        # the derivative of y + (factor h) acc, column by column
                        for c in range(m):
                            if SINGLE_TERM_STAGES:
                                dacc = STAGE_A[a, one] * Kt[one, j, c]
                            elif one >= 0:
                                dacc = STAGE_A[a, one] * Kt[one, j, c]
                            else:
                                dacc = 0.0
                                first = True
                                for q in range(ns):
                                    w = STAGE_A[a, q]
                                    if w != 0.0:
                                        if first:
                                            dacc = w * Kt[q, j, c]
                                            first = False
                                        else:
                                            dacc += w * Kt[q, j, c]
                            if fa == 1.0:
                                Yt[j, c] = Y[j, c] + dh[c] * acc + h * dacc
                            else:
                                Yt[j, c] = Y[j, c] + fa * (dh[c] * acc + h * dacc)
                Rs = Rn if STAGE_C[a] == 1.0 else R + STAGE_C[a] * h
                st, lo = _rhs(mp, Rs, yt[0], yt[2], yt[3], pn, e2, k, a, fields, Am, hist, lo)
                if TANGENT:
                    if st == OK:
                        if STAGE_C[a] == 1.0:
                            for c in range(m):
                                dRs[c] = dRn[c]
                        else:
                            for c in range(m):
                                dRs[c] = dR[c] + STAGE_C[a] * dh[c]
                        _apply_tl(Am, Yt, dp, de2, dRs, Kt, a)
        if st != OK:
            return st
        for j in range(5):
            incr = 0.0
            first = True
            for a in range(ns):
                w = WEIGHTS[a]
                if w != 0.0:
                    if first:
                        incr = w * k[a, j]
                        first = False
                    else:
                        incr += w * k[a, j]
            if TANGENT:
                for c in range(m):
                    dincr = 0.0
                    first = True
                    for a in range(ns):
                        w = WEIGHTS[a]
                        if w != 0.0:
                            if first:
                                dincr = w * Kt[a, j, c]
                                first = False
                            else:
                                dincr += w * Kt[a, j, c]
                    Y[j, c] += (dh[c] * incr + h * dincr) / DENOMINATOR
            y[j] += h * incr / DENOMINATOR
        R = Rn
        if TANGENT:
            for c in range(m):
                dR[c] = dRn[c]
        if not (math.isfinite(y[0]) and math.isfinite(y[2]) and math.isfinite(y[3])):
            return NOT_FINITE
        if y[0] <= 0.0 or y[3] <= 0.0:
            return NOT_FINITE
    for j in range(5):
        out[j] = y[j]
    for e in range(X.N_EXTREMES):
        out[MIN_S1 + e] = X.value(xs, e)
    if TANGENT:
        for j in range(5):
            for c in range(m):
                jac[j, c] = Y[j, c]
        if EXTREME_DERIVATIVES and want_ext:
            for e in range(X.N_EXTREMES):
                X.derivative(xs, dxs, e, jac, MIN_S1 + e)
        elif want_ext:  # a variant without them: no number that looks like one
            for e in range(X.N_EXTREMES):
                for c in range(m):
                    jac[MIN_S1 + e, c] = np.nan
    if HISTORY:
        if out.size > N_OUT:
            out[N_OUT] = b_edge if kind != APEX else 0.0
    return OK


# --- the entry points --------------------------------------------------------------------------
#
# A variant's entry points are _march (its state kernel: "integrate"; with TANGENT, "tangent")
# and _shoot_fd (finite differences, "shoot"), each compiled as it is: a wrapper would be
# compiled (and optimised) once more around the whole march.

@njit(error_model="numpy")
def _shoot_fd(mp, kind, x, n, want, central, out, jac, hist=None):
    """One shot at x = (s, p, e2, B) and its finite-difference Jacobian, by INTEGRATE.

    ``want`` lists the parameter indices (0..3) to differentiate; column j of
    ``jac`` (5 x len(want)) holds d(r, z, theta, l1, V)(R = 1) / d x[want[j]].
    The grid topology (number of doubling steps) is frozen at the base point
    so that the map stays smooth in B.
    """
    if kind != APEX and not (0.0 < x[3] < 1.0):
        for j in range(out.size):
            out[j] = np.nan
        return BAD_START
    ngeo = _geometric_start_steps(kind, x[3], n)
    empty = np.empty((0, 6))  # the profile argument of a shot from Python: one specialisation
    # the history after the tangent's two arguments, as from Python
    # (:func:`hcde.membrane.history_kernel.integrate_history_impl`): one specialisation
    extra = (None, None, hist) if HISTORY else ()
    st = INTEGRATE(mp, kind, x[0], x[1], x[2], x[3], n, ngeo, out, empty, *extra)
    if st != OK:
        return st
    tmp = np.empty(out.size)
    tmp2 = np.empty(out.size)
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
        st = INTEGRATE(mp, kind, xp[0], xp[1], xp[2], xp[3], n, ngeo, tmp, empty, *extra)
        if st != OK:
            return st
        if central:
            xp[w] = x[w] - d
            st = INTEGRATE(mp, kind, xp[0], xp[1], xp[2], xp[3], n, ngeo, tmp2, empty, *extra)
            if st != OK:
                return st
            for q in range(5):
                jac[q, j] = (tmp[q] - tmp2[q]) / (2.0 * d)
        else:
            for q in range(5):
                jac[q, j] = (tmp[q] - out[q]) / d
    return OK


@njit(cache=True, error_model="numpy")
def rhs(mp, R, r, z, th, l1, p, e2, dy, fields):
    """The right-hand side of the built-in laws at a point, for alternative schemes
    (benchmarks): dy, and (s1, s2, s11, l2) into ``fields``; returns a status."""
    k = np.empty((1, 5))
    st = _rhs(mp, R, r, th, l1, p, e2, k, 0, fields, _NO_JAC, None, 0)[0]
    for j in range(5):
        dy[j] = k[0, j]
    return st


@njit(cache=True, error_model="numpy")
def apex_series(mp, R, l0, p, e2, y):
    """The apex series of the built-in laws at R into y; returns a status."""
    return _apex_series(mp, R, l0, p, e2, y, _NO_JAC, None)


# --- one compiled copy per variant ------------------------------------------------------------

#: the functions that read the bound names, cloned into each variant
_BOUND = ("_rhs", "_apex_series", "_march", "_shoot_fd")
_PY = {name: globals()[name].py_func for name in _BOUND}


def source_stamp(*files: str) -> str:
    """A digest of the kernels' source and of ``files``, for the cached clones' names:
    numba checks only a cached function's own file, and a clone embeds the laws."""
    digest = hashlib.sha1(Path(__file__).read_bytes() + Path(MK.__file__).read_bytes()
                          + Path(shotgrid.__file__).read_bytes() + Path(X.__file__).read_bytes())
    for name in files:
        digest.update(Path(name).read_bytes())
    return digest.hexdigest()[:12]


_STAMP: list = []


def _stamp() -> str:
    if not _STAMP:
        _STAMP.append(source_stamp())
    return _STAMP[0]


def clone_kernels(*, four, three=None, scheme="rk4", tangent=False, history=False,
                  extremes=False, suffix=None) -> dict:
    """The entry points of one variant: the law ``four`` (W1, W2, W11, W12) (and ``three``,
    its eight values, for the tangent), the scheme's name, and the flags.

    The names that the kernels read are bound in a private namespace, so one source
    serves every variant. Returns {"integrate" or "tangent": the march, "shoot": its
    finite differences (None with the tangent)}; nothing is compiled before its first
    call. With a ``suffix`` the entry points get their own qualified names (with the
    source's stamp) and are cached on disk like the module's functions (the built-in
    laws: compiled once, not on every start); a user's law is compiled in each process.
    """
    if tangent and history:
        raise ValueError("the history kernel has no tangent-linear")
    namespace = dict(globals())
    namespace.update(scheme_constants(scheme))
    namespace.update(material_derivs=four, material_derivs3=three, TANGENT=tangent,
                     HISTORY=history, EXTREME_DERIVATIVES=tangent and extremes)

    def compiled(name, role=None):
        py = _PY[name]
        fn = types.FunctionType(py.__code__, namespace, name, py.__defaults__, py.__closure__)
        if suffix is not None:
            # every variant's helpers under their own names too: a cached entry point links
            # its helpers by name, and two laws' "_rhs" would resolve to the first compiled
            fn.__qualname__ = f"{name}__{suffix}__{_stamp()}"
        if role is None or suffix is None:
            return njit(fn, error_model="numpy")
        fn.__qualname__ = f"{role}__{suffix}__{_stamp()}"  # its own cache file
        return njit(fn, cache=True, error_model="numpy")

    # compiled into the entry points (linked there), not called from Python
    namespace["_rhs"] = compiled("_rhs")
    namespace["_apex_series"] = compiled("_apex_series")
    march = compiled("_march", ("tangent_extremes" if extremes else "tangent") if tangent
                     else "integrate")
    if tangent:
        return {"tangent": march, "shoot": None}
    namespace["INTEGRATE"] = march
    return {"integrate": march, "shoot": compiled("_shoot_fd", "shoot")}


def _law_set(four, three, scheme, suffix):
    """The kernels of a law and a scheme: state, finite differences, and the tangent
    (None without third derivatives)."""
    tag = None if suffix is None else f"{suffix}_{scheme}"
    fns = clone_kernels(four=four, scheme=scheme, suffix=tag)
    fns["tangent"] = fns["tangent_extremes"] = None
    if three is not None:
        fns["tangent"] = clone_kernels(four=four, three=three, scheme=scheme, tangent=True,
                                       suffix=tag)["tangent"]
        # the extremes' derivatives too, compiled on the first shot that asks for them
        fns["tangent_extremes"] = clone_kernels(
            four=four, three=three, scheme=scheme, tangent=True, extremes=True,
            suffix=None if tag is None else f"{tag}_ext")["tangent"]
    return fns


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


#: One set of kernels per built-in law (:data:`hcde.materials.kernels.LAWS`: the four
#: values, the eight, the name under which they are cached), not one that dispatches on
#: the law at every evaluation: the dispatch costs a third of an exact shot (measured:
#: 49 -> 32 us, 2 columns).
_KERNELS: dict = {}


def kernels(derivs, mp, scheme: str = "rk4") -> dict:
    """The compiled kernels of a law (None: the built-in law coded in ``mp[0]``) and a scheme.

    Returns
    -------
    dict
        ``integrate`` (mp, kind, s, p, e2, B, n, ngeo, out, prof), ``tangent``
        (mp, kind, s, p, e2, B, n, ngeo, out, prof, want, jac), None for a law without
        third derivatives (see :func:`_march`; a ``jac`` of N_OUT rows gets NaN
        derivatives of the extremes), ``tangent_extremes`` (the same, with the
        extremes' derivatives in those rows), ``shoot`` (mp, kind, x, n, want,
        central, out, jac) by finite differences (:func:`_shoot_fd`),
        and ``suffix``: the name under which clones of them are cached on disk, or
        None for a user's law (compiled in each process). Nothing is compiled before
        its first call.
    """
    tableau(scheme)
    key = (int(mp[0]) if derivs is None else derivs, scheme)
    fns = _KERNELS.get(key)
    if fns is None:
        if derivs is None:
            four, three, suffix = MK.LAWS[key[0]]
        else:
            suffix = None
            if law_values(derivs, mp) == 8:  # third derivatives: exact Jacobians
                four, three = _first_four(derivs), derivs
            else:
                four, three = derivs, None
        fns = _KERNELS[key] = {**_law_set(four, three, scheme, suffix), "suffix": suffix}
    return fns


def law_kernels(derivs, mp) -> dict:
    """The compiled RK4 kernels of a law (see :func:`kernels`)."""
    return dict(kernels(derivs, mp))


def has_exact_jacobian(derivs, mp) -> bool:
    """Whether shots of this law (None: the built-in laws) get exact Jacobians."""
    return kernels(derivs, mp)["tangent"] is not None


def integrate(derivs, mp, kind, s, p, e2, B, n, ngeo, out, prof, *, scheme="rk4"):
    """Run the state kernel of the scheme for the built-in laws (derivs None) or a
    user's law; see :func:`_march`."""
    return kernels(derivs, mp, scheme)["integrate"](mp, kind, s, p, e2, B, n, ngeo, out, prof)


def shoot(derivs, mp, kind, x, n, want, central, out, jac, *, exact=False, scheme="rk4"):
    """One shot and its Jacobian ``jac`` (5 x len(want), or N_OUT x len(want) with the extremes).

    With ``exact`` the Jacobian is exact for the discrete map (:func:`_march` with TANGENT)
    whenever the law has third derivatives (every built-in law; a user's law that
    returns eight values); ``central`` then has no effect. Otherwise (the default,
    as before ``exact`` existed) it comes from forward (or, with ``central``,
    central) differences (:func:`_shoot_fd`), and the rows of the extremes, if
    asked for, are NaN. ``scheme`` names the integration
    scheme (see :data:`hcde.membrane.shotgrid.SCHEMES`).
    """
    fns = kernels(derivs, mp, scheme)
    if exact and fns["tangent"] is not None and want.size:
        tangent = fns["tangent_extremes"] if jac.shape[0] >= N_OUT else fns["tangent"]
        ngeo = start_steps(kind, x[3], n)
        return tangent(mp, kind, x[0], x[1], x[2], x[3], n, ngeo, out, _NO_PROFILE, want, jac)
    if jac.shape[0] > 5:
        jac[5:] = np.nan
    return fns["shoot"](mp, kind, x, n, want, central, out, jac[:5] if jac.shape[0] > 5 else jac)


_HISTORY: dict = {}


def history_kernels() -> dict:
    """The history membrane's kernels (RK4, the built-in laws dispatched on ``mp[0]``):
    ``integrate`` (mp, kind, s, p, e2, B, n, ngeo, out, prof, None, None, (Rh, G, dG, lq))
    and ``shoot`` (mp, kind, x, n, want, central, out, jac, (Rh, G, dG, lq)); see
    :func:`_march` and :func:`_shoot_fd`."""
    if not _HISTORY:
        _HISTORY.update(clone_kernels(four=MK.builtin_derivs, history=True, suffix="history"))
    return _HISTORY
