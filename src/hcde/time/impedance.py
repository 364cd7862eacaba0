r"""The fluid's impedance for the membranes' motion, at any frequency and viscosity.

The lens's fluid resists a motion x' exp(i w t) of the membranes (one generalised velocity,
the data of :mod:`hcde.time.lens`) with the force Z(w) x': damping Re Z, added mass
Im Z / w. :func:`fluid_impedance` builds Z from the unsteady Stokes flow in the deformed
lens (:mod:`hcde.time.stokes`) where that is affordable and from its thin-layer form
beyond:

* 0 <= w <= w_s, the Stokes layer delta = sqrt(2 eta / (rho w)) at least
  :data:`THIN_LAYER` times the lens height H: the rational interpolant of the exact
  solves (from the creeping flow at w = 0 up to w_s). All of a grease's range is here.
* w > w_s (thin layers; water above a few hertz): the potential flow's added mass and its
  Stokes layers, i w m_pot + (1 + i) sqrt(rho eta w / 2) S (S the slip of the potential
  flow against the walls, :func:`hcde.time.stokes.inviscid_limit`), plus the constant
  that makes Z continuous at w_s. A constant is the next term of the thin-layer
  expansion: the O(delta / H) correction of the layers' damping, sqrt(w) x w^(-1/2), and
  the bulk dissipation of the irrotational flow are both independent of w. (For water in
  the Table 1 lens the difference c - c_layer is -2.7e-5 N s/m within 2 % from 10 Hz to
  1 kHz, delta / H from 0.05 to 0.005.)

The mesh is graded for the thinnest layer it meets (at w_s or the highest frequency
asked), so an exact solve never needs the tens of layers a 1 kHz water flow would.

A time integration needs Z as states: :meth:`FluidImpedance.realization` fits the
Stieltjes form of the exact problem,

    Z(w) ~ c0 + i w m_inf + sum_k a_k nu_k i w / (nu_k + i w),   a_k >= 0,

(creeping damping c0, high-frequency mass m_inf, relaxing masses a_k at rates nu_k; the
exact Z has this form over the discrete Stokes modes), by non-negative least squares on
log-spaced rates: each term is passive, stores a_k z_k^2 / 2 and dissipates
a_k nu_k (x' - z_k)^2 with z_k' = nu_k (x' - z_k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde.errors import ConfigError
from hcde.time.lens import Lens
from hcde.time.stokes import DEFAULT_MESH, inviscid_limit, lens_impedance, lens_mesh, stokes_layer

#: delta / H below which the thin-layer form takes over from the exact solves
THIN_LAYER = 0.1
#: tolerance of the rational sweep of the exact solves (relative)
SWEEP_TOL = 1e-5
#: wall cells per Stokes layer of the exact solves' grading: at delta / H = THIN_LAYER one
#: cell per layer moves the Table 1 lens's damping by 0.09 % from two cells, at a third of
#: the unknowns
CELLS_PER_DELTA = 1.0


@dataclass(frozen=True)
class FluidImpedance:
    """Z(w) of the lens for one motion of the membranes (SI, per unit of the motion's data).

    Call it with angular frequencies [rad/s] for Z [N s/m per unit data^2], complex.
    """

    density: float  #: rho [kg/m^3]
    viscosity: float  #: eta [Pa s]
    height: float  #: H, the largest gap of the lens [m]
    creeping_damping: float  #: c0 = Z(0) [N s/m per unit data^2]
    creeping_mass: float  #: m0 = lim Im Z / w at w -> 0 [kg per unit data^2]
    switch: float  #: w_s [rad/s]: exact solves below, the thin-layer form above (inf: none)
    potential_mass: float = math.nan  #: m_pot of the potential flow (thin-layer form)
    slip: float = math.nan  #: S [m^2 per unit data^2] of the potential flow (thin-layer form)
    offset: complex = 0j  #: the constant of the thin-layer form that meets Z(w_s)
    model: object = field(default=None, repr=False)  #: the exact solves' interpolant
    details: dict = field(default_factory=dict, repr=False)  #: mesh, solves, times
    reach: float = math.inf  #: the highest angular frequency Z is known at [rad/s]

    def __call__(self, omega) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, float))
        if np.any(~np.isfinite(w)) or np.any(w < 0):
            raise ConfigError("fluid impedance: angular frequencies must be finite and >= 0")
        if np.any(w > self.reach * (1 + 1e-9)):
            raise ConfigError(f"fluid impedance: known up to {self.reach:.6g} rad/s only (the "
                              "exact solves' reach: build it with a larger omega_max)")
        Z = np.empty(w.shape, complex)
        low = w <= self.switch
        if np.any(low):
            if self.model is None:
                Z[low] = self.creeping_damping + 1j * w[low] * self.creeping_mass
            else:
                Z[low] = self.model(w[low])
        if np.any(~low):
            Z[~low] = self.thin_layer(w[~low]) + self.offset
        return Z

    def thin_layer(self, omega) -> np.ndarray:
        """i w m_pot + (1 + i) sqrt(rho eta w / 2) S: the potential flow and its layers."""
        w = np.asarray(omega, float)
        return (1j * w * self.potential_mass
                + (1 + 1j) * np.sqrt(0.5 * self.density * self.viscosity * w) * self.slip)

    def damping(self, omega) -> np.ndarray:
        """Re Z [N s/m per unit data^2]."""
        return self(omega).real

    def added_mass(self, omega) -> np.ndarray:
        """Im Z / w [kg per unit data^2] (the creeping mass at w = 0)."""
        w = np.atleast_1d(np.asarray(omega, float))
        Z = self(w)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, Z.imag / np.where(w > 0, w, 1.0), self.creeping_mass)

    def realization(self, omega_min: float, omega_max: float, *, per_decade: int = 3,
                    samples: int = 24, rates=None) -> Realization:
        """The states that give Z over [omega_min, omega_max] [rad/s] in time (see the
        module docstring): c0 and m_inf exact, the relaxing masses by non-negative least
        squares on rates ``per_decade`` per decade spanning the band a decade beyond each
        side, fitted at ``samples`` per decade in the band. The fit's largest relative
        miss of |Z| in the band is ``Realization.error``."""
        lo, hi = float(omega_min), float(omega_max)
        if not 0 < lo < hi:
            raise ConfigError(f"realization: need 0 < omega_min < omega_max, got {lo}, {hi}")
        # lazy: scipy's submodules cost at import, and only the time integration needs it
        from scipy.optimize import nnls

        w = np.logspace(math.log10(lo), math.log10(hi), max(8, int(samples * math.log10(hi / lo))))
        Z = self(w)
        c0 = self.creeping_damping
        m_inf = self.high_frequency_mass(hi)
        n = max(2, int(round(per_decade * (math.log10(hi / lo) + 2))))
        nu = np.logspace(math.log10(lo) - 1, math.log10(hi) + 1, n)  # the same for any motion
        s = 1j * w[:, None]
        basis = nu[None, :] * s / (nu[None, :] + s)  # per unit a_k
        target = Z - c0 - 1j * w * m_inf
        scale = np.abs(Z)
        A = np.vstack([(basis.real / scale[:, None]), (basis.imag / scale[:, None])])
        b = np.concatenate([target.real / scale, target.imag / scale])
        a, _ = nnls(A, b)
        keep = a > 0
        fit = c0 + 1j * w * m_inf + basis[:, keep] @ a[keep]
        err = float(np.max(np.abs(fit - Z) / np.abs(Z)))
        if rates is not None:  # every rate of the fit, masses 0 included (to combine motions)
            return Realization(c0, m_inf, tuple(a), tuple(nu), err, (lo, hi))
        return Realization(c0, m_inf, tuple(a[keep]), tuple(nu[keep]), err, (lo, hi))

    def high_frequency_mass(self, omega: float) -> float:
        """The mass the fluid keeps at high frequency: m_pot where the thin-layer form
        applies, else the interpolant's Im Z / w at ``omega`` (creeping flows)."""
        if math.isfinite(self.potential_mass):
            return self.potential_mass
        return float(self.added_mass([omega])[0])


@dataclass(frozen=True)
class Realization:
    """Z(w) ~ c0 + i w m_inf + sum_k a_k nu_k i w / (nu_k + i w), a_k >= 0 (SI)."""

    damping: float  #: c0 [N s/m per unit data^2]
    mass: float  #: m_inf [kg per unit data^2]
    masses: tuple  #: a_k [kg per unit data^2], > 0
    rates: tuple  #: nu_k [1/s]
    error: float  #: the largest relative miss of |Z| in the band [-]
    band: tuple  #: (omega_min, omega_max) [rad/s]

    def __call__(self, omega) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, float))
        s = 1j * w
        out = self.damping + s * self.mass
        for a, nu in zip(self.masses, self.rates):
            out = out + a * nu * s / (nu + s)
        return out

    @property
    def all_masses(self) -> tuple:
        return self.masses

    @property
    def low_frequency_mass(self) -> float:
        """m_inf + sum a_k: the mass the states carry as w -> 0 [kg per unit data^2]."""
        return self.mass + float(sum(self.masses))


def fluid_impedance(lens: Lens, top_rate, bottom_rate, *, density: float, viscosity: float,
                    omega_max: float, top_tangential=None, bottom_tangential=None,
                    mesh: tuple[int, int] = DEFAULT_MESH, thin_layer: float = THIN_LAYER,
                    cells_per_delta: float = CELLS_PER_DELTA, refine: int = 0) -> FluidImpedance:
    """The fluid's :class:`FluidImpedance` for the membranes' motion (see the module docstring).

    Parameters
    ----------
    lens : Lens
        The deformed lens [m].
    top_rate, bottom_rate : callable or array
        w(r) per unit motion (:func:`hcde.time.stokes.lens_impedance`).
    density : float
        rho [kg/m^3], > 0.
    viscosity : float
        eta [Pa s], >= 0 (0: the potential flow alone, no damping).
    omega_max : float
        The highest angular frequency of interest [rad/s], > 0: the exact solves cover
        [0, min(omega_max, w_s)].
    top_tangential, bottom_tangential : callable or array, optional
        The membranes' tangential material velocity per unit motion (default 0).
    mesh : (int, int)
        (columns, layers) of the lens mesh before the wall grading.
    thin_layer : float
        delta / H at which the thin-layer form takes over, > 0 (small values mean fine
        meshes: the grading follows the thinnest layer solved exactly).
    cells_per_delta, refine : float, int
        The wall grading and uniform refinement of the mesh
        (:func:`hcde.time.stokes.lens_impedance`), for convergence studies.
    """
    return fluid_impedances(lens, [(top_rate, bottom_rate, top_tangential, bottom_tangential)],
                            density=density, viscosity=viscosity, omega_max=omega_max,
                            mesh=mesh, thin_layer=thin_layer, cells_per_delta=cells_per_delta,
                            refine=refine)[0]


def fluid_impedances(lens: Lens, motions, *, density: float, viscosity: float,
                     omega_max: float, mesh: tuple[int, int] = DEFAULT_MESH,
                     thin_layer: float = THIN_LAYER, cells_per_delta: float = CELLS_PER_DELTA,
                     refine: int = 0) -> list[FluidImpedance]:
    """:func:`fluid_impedance` of several motions (top_rate, bottom_rate, top_tangential,
    bottom_tangential) of the membranes on one mesh: each exact solve's factorisation serves
    them all."""
    if not (math.isfinite(density) and density > 0):
        raise ConfigError(f"fluid impedance: density must be > 0 kg/m^3, got {density!r}")
    if not (math.isfinite(viscosity) and viscosity >= 0):
        raise ConfigError(f"fluid impedance: viscosity must be >= 0 Pa s, got {viscosity!r}")
    if not (math.isfinite(omega_max) and omega_max > 0):
        raise ConfigError(f"fluid impedance: omega_max must be > 0 rad/s, got {omega_max!r}")
    if not (math.isfinite(thin_layer) and thin_layer > 0):
        raise ConfigError(f"fluid impedance: thin_layer must be > 0, got {thin_layer!r}")
    H = lens_mesh(lens, mesh[0], 1).height

    def potential(motion):
        tr, br, tt, bt = motion
        return inviscid_limit(lens, tr, br, density=density, mesh=mesh, refine=refine,
                              top_tangential=tt, bottom_tangential=bt)

    if viscosity == 0.0:
        out = []
        for motion in motions:
            pf = potential(motion)
            m = pf["added_mass"]
            out.append(FluidImpedance(density, 0.0, H, 0.0, m, 0.0, m, pf["slip_integral"], 0j,
                                      details={"potential_flow": {"dofs": pf["dofs"]}}))
        return out
    switch = 2.0 * viscosity / (density * (thin_layer * H) ** 2)
    top = min(float(omega_max), switch)
    omegas = np.concatenate([[0.0], np.geomspace(1e-2 * top, top, 25)])
    (tr, br, tt, bt), rest = motions[0], list(motions[1:])
    out = lens_impedance(lens, tr, br, omegas, density=density, viscosity=viscosity, mesh=mesh,
                         sweep="rational", sweep_tol=SWEEP_TOL, cells_per_delta=cells_per_delta,
                         refine=refine, top_tangential=tt, bottom_tangential=bt, also=rest)
    details = {k: out[k] for k in ("lens_height", "mesh_size", "wall_cell", "elements",
                                   "velocity_dofs", "pressure_dofs", "layers_used",
                                   "columns_used", "solves", "sweep_error", "time_assembly",
                                   "time_solves")}
    each = [{"damping": out["damping"], "added_mass": out["added_mass"], "model": out["model"],
             "flux_imbalance": out["flux_imbalance"]}] + out["also"]
    result = []
    for motion, e in zip(motions, each):
        d = {**details, "flux_imbalance": e["flux_imbalance"]}
        c0, m0 = float(e["damping"][0]), float(e["added_mass"][0])
        if omega_max <= switch:
            result.append(FluidImpedance(density, viscosity, H, c0, m0, math.inf,
                                         model=e["model"], details=d, reach=float(omega_max)))
            continue
        pf = potential(motion)
        fi = FluidImpedance(density, viscosity, H, c0, m0, switch, pf["added_mass"],
                            pf["slip_integral"], 0j, e["model"], d)
        offset = complex(e["model"](switch)[0] - fi.thin_layer(switch))
        d["thin_layer_offset"] = [offset.real, offset.imag]
        d["stokes_layer_at_switch"] = float(stokes_layer(switch, density, viscosity))
        result.append(FluidImpedance(density, viscosity, H, c0, m0, switch, pf["added_mass"],
                                     pf["slip_integral"], offset, e["model"], d))
    return result


@dataclass(frozen=True)
class ImpedanceMatrix:
    """The 2 x 2 impedance of two motions a, b of the membranes (SI, per unit of each):
    Z_aa, Z_bb and Z_ab from the impedances of a, b and a + s b (Z is a quadratic form of the
    motion: Z(a + s b) = Z_aa + 2 s Z_ab + s^2 Z_bb; s scales b to a's size)."""

    a: FluidImpedance
    b: FluidImpedance
    both: FluidImpedance  #: of a + scale b
    scale: float

    def __call__(self, omega) -> np.ndarray:
        """Z(w), shape (len(w), 2, 2), complex symmetric."""
        Za, Zb, Zc = self.a(omega), self.b(omega), self.both(omega)
        s = self.scale
        Zab = (Zc - Za - s * s * Zb) / (2.0 * s)
        out = np.empty((Za.size, 2, 2), complex)
        out[:, 0, 0], out[:, 1, 1] = Za, Zb
        out[:, 0, 1] = out[:, 1, 0] = Zab
        return out

    @property
    def creeping_damping(self) -> np.ndarray:
        return self(np.array([0.0]))[0].real

    @property
    def reach(self) -> float:
        return min(self.a.reach, self.b.reach, self.both.reach)

    @property
    def viscosity(self) -> float:
        return self.a.viscosity

    @property
    def density(self) -> float:
        return self.a.density

    def high_frequency_mass(self, omega: float) -> np.ndarray:
        """The mass matrix the fluid keeps at high frequency (2 x 2) [kg per unit^2]."""
        ma, mb, mc = (f.high_frequency_mass(omega) for f in (self.a, self.b, self.both))
        s = self.scale
        mab = (mc - ma - s * s * mb) / (2 * s)
        return np.array([[ma, mab], [mab, mb]])

    def realization(self, omega_min: float, omega_max: float, **options) -> MatrixRealization:
        """States for a time integration: each of a, b and a + s b realised on the same
        rates (:meth:`FluidImpedance.realization`), their masses combined into 2 x 2 ones,
        each kept positive semi-definite (the off-diagonal clipped to the diagonal's
        geometric mean: the states stay passive)."""
        ra, rb, rc = (f.realization(omega_min, omega_max, rates=_RATES, **options)
                      for f in (self.a, self.b, self.both))
        s = self.scale

        def combine(xa, xb, xc):
            xab = (xc - xa - s * s * xb) / (2 * s)
            lim = math.sqrt(max(xa, 0.0) * max(xb, 0.0))
            return np.array([[xa, max(-lim, min(lim, xab))], [max(-lim, min(lim, xab)), xb]])

        nu = np.array(ra.rates)
        masses = [combine(x, y, z) for x, y, z in zip(ra.all_masses, rb.all_masses, rc.all_masses)]
        keep = [k for k, m in enumerate(masses) if np.any(m != 0.0)]
        C0 = combine(ra.damping, rb.damping, rc.damping)
        Minf = combine(ra.mass, rb.mass, rc.mass)
        mr = MatrixRealization(C0, Minf, tuple(masses[k] for k in keep), tuple(nu[keep]),
                               (omega_min, omega_max))
        w = np.logspace(math.log10(omega_min), math.log10(omega_max), 40)
        Z, F = self(w), mr(w)
        mr_err = float(np.max(np.abs(F - Z)) / np.max(np.abs(Z)))
        return MatrixRealization(C0, Minf, mr.masses, mr.rates, mr.band, mr_err)


#: a marker: realise on the rates of the first fit
_RATES = "shared"


@dataclass(frozen=True)
class MatrixRealization:
    """Z(w) ~ C0 + i w M_inf + sum_k A_k nu_k i w / (nu_k + i w), A_k 2 x 2 positive
    semi-definite (SI)."""

    damping: np.ndarray  #: C0 (2, 2)
    mass: np.ndarray  #: M_inf (2, 2)
    masses: tuple  #: A_k (2, 2) each
    rates: tuple  #: nu_k [1/s]
    band: tuple  #: [rad/s]
    error: float = math.nan  #: largest miss in the band, relative to the largest entry

    def __call__(self, omega) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, float))
        s = (1j * w)[:, None, None]
        out = self.damping[None] + s * self.mass[None]
        for A, nu in zip(self.masses, self.rates):
            out = out + A[None] * nu * s / (nu + s)
        return out


__all__ = ["THIN_LAYER", "FluidImpedance", "ImpedanceMatrix", "MatrixRealization", "Realization",
           "fluid_impedance", "fluid_impedances"]
