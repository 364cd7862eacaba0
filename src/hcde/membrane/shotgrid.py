"""The grid of a membrane shot (its nodes in the reference radius, their count) and its
Runge-Kutta schemes.

Plain Python functions (callers in Python need no compiled call); :mod:`hcde.membrane.kernel`
compiles twins of them that its kernels inline. A grid starts at the apex (``APEX``), on
the rim of a punch's contact disc (``PUNCH``), or at the apex under a punch (``CONTACT``:
it crosses the disc first).
"""

from __future__ import annotations

import math

import numpy as np

APEX = 0
PUNCH = 1
CONTACT = 2

def geometric_start_steps(kind, B, n):
    """Number of doubling steps that precede the graded grid of a punch start.

    The first graded step is (1 - B)/n^2; a contact radius B below that makes
    the start stiff (the 1/R terms), so the grid first doubles from B.
    """
    if kind == APEX or not B > 0.0:  # no punch, or no contact radius (a bad start)
        return 0
    h = 1.0 / (n * n)
    if B >= h:
        return 0
    return int(math.ceil(math.log(h / B) / math.log(2.0)))


def disc_steps(n):
    """Number of graded steps across the contact disc of a CONTACT start."""
    return max(8, n // 2)


def node_count(kind, n, ngeo):
    """Number of grid nodes (start included) for n graded steps."""
    if kind == APEX:
        return n
    if kind == CONTACT:
        return max(8, n // 2) + n + ngeo  # the disc's steps, then the punch grid's nodes
    return n + ngeo + 1


def grid_node(kind, B, n, ngeo, i):
    """Reference radius R of node i of the grid (0 <= i < node_count).

    Quadratic grading R = Rs + (1 - Rs) (j/n)^2 makes the steps h/R <= 2/j near
    the start, which keeps RK4 fourth order despite the 1/R terms (a uniform
    grid from the apex is only second order). The apex grid starts at
    R = 1/n^2, where the O(R^4) series is far below the RK4 error. A CONTACT
    grid crosses the disc on B ((i + 1)/nd)^2, then follows the punch grid.
    """
    if kind == APEX:
        u = (i + 1.0) / n
        return u * u
    if kind == CONTACT:
        nd = max(8, n // 2)  # disc_steps
        if i < nd:
            u = (i + 1.0) / nd
            return B * u * u
        i = i - nd + 1
    if i <= ngeo:
        return B * 2.0**i
    rg = B * 2.0**ngeo
    u = (i - ngeo) / n
    return rg + (1.0 - rg) * u * u


def grid_node_dB(kind, B, n, ngeo, i):
    """dR/dB of node i of the grid (zero for the apex grid), with the topology ngeo frozen."""
    if kind == APEX:
        return 0.0
    if i <= ngeo:
        return 2.0**i
    u = (i - ngeo) / n
    return 2.0**ngeo * (1.0 - u * u)


#: the number of doubling steps for a start (0 for a contact radius outside (0, 1))
start_steps = geometric_start_steps


# --- schemes ----------------------------------------------------------------------------------
#
# A stage row is (c, factor, a_0 .. a_{i-1}): stage i is evaluated at R + c h (at the next
# node itself for c = 1) from y + (factor h) sum_q a_q k_q. The common factor is kept apart
# as RK4 is written (y + h/2 k1), so that the rounding is that of the hand-written scheme.
# The update is y + h sum_a w_a k_a / denominator (RK4: (1, 2, 2, 1) / 6).

RK4_STAGES = ((0.5, 0.5, 1.0), (0.5, 0.5, 0.0, 1.0), (1.0, 1.0, 0.0, 0.0, 1.0))
RK4_WEIGHTS = (1.0, 2.0, 2.0, 1.0)
RK6_STAGES = (
    (1.0 / 3.0, 1.0, 1.0 / 3.0),
    (2.0 / 3.0, 1.0, 0.0, 2.0 / 3.0),
    (1.0 / 3.0, 1.0, 1.0 / 12.0, 1.0 / 3.0, -1.0 / 12.0),
    (1.0 / 2.0, 1.0, -1.0 / 16.0, 9.0 / 8.0, -3.0 / 16.0, -3.0 / 8.0),
    (1.0 / 2.0, 1.0, 0.0, 9.0 / 8.0, -3.0 / 8.0, -3.0 / 4.0, 1.0 / 2.0),
    (1.0, 1.0, 9.0 / 44.0, -9.0 / 11.0, 63.0 / 44.0, 18.0 / 11.0, 0.0, -16.0 / 11.0),
)
RK6_WEIGHTS = (11.0 / 120.0, 0.0, 27.0 / 40.0, 27.0 / 40.0, -4.0 / 15.0, -4.0 / 15.0,
               11.0 / 120.0)
#: integration schemes by name: (stage rows, weights, denominator)
SCHEMES = {"rk4": (RK4_STAGES, RK4_WEIGHTS, 6.0), "rk6": (RK6_STAGES, RK6_WEIGHTS, 1.0)}


def tableau(scheme):
    try:
        return SCHEMES[scheme]
    except KeyError:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}") from None


def scheme_constants(scheme):
    """The names of a scheme bound in its variants: the stage rows as arrays (row 0, the
    first stage, is unused), the weights and their denominator."""
    stages, weights, denominator = tableau(scheme)
    ns = len(weights)
    c = np.zeros(ns)
    factor = np.ones(ns)
    a = np.zeros((ns, ns))
    for i, row in enumerate(stages, start=1):
        c[i], factor[i] = row[0], row[1]
        a[i, :i] = row[2:]
    # the column of a row's one nonzero coefficient, -1 for a row of several
    one = np.array([int(np.flatnonzero(row)[0]) if np.count_nonzero(row) == 1 else -1 for row in a])
    return {"STAGE_C": c, "STAGE_FACTOR": factor, "STAGE_A": a,
            "STAGE_ONE": one, "WEIGHTS": np.array(weights), "DENOMINATOR": denominator,
            "NSTAGES": ns, "SINGLE_TERM_STAGES": bool(np.all(one[1:] >= 0))}
