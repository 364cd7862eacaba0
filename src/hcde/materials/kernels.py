"""Compiled derivatives of the built-in stretch energies.

Each law is a scalar function ``(l1, l2, mp) -> (W1, W2, W11, W12)`` of the
two in-plane stretches and a parameter vector ``mp`` (``mp[0]`` is the law's
code, the rest its dimensionless constants); energies are normalised by the
small-strain shear modulus mu. A stretch beyond the law's limit returns NaN,
which the membrane kernel reports as a stretch-limit failure.

:func:`builtin_derivs` dispatches on the code so that one compiled membrane
kernel (cached on disk) serves every built-in law.
"""

from __future__ import annotations

import numpy as np
from numba import njit

NEO_HOOKEAN = 0
GENT = 1
MOONEY_RIVLIN = 2
OGDEN = 3

#: Largest number of Ogden terms the compiled kernel accepts.
OGDEN_MAX_TERMS = 4


@njit(cache=True, error_model="numpy", inline="always")
def neo_hookean_derivs(l1, l2, mp):
    d = 1.0 / (l1 * l1 * l2 * l2)
    w1 = l1 - d / l1
    w2 = l2 - d / l2
    w11 = 1.0 + 3.0 * d / (l1 * l1)
    w12 = 2.0 * d / (l1 * l2)
    return w1, w2, w11, w12


@njit(cache=True, error_model="numpy", inline="always")
def gent_derivs(l1, l2, mp):
    jm = mp[1]
    d = 1.0 / (l1 * l1 * l2 * l2)
    excess = l1 * l1 + l2 * l2 + d - 3.0
    room = jm - excess
    if room <= 0.0:
        return np.nan, np.nan, np.nan, np.nan
    g = jm / room
    gp = g * g / jm
    n1 = l1 - d / l1  # (dI/dl1)/2
    n2 = l2 - d / l2
    w1 = g * n1
    w2 = g * n2
    w11 = 2.0 * gp * n1 * n1 + g * (1.0 + 3.0 * d / (l1 * l1))
    w12 = 2.0 * gp * n1 * n2 + g * (2.0 * d / (l1 * l2))
    return w1, w2, w11, w12


@njit(cache=True, error_model="numpy", inline="always")
def mooney_rivlin_derivs(l1, l2, mp):
    frac = mp[1]  # share of mu carried by the second invariant, 2 C2 / mu
    d = 1.0 / (l1 * l1 * l2 * l2)
    w1 = (1.0 - frac) * (l1 - d / l1) + frac * (l1 * l2 * l2 - 1.0 / (l1 * l1 * l1))
    w2 = (1.0 - frac) * (l2 - d / l2) + frac * (l2 * l1 * l1 - 1.0 / (l2 * l2 * l2))
    w11 = (1.0 - frac) * (1.0 + 3.0 * d / (l1 * l1)) + frac * (l2 * l2 + 3.0 / (l1 * l1 * l1 * l1))
    w12 = (1.0 - frac) * (2.0 * d / (l1 * l2)) + frac * (2.0 * l1 * l2)
    return w1, w2, w11, w12


@njit(cache=True, error_model="numpy", inline="always")
def ogden_derivs(l1, l2, mp):
    nterms = int(mp[1])
    w1 = 0.0
    w2 = 0.0
    w11 = 0.0
    w12 = 0.0
    for k in range(nterms):
        share = mp[2 + 2 * k]  # mu_k / mu
        a = mp[3 + 2 * k]
        c = 2.0 * share / a
        l3a = (l1 * l2) ** (-a)  # l3^a
        w1 += c * (l1 ** (a - 1.0) - l3a / l1)
        w2 += c * (l2 ** (a - 1.0) - l3a / l2)
        w11 += c * ((a - 1.0) * l1 ** (a - 2.0) + (a + 1.0) * l3a / (l1 * l1))
        w12 += c * (a * l3a / (l1 * l2))
    return w1, w2, w11, w12


@njit(cache=True, error_model="numpy", inline="always")
def builtin_derivs(l1, l2, mp):
    code = int(mp[0])
    if code == NEO_HOOKEAN:
        return neo_hookean_derivs(l1, l2, mp)
    if code == GENT:
        return gent_derivs(l1, l2, mp)
    if code == MOONEY_RIVLIN:
        return mooney_rivlin_derivs(l1, l2, mp)
    return ogden_derivs(l1, l2, mp)


@njit(cache=True, error_model="numpy")
def builtin_derivs_array(l1, l2, mp):
    n = l1.size
    out = np.empty((4, n))
    for i in range(n):
        a, b, c, d = builtin_derivs(l1[i], l2[i], mp)
        out[0, i] = a
        out[1, i] = b
        out[2, i] = c
        out[3, i] = d
    return out
