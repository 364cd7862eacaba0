r"""The small signal of one membrane about an equilibrium, with a complex tangent.

A membrane at an equilibrium of its equilibrium branch (apex stretch l0, pressure p,
squared field e2; :mod:`hcde.membrane.kernel`), whose viscous branches have all relaxed
there, answers a small harmonic perturbation exp(i w t) of its start values with the
tangent moduli

    T(w) = T_eq + C(w) T_b,     C(w) = sum_i g_i i w tau_i / (1 + i w tau_i),

T_eq = d(s1, s2)/d(l1, l2) of the equilibrium law under the field, and T_b the glassy
tangent of a branch of unit modulus relaxed at the bias (a_k = l_k^-2 there):
ds1/dl1 = 4 / l1^2, ds1/dl2 = ds2/dl1 = 2 / (l1 l2), ds2/dl2 = 4 / l2^2. (Linearise
s_k = g (l_k a_k - l3^2 a_3 / l_k) with d a_k / dt = (l_k^-2 - a_k) / tau: the branch
stress is the glassy tangent times i w tau / (1 + i w tau), since a branch that follows
its relaxed target carries no stress at all.) Every branch relaxed at the same state has
the same tangent, so a membrane's small signal depends on its branches only through the
one complex number C (C = 0: the equilibrium branch alone; C = sum_i g_i: glassy).

The perturbation is integrated in stress form, which needs no derivative of the tangent
along R: with u = (dr, dz, dtheta, ds1, dV), dl2 = dr / R,
dl1 = (ds1 - T12 dl2 - E1 de2) / T11 and ds2 = T12 dl1 + T22 dl2 + E2 de2
(E1 = ds1/de2 = -l1 l2^2, E2 = -l1^2 l2),

    dr'     = dl1 cos(theta) - l1 sin(theta) dtheta
    dz'     = -dl1 sin(theta) - l1 cos(theta) dtheta
    dtheta' = [p (l2 dl1 + l1 dl2) + l1 l2 dp] / s1 - l1 l2 p ds1 / s1^2
              - (ds2 sin(theta) + s2 cos(theta) dtheta) / (s1 R) + s2 sin(theta) ds1 / (s1^2 R)
    ds1'    = (ds2 cos(theta) - s2 sin(theta) dtheta - ds1) / R
    dV'     = pi (2 r l1 sin(theta) dr + r^2 sin(theta) dl1 + r^2 l1 cos(theta) dtheta),

the linearisation of r' = l1 cos(theta), z' = -l1 sin(theta),
theta' = l1 l2 p / s1 - s2 sin(theta) / (s1 R), d s1 / dR = (s2 cos(theta) - s1) / R and
V' = pi r^2 l1 sin(theta). The bias itself is integrated beside it (the kernel's
equations, elastic law), by classic RK4 on the kernel's graded apex grid, from
R0 = 1/n^2 with the apex series (bias) and its leading order (perturbation, whose
neglected terms are O(R0^2) ~ 1e-8 at the default grid). The result converges at fourth
order in the steps to the linearisation of the membrane equations themselves (not of
their discrete map); with C = 0 it is the derivative of a shot.

Columns of the start perturbation: (dl0, dp, de2), each per unit. Outputs at R = 1:
(dr, dz, dtheta, ds1, dV), normalised as in :mod:`hcde.membrane.model` (z from the
apex, so the apex height is -z(1)).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hcde.errors import ConfigError, SolverError
from hcde.materials.kernels import builtin_derivs3
from hcde.membrane.kernel import OK, apex_series
from hcde.membrane.shotgrid import APEX, grid_node

#: the grid's node radius, compiled to inline where the shot below calls it
_grid_node = njit(grid_node, inline="always", error_model="numpy")

#: the perturbation's state: rows of its output
DR, DZ, DTHETA, DS1, DV = 0, 1, 2, 3, 4


@njit(cache=True, error_model="numpy")
def _bias_rhs(mp, R, y, e2, p, dy, fields):
    """The kernel's right-hand side (elastic law); fields (s1, s2, T11, T12, T22, l2)."""
    r, th, l1 = y[0], y[2], y[3]
    l2 = r / R
    w1, w2, w11, w12, w22, _, _, _ = builtin_derivs3(l1, l2, mp)
    s1 = w1 - e2 * l1 * l2 * l2
    s2 = w2 - e2 * l1 * l1 * l2
    s11 = w11 - e2 * l2 * l2
    s12 = w12 - 2.0 * e2 * l1 * l2
    s22 = w22 - e2 * l1 * l1
    c = math.cos(th)
    sn = math.sin(th)
    dy[0] = l1 * c
    dy[1] = -l1 * sn
    dy[2] = (l1 * l2 * p - s2 * sn / R) / s1
    dy[3] = (s2 * c - s1 - s12 * (l1 * c - l2)) / (R * s11)
    dy[4] = math.pi * r * r * l1 * sn
    fields[0] = s1
    fields[1] = s2
    fields[2] = s11
    fields[3] = s12
    fields[4] = s22
    fields[5] = l2


@njit(cache=True, error_model="numpy")
def _pert_rhs(R, y, fields, p, C, u, dp, de2, du):
    """The perturbation's right-hand side (module docstring) for one column."""
    r, th, l1 = y[0], y[2], y[3]
    s1, s2, s11, s12, s22, l2 = fields[0], fields[1], fields[2], fields[3], fields[4], fields[5]
    T11 = s11 + C * (4.0 / (l1 * l1))
    T12 = s12 + C * (2.0 / (l1 * l2))
    T22 = s22 + C * (4.0 / (l2 * l2))
    E1 = -l1 * l2 * l2
    E2 = -l1 * l1 * l2
    c = math.cos(th)
    sn = math.sin(th)
    dl2 = u[0] / R
    dl1 = (u[3] - T12 * dl2 - E1 * de2) / T11
    ds2 = T12 * dl1 + T22 * dl2 + E2 * de2
    du[0] = dl1 * c - l1 * sn * u[2]
    du[1] = -dl1 * sn - l1 * c * u[2]
    du[2] = ((p * (l2 * dl1 + l1 * dl2) + l1 * l2 * dp) / s1 - l1 * l2 * p * u[3] / (s1 * s1)
             - (ds2 * sn + s2 * c * u[2]) / (s1 * R) + s2 * sn * u[3] / (s1 * s1 * R))
    du[3] = (ds2 * c - s2 * sn * u[2] - u[3]) / R
    du[4] = math.pi * (2.0 * r * l1 * sn * u[0] + r * r * sn * dl1 + r * r * l1 * c * u[2])


@njit(cache=True, error_model="numpy")
def _pert_start(mp, R, l0, p, e2, C, d, u):
    """Leading order of the perturbation's apex series for the start d = (dl0, dp, de2)."""
    w1, _, w11, w12, _, _, _, _ = builtin_derivs3(l0, l0, mp)
    s0 = w1 - e2 * l0**3
    T = w11 + w12 - 3.0 * e2 * l0 * l0 + C * 6.0 / (l0 * l0)  # (T11 + T12) at the apex
    k = l0 * l0 * p / (2.0 * s0)
    dl0, dp, de2 = d[0], d[1], d[2]
    ds0 = T * dl0 - l0**3 * de2
    dk = (2.0 * l0 * p * dl0 + l0 * l0 * dp) / (2.0 * s0) - k * ds0 / s0
    u[0] = dl0 * R
    u[1] = -(dl0 * k + l0 * dk) * R * R / 2.0
    u[2] = dk * R
    u[3] = ds0
    u[4] = math.pi * (3.0 * l0 * l0 * k * dl0 + l0**3 * dk) * R**4 / 4.0


@njit(cache=True, error_model="numpy")
def _integrate(mp, l0, p, e2, n, C, starts, out, bias_end, prof, bias_prof):
    """RK4 of the bias and of every (C[j], starts[j, c]) perturbation; returns 0 or 1 (a
    bias that leaves the membrane's range: non-positive s1 or ds1/dl1, non-finite).

    C : (nc,) complex; starts : (nc, ncol, 3) complex; out : (nc, ncol, 5) complex.
    prof : (nc, ncol, n, 5) complex or empty (n, the nodes); bias_prof : (n, 6) or empty:
    (R, r, z, theta, l1, V) at the nodes.
    """
    nc, ncol = starts.shape[0], starts.shape[1]
    y = np.empty(5)
    yt = np.empty(5)
    k1 = np.empty(5)
    k2 = np.empty(5)
    k3 = np.empty(5)
    k4 = np.empty(5)
    f1 = np.empty(6)
    f2 = np.empty(6)
    f3 = np.empty(6)
    f4 = np.empty(6)
    R = _grid_node(APEX, 0.0, n, 0, 0)
    if apex_series(mp, R, l0, p, e2, y) != OK:  # the kernel's own start (elastic law)
        return 1
    u = np.empty((nc, ncol, 5), dtype=np.complex128)
    ut = np.empty(5, dtype=np.complex128)
    q1 = np.empty(5, dtype=np.complex128)
    q2 = np.empty(5, dtype=np.complex128)
    q3 = np.empty(5, dtype=np.complex128)
    q4 = np.empty(5, dtype=np.complex128)
    for j in range(nc):
        for c in range(ncol):
            _pert_start(mp, R, l0, p, e2, C[j], starts[j, c], u[j, c])
    keep = prof.shape[0] > 0
    if bias_prof.shape[0] > 0:
        bias_prof[0, 0] = R
        for m in range(5):
            bias_prof[0, m + 1] = y[m]
    if keep:
        for j in range(nc):
            for c in range(ncol):
                for m in range(5):
                    prof[j, c, 0, m] = u[j, c, m]
    for i in range(n - 1):
        R1 = _grid_node(APEX, 0.0, n, 0, i + 1)
        h = R1 - R
        Rm = R + 0.5 * h
        _bias_rhs(mp, R, y, e2, p, k1, f1)
        for m in range(5):
            yt[m] = y[m] + 0.5 * h * k1[m]
        _bias_rhs(mp, Rm, yt, e2, p, k2, f2)
        for m in range(5):
            yt[m] = y[m] + 0.5 * h * k2[m]
        _bias_rhs(mp, Rm, yt, e2, p, k3, f3)
        y2 = yt.copy()
        for m in range(5):
            yt[m] = y[m] + h * k3[m]
        _bias_rhs(mp, R1, yt, e2, p, k4, f4)
        y3 = yt.copy()
        if not (f1[0] > 0.0 and f1[2] > 0.0 and f4[0] > 0.0 and f4[2] > 0.0):
            return 1
        # the stage states of the bias, for the perturbation's stages
        y1 = np.empty(5)
        for m in range(5):
            y1[m] = y[m] + 0.5 * h * k1[m]
        for j in range(nc):
            Cj = C[j]
            for c in range(ncol):
                dp = starts[j, c, 1]
                de2 = starts[j, c, 2]
                uu = u[j, c]
                _pert_rhs(R, y, f1, p, Cj, uu, dp, de2, q1)
                for m in range(5):
                    ut[m] = uu[m] + 0.5 * h * q1[m]
                _pert_rhs(Rm, y1, f2, p, Cj, ut, dp, de2, q2)
                for m in range(5):
                    ut[m] = uu[m] + 0.5 * h * q2[m]
                _pert_rhs(Rm, y2, f3, p, Cj, ut, dp, de2, q3)
                for m in range(5):
                    ut[m] = uu[m] + h * q3[m]
                _pert_rhs(R1, y3, f4, p, Cj, ut, dp, de2, q4)
                for m in range(5):
                    uu[m] = uu[m] + h / 6.0 * (q1[m] + 2.0 * q2[m] + 2.0 * q3[m] + q4[m])
                if keep:
                    for m in range(5):
                        prof[j, c, i + 1, m] = uu[m]
        for m in range(5):
            y[m] = y[m] + h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
        R = R1
        if bias_prof.shape[0] > 0:
            bias_prof[i + 1, 0] = R
            for m in range(5):
                bias_prof[i + 1, m + 1] = y[m]
    for m in range(5):
        if not math.isfinite(y[m]):
            return 1
        bias_end[m] = y[m]
    for j in range(nc):
        for c in range(ncol):
            for m in range(5):
                out[j, c, m] = u[j, c, m]
    return 0


_NO_PROFILE = np.zeros((0, 0, 0, 5), dtype=np.complex128)
_NO_BIAS = np.zeros((0, 6))


def _law(membrane):
    mat = membrane.material
    if mat.kernel_derivs is not None:
        raise ConfigError("the small signal of a membrane needs a built-in material law "
                          "(neo-Hookean, Gent, Mooney-Rivlin, Ogden), not a custom one")
    return np.asarray(mat.parameters(), float)


def _checked(status, what):
    if status != 0:
        raise SolverError(f"{what}: the biased membrane leaves its range (s1 or ds1/dl1 "
                          "<= 0, or non-finite values) before its clamp")


def tangent_shot(membrane, l0: float, p: float, e2: float, C) -> tuple[np.ndarray, np.ndarray]:
    """The membrane's end values per unit start perturbation, for each complex C.

    Parameters
    ----------
    membrane : Membrane
        The equilibrium branch (its built-in law, prestretch and steps).
    l0, p, e2 : float
        The bias: apex stretch, pressure / (mu H / A), squared nominal field [-].
    C : complex or array of complex
        sum_i g_i i w tau_i / (1 + i w tau_i) of the membrane's branches (g_i = G_i / mu).

    Returns
    -------
    J : ndarray, complex, shape (len(C), 5, 3)
        d(r, z, theta, s1, V)(R = 1) / d(l0, p, e2), normalised.
    bias_end : ndarray, shape (5,)
        (r, z, theta, l1, V) of the bias at R = 1.
    """
    Cs = np.atleast_1d(np.asarray(C, complex)).ravel()
    starts = np.zeros((Cs.size, 3, 3), dtype=np.complex128)
    starts[:, 0, 0] = starts[:, 1, 1] = starts[:, 2, 2] = 1.0
    out = np.empty((Cs.size, 3, 5), dtype=np.complex128)
    end = np.empty(5)
    st = _integrate(_law(membrane), float(l0), float(p), float(e2), int(membrane.steps), Cs,
                    starts, out, end, _NO_PROFILE, _NO_BIAS)
    _checked(st, "tangent shot")
    return np.transpose(out, (0, 2, 1)), end


def tangent_profile(membrane, l0: float, p: float, e2: float, C: complex, start):
    """The perturbation along R for one C and one start (dl0, dp, de2).

    Returns
    -------
    bias : ndarray, shape (n, 6)
        (R, r, z, theta, l1, V) of the bias at the nodes (z from the apex).
    u : ndarray, complex, shape (n, 5)
        (dr, dz, dtheta, ds1, dV) at the nodes.
    """
    bias, u = tangent_profiles(membrane, l0, p, e2, [C], [start])
    return bias, u[0]


def tangent_profiles(membrane, l0: float, p: float, e2: float, C, starts):
    """The perturbations along R for each C[j] and its start starts[j] = (dl0, dp, de2):
    (bias (n, 6), u (len(C), n, 5) complex), as :func:`tangent_profile`."""
    n = int(membrane.steps)
    Cs = np.atleast_1d(np.asarray(C, complex)).ravel()
    st_ = np.asarray(starts, complex).reshape(Cs.size, 1, 3)
    out = np.empty((Cs.size, 1, 5), dtype=np.complex128)
    prof = np.empty((Cs.size, 1, n, 5), dtype=np.complex128)
    bias = np.empty((n, 6))
    st = _integrate(_law(membrane), float(l0), float(p), float(e2), n, Cs, st_, out,
                    np.empty(5), prof, bias)
    _checked(st, "tangent profile")
    return bias, prof[:, 0]


def clamped(J: np.ndarray) -> dict:
    """The clamped membrane's small signal from :func:`tangent_shot`'s J (..., 5, 3).

    With dr(1) = 0 the start stretch follows the pressure and the field:
    dl0 = -(r_p dp + r_e de2) / r_l0. Returns, per C (arrays of complex):

    * ``dV_dp``, ``dV_de2``: the volume per pressure and per e2 [normalised];
    * ``dh_dp``, ``dh_de2``: the apex height (-z(1)) likewise;
    * ``dl0_dp``, ``dl0_de2``: the start stretch.
    """
    r, z, V = J[..., DR, :], J[..., DZ, :], J[..., DV, :]
    out = {}
    for name, col in (("dp", 1), ("de2", 2)):
        dl0 = -r[..., col] / r[..., 0]
        out[f"dl0_{name}"] = dl0
        out[f"dV_{name}"] = V[..., col] + V[..., 0] * dl0
        out[f"dh_{name}"] = -(z[..., col] + z[..., 0] * dl0)
    return out


__all__ = ["DR", "DS1", "DTHETA", "DV", "DZ", "clamped", "tangent_profile", "tangent_profiles",
           "tangent_shot"]
