r"""The extremes of a shot along its grid, continuous in the grid: compiled helpers that
the kernels (:mod:`hcde.membrane.kernel`) inline.

A shot reports six extremes along the membrane: the least s1, s2 and ds1/dl1 and the
largest areal stretch, l1 and l2. Taken at the grid's nodes, an extreme jumps by O(h^2)
whenever the node where it lies changes, and it lies above the field's true least value
by as much: the continuation could not locate a named end (s1 falling to its margin,
ds1/dl1 to its margin) where the condition holds, and the kernel's own checks at the
stage points met the condition first.

Here an extreme is the least value of a piecewise-cubic interpolant of the field over
the two grid steps beside its least node b (each extreme is kept as a least value: the
largest stretches negated). On the step [R_j, R_j+1] the cubic is the one through the
nodes j-1 .. j+2, the four nearest the step (shifted inwards at an end of the grid):
one cubic per step whatever b is, so the interpolant is continuous along the grid and
the extreme continuous in the shot's unknowns when b changes (the least value then lies
on the step the two nodes share). Its value is O(h^4) off the field's least value (a
parabola through three nodes, the first version, was O(h^3): 1.3e-4 in s2 on a stiff
Gent membrane at 120 steps, 1.6e-5 in its branch end's voltage). An extreme at the
field's end (the start, the clamp), where the interpolant has no interior least value
on either step, is the node's value itself: smooth in the unknowns.

The least value of a step's cubic p inside the step, at p'(R*) = 0 with p''(R*) > 0, moves
with the unknowns as sum_k L_k(R*) (df_k - p'(R_k) dR_k) over its four nodes (L_k the
Lagrange basis; the nodes R_k move with a contact radius).

Layout of the tracker ``xs`` (6, :data:`N_TRACK`), per extreme: (R, f) of the seven nodes
b-3 .. b+3 in columns 0..13, (R, f) of the last three nodes taken in (the oldest first)
in 14..19, the least node value, the number of nodes taken in, the index of b, the number
of nodes after b taken in. ``fl`` (6, :data:`N_FLAGS`): a node after b is awaited, this
node is b, this node is b+1, b+2, b+3 (for the tangent's copy of the derivatives).
``dxs`` (6, :data:`N_DTRACK`, m): d(R, f) of the seven nodes, then of the two nodes before
the previous one.
"""

from __future__ import annotations

import math

from numba import njit

#: the six extremes, in the order of the kernel's outputs MIN_S1 .. MAX_L2 (the last three
#: largest values, kept negated)
N_EXTREMES = 6
#: nodes kept on either side of the least node: a step's cubic reaches one node beyond
#: the step, and at an end of the grid the cubic of the end step one more
_SIDE = 3
#: columns of the tracker ``xs`` per extreme, of its flags ``fl`` and of its derivatives
#: ``dxs`` (see the module's docstring)
N_TRACK = 24
N_FLAGS = 5
N_DTRACK = 18

_WIN = 14  # the window of the last three nodes in xs (and of two in dxs)
_LEAST, _COUNT, _AT, _AFTER = 20, 21, 22, 23
_B = 2 * _SIDE  # column of R_b in the stencil (f_b beside it)


@njit(error_model="numpy", inline="always")
def start(xs, fl):
    """An empty tracker."""
    for e in range(N_EXTREMES):
        for j in range(N_TRACK):
            xs[e, j] = math.nan
        xs[e, _LEAST] = math.inf
        xs[e, _COUNT] = 0.0
        xs[e, _AT] = 0.0
        xs[e, _AFTER] = 0.0
        for j in range(N_FLAGS):
            fl[e, j] = False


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
    """Take in the node at R with values f (``R_prev`` and ``first``, the previous node and
    whether this is the grid's first, are kept in the tracker itself)."""
    for e in range(N_EXTREMES):
        v = f[e]
        for j in range(2, N_FLAGS):
            fl[e, j] = False
        if fl[e, 0]:  # a node after the least one
            k = int(xs[e, _AFTER])
            col = _B + 2 * (k + 1)
            xs[e, col] = R
            xs[e, col + 1] = v
            fl[e, 2 + k] = True
            xs[e, _AFTER] = k + 1.0
            fl[e, 0] = k + 1 < _SIDE
        hit = v < xs[e, _LEAST]
        fl[e, 1] = hit
        if hit:
            xs[e, _LEAST] = v
            for j in range(_B):
                xs[e, j] = xs[e, _WIN + j]
            xs[e, _B] = R
            xs[e, _B + 1] = v
            xs[e, _AT] = xs[e, _COUNT]
            xs[e, _AFTER] = 0.0
            fl[e, 0] = True
            for j in range(2, N_FLAGS):
                fl[e, j] = False
        for j in range(_B - 2):
            xs[e, _WIN + j] = xs[e, _WIN + 2 + j]
        xs[e, _WIN + _B - 2] = R
        xs[e, _WIN + _B - 1] = v
        xs[e, _COUNT] += 1.0


@njit(error_model="numpy", inline="always")
def _step_least(xs, e, k0, j):
    """The interior least value of the cubic through stencil nodes k0 .. k0+3 on the step
    from stencil node j to j+1: (value, R* - R_k0, c1, c2, c3) with p = f_k0 + c1 t + c2 t^2
    + c3 t^3 in t = R - R_k0, or (inf, nan, ...) when it has none there."""
    r0 = xs[e, 2 * k0]
    y0 = xs[e, 2 * k0 + 1]
    t1 = xs[e, 2 * k0 + 2] - r0
    t2 = xs[e, 2 * k0 + 4] - r0
    t3 = xs[e, 2 * k0 + 6] - r0
    # Newton's divided differences on the nodes 0, t1, t2, t3
    d01 = (xs[e, 2 * k0 + 3] - y0) / t1
    d12 = (xs[e, 2 * k0 + 5] - xs[e, 2 * k0 + 3]) / (t2 - t1)
    d23 = (xs[e, 2 * k0 + 7] - xs[e, 2 * k0 + 5]) / (t3 - t2)
    d012 = (d12 - d01) / t2
    d123 = (d23 - d12) / (t3 - t1)
    a3 = (d123 - d012) / t3
    c1 = d01 - d012 * t1 + a3 * t1 * t2
    c2 = d012 - a3 * (t1 + t2)
    c3 = a3
    # p'(t) = c1 + 2 c2 t + 3 c3 t^2: the root where p'' = sqrt(disc) > 0, without cancellation
    qa = 3.0 * c3
    qb = 2.0 * c2
    disc = qb * qb - 4.0 * qa * c1
    if not disc > 0.0:
        return math.inf, math.nan, c1, c2, c3
    sq = math.sqrt(disc)
    if qb >= 0.0:
        ts = -2.0 * c1 / (qb + sq)
    elif qa != 0.0:
        ts = (sq - qb) / (2.0 * qa)
    else:
        return math.inf, math.nan, c1, c2, c3
    lo = xs[e, 2 * j] - r0
    hi = xs[e, 2 * j + 2] - r0
    if not (lo < ts < hi):
        return math.inf, math.nan, c1, c2, c3
    return y0 + ts * (c1 + ts * (c2 + ts * c3)), ts, c1, c2, c3


@njit(error_model="numpy", inline="always")
def _least(xs, e):
    """Extreme e as a least value: (value, k0, t*, c1, c2, c3), k0 the first stencil node
    of the cubic that holds it (-1: the least node's own value)."""
    v = xs[e, _LEAST]
    k_best = -1
    t_best = math.nan
    cb1 = 0.0
    cb2 = 0.0
    cb3 = 0.0
    last = int(xs[e, _COUNT]) - 1
    if last >= 3:
        b = int(xs[e, _AT])
        # the cubic of step [j, j+1] starts at node j-1, shifted inwards at the grid's ends
        for j in (b - 1, b):
            if 0 <= j < last:
                first = min(max(j - 1, 0), last - 3)
                w, ts, c1, c2, c3 = _step_least(xs, e, first - b + _SIDE, j - b + _SIDE)
                if w < v:
                    v = w
                    k_best = first - b + _SIDE
                    t_best = ts
                    cb1 = c1
                    cb2 = c2
                    cb3 = c3
    return v, k_best, t_best, cb1, cb2, cb3


@njit(error_model="numpy", inline="always")
def value(xs, fl, e):
    """Extreme e (in its own sign: a largest value is returned as such)."""
    v = _least(xs, e)[0]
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
    """The tangent's share of :func:`track` at a node, called after it: ``dxs`` (6,
    :data:`N_DTRACK`, m) holds d(R, f) of the stencil's nodes and of the two nodes before
    the previous one (``got_c``, whether a node after the extreme was awaited, is read
    from the flags that :func:`track` left)."""
    m = df.shape[1]
    for e in range(N_EXTREMES):
        for k in range(_SIDE):
            if fl[e, 2 + k]:
                col = _B + 2 * (k + 1)
                for c in range(m):
                    dxs[e, col, c] = dR[c]
                    dxs[e, col + 1, c] = df[e, c]
        if fl[e, 1]:
            for c in range(m):
                for j in range(4):
                    dxs[e, j, c] = dxs[e, _WIN + j, c]
                dxs[e, 4, c] = dR_prev[c]
                dxs[e, 5, c] = df_prev[e, c]
                dxs[e, _B, c] = dR[c]
                dxs[e, _B + 1, c] = df[e, c]
        for c in range(m):
            dxs[e, _WIN, c] = dxs[e, _WIN + 2, c]
            dxs[e, _WIN + 1, c] = dxs[e, _WIN + 3, c]
            dxs[e, _WIN + 2, c] = dR_prev[c]
            dxs[e, _WIN + 3, c] = df_prev[e, c]


@njit(error_model="numpy", inline="always")
def derivative(xs, fl, dxs, e, out, row):
    """d extreme e / d unknowns into out[row, :] (in the extreme's own sign)."""
    sign = -1.0 if e >= 3 else 1.0
    m = dxs.shape[2]
    _, k0, ts, c1, c2, c3 = _least(xs, e)
    if k0 < 0:
        for c in range(m):
            out[row, c] = sign * dxs[e, _B + 1, c]
        return
    r0 = xs[e, 2 * k0]
    for c in range(m):
        out[row, c] = 0.0
    for k in range(4):
        tk = xs[e, 2 * (k0 + k)] - r0
        # L_k(t*) and p'(t_k)
        lk = 1.0
        for q in range(4):
            if q != k:
                tq = xs[e, 2 * (k0 + q)] - r0
                lk *= (ts - tq) / (tk - tq)
        slope = c1 + tk * (2.0 * c2 + 3.0 * c3 * tk)
        col = 2 * (k0 + k)
        for c in range(m):
            out[row, c] += sign * lk * (dxs[e, col + 1, c] - slope * dxs[e, col, c])


__all__ = [
    "N_DTRACK",
    "N_EXTREMES",
    "N_FLAGS",
    "N_TRACK",
    "derivative",
    "node_derivatives",
    "node_values",
    "start",
    "track",
    "track_derivatives",
    "value",
]
