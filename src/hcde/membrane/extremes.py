r"""The extremes of a shot along its grid, continuous in the grid: compiled helpers that
the kernels (:mod:`hcde.membrane.kernel`) inline.

A shot reports six extremes along the membrane: the least s1, s2 and ds1/dl1 and the
largest areal stretch, l1 and l2. Taken at the grid's nodes, an extreme jumps by O(h^2)
whenever the node where it lies changes, and it lies above the field's true least value
by as much: the continuation could not locate a named end (s1 falling to its margin,
ds1/dl1 to its margin) where the condition holds, and the kernel's own checks at the
stage points met the condition first.

Here an extreme inside the grid is the vertex of the parabola through its node and the
two nodes beside it (each extreme is kept as a least value: the largest stretches
negated). With f_b the least node value between f_a and f_c at R_a < R_b < R_c,

    d1 = (f_b - f_a) / (R_b - R_a),  d2 = (f_c - f_b) / (R_c - R_b),
    c2 = (d2 - d1) / (R_c - R_a) > 0,  m = d1 + c2 (R_b - R_a)   (the slope at R_b),
    extreme = f_b - m^2 / (4 c2),

a smooth function of the shot's unknowns while the extreme node stays, and within
O(h^3) of the field's least value where it changes (the parabola is the field's to
second order). An extreme at the first or last node (the start, the clamp) is that
node's value: an end of the grid is an end of the field, and its value is smooth.

Layout of the tracker ``xs`` (6, 8): R_a, f_a, R_b, f_b, R_c, f_c, the least value so
far, the previous node's value; ``fl`` (6, 2): the node after the extreme is awaited,
this node set the extreme (for the tangent's copy of the derivatives).
"""

from __future__ import annotations

import math

from numba import njit

#: the six extremes, in the order of the kernel's outputs MIN_S1 .. MAX_L2 (the last three
#: largest values, kept negated)
N_EXTREMES = 6


@njit(error_model="numpy", inline="always")
def start(xs, fl):
    """An empty tracker."""
    for e in range(N_EXTREMES):
        xs[e, 6] = math.inf
        xs[e, 0] = math.nan
        fl[e, 0] = False
        fl[e, 1] = False


@njit(error_model="numpy", inline="always")
def node_values(fields, l1, f):
    """The six fields of a node as least values: s1, s2, ds1/dl1, -l1 l2, -l1, -l2
    (``fields`` is the right-hand side's (s1, s2, s11, l2, ...))."""
    f[0] = fields[0]
    f[1] = fields[1]
    f[2] = fields[2]
    f[3] = -(l1 * fields[3])
    f[4] = -l1
    f[5] = -fields[3]


@njit(error_model="numpy", inline="always")
def track(xs, fl, f, R, R_prev, first):
    """Take in the node at R with values f (``first``: the grid's first node)."""
    for e in range(N_EXTREMES):
        v = f[e]
        if fl[e, 0]:  # the node after the extreme
            xs[e, 4] = R
            xs[e, 5] = v
            fl[e, 0] = False
        hit = v < xs[e, 6]
        fl[e, 1] = hit
        if hit:
            xs[e, 6] = v
            xs[e, 0] = math.nan if first else R_prev
            xs[e, 1] = xs[e, 7]
            xs[e, 2] = R
            xs[e, 3] = v
            fl[e, 0] = True
        xs[e, 7] = v


@njit(error_model="numpy", inline="always")
def _inside(xs, fl, e):
    """Whether extreme e has a node on either side (else it lies at an end of the grid)."""
    return not fl[e, 0] and not math.isnan(xs[e, 0])


@njit(error_model="numpy", inline="always")
def value(xs, fl, e):
    """Extreme e (in its own sign: a largest value is returned as such)."""
    v = xs[e, 6]
    if _inside(xs, fl, e):
        ha = xs[e, 2] - xs[e, 0]
        hb = xs[e, 4] - xs[e, 2]
        d1 = (xs[e, 3] - xs[e, 1]) / ha
        d2 = (xs[e, 5] - xs[e, 3]) / hb
        c2 = (d2 - d1) / (ha + hb)
        if c2 > 0.0:
            m = d1 + c2 * ha
            v = xs[e, 3] - m * m / (4.0 * c2)
    return -v if e >= 3 else v


@njit(error_model="numpy", inline="always")
def node_derivatives(fields, l1, e2, R, Y, dR, de2, df):
    """Derivatives of the node's six values (see :func:`node_values`) along each tangent
    column (``fields`` with the tangent's (s12, s22, ds11/dl1, ds11/dl2) in 4..7)."""
    s11 = fields[2]
    l2 = fields[3]
    s12 = fields[4]
    s22 = fields[5]
    s111 = fields[6]
    s112 = fields[7]
    for c in range(Y.shape[1]):
        dl1 = Y[3, c]
        dl2 = (Y[0, c] - l2 * dR[c]) / R
        df[0, c] = s11 * dl1 + s12 * dl2 - l1 * l2 * l2 * de2[c]
        df[1, c] = s12 * dl1 + s22 * dl2 - l1 * l1 * l2 * de2[c]
        df[2, c] = s111 * dl1 + s112 * dl2 - l2 * l2 * de2[c]
        df[3, c] = -(l2 * dl1 + l1 * dl2)
        df[4, c] = -dl1
        df[5, c] = -dl2


@njit(error_model="numpy", inline="always")
def track_derivatives(fl, df, df_prev, dR, dR_prev, got_c, dxs):
    """The tangent's share of :func:`track` at a node: ``dxs`` (6, 6, m) holds d(R_a, f_a,
    R_b, f_b, R_c, f_c); ``got_c[e]`` says that this node is the one after extreme e
    (read before :func:`track` cleared it)."""
    m = df.shape[1]
    for e in range(N_EXTREMES):
        if got_c[e]:
            for c in range(m):
                dxs[e, 4, c] = dR[c]
                dxs[e, 5, c] = df[e, c]
        if fl[e, 1]:
            for c in range(m):
                dxs[e, 0, c] = dR_prev[c]
                dxs[e, 1, c] = df_prev[e, c]
                dxs[e, 2, c] = dR[c]
                dxs[e, 3, c] = df[e, c]


@njit(error_model="numpy", inline="always")
def derivative(xs, fl, dxs, e, out, row):
    """d extreme e / d unknowns into out[row, :] (in the extreme's own sign)."""
    sign = -1.0 if e >= 3 else 1.0
    m = dxs.shape[2]
    if _inside(xs, fl, e):
        ha = xs[e, 2] - xs[e, 0]
        hb = xs[e, 4] - xs[e, 2]
        H = ha + hb
        d1 = (xs[e, 3] - xs[e, 1]) / ha
        d2 = (xs[e, 5] - xs[e, 3]) / hb
        c2 = (d2 - d1) / H
        if c2 > 0.0:
            mb = d1 + c2 * ha
            for c in range(m):
                dha = dxs[e, 2, c] - dxs[e, 0, c]
                dhb = dxs[e, 4, c] - dxs[e, 2, c]
                dd1 = (dxs[e, 3, c] - dxs[e, 1, c] - d1 * dha) / ha
                dd2 = (dxs[e, 5, c] - dxs[e, 3, c] - d2 * dhb) / hb
                dc2 = (dd2 - dd1 - c2 * (dha + dhb)) / H
                dm = dd1 + dc2 * ha + c2 * dha
                dv = dxs[e, 3, c] - mb * dm / (2.0 * c2) + mb * mb * dc2 / (4.0 * c2 * c2)
                out[row, c] = sign * dv
            return
    for c in range(m):
        out[row, c] = sign * dxs[e, 3, c]


__all__ = [
    "N_EXTREMES",
    "derivative",
    "node_derivatives",
    "node_values",
    "start",
    "track",
    "track_derivatives",
    "value",
]
