"""Compiled derivatives of the built-in stretch energies.

Each law is a scalar function ``(l1, l2, mp) -> (W1, W2, W11, W12)`` of the
two in-plane stretches and a parameter vector ``mp`` (``mp[0]`` is the law's
code, the rest its dimensionless constants); energies are normalised by the
small-strain shear modulus mu. A stretch beyond the law's limit returns NaN,
which the membrane kernel reports as a stretch-limit failure.

:func:`builtin_derivs` dispatches on the code: in compiled code (the history
membrane's kernel, one for every built-in law), and from Python without
compiling anything (the law's own Python function). The elastic kernels bind
the law itself (:mod:`hcde.membrane.kernel`), and the arrays of values that
Python asks for (:func:`builtin_derivs_array`) come from a compiled loop per
law, compiled for the laws in use only.

The exact Jacobian of a shot (the tangent-linear of the discrete RK4 map)
differentiates the right-hand side of the membrane equations, which already
holds W11 and W12; so it needs W22 and the third derivatives as well. Each law
therefore also has a ``*_derivs3`` function ``(l1, l2, mp) -> (W1, W2, W11,
W12, W22, W111, W112, W122)``, dispatched by :func:`builtin_derivs3`. Its
first four values are those of the four-valued function, bit for bit, so the
state carried beside the tangent is the state of a plain shot.
"""

from __future__ import annotations

import types

import numpy as np
from numba import njit
from numba.extending import overload

from hcde.jit import compile_without_vectorizers

compile_without_vectorizers()  # before any of this module's functions compiles

NEO_HOOKEAN = 0
GENT = 1
MOONEY_RIVLIN = 2
OGDEN = 3

#: Largest number of Ogden terms the compiled kernel accepts.
OGDEN_MAX_TERMS = 4


# One division per evaluation (the reciprocal of l1 l2), the rest multiplications: a shot
# is a chain of dependent right-hand sides, and the latency of chained divisions, more
# than the number of operations, sets its time.


@njit(cache=True, error_model="numpy", inline="always")
def neo_hookean_derivs(l1, l2, mp):
    inv = 1.0 / (l1 * l2)
    i1 = inv * l2  # 1 / l1
    i2 = inv * l1  # 1 / l2
    d = inv * inv
    w1 = l1 - d * i1
    w2 = l2 - d * i2
    w11 = 1.0 + 3.0 * d * i1 * i1
    w12 = 2.0 * d * inv
    return w1, w2, w11, w12


# --- laws of the first invariant alone, W = F(I): Gent and Yeoh ----------------------------------
# With g = 2 dF/dI and its I-derivatives gp, gpp, and n_a = (dI/dl_a) / 2, the chain rule gives
# W_a = g n_a, W_ab = 2 gp n_a n_b + g m_ab and W_abc = 4 gpp n_a n_b n_c
# + 2 gp (m_ab n_c + m_ac n_b + m_bc n_a) + g t_abc, with m and t the halves of I's second and
# third derivatives: one code for both laws, which differ only in g(I).


@njit(cache=True, error_model="numpy", inline="always")
def _invariant(l1, l2):
    """(1/(l1 l2), l2/(l1 l2), l1/(l1 l2), 1/(l1 l2)^2, I - 3) of the stretches."""
    inv = 1.0 / (l1 * l2)
    i1 = inv * l2
    i2 = inv * l1
    d = inv * inv
    return inv, i1, i2, d, l1 * l1 + l2 * l2 + d - 3.0


@njit(cache=True, error_model="numpy", inline="always")
def _of_invariant(l1, l2, inv, i1, i2, d, g, gp):
    """(W1, W2, W11, W12) of W = F(I) from g = 2 F'(I) and gp = dg/dI (see above)."""
    n1 = l1 - d * i1  # (dI/dl1)/2
    n2 = l2 - d * i2
    w1 = g * n1
    w2 = g * n2
    w11 = 2.0 * gp * n1 * n1 + g * (1.0 + 3.0 * d * i1 * i1)
    w12 = 2.0 * gp * n1 * n2 + g * (2.0 * d * inv)
    return w1, w2, w11, w12


@njit(cache=True, error_model="numpy", inline="always")
def _of_invariant3(l1, l2, inv, i1, i2, d, g, gp, gpp):
    """(W22, W111, W112, W122) of W = F(I), with gpp = d2g/dI2 (see above)."""
    n1 = l1 - d * i1  # (dI/dl_a) / 2
    n2 = l2 - d * i2
    m11 = 1.0 + 3.0 * d * i1 * i1  # (d2I/dl_a dl_b) / 2
    m12 = 2.0 * d * inv
    m22 = 1.0 + 3.0 * d * i2 * i2
    t111 = -12.0 * d * i1 * i1 * i1  # (d3I/dl_a dl_b dl_c) / 2
    t112 = -6.0 * d * i1 * inv
    t122 = -6.0 * d * i2 * inv
    w22 = 2.0 * gp * n2 * n2 + g * m22
    w111 = 4.0 * gpp * n1 * n1 * n1 + 6.0 * gp * m11 * n1 + g * t111
    w112 = 4.0 * gpp * n1 * n1 * n2 + 2.0 * gp * (m11 * n2 + 2.0 * m12 * n1) + g * t112
    w122 = 4.0 * gpp * n1 * n2 * n2 + 2.0 * gp * (m22 * n1 + 2.0 * m12 * n2) + g * t122
    return w22, w111, w112, w122


@njit(cache=True, error_model="numpy", inline="always")
def gent_derivs(l1, l2, mp):
    jm = mp[1]
    inv, i1, i2, d, excess = _invariant(l1, l2)
    room = jm - excess
    if room <= 0.0:
        return np.nan, np.nan, np.nan, np.nan
    g = jm / room
    return _of_invariant(l1, l2, inv, i1, i2, d, g, g * g / jm)


@njit(cache=True, error_model="numpy", inline="always")
def mooney_rivlin_derivs(l1, l2, mp):
    frac = mp[1]  # share of mu carried by the second invariant, 2 C2 / mu
    inv = 1.0 / (l1 * l2)
    i1 = inv * l2
    i2 = inv * l1
    d = inv * inv
    w1 = (1.0 - frac) * (l1 - d * i1) + frac * (l1 * l2 * l2 - i1 * i1 * i1)
    w2 = (1.0 - frac) * (l2 - d * i2) + frac * (l2 * l1 * l1 - i2 * i2 * i2)
    w11 = (1.0 - frac) * (1.0 + 3.0 * d * i1 * i1) + frac * (l2 * l2 + 3.0 * (i1 * i1) * (i1 * i1))
    w12 = (1.0 - frac) * (2.0 * d * inv) + frac * (2.0 * l1 * l2)
    return w1, w2, w11, w12


@njit(cache=True, error_model="numpy", inline="always")
def ogden_derivs(l1, l2, mp):
    nterms = int(mp[1])
    inv = 1.0 / (l1 * l2)
    i1 = inv * l2
    i2 = inv * l1
    w1 = 0.0
    w2 = 0.0
    w11 = 0.0
    w12 = 0.0
    for k in range(nterms):
        share = mp[2 + 2 * k]  # mu_k / mu
        a = mp[3 + 2 * k]
        c = 2.0 * share / a
        l3a = (l1 * l2) ** (-a)  # l3^a
        w1 += c * (l1 ** (a - 1.0) - l3a * i1)
        w2 += c * (l2 ** (a - 1.0) - l3a * i2)
        w11 += c * ((a - 1.0) * l1 ** (a - 2.0) + (a + 1.0) * l3a * i1 * i1)
        w12 += c * (a * l3a * inv)
    return w1, w2, w11, w12


def builtin_derivs(l1, l2, mp):
    """(W1, W2, W11, W12) of the built-in law coded in ``mp[0]`` at the stretches (l1, l2).

    From Python: the law's own Python function, the same arithmetic as the compiled one
    (nothing to compile for a few calls). In compiled code: a dispatch on the code
    (:func:`_compiled_builtin_derivs`).
    """
    return LAWS[int(mp[0])][0].py_func(l1, l2, mp)


def _dispatch_on_code(neo_hookean, gent, mooney_rivlin, ogden):
    """The compiled dispatch on the law's code in ``mp[0]`` to one of four compiled laws
    (numba's overloads take a function of the arguments: one per set of values)."""

    def dispatch(l1, l2, mp):
        code = int(mp[0])
        if code == NEO_HOOKEAN:
            return neo_hookean(l1, l2, mp)
        if code == GENT:
            return gent(l1, l2, mp)
        if code == MOONEY_RIVLIN:
            return mooney_rivlin(l1, l2, mp)
        return ogden(l1, l2, mp)

    return dispatch


@overload(builtin_derivs, inline="always", jit_options={"error_model": "numpy"})
def _compiled_builtin_derivs(l1, l2, mp):
    return _dispatch_on_code(neo_hookean_derivs, gent_derivs, mooney_rivlin_derivs, ogden_derivs)


@njit(cache=True, error_model="numpy", inline="always")
def neo_hookean_derivs3(l1, l2, mp):
    w1, w2, w11, w12 = neo_hookean_derivs(l1, l2, mp)
    inv = 1.0 / (l1 * l2)  # the same expressions as above: computed once after inlining
    i1 = inv * l2
    i2 = inv * l1
    d = inv * inv
    w22 = 1.0 + 3.0 * d * i2 * i2
    w111 = -12.0 * d * i1 * i1 * i1
    w112 = -6.0 * d * i1 * inv
    w122 = -6.0 * d * i2 * inv
    return w1, w2, w11, w12, w22, w111, w112, w122


@njit(cache=True, error_model="numpy", inline="always")
def gent_derivs3(l1, l2, mp):
    w1, w2, w11, w12 = gent_derivs(l1, l2, mp)
    if not (w1 == w1):  # beyond the stretch limit: NaN throughout
        return w1, w1, w1, w1, w1, w1, w1, w1
    jm = mp[1]
    inv, i1, i2, d, excess = _invariant(l1, l2)
    g = jm / (jm - excess)
    gp = g * g / jm  # dg/dI
    gpp = 2.0 * g * gp / jm  # d2g/dI2
    w22, w111, w112, w122 = _of_invariant3(l1, l2, inv, i1, i2, d, g, gp, gpp)
    return w1, w2, w11, w12, w22, w111, w112, w122


@njit(cache=True, error_model="numpy", inline="always")
def mooney_rivlin_derivs3(l1, l2, mp):
    w1, w2, w11, w12 = mooney_rivlin_derivs(l1, l2, mp)
    frac = mp[1]
    inv = 1.0 / (l1 * l2)
    i1 = inv * l2
    i2 = inv * l1
    d = inv * inv
    w22 = (1.0 - frac) * (1.0 + 3.0 * d * i2 * i2) + frac * (l1 * l1 + 3.0 * (i2 * i2) * (i2 * i2))
    w111 = (1.0 - frac) * (-12.0 * d * i1 * i1 * i1) + frac * (-12.0 * (i1 * i1) * (i1 * i1) * i1)
    w112 = (1.0 - frac) * (-6.0 * d * i1 * inv) + frac * (2.0 * l2)
    w122 = (1.0 - frac) * (-6.0 * d * i2 * inv) + frac * (2.0 * l1)
    return w1, w2, w11, w12, w22, w111, w112, w122


@njit(cache=True, error_model="numpy", inline="always")
def ogden_derivs3(l1, l2, mp):
    w1, w2, w11, w12 = ogden_derivs(l1, l2, mp)
    nterms = int(mp[1])
    inv = 1.0 / (l1 * l2)
    i1 = inv * l2
    i2 = inv * l1
    w22 = 0.0
    w111 = 0.0
    w112 = 0.0
    w122 = 0.0
    for k in range(nterms):
        share = mp[2 + 2 * k]
        a = mp[3 + 2 * k]
        c = 2.0 * share / a
        l3a = (l1 * l2) ** (-a)
        w22 += c * ((a - 1.0) * l2 ** (a - 2.0) + (a + 1.0) * l3a * i2 * i2)
        w111 += c * ((a - 1.0) * (a - 2.0) * l1 ** (a - 3.0)
                     - (a + 1.0) * (a + 2.0) * l3a * i1 * i1 * i1)
        w112 -= c * a * (a + 1.0) * l3a * i1 * inv
        w122 -= c * a * (a + 1.0) * l3a * i2 * inv
    return w1, w2, w11, w12, w22, w111, w112, w122


def builtin_derivs3(l1, l2, mp):
    """The eight values of the built-in law coded in ``mp[0]`` (as :func:`builtin_derivs`)."""
    return LAWS[int(mp[0])][1].py_func(l1, l2, mp)


@overload(builtin_derivs3, inline="always", jit_options={"error_model": "numpy"})
def _compiled_builtin_derivs3(l1, l2, mp):
    return _dispatch_on_code(neo_hookean_derivs3, gent_derivs3, mooney_rivlin_derivs3,
                             ogden_derivs3)


#: the built-in laws by code: (four values, eight values, name)
LAWS = {
    NEO_HOOKEAN: (neo_hookean_derivs, neo_hookean_derivs3, "neo_hookean"),
    GENT: (gent_derivs, gent_derivs3, "gent"),
    MOONEY_RIVLIN: (mooney_rivlin_derivs, mooney_rivlin_derivs3, "mooney_rivlin"),
    OGDEN: (ogden_derivs, ogden_derivs3, "ogden"),
}

# the law and its number of values, bound in each compiled copy of _values_array
LAW = None
VALUES = 0


def _values_array(l1, l2, mp):
    n = l1.size
    out = np.empty((VALUES, n))
    for i in range(n):
        vals = LAW(l1[i], l2[i], mp)
        for j in range(VALUES):
            out[j, i] = vals[j]
    return out


_ARRAYS: dict = {}


def _array_function(code: int, eight: bool):
    """The compiled loop of :func:`_values_array` for one law, cached on disk."""
    key = (code, eight)
    fn = _ARRAYS.get(key)
    if fn is None:
        four, three, name = LAWS[code]
        namespace = dict(globals(), LAW=three if eight else four, VALUES=8 if eight else 4)
        py = types.FunctionType(_values_array.__code__, namespace, "_values_array")
        py.__qualname__ = f"values_array__{name}__{8 if eight else 4}"  # its own cache file
        fn = _ARRAYS[key] = njit(py, cache=True, error_model="numpy")
    return fn


def builtin_derivs_array(l1, l2, mp):
    """(4, n) array of :func:`builtin_derivs` at each pair of stretches (1-d float arrays)."""
    return _array_function(int(mp[0]), False)(l1, l2, mp)


def builtin_derivs3_array(l1, l2, mp):
    """(8, n) array of :func:`builtin_derivs3` at each pair of stretches."""
    return _array_function(int(mp[0]), True)(l1, l2, mp)


# --- Yeoh, W/mu = (x + k2 x^2 + k3 x^3) / 2 with x = I - 3 --------------------------------
# Its constants are mp[0] = k2 and mp[1] = k3 (no law code: the Yeoh law reaches the membrane
# kernels as a compiled law of its own, :class:`hcde.materials.laws.Yeoh`, not through the
# dispatch above). With g = dW/dI * 2 = 1 + 2 k2 x + 3 k3 x^2, the derivatives are those of
# any W = F(I) (:func:`_of_invariant`, :func:`_of_invariant3`).


@njit(cache=True, error_model="numpy", inline="always")
def yeoh_derivs(l1, l2, mp):
    k2 = mp[0]
    k3 = mp[1]
    inv, i1, i2, d, x = _invariant(l1, l2)
    g = 1.0 + (2.0 * k2 + 3.0 * k3 * x) * x
    gp = 2.0 * k2 + 6.0 * k3 * x  # dg/dI
    return _of_invariant(l1, l2, inv, i1, i2, d, g, gp)


@njit(cache=True, error_model="numpy", inline="always")
def yeoh_derivs3(l1, l2, mp):
    w1, w2, w11, w12 = yeoh_derivs(l1, l2, mp)
    k2 = mp[0]
    k3 = mp[1]
    inv, i1, i2, d, x = _invariant(l1, l2)
    g = 1.0 + (2.0 * k2 + 3.0 * k3 * x) * x
    gp = 2.0 * k2 + 6.0 * k3 * x
    gpp = 6.0 * k3  # d2g/dI2
    w22, w111, w112, w122 = _of_invariant3(l1, l2, inv, i1, i2, d, g, gp, gpp)
    return w1, w2, w11, w12, w22, w111, w112, w122
