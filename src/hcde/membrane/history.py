"""One membrane with a frozen viscous history: the elastic problem of one time step.

A :class:`HistoryMembrane` is a :class:`~hcde.membrane.model.Membrane` (the
equilibrium branch) plus the frozen fields A(R) of its viscous branches on a
fixed material grid (:func:`history_grid`). It offers the part of the
Membrane interface that the pair problem and the actuator's stability and
profiles use (``shot``, ``profile``, ``prestretch``, ``material``...), so a
:class:`~hcde.actuator.pair.Pair` of two of them is solved by the same
:class:`~hcde.actuator.pair.PairProblem`. All quantities are normalised as in
:mod:`hcde.membrane.model`; A is dimensionless, g_i = G_i / mu.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde.errors import ConfigError
from hcde.materials.electro import nominal_stresses, stress_derivatives
from hcde.materials.viscous import branch_stresses
from hcde.membrane import history_kernel as HK
from hcde.membrane import kernel as K
from hcde.membrane.grid import hermite_eval_many, rk4_stage_radii, spline_slopes
from hcde.membrane.model import Membrane, Profile, Shot, status_error


def _kind(kind: int, uniform: bool) -> int:
    """The history kernel's start for a Membrane start kind: a punch integrates its disc
    from R = 0 unless the history is uniform along R (the disc is then uniform too)."""
    return HK.CONTACT if kind == K.PUNCH and not uniform else kind


def start_branch_terms(membrane, stretch: float) -> tuple[float, float]:
    """(s1, ds1/dl1) [mu] that a membrane's frozen branches add at an equi-biaxial start of
    ``stretch`` (the apex, or the centre of a contact disc integrated from R = 0); (0, 0)
    for a membrane without a viscous history. With the field (a, a, a3) there,
    s1 = a l - a3 l^-5 and ds1/dl1 = a + 3 a3 l^-6 (:mod:`hcde.membrane.history_kernel`)."""
    if not isinstance(membrane, HistoryMembrane) or membrane.g.size == 0:
        return 0.0, 0.0
    a, a3 = membrane.apex_field
    lam = float(stretch)
    return a * lam - a3 * lam ** -5, a + 3.0 * a3 * lam ** -6


def history_grid(steps: int) -> np.ndarray:
    """The default material grid of the history: the apex shot's nodes and the midpoints
    of its steps (2 steps - 1 radii / A), where an apex shot reads the law."""
    nodes = np.array([K.grid_node(K.APEX, 0.0, steps, 0, i) for i in range(steps)])
    return rk4_stage_radii(nodes)


_SLOPES: dict[bytes, np.ndarray] = {}


def slope_operator(radii: np.ndarray) -> np.ndarray:
    """The matrix S (m x m) with dY/dR = Y @ S.T for the not-a-knot spline slopes of
    :func:`hcde.membrane.grid.spline_slopes` on ``radii`` (cached per grid: a time
    step then costs one small product, not a spline fit)."""
    key = np.asarray(radii, float).tobytes()
    if key not in _SLOPES:
        if len(_SLOPES) > 8:
            _SLOPES.clear()
        _SLOPES[key] = np.ascontiguousarray(spline_slopes(radii, np.eye(len(radii))).T)
    return _SLOPES[key]


@dataclass(frozen=True, eq=False)
class HistoryMembrane:
    """A membrane whose branch stresses come from the frozen field ``A`` on ``radii``.

    Parameters
    ----------
    membrane : Membrane
        The equilibrium branch, its prestretch and its discretisation (RK4 only).
    g : ndarray, shape (n_branches,)
        G_i / mu [-].
    radii : ndarray, shape (m,)
        Increasing reference radii / A of the history grid (default :func:`history_grid`).
    A : ndarray, shape (n_branches, 3, m)
        The frozen field (internal variables for a glassy response) [-].
    """

    membrane: Membrane
    g: np.ndarray
    radii: np.ndarray
    A: np.ndarray
    _Y: np.ndarray = field(init=False, repr=False)
    _dY: np.ndarray = field(init=False, repr=False)
    _uniform: bool = field(init=False, repr=False)

    def __post_init__(self):
        m = self.membrane
        if m.scheme != "rk4":
            raise ConfigError("a membrane with a viscous history is integrated by RK4 only")
        if m.material.kernel_derivs is not None:
            raise ConfigError("a viscous history needs a built-in material law")
        g = np.ascontiguousarray(self.g, dtype=float).ravel()
        R = np.ascontiguousarray(self.radii, dtype=float).ravel()
        A = np.asarray(self.A, float)
        if A.shape != (g.size, 3, R.size):
            raise ConfigError(f"A must have shape (n_branches, 3, n_radii) = ({g.size}, 3, "
                              f"{R.size}), got {A.shape}")
        # the branch stress is linear in A: the kernel needs only G_k = sum_i g_i A_ik
        if g.size:
            Y = np.ascontiguousarray(np.einsum("i,ikm->km", g, A))
            dY = np.ascontiguousarray(Y @ slope_operator(R).T)
        else:
            Y = np.zeros((3, 0))
            dY = np.zeros((3, 0))
        object.__setattr__(self, "g", g)
        object.__setattr__(self, "radii", R)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "_uniform", bool(np.all(Y == Y[:, :1])) if Y.size else True)
        object.__setattr__(self, "_Y", Y)
        object.__setattr__(self, "_dY", dY)

    # --- the Membrane interface used by the pair, stability and profiles -------------
    prestretch = property(lambda self: self.membrane.prestretch)
    material = property(lambda self: self.membrane.material)
    steps = property(lambda self: self.membrane.steps)
    scheme = property(lambda self: "rk4")
    jacobian = property(lambda self: "differences")
    exact_jacobian = property(lambda self: False)

    def with_history(self, A) -> HistoryMembrane:
        """The same membrane with another frozen field on the same grid."""
        return HistoryMembrane(self.membrane, self.g, self.radii, A)

    def shot(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0, want=(), *,
             central: bool = False, exact: bool | None = None, extremes: bool = False) -> Shot:
        """One shot and its finite-difference Jacobian (see :meth:`Membrane.shot`).

        ``exact`` is ignored (no tangent-linear for the history kernel); with
        ``extremes`` the rows of the extremes are NaN. A punched start (kind PUNCH)
        of a history that varies along R integrates the contact disc from R = 0
        (:data:`HK.CONTACT`): ``s`` is then the stretch at the centre of the disc.
        ``out[K.N_OUT]`` is the deformed contact radius b = r(B) (s B for a uniform disc).
        """
        out = np.empty(K.N_OUT + 1)
        want = np.asarray(want, dtype=np.int64)
        jac = np.zeros((5, want.size))
        x = np.array([s, p, e2, B], dtype=float)
        st = HK.shoot_history_impl(self.membrane.kernel_parameters, _kind(kind, self._uniform), x, self.steps,
                                   want, central, out, jac, self.radii, self._Y, self._dY)
        if extremes:
            jac = np.vstack([jac, np.full((K.N_OUT - 5, want.size), np.nan)])
        return Shot(int(st), out, jac)

    def integrate(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0, *,
                  profile: bool = False, stretches: bool = False):
        """(status, out, profile rows or None, (l1, l2) at the history grid or None)."""
        ngeo = K.geometric_start_steps(kind, B, self.steps)
        nodes = HK.history_node_count(_kind(kind, self._uniform), self.steps, ngeo)
        prof = np.empty((nodes, 6)) if profile else np.empty((0, 6))
        lq = np.empty((2, self.radii.size)) if stretches else np.empty((0, self.radii.size))
        out = np.empty(K.N_OUT + 1)
        st = HK.integrate_history_impl(self.membrane.kernel_parameters, _kind(kind, self._uniform), float(s),
                                       float(p), float(e2), float(B), self.steps, ngeo, out,
                                       prof, self.radii, self._Y, self._dY, lq)
        return int(st), out, (prof if profile else None), (lq if stretches else None)

    def stretches(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0):
        """(l1, l2) at the history grid for the given start: shape (2, m)."""
        st, _, _, lq = self.integrate(kind, s, p, e2, B, stretches=True)
        if st != K.OK:
            raise status_error(st, "stretches at the history grid")
        return lq

    def field_at(self, R) -> np.ndarray:
        """A at the radii R (Hermite, as the kernel reads it): shape (n_branches, 3, len(R))."""
        R = np.atleast_1d(np.asarray(R, float))
        Y = np.ascontiguousarray(self.A.reshape(3 * self.g.size, self.radii.size))
        vals, _ = hermite_eval_many(self.radii, Y, spline_slopes(self.radii, Y), R)
        return vals.reshape(self.g.size, 3, R.size)

    def profile(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0) -> Profile:
        """All fields along R (as :meth:`Membrane.profile`), branch stresses included."""
        if kind == K.PUNCH and not (0.0 < B < 1.0):
            raise status_error(K.BAD_START, "profile")
        st, _, prof, _ = self.integrate(kind, s, p, e2, B, profile=True)
        if st != K.OK:
            raise status_error(st, "profile")
        R, r, z, th, l1, V = prof.T
        if kind == K.APEX or not self._uniform:
            # the apex, or the centre of the contact disc (integrated from R = 0), itself
            R, r, z, th, l1, V = (np.concatenate([[v0], a]) for v0, a in
                                  zip((0.0, 0.0, 0.0, 0.0, s, 0.0), (R, r, z, th, l1, V)))
            l2 = np.concatenate([[s], r[1:] / R[1:]])
        else:
            # a uniform history: the flat contact disc is uniform, at stretch s
            disc = np.linspace(0.0, B, 16)[:-1]
            R = np.concatenate([disc, R])
            r = np.concatenate([s * disc, r])
            z = np.concatenate([np.zeros_like(disc), z])
            th = np.concatenate([np.zeros_like(disc), th])
            l1 = np.concatenate([np.full_like(disc, s), l1])
            V = np.concatenate([np.zeros_like(disc), V])
            l2 = np.where(R > 0, r / np.where(R > 0, R, 1.0), s)
        s1, s2 = nominal_stresses(self.material, l1, l2, e2)
        s11, _ = stress_derivatives(self.material, l1, l2, e2)
        if self.g.size:
            Rr = np.clip(R, self.radii[0], None)
            br = branch_stresses(l1, l2, self.field_at(Rr), self.g)
            s1, s2, s11 = s1 + br[0], s2 + br[1], s11 + br[2]
        height = z - z[-1]
        e = math.sqrt(max(e2, 0.0))
        return Profile(R=R, r=r, z=height, theta=th, l1=l1, l2=l2, s1=s1, s2=s2,
                       sigma1=l1 * s1, sigma2=l2 * s2, true_field=e * l1 * l2, volume=V,
                       ds1_dl1=s11, contact_radius=float(B if kind == K.PUNCH else 0.0))

    def stiffness(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0) -> float:
        """dp/dV along the membrane's characteristic at fixed e2 (central differences)."""
        sh = self.shot(kind, s, p, e2, B, (0, 1), central=True)
        if not sh.ok:
            raise status_error(sh.status, "stiffness")
        (r_s, r_p), (v_s, v_p) = sh.jac[K.R_END], sh.jac[K.V_END]
        return r_s / (v_p * r_s - v_s * r_p)

    @property
    def apex_field(self) -> tuple[float, float]:
        """(A_1 = A_2, A_3) of the modulus-weighted field sum_i g_i A_i at R = 0, as the
        kernel's apex series reads it (A = A0 + A2 R^2 through the first two grid points,
        the mean of A_1 and A_2): what the branches add at an equi-biaxial start."""
        Y = self._Y
        if Y.shape[1] < 2:
            return 0.0, 0.0
        r0, r1 = self.radii[0] ** 2, self.radii[1] ** 2
        a0 = (Y[:, 0] * r1 - Y[:, 1] * r0) / (r1 - r0)
        return float(0.5 * (a0[0] + a0[1])), float(a0[2])

    # the free membrane's solvers of Membrane work unchanged on these shots (they use only
    # shot, prestretch and material); the all-equilibria analysis of a state calls them
    cap_guess = Membrane.cap_guess
    free_state = Membrane.free_state
    _free_newton = Membrane._free_newton
    _free_march = Membrane._free_march

    def _quick_free_newton(self, *args):
        """None: the compiled free-membrane Newton calls the law's kernels, which know
        nothing of the frozen field; the damped Newton on this membrane's shots runs."""
        return None
