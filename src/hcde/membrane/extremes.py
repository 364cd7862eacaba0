r"""The extremes of a shot along its grid, continuous in the grid: compiled helpers that
the kernels (:mod:`hcde.membrane.kernel`) call.

The per-node helpers (:func:`node_values`, :func:`track` and their tangent twins) are
inlined into the kernels, where they run at every node; those that run once a shot
(:func:`start`, :func:`value`, :func:`derivative` and the cubic's least value under them)
are compiled functions of their own: inlined, they were about a sixth of the tangent
kernel's compile time (1.2 s of a first run) for no measurable gain in a shot.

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

The nodes are kept in a ring of the last eight, written once per node (one value per
extreme, one radius for all): the seven nodes b-3 .. b+3 of the least node b are copied out
of it only when b has stayed the least for four more nodes (the ring would lose them
next), so that a field falling along the whole grid (a new least node at every node)
costs no copies; at the end of the grid they are read from the ring where b lies within
four nodes of it.

Layout of the tracker ``xs`` (6, :data:`N_TRACK`), per extreme: (R, f) of the seven nodes
b-3 .. b+3 once copied, in columns 0..13; the ring of the last eight values in 14..21 (and
in row 0 the ring of their radii in 22..29); the least node value, the number of nodes
taken in (row 0), the index of b, whether the seven nodes are copied. ``fl`` (6,
:data:`N_FLAGS`): b's nodes are still in the ring, they are copied at this node, and in
row 0 the ring's slot of this node in three bits. ``dxs`` (6, :data:`N_DTRACK`, m):
d(R, f) in the same columns as ``xs`` (without the counters).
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
_RING = 8  # a power of two above the 2 _SIDE + 1 nodes of b's stencil
#: columns of the tracker ``xs`` per extreme, of its flags ``fl`` and of its derivatives
#: ``dxs`` (see the module's docstring)
N_TRACK = 34
N_FLAGS = 5
N_DTRACK = 30

_RING_F, _RING_R = 14, 22
_LEAST, _COUNT, _AT, _COPIED = 30, 31, 32, 33
_LIVE, _NOW, _SLOT = 0, 1, 2


@njit(error_model="numpy")
def start(xs, fl):
    """An empty tracker."""
    for e in range(N_EXTREMES):
        for j in range(N_TRACK):
            xs[e, j] = math.nan
        xs[e, _LEAST] = math.inf
        xs[e, _COUNT] = 0.0
        xs[e, _AT] = 0.0
        xs[e, _COPIED] = 0.0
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
def track(xs, fl, f, R):
    """Take in the node at R with values f (the node's index is kept in the tracker)."""
    i = int(xs[0, _COUNT])
    slot = i & (_RING - 1)
    for e in range(N_EXTREMES):
        now = False
        if fl[e, _LIVE]:
            b = int(xs[e, _AT])
            if i == b + _SIDE + 1:  # the ring would lose b-3 at the next node
                for k in range(2 * _SIDE + 1):
                    q = (b - _SIDE + k) & (_RING - 1)
                    xs[e, 2 * k] = xs[0, _RING_R + q]
                    xs[e, 2 * k + 1] = xs[e, _RING_F + q]
                xs[e, _COPIED] = 1.0
                fl[e, _LIVE] = False
                now = True
        fl[e, _NOW] = now
        v = f[e]
        xs[e, _RING_F + slot] = v
        if v < xs[e, _LEAST]:
            xs[e, _LEAST] = v
            xs[e, _AT] = i
            xs[e, _COPIED] = 0.0
            fl[e, _LIVE] = True
    xs[0, _RING_R + slot] = R
    xs[0, _COUNT] = i + 1.0
    fl[0, _SLOT] = (slot & 1) != 0
    fl[0, _SLOT + 1] = (slot & 2) != 0
    fl[0, _SLOT + 2] = (slot & 4) != 0


@njit(error_model="numpy")
def _node(xs, e, k):
    """(R, f) of node b-3+k of extreme e: copied out, or still in the ring."""
    if xs[e, _COPIED] > 0.0:
        return xs[e, 2 * k], xs[e, 2 * k + 1]
    q = (int(xs[e, _AT]) - _SIDE + k) & (_RING - 1)
    return xs[0, _RING_R + q], xs[e, _RING_F + q]


@njit(error_model="numpy", inline="always")
def _dnode(xs, dxs, e, k, c):
    """d(R, f) of node b-3+k of extreme e along tangent column c (see :func:`_node`)."""
    if xs[e, _COPIED] > 0.0:
        return dxs[e, 2 * k, c], dxs[e, 2 * k + 1, c]
    q = (int(xs[e, _AT]) - _SIDE + k) & (_RING - 1)
    return dxs[0, _RING_R + q, c], dxs[e, _RING_F + q, c]


@njit(error_model="numpy")
def _step_least(xs, e, k0, j):
    """The interior least value of the cubic through stencil nodes k0 .. k0+3 on the step
    from stencil node j to j+1: (value, R* - R_k0, c1, c2, c3) with p = f_k0 + c1 t + c2 t^2
    + c3 t^3 in t = R - R_k0, or (inf, nan, ...) when it has none there."""
    r0, y0 = _node(xs, e, k0)
    r1, y1 = _node(xs, e, k0 + 1)
    r2, y2 = _node(xs, e, k0 + 2)
    r3, y3 = _node(xs, e, k0 + 3)
    t1 = r1 - r0
    t2 = r2 - r0
    t3 = r3 - r0
    # Newton's divided differences on the nodes 0, t1, t2, t3
    d01 = (y1 - y0) / t1
    d12 = (y2 - y1) / (t2 - t1)
    d23 = (y3 - y2) / (t3 - t2)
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
    lo = _node(xs, e, j)[0] - r0
    hi = _node(xs, e, j + 1)[0] - r0
    if not (lo < ts < hi):
        return math.inf, math.nan, c1, c2, c3
    return y0 + ts * (c1 + ts * (c2 + ts * c3)), ts, c1, c2, c3


@njit(error_model="numpy")
def _least(xs, e):
    """Extreme e as a least value: (value, k0, t*, c1, c2, c3), k0 the first stencil node
    of the cubic that holds it (-1: the least node's own value)."""
    v = xs[e, _LEAST]
    k_best = -1
    t_best = math.nan
    cb1 = 0.0
    cb2 = 0.0
    cb3 = 0.0
    last = int(xs[0, _COUNT]) - 1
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


@njit(error_model="numpy")
def value(xs, e):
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
def track_derivatives(fl, df, dR, dxs):
    """The tangent's share of :func:`track` at a node, called after it, with the node's
    derivatives df (6, m) and dR (m): ``dxs`` (6, :data:`N_DTRACK`, m) holds d(R, f) in the
    columns of the tracker's (R, f) (the ring keeps the earlier nodes')."""
    m = df.shape[1]
    slot = int(fl[0, _SLOT]) + 2 * int(fl[0, _SLOT + 1]) + 4 * int(fl[0, _SLOT + 2])
    for e in range(N_EXTREMES):
        if fl[e, _NOW]:
            # b-3 .. b+3 are the seven nodes before this one
            for k in range(2 * _SIDE + 1):
                q = (slot + 1 + k) & (_RING - 1)
                for c in range(m):
                    dxs[e, 2 * k, c] = dxs[0, _RING_R + q, c]
                    dxs[e, 2 * k + 1, c] = dxs[e, _RING_F + q, c]
        for c in range(m):
            dxs[e, _RING_F + slot, c] = df[e, c]
    for c in range(m):
        dxs[0, _RING_R + slot, c] = dR[c]


@njit(error_model="numpy")
def derivative(xs, dxs, e, out, row):
    """d extreme e / d unknowns into out[row, :] (in the extreme's own sign)."""
    sign = -1.0 if e >= 3 else 1.0
    m = dxs.shape[2]
    _, k0, ts, c1, c2, c3 = _least(xs, e)
    if k0 < 0:
        for c in range(m):
            out[row, c] = sign * _dnode(xs, dxs, e, _SIDE, c)[1]
        return
    r0 = _node(xs, e, k0)[0]
    for c in range(m):
        out[row, c] = 0.0
    for k in range(4):
        tk = _node(xs, e, k0 + k)[0] - r0
        # L_k(t*) and p'(t_k)
        lk = 1.0
        for q in range(4):
            if q != k:
                tq = _node(xs, e, k0 + q)[0] - r0
                lk *= (ts - tq) / (tk - tq)
        slope = c1 + tk * (2.0 * c2 + 3.0 * c3 * tk)
        for c in range(m):
            d_r, d_f = _dnode(xs, dxs, e, k0 + k, c)
            out[row, c] += sign * lk * (d_f - slope * d_r)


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
