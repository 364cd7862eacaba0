"""One membrane in normalised units: shots, profiles and free states.

A :class:`Membrane` wraps the compiled kernel for one material and
prestretch. All quantities here are normalised as in the physics notes
(lengths by A, stresses by mu, pressure by mu H / A, volume by A^3, squared
nominal field e2 = (Phi / (H sqrt(mu/eps)))^2).

A free (unpunched) membrane at fixed e2 has a one-parameter family of
equilibria; it is parametrised here by its volume or apex height, never by
pressure, which is not monotone along an inflation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde import limits
from hcde.errors import (
    ConfigError,
    LossOfTension,
    MaterialInstability,
    NotConverged,
    SolverError,
    StretchLimit,
)
from hcde.materials import Material, NeoHookean
from hcde.materials.electro import nominal_stresses, stress_derivatives
from hcde.membrane import kernel as K
from hcde.membrane.compiled import (
    COARSE_STEPS,
    CONVERGED,
    FREE_INFO_SIZE,
    SLOW_AFTER,
    coarse_start,
    free_membrane_newton,
)
from hcde.membrane.shotgrid import SCHEMES
from hcde.solvers.march import REACHED, march
from hcde.solvers.newton import NewtonResult, newton

#: default number of graded RK4 steps; error in volume ~1e-8 relative (see tests)
DEFAULT_STEPS = 120

#: how :meth:`Membrane.shot` takes its Jacobians: finite differences of the discrete map
#: (forward, or central on request), or the exact derivative of the discrete map
JACOBIANS = ("differences", "exact")

#: steps of the sixth-order scheme ("rk6") that keep every converged quantity within 1e-8
#: (benchmarks/bench_steps.py): a free membrane needs only 12 to 20 (errors 1e-9 to 1e-10),
#: but next to a small contact radius (1e-3 <= B <= 0.03) the solution varies on the
#: scale B, and 30 steps are needed there (errors <= 8e-9); 210 evaluations against 480
RK6_STEPS = 30

_NO_PROFILE = np.empty((0, 6))
#: the Jacobian of a shot without one (no columns: nothing can be written into it)
_NO_COLUMNS = np.zeros((5, 0))
#: iterations the compiled free-membrane Newton may take from a spherical-cap guess
QUICK_FREE_ITERATIONS = 8
_NO_COLUMNS_EXT = np.zeros((K.N_OUT, 0))

_ERRORS = {
    K.STRETCH_LIMIT: StretchLimit,
    K.MATERIAL_INSTABILITY: MaterialInstability,
    K.LOSS_OF_TENSION: LossOfTension,
}


def status_error(status: int, context: str = "") -> SolverError:
    """The typed exception for a kernel status code."""
    cls = _ERRORS.get(status, SolverError)
    msg = K.STATUS_MESSAGES.get(status, f"kernel status {status}")
    return cls(f"{context}: {msg}" if context else msg)


class Shot:
    """Result of one integration from the start to the clamp (normalised).

    ``status`` is the kernel's status (0 ok); ``out`` holds (r, z, theta, l1, V) at
    R = 1 and the extremes (see kernel.N_OUT); ``jac`` is d(r, z, theta, l1, V)/d(the
    wanted parameters), 5 x k (N_OUT x k with the extremes). A plain slotted class: a
    Newton step makes several, and a frozen dataclass costs a microsecond each.
    """

    __slots__ = ("status", "out", "jac")

    def __init__(self, status: int, out: np.ndarray, jac: np.ndarray):
        self.status, self.out, self.jac = status, out, jac

    def __repr__(self) -> str:
        return f"Shot(status={self.status}, out={self.out!r})"

    @property
    def ok(self) -> bool:
        return self.status == K.OK

    @property
    def r_end(self) -> float:
        return float(self.out[K.R_END])

    @property
    def apex_height(self) -> float:
        """h = -z(1): height of the start (apex or punch face) above the ring plane."""
        return -float(self.out[K.Z_END])

    @property
    def volume(self) -> float:
        return float(self.out[K.V_END])


@dataclass(frozen=True)
class Profile:
    """Fields along the reference radius of one membrane (normalised, arrays over R)."""

    R: np.ndarray  #: reference radius / A
    r: np.ndarray  #: radius / A
    z: np.ndarray  #: height above the ring plane / A (apex or punch face at the top)
    theta: np.ndarray  #: slope [rad]
    l1: np.ndarray  #: longitudinal stretch
    l2: np.ndarray  #: latitudinal stretch r / R
    s1: np.ndarray  #: nominal stresses / mu
    s2: np.ndarray
    sigma1: np.ndarray  #: true stresses / mu (Maxwell stress included)
    sigma2: np.ndarray
    true_field: np.ndarray  #: E / sqrt(mu/eps)
    volume: np.ndarray  #: volume of the bulge above the slice at R, / A^3
    ds1_dl1: np.ndarray  #: tangent modulus, zero at the material's electromechanical instability
    contact_radius: float  #: B of the flat contact disc (0 for a free membrane)

    def as_dict(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "contact_radius"}


@dataclass(frozen=True)
class FreeState:
    """A free membrane in equilibrium (normalised)."""

    apex_stretch: float
    pressure: float
    e2: float
    volume: float
    apex_height: float
    residual: float
    out: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Membrane:
    """One clamped membrane in normalised units: material, prestretch and discretisation.

    The extremes of a shot (min s1, max stretch...) are sampled at the grid nodes,
    so fewer steps sample them more coarsely.

    Parameters
    ----------
    material : hcde.materials.Material, optional
        Stretch energy, normalised by mu; :class:`~hcde.NeoHookean` by default.
    prestretch : float, default 4.0
        Equi-biaxial prestretch lambda_p [-], > 1: the clamp is at r(1) = lambda_p.
    steps : int, default 120
        Graded integration steps from the start to the clamp, in [8, 100000]; the
        RK4 error falls as steps^-4 (see the convergence tests).
    jacobian : str, default "exact"
        How shots are differentiated (see :data:`JACOBIANS` and :meth:`shot`):
        "exact" is the tangent-linear of the discrete map (Newton stays quadratic,
        slopes and tangents carry no difference noise), "differences" the finite
        differences of earlier versions.
    scheme : str, default "rk4"
        "rk4" (classic RK4, error ~ steps^-4) or "rk6" (Butcher's sixth-order
        scheme, error ~ steps^-6; :data:`RK6_STEPS` steps keep 1e-8 at less than
        half the default RK4's cost).

    Raises
    ------
    hcde.errors.ConfigError
        If an option is out of range or unknown.
    """

    material: Material = field(default_factory=NeoHookean)
    prestretch: float = 4.0
    steps: int = DEFAULT_STEPS
    jacobian: str = "exact"  # the tangent-linear of the discrete map: Newton stays quadratic
    scheme: str = "rk4"

    def __post_init__(self):
        if self.scheme not in SCHEMES:
            raise ConfigError(f"scheme must be one of {', '.join(SCHEMES)}; got {self.scheme!r}")
        if self.jacobian not in JACOBIANS:
            raise ConfigError(f"jacobian must be one of {', '.join(JACOBIANS)}; "
                              f"got {self.jacobian!r}")
        limits.check("steps", self.steps)
        if not (math.isfinite(self.prestretch) and self.prestretch > 1.0):
            raise ConfigError(f"prestretch must be > 1, got {self.prestretch!r}")
        object.__setattr__(self, "_mp", self.material.parameters())
        object.__setattr__(self, "_derivs", self.material.kernel_derivs)
        # a shot without Jacobian (most of them: Newton's trial points) goes straight to its
        # kernel, looked up once: a few microseconds of Python around a kernel of 6 to 13 us
        fns = K.kernels(self._derivs, self._mp, self.scheme)
        object.__setattr__(self, "_plain", fns["integrate"])
        # the same for a shot with its exact Jacobian (None: differences, through K.shoot)
        object.__setattr__(self, "_tangent", fns["tangent"] if self.jacobian == "exact" else None)
        object.__setattr__(self, "_tangent_extremes",
                           fns["tangent_extremes"] if self.jacobian == "exact" else None)
        object.__setattr__(self, "_wants", {})

    # --- raw kernel access ------------------------------------------------------------
    def shot(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0,
             want=(), *, central: bool = False, exact: bool | None = None,
             extremes: bool = False) -> Shot:
        """Integrate once from the start to the clamp, with derivatives on request.

        With ``exact`` (default: the membrane's ``jacobian == "exact"``) the
        Jacobian is the exact derivative of the discrete map (the tangent-linear
        of the RK4 scheme) when the law has third derivatives (every built-in
        law; a custom law that returns eight values), and ``central`` has no
        effect. Otherwise it comes from forward differences, or central ones with
        ``central``.

        Parameters
        ----------
        kind : int
            Where the integration starts: ``hcde.membrane.kernel.APEX`` (a free
            membrane) or ``hcde.membrane.kernel.PUNCH`` (the edge of a punch contact).
        s : float
            Apex stretch, or the stretch of the contact disc [-].
        p : float
            Pressure / (mu H / A) [-].
        e2 : float, default 0.0
            Squared nominal field, (Phi / (H sqrt(mu/eps)))^2 [-].
        B : float, default 0.0
            Reference contact radius / A [-] (PUNCH only).
        want : sequence of int, default ()
            Parameter indices to differentiate by (0 s, 1 p, 2 e2, 3 B).
        central : bool, default False
            Central instead of forward differences (finite differences only).
        exact : bool, optional
            Exact derivatives of the discrete map; the membrane's ``jacobian`` by
            default.
        extremes : bool, default False
            The Jacobian has N_OUT rows: the derivatives of the extremes follow those
            of the end state (NaN under finite differences).

        Returns
        -------
        Shot
            The kernel status, the outputs (end state and extremes) and the Jacobian
            (5 x len(want), or N_OUT x len(want) with ``extremes``).
        """
        out = np.empty(K.N_OUT)
        if not len(want):
            ngeo = K.start_steps(kind, B, self.steps) if kind == K.PUNCH else 0
            st = self._plain(self._mp, kind, s, p, e2, B, self.steps, ngeo, out, _NO_PROFILE)
            return Shot(int(st), out, _NO_COLUMNS_EXT if extremes else _NO_COLUMNS)
        if not (isinstance(want, np.ndarray) and want.dtype == np.int64):
            key = tuple(want)
            want = self._wants.get(key)
            if want is None:
                want = self._wants.setdefault(key, np.asarray(key, dtype=np.int64))
        jac = np.zeros((K.N_OUT if extremes else 5, want.size))
        if exact is None and self._tangent is not None:
            # the default exact shot, straight to its kernel
            ngeo = K.start_steps(kind, B, self.steps) if kind == K.PUNCH else 0
            tangent = self._tangent_extremes if extremes else self._tangent
            st = tangent(self._mp, kind, s, p, e2, B, self.steps, ngeo, out, _NO_PROFILE, want,
                         jac)
            return Shot(int(st), out, jac)
        x = np.array([s, p, e2, B], dtype=float)
        if exact is None:
            exact = self.jacobian == "exact"
        st = K.shoot(self._derivs, self._mp, kind, x, self.steps, want, central, out, jac,
                     exact=exact, scheme=self.scheme)
        return Shot(int(st), out, jac)

    def compiled_kernels(self) -> dict | None:
        """The law's compiled kernels, for code that calls them from compiled code.

        Returns
        -------
        dict or None
            ``integrate`` (a shot), ``tangent`` (a shot with its exact Jacobian) and
            ``suffix`` (the name their clones are cached under, None for a user's law),
            when this membrane's shots take exact Jacobians on the RK4 grid; None
            otherwise (the sixth-order scheme, finite differences).
        """
        if self.scheme != "rk4" or self._tangent is None:
            return None
        cached = self.__dict__.get("_compiled")
        if cached is None:
            cached = K.law_kernels(self._derivs, self._mp)
            object.__setattr__(self, "_compiled", cached)
        return cached

    @property
    def kernel_parameters(self) -> np.ndarray:
        """The law's parameter vector as the compiled kernels read it.

        Returns
        -------
        numpy.ndarray
            The law's code and its dimensionless constants (see
            :meth:`hcde.materials.Material.parameters`).
        """
        return self._mp

    @property
    def exact_jacobian(self) -> bool:
        """Whether the law has third derivatives, so that exact Jacobians are available."""
        return K.has_exact_jacobian(self._derivs, self._mp)

    @property
    def exact_shots(self) -> bool:
        """Whether a default shot's Jacobian is the exact derivative of the discrete map
        (``jacobian == "exact"`` and a law with third derivatives): then it does not
        depend on how it is differenced, and recomputing it at the same point gives the
        same numbers."""
        return self._tangent is not None

    def profile(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0) -> Profile:
        """All fields along R for the given start (apex or punch edge).

        Parameters
        ----------
        kind : int
            ``hcde.membrane.kernel.APEX`` or ``hcde.membrane.kernel.PUNCH``.
        s : float
            Apex stretch, or the stretch of the contact disc [-].
        p : float
            Pressure / (mu H / A) [-].
        e2 : float, default 0.0
            Squared nominal field, (Phi / (H sqrt(mu/eps)))^2 [-].
        B : float, default 0.0
            Reference contact radius / A [-], in (0, 1) for PUNCH.

        Returns
        -------
        Profile
            Normalised fields along the reference radius, from the apex (or the
            centre of the contact disc) to the clamp.

        Raises
        ------
        hcde.errors.SolverError
            If the integration fails (a subclass names why: stretch limit, material
            instability, loss of tension).
        """
        if kind == K.PUNCH and not (0.0 < B < 1.0):
            raise status_error(K.BAD_START, "profile")
        ngeo = K.geometric_start_steps(kind, B, self.steps)
        nodes = K.node_count(kind, self.steps, ngeo)
        prof = np.empty((nodes, 6))
        out = np.empty(K.N_OUT)
        st = K.integrate(self._derivs, self._mp, kind, s, p, e2, B, self.steps, ngeo, out, prof,
                         scheme=self.scheme)
        if st != K.OK:
            raise status_error(st, "profile")
        R, r, z, th, l1, V = prof.T
        if kind == K.APEX:
            # prepend the apex itself, where the fields are equi-biaxial
            R, r, z, th, l1, V = (np.concatenate([[v0], a]) for v0, a in
                                  zip((0.0, 0.0, 0.0, 0.0, s, 0.0), (R, r, z, th, l1, V)))
            l2 = np.concatenate([[s], r[1:] / R[1:]])
        else:
            # the flat contact disc R < B, equi-biaxial at stretch s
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
        height = z - z[-1]  # above the ring plane
        e = math.sqrt(max(e2, 0.0))
        return Profile(R=R, r=r, z=height, theta=th, l1=l1, l2=l2, s1=s1, s2=s2,
                       sigma1=l1 * s1, sigma2=l2 * s2, true_field=e * l1 * l2, volume=V,
                       ds1_dl1=s11, contact_radius=float(B if kind == K.PUNCH else 0.0))

    # --- free membrane ------------------------------------------------------------------
    def cap_guess(self, *, volume: float | None = None, apex_height: float | None = None,
                  e2: float = 0.0) -> tuple[float, float]:
        """(apex stretch, pressure) of a spherical cap of the given volume or height.

        Parameters
        ----------
        volume : float, optional
            Volume of the bulge / A^3 [-].
        apex_height : float, optional
            Apex height above the ring plane / A [-]; takes precedence over ``volume``.
        e2 : float, default 0.0
            Squared nominal field [-].

        Returns
        -------
        apex_stretch : float
            Guess of the apex stretch [-].
        pressure : float
            Guess of the pressure / (mu H / A) [-].

        Raises
        ------
        hcde.errors.ConfigError
            If neither ``volume`` nor ``apex_height`` is given.
        """
        lam = self.prestretch
        if apex_height is None:
            if volume is None:
                raise ConfigError("cap_guess needs volume or apex_height")
            # cap volume pi h (3 a^2 + h^2) / 6 is monotone in h: solve the cubic
            roots = np.roots([math.pi / 6.0, 0.0, math.pi * lam**2 / 2.0, -volume])
            apex_height = float(np.real(roots[np.argmin(np.abs(np.imag(roots)))]))
        h = apex_height
        if abs(h) < 1e-12:
            return lam, 0.0
        rho = (lam**2 + h**2) / (2.0 * h)
        phi = math.asin(min(1.0, lam / abs(rho)))
        if abs(h) > lam:
            phi = math.pi - phi
        l0 = max(abs(rho) * phi, lam)
        # a stiffening law (Gent) may lock before the cap's stretch: stay inside its limit
        for _ in range(60):
            if float(self.material.stretch_margin(l0, l0)) > 0.02:
                break
            l0 = lam + 0.7 * (l0 - lam)
        w1 = float(self.material.derivatives(l0, l0)[0])
        s0 = w1 - e2 * l0**3
        return l0, 2.0 * s0 / (l0 * rho)

    def _free_newton(self, kind_row: int, target: float, e2: float, guess, tol: float,
                     far: bool = False):
        """Newton for the free membrane from ``guess`` (``far``: a rough guess, such as the
        cap's, that a coarse-grid pre-solve first brings close)."""
        lam = self.prestretch
        sign = 1.0 if kind_row == K.V_END else -1.0
        quick = self._quick_free_newton(kind_row, sign, target, e2, guess, tol, far)
        if quick is not None:
            return quick

        last = {}

        def residual(x, want=()):
            sh = self.shot(K.APEX, x[0], x[1], e2, 0.0, want)
            last["x"], last["shot"] = x, sh
            if not sh.ok:
                return None, sh.status
            return np.array([sh.out[K.R_END] - lam, sign * sh.out[kind_row] - target]), 0

        def fun(x):
            F, status = residual(x, (0, 1))
            if F is None:
                return None, None, status
            jac = last["shot"].jac
            return F, np.array([jac[K.R_END], sign * jac[kind_row]]), 0

        res = newton(fun, np.array(guess, float), tol=tol, lower=np.array([1e-3, -np.inf]),
                     slow_after=SLOW_AFTER, residual=residual)
        # the shot at the answer, when Newton's last evaluation was there
        shot = last.get("shot") if np.array_equal(last.get("x"), res.x) else None
        return res, shot

    def _quick_free_newton(self, kind_row, sign, target, e2, guess, tol, far=False):
        """(result, shot at the answer) of the compiled iteration
        (:func:`hcde.membrane.compiled.free_membrane_newton`), or None where the law has no
        compiled exact shots or the start does not converge quickly and monotonically.
        From a ``far`` guess the iteration runs on the coarse grid first (its answer is
        only the start of the default grid's)."""
        kernels = self.compiled_kernels()
        if kernels is None:
            return None
        x = np.array(guess, dtype=float)
        if x.shape != (2,) or not all(map(math.isfinite, x.tolist())):
            return None
        fn = free_membrane_newton(kernels)
        out, jac, info = np.empty(K.N_OUT), np.zeros((5, 2)), np.empty(FREE_INFO_SIZE)
        args = (self.prestretch, kind_row, sign, float(target), float(e2))

        def run(coarse, x, tol):
            fn(self._mp, COARSE_STEPS if coarse else self.steps, *args, x, tol,
               QUICK_FREE_ITERATIONS, out, jac, info)
            return info[0] == CONVERGED

        x = coarse_start(run, x, self.steps, far)
        if not run(False, x, tol):
            return None
        return (NewtonResult(x, True, float(info[2]), int(info[1]), "converged"),
                Shot(0, out, _NO_COLUMNS))

    def free_state(self, *, volume: float | None = None, apex_height: float | None = None,
                   e2: float = 0.0, guess: tuple[float, float] | None = None,
                   tol: float = 1e-11) -> FreeState:
        """The free membrane at squared field e2 with the given volume or apex height.

        Newton from a spherical-cap guess; if that fails, the membrane is
        inflated in steps from a small bulge (where the cap guess is exact to
        first order), so that any state connected to the flat membrane is found.

        Parameters
        ----------
        volume : float, optional
            Volume of the bulge / A^3 [-].
        apex_height : float, optional
            Apex height above the ring plane / A [-].
        e2 : float, default 0.0
            Squared nominal field, (Phi / (H sqrt(mu/eps)))^2 [-].
        guess : tuple of float, optional
            Start of Newton: (apex stretch, pressure / (mu H / A)); the cap guess by
            default.
        tol : float, default 1e-11
            Newton's tolerance on the residuals (normalised).

        Returns
        -------
        FreeState
            Apex stretch, pressure, volume and apex height (normalised).

        Raises
        ------
        hcde.errors.ConfigError
            If not exactly one of ``volume`` and ``apex_height`` is given.
        hcde.errors.SolverError
            If no equilibrium is found (:class:`~hcde.errors.StretchLimit` near the
            material's limit, :class:`~hcde.errors.NotConverged` otherwise).
        """
        if (volume is None) == (apex_height is None):
            raise ConfigError("free_state needs exactly one of volume or apex_height")
        by_volume = volume is not None
        target = float(volume if by_volume else apex_height)
        row = K.V_END if by_volume else K.Z_END
        what = (f"free membrane (e2 = {e2:g}, "
                + (f"volume {target:g} A^3)" if by_volume else f"apex height {target:g} A)"))
        far = guess is None
        if far:
            guess = self.cap_guess(volume=volume, apex_height=apex_height, e2=e2)
        res, sh = self._free_newton(row, target, e2, guess, tol, far)
        if not res.converged:
            res, sh = self._free_march(row, target, e2, tol, what), None
        if sh is None:
            sh = self.shot(K.APEX, res.x[0], res.x[1], e2)
        if not sh.ok:
            raise status_error(sh.status, what)
        return FreeState(apex_stretch=float(res.x[0]), pressure=float(res.x[1]), e2=e2,
                         volume=sh.volume, apex_height=sh.apex_height, residual=res.residual,
                         out=sh.out)

    def _free_march(self, row, target, e2, tol, what):
        """Inflate from a small bulge to ``target`` with adaptive steps."""
        key = "volume" if row == K.V_END else "apex_height"
        start = 0.02 * target
        res, _ = self._free_newton(row, start, e2, self.cap_guess(**{key: start}, e2=e2), tol)
        if not res.converged:
            raise NotConverged(f"{what}: no equilibrium even for a small bulge ({res.message})")

        def solve(q, guess):
            return self._free_newton(row, q, e2, guess, tol)[0]

        run = march(solve, res.x, start, target, step=0.1 * target, grow=1.5, shrink=0.5,
                    min_step=1e-4 * abs(target),
                    accept=lambda q, trial, guess: bool(trial.converged),
                    solution=lambda trial: trial.x)
        if run.status == REACHED:
            return run.answer
        x, trial = run.x, run.failure
        reached = (f"the inflation stops at {key.replace('_', ' ')} {run.q:.6g} "
                   + ("A^3" if key == "volume" else "A"))
        margin = float(self.material.stretch_margin(x[0], x[0]))
        if margin < 0.1:
            raise StretchLimit(f"{what}: {reached}, where the material nears its stretch "
                               f"limit (margin {margin:.3g} at the apex)")
        if trial is not None and trial.status:
            err = status_error(trial.status, what)
            raise type(err)(f"{err}: {reached}")
        raise NotConverged(f"{what}: {reached} ({trial.message if trial is not None else ''})")

    def stiffness(self, kind: int, s: float, p: float, e2: float = 0.0, B: float = 0.0) -> float:
        """dp/dV along the free membrane's characteristic at fixed e2 (kind APEX).

        With the clamp r(1; s, p) = lambda fixed the characteristic has the
        tangent (ds, dp) = (-r_p, r_s), so dp/dV = r_s / (V_p r_s - V_s r_p).
        Exact derivatives of the discrete map (central differences, error ~1e-10,
        for a user's law without third derivatives).

        Parameters
        ----------
        kind : int
            ``hcde.membrane.kernel.APEX`` (the characteristic of a free membrane).
        s : float
            Apex stretch [-].
        p : float
            Pressure / (mu H / A) [-].
        e2 : float, default 0.0
            Squared nominal field [-].
        B : float, default 0.0
            Reference contact radius / A [-].

        Returns
        -------
        float
            dp/dV in normalised units, (mu H / A) / A^3.

        Raises
        ------
        hcde.errors.SolverError
            If the shot fails.
        """
        sh = self.shot(kind, s, p, e2, B, (0, 1), central=True)
        if not sh.ok:
            raise status_error(sh.status, "stiffness")
        (r_s, r_p), (v_s, v_p) = sh.jac[K.R_END], sh.jac[K.V_END]
        # along the tangent (-r_p, r_s) of the clamp r = lambda; no division by r_p, which
        # vanishes at the flat membrane (r is even in p)
        return r_s / (v_p * r_s - v_s * r_p)


def design_membranes(design, steps: int = DEFAULT_STEPS,
                     bottom_steps: int | None = None) -> tuple[Membrane, Membrane]:
    """The top and bottom :class:`Membrane` of an actuator design (one object for both
    when the design's membranes are identical and on one grid), each in its own
    normalised units; the bottom on ``bottom_steps`` (``steps`` by default)."""
    bottom_steps = steps if bottom_steps is None else bottom_steps
    top = Membrane(design.top.material, design.top.prestretch, steps)
    bottom = top if design.identical and bottom_steps == steps else Membrane(
        design.bottom.material, design.bottom.prestretch, bottom_steps)
    return top, bottom


def state_profiles(top: Membrane, bottom: Membrane, kp: float, st: float, p: float, B: float,
                  sb: float, e2: float) -> tuple[Profile, Profile]:
    """(top, bottom) normalised profiles (own units each) of a solved state of a pair.

    ``kp`` turns the pressure from top units into the bottom's (p_bottom = kp p); the top
    is punched on a contact disc of reference radius B (0: free, from its apex st), the
    bottom free at the squared field e2 from its apex sb.
    """
    kind = K.PUNCH if B > 0 else K.APEX
    return top.profile(kind, st, p, 0.0, B), bottom.profile(K.APEX, sb, kp * p, e2)
