r"""Unsteady Stokes flow in the deformed lens: the fluid's complex generalised impedance.

Geometry and motion: :mod:`hcde.time.lens` (the lens, the rates w(r) per unit
generalised velocity x', the material's tangential velocity v_t).

Equations
---------
Small-amplitude oscillatory flow u e^{i omega t}, p e^{i omega t} of a
Newtonian fluid (density rho, viscosity eta), linearised about the lens at
rest (the convective term is second order in the amplitude):

    i omega rho u = div sigma,   sigma = -p I + 2 eta e(u),   div u = 0,

with e(u) = (grad u + grad u^T)/2. Axisymmetric without swirl, u = (u_r, u_z)(r, z):
e_rr = u_r,r, e_zz = u_z,z, e_tt = u_r / r (hoop), e_rz = (u_r,z + u_z,r)/2.

Boundary conditions (no slip to the material velocity of each wall)
-------------------------------------------------------------------
* Membranes: u = V, the membrane material velocity per unit x'. Its normal
  part is fixed by the surface's motion: V.n = w n_z, i.e.
  V = w (-Z', 1)/(1 + Z'^2) + v_t (1, Z')/sqrt(1 + Z'^2),
  where v_t is the material velocity along the unit tangent
  t = (1, Z')/sqrt(1 + Z'^2) (pointing away from the axis). v_t is NOT fixed
  by the surface's shape change (the material can slide within the surface):
  it comes from the membrane mechanics (the quasi-static mode's material velocity
  (v_r, v_z): :func:`hcde.time.lens.tangential_from_material`). Default
  v_t = 0: the material moves along the surface normal. The other natural
  choice, v_r = 0 (material moving vertically), is
  :func:`hcde.time.lens.vertical_tangential`. Both vanish at the ring (clamped material).
* Rigid annulus (rings of different radii) and the rings: u = 0.
* Axis r = 0: u_r = 0 (regularity); u_z free (natural).
* An open outlet (only in the internal squeeze-film check): sigma n = 0.

Weak form (per radian; the 2 pi is put back in the outputs)
------------------------------------------------------------
Find u (= V on the walls), p with, for all v vanishing on the walls, all q:

    i omega rho m(u, v) + eta k(u, v) + b(v, p) = 0,    b(u, q) = 0,
    m(u, v) = int (u_r v_r + u_z v_z) r dr dz,
    k(u, v) = int [2 (u_r,r v_r,r + u_z,z v_z,z + u_r v_r / r^2)
                   + (u_r,z + u_z,r)(v_r,z + v_z,r)] r dr dz,
    b(u, q) = -int q (u_r,r + u_r / r + u_z,z) r dr dz.

(The symmetric-gradient form, so that the boundary reaction is the physical
traction sigma n; the u_r v_r / r^2 term is the hoop strain rate.) Taylor-Hood
P2/P1 on an isoparametric (quadratic, MeshTri2) mesh of columns in r and
layers between the surfaces, graded towards the walls for thin Stokes layers
(:func:`lens_mesh`). The matrices K, M, B are assembled once per mesh; for
each omega the sparse complex system with (eta K + i omega rho M) is solved
(scaled as K + i beta M with beta = omega rho / eta = 2 / delta^2, so that
Z = eta Z^(beta): the same mesh serves every fluid). The pressure's constant
is fixed at one node; this is consistent because the discrete boundary data
are made to carry exactly zero net discrete flux (a uniform normal velocity
on the membranes removes the O(h^3) imbalance of the interpolated data;
reported as ``flux_imbalance``).

Outputs
-------
The generalised force of the fluid on the membranes is -Z x', with the
impedance

    Z(omega) = 2 pi int_walls (sigma n) . V r ds      (x' = 1)
             = 2 eta int e(u):conj(e(u)) dV  +  i omega rho int |u|^2 dV

(power identity: multiply the momentum equation by conj(u), V real).
Hence c(omega) = Re Z [N s/m], the dissipation, and m(omega) = Im Z / omega
= rho int |u|^2 dV [kg], the kinetic energy of the complex field. On the
discrete system the reaction at the Dirichlet dofs dotted with their values
equals the discrete energy U^H (eta K + i omega rho M) U exactly (the
divergence rows vanish), so c and m are computed as 2 pi eta U^H K U and
2 pi rho U^H M U: non-negative, defined at omega = 0, and converging at the
energy rate. The boundary-traction integral (reported as
``impedance_traction``) converges more slowly (pressure and velocity
gradients on the boundary) and is only a diagnostic.

At omega = 0 the flow is creeping: Z = c_0, real, proportional to eta. The
added mass reported there is the limit lim_{omega->0} Im Z / omega =
rho int |u_0|^2 dV of the creeping field u_0 (dZ/d(i omega) at 0, by the
stationarity of the energy), which is >= the potential-flow added mass
(Kelvin's minimum-energy theorem: u_0 has the same normal wall velocity).

As eta -> 0 at fixed omega (Stokes layer delta = sqrt(2 eta / (rho omega))
thin against the lens height H), m -> the potential-flow added mass
(:func:`hcde.time.fluid.potential_flow`) with an O(delta / H) correction, and
c -> sqrt(rho eta omega / 2) S, S = int |u_t,potential - V_t|^2 dS the
slip of the potential flow against the walls (the Stokes layers).

Accuracy of the default mesh (64 columns, 8 layers, automatic wall grading with
two cells per Stokes layer at the apex gap): c within 1e-5 in creeping flow and
within 1 % down to delta / H ~ 0.002 (the error grows as delta / H falls, set by
the radial resolution: raise the columns below that); m within 1e-5 throughout.
Observed convergence under uniform refinement: O(h^4) for c and m (energy
rate), O(h^2) for the boundary-traction integral. The tests check the rates (``tests/time/test_stokes.py``).

Many frequencies: ``sweep="rational"`` (automatic beyond 24 omegas) fits an AAA
rational interpolant through a few exact solves (see :func:`lens_impedance`).

Units: SI throughout (m, s, kg, Pa s, rad/s).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, replace

import numpy as np

from hcde import limits
from hcde.errors import ConfigError, SolverError
from hcde.time.lens import Lens, column_radii, lens_grid, surface_function

#: (columns, layers) of the default lens mesh
DEFAULT_MESH = (64, 8)
#: largest ratio of neighbouring layer thicknesses in the wall grading
GROWTH = 1.25
#: wall cells per Stokes-layer thickness delta at the apex gap (automatic grading)
CELLS_PER_DELTA = 2.0


def layer_fractions(layers: int, wall_cell: float | None = None, refine: int = 0,
                    growth: float = GROWTH) -> np.ndarray:
    """Node fractions t in [0, 1] across the lens (0 bottom, 1 top), symmetric.

    layers : int
        Layers of the uniform mesh; the central cells have thickness ~1/layers.
    wall_cell : float or None
        Thickness of the cell at each wall as a fraction of the local height; None (or
        >= 1/layers): uniform. Otherwise the cells grow geometrically (ratio <= ``growth``)
        from ``wall_cell`` to ~1/layers; extra layers are added as needed.
    refine : int
        Each cell is split in 2**refine along the same smooth (PCHIP) map of the base
        distribution, for mesh-convergence studies.
    """
    sc = 1.0 / layers
    if wall_cell is None or wall_cell >= sc:
        t = np.linspace(0.0, 1.0, layers + 1)
    else:
        while True:
            ng = max(1, math.ceil(math.log(sc / wall_cell) / math.log(growth)))
            q = (sc / wall_cell) ** (1.0 / ng)
            cells = wall_cell * q ** np.arange(ng)
            g = float(cells.sum())
            if 1.0 - 2.0 * g >= 2.0 * sc:
                break
            sc *= 0.9
        nc = max(2, int(math.ceil((1.0 - 2.0 * g) / sc - 1e-9)))
        sizes = np.concatenate([cells, np.full(nc, (1.0 - 2.0 * g) / nc), cells[::-1]])
        t = np.concatenate([[0.0], np.cumsum(sizes)])
        t /= t[-1]
    if refine:
        xi = np.linspace(0.0, 1.0, t.size)
        n = (t.size - 1) * 2 ** refine
        from scipy.interpolate import PchipInterpolator  # lazy: scipy's submodules

        t = PchipInterpolator(xi, t)(np.linspace(0.0, 1.0, n + 1))
        t[0], t[-1] = 0.0, 1.0
    return t


@dataclass(frozen=True)
class LensMesh:
    """A triangulated lens: the isoparametric scikit-fem mesh and its boundary facets.

    mesh : skfem.MeshTri2, coordinates (r, z) [m]
    top, bottom, wall, axis : arrays of facet indices (membranes, rigid annulus, r = 0)
    t : array, the layer fractions; radii : array, the column radii [m]
    height : float, largest gap Z_top - Z_bottom over the columns [m]
    wall_cell : float, thinnest cell at the walls [m] (at the largest gap)
    size : float, largest edge (chord) [m]
    """

    mesh: object
    top: np.ndarray
    bottom: np.ndarray
    wall: np.ndarray
    axis: np.ndarray
    t: np.ndarray
    radii: np.ndarray
    height: float
    wall_cell: float
    size: float

    @property
    def elements(self) -> int:
        return int(self.mesh.t.shape[1])


def lens_mesh(lens: Lens, columns: int = DEFAULT_MESH[0], layers: int = DEFAULT_MESH[1], *,
              wall_cell: float | None = None, refine: int = 0, growth: float = GROWTH
              ) -> LensMesh:
    """Quadratic (isoparametric) triangles in columns of r, layers between the surfaces.

    Parameters
    ----------
    lens : Lens
    columns : int
        Columns from the axis to the outer ring (graded as r = a sin(pi s / 2), finer at
        the ring), before ``refine``.
    layers : int
        Layers of the uniform layer distribution, before ``refine``.
    wall_cell : float or None
        Wall-cell thickness as a fraction of the local gap (see :func:`layer_fractions`).
    refine : int
        Uniform refinement levels (columns and layers times 2**refine along the same maps).
    growth : float
        Largest thickness ratio of neighbouring layers in the wall grading.

    The mesh is the image of a structured (r, t) grid under
    (r, t) -> (r, Z_bottom(r) + t (Z_top(r) - Z_bottom(r))), the midside nodes mapped too,
    so the membranes are represented to third order. The last column closes in a fan at
    the outer ring, where both surfaces meet z = 0.
    """
    # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
    from skfem import MeshTri, MeshTri2

    columns = limits.check("mesh_columns", columns, "lens mesh columns")
    layers = limits.check("mesh_layers", layers, "lens mesh layers")
    z_top, z_bottom = lens.surfaces()
    grid = lens_grid(lens, column_radii(lens.top_radius, lens.bottom_radius, int(columns), refine),
                     layer_fractions(int(layers), wall_cell, refine, growth))
    r, t, pts = grid.radii, grid.t, grid.points
    L = t.size - 1
    nc = len(r) - 1  # columns of nodes before the rim node
    par_r = np.concatenate([np.repeat(r[:-1], L + 1), [r[-1]]])
    par_t = np.concatenate([np.tile(t, nc), [np.nan]])  # the rim: any t
    m1 = MeshTri(pts.T.copy(), grid.triangles.T.copy())
    m2 = MeshTri2.from_mesh(m1)
    nv = m1.p.shape[1]
    f = m2.facets
    tr = 0.5 * (par_r[f[0]] + par_r[f[1]])
    t0, t1 = par_t[f[0]], par_t[f[1]]
    t0 = np.where(np.isnan(t0), t1, t0)
    t1 = np.where(np.isnan(t1), t0, t1)
    tt = 0.5 * (t0 + t1)
    doflocs = m2.doflocs.copy()
    doflocs[0, nv:] = tr
    doflocs[1, nv:] = z_bottom(tr) + tt * (z_top(tr) - z_bottom(tr))
    mesh = replace(m2, doflocs=doflocs)

    is_top = np.zeros(nv, bool)
    is_bot = np.zeros(nv, bool)
    is_top[grid.top_nodes] = True
    is_bot[grid.bottom_nodes] = True
    bf = mesh.boundary_facets()
    a_, b_ = mesh.facets[0, bf], mesh.facets[1, bf]
    mid = 0.5 * (pts[a_, 0] + pts[b_, 0])
    on_axis = (pts[a_, 0] == 0.0) & (pts[b_, 0] == 0.0)
    on_top = is_top[a_] & is_top[b_] & ~on_axis
    on_bot = is_bot[a_] & is_bot[b_] & ~on_axis
    top = bf[on_top & (mid < lens.top_radius)]
    bottom = bf[on_bot & (mid < lens.bottom_radius)]
    wall = bf[(on_top & (mid >= lens.top_radius)) | (on_bot & (mid >= lens.bottom_radius))]
    axis = bf[on_axis]
    if top.size + bottom.size + wall.size + axis.size != bf.size:
        raise SolverError("lens mesh: unclassified boundary facets")
    edges = pts[mesh.facets[1]] - pts[mesh.facets[0]]
    gap = grid.gap
    return LensMesh(mesh, top, bottom, wall, axis, t, r, float(gap.max()),
                    float(np.min(np.diff(t)) * gap.max()), float(np.max(np.hypot(*edges.T))))


# ----------------------------------------------------------------------------------------
# the Stokes system
# ----------------------------------------------------------------------------------------

class StokesSystem:
    """Taylor-Hood P2/P1 matrices of the axisymmetric unsteady Stokes problem on one mesh.

    K (viscous, without eta), M (mass, without rho), B (divergence, P1 x P2), per radian,
    assembled once on the mesh scaled by 1/length (stored dimensionless: K = L K^,
    M = L^3 M^, B = L^2 B^). :meth:`prepare` fixes the Dirichlet dofs, :meth:`solve`
    solves for their values at beta = omega rho / eta [1/m^2], :meth:`energies` and
    :meth:`reaction` give the (dimensional) power integrals. Velocity dofs interleave
    (u_r, u_z) per scalar P2 node: 2k, 2k + 1 for node k of ``mesh.doflocs``.

    Parameters
    ----------
    mesh : skfem mesh (MeshTri2 or MeshTri), coordinates (r, z) [m]
    intorder : int
        Quadrature order of the cell integrals.
    length : float, optional
        The length scale L [m] (default: the largest coordinate).
    """

    def __init__(self, mesh, intorder: int = 6, length: float | None = None):
        # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
        from skfem import Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, asm

        self.mesh = mesh
        self.length = float(np.max(np.abs(mesh.doflocs))) if length is None else float(length)
        # assembled on the mesh scaled by 1 / length (conditioning); dimensional on return
        self.scaled = replace(mesh, doflocs=mesh.doflocs / self.length)
        self.bu = Basis(self.scaled, ElementVector(ElementTriP2()), intorder=intorder)
        self.bp = self.bu.with_element(ElementTriP1())

        @BilinearForm
        def visc(u, v, w):
            r = w.x[0]
            gu, gv = u.grad, v.grad
            return (2.0 * (gu[0][0] * gv[0][0] + gu[1][1] * gv[1][1] + u[0] * v[0] / r ** 2)
                    + (gu[0][1] + gu[1][0]) * (gv[0][1] + gv[1][0])) * r

        @BilinearForm
        def mass(u, v, w):
            return (u[0] * v[0] + u[1] * v[1]) * w.x[0]

        @BilinearForm
        def div(u, q, w):
            r = w.x[0]
            return -(u.grad[0][0] * r + u[0] + u.grad[1][1] * r) * q

        # dimensionless K^, M^, B^: K = L K^ [m], M = L^3 M^ [m^3], B = L^2 B^ [m^2]
        self.K = asm(visc, self.bu).tocsr()
        self.M = asm(mass, self.bu).tocsr()
        self.B = asm(div, self.bu, self.bp).tocsr()  # (Np, Nu)
        self.b0 = np.asarray(self.B.sum(axis=0)).ravel()  # -(outward flux) / L^2 per dof value
        self._pattern = None

    @property
    def nu(self) -> int:
        return int(self.bu.N)

    @property
    def np_(self) -> int:
        return int(self.bp.N)

    def prepare(self, dirichlet: np.ndarray, pin_pressure: bool = True):
        """Fix the Dirichlet velocity dofs (and whether the pressure's constant is pinned)
        and build the block matrices S0 = [[K_II, B_I^T], [B_I, 0]], SM = [[M_II, 0], [0, 0]]
        on one sparsity pattern, so that S(beta) = S0 + i beta SM costs one vector sum."""
        import scipy.sparse as sp  # lazy: scipy's submodules cost at import

        D = np.unique(np.asarray(dirichlet, np.int64))
        free = np.setdiff1d(np.arange(self.nu), D)
        pfree = np.arange(1, self.np_) if pin_pressure else np.arange(self.np_)
        Kii = self.K[free][:, free]
        Mii = self.M[free][:, free]
        Bi = self.B[pfree][:, free]
        nI, nP = free.size, pfree.size
        Z = sp.csr_matrix((nP, nP))
        S0 = sp.bmat([[Kii, Bi.T], [Bi, Z]], format="csc")
        SM = sp.bmat([[Mii, None], [None, Z]], format="csc")
        C = (S0 + 1j * SM).tocsc()  # the union pattern (no cancellation: real + imaginary)
        C.sort_indices()
        S0 = sp.csc_matrix((C.data.real.copy(), C.indices, C.indptr), shape=C.shape)
        SM = sp.csc_matrix((C.data.imag.copy(), C.indices, C.indptr), shape=C.shape)
        self._pattern = dict(D=D, free=free, pfree=pfree, S0=S0, SM=SM, nI=nI,
                             K_ID=self.K[free][:, D], M_ID=self.M[free][:, D],
                             B_D=self.B[pfree][:, D])

    def solve(self, beta: float, values: np.ndarray):
        """Velocity U [per unit x'] and P / eta [1/m] (per unit x') for the Dirichlet values
        ``values`` (real, on the dofs given to :meth:`prepare`); beta = omega rho / eta
        [1/m^2]. One sparse LU (SuperLU, COLAMD ordering) of the complex block system."""
        return self.solve_many(beta, [values])[0]

    def solve_many(self, beta: float, value_sets) -> list:
        """:meth:`solve` for several sets of Dirichlet values on the same dofs: one LU."""
        # lazy: scipy's submodules cost at import, and only the lens's flow needs them
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu  # lazy: as above

        pat = self._pattern
        D, free, pfree, nI = pat["D"], pat["free"], pat["pfree"], pat["nI"]
        bh = beta * self.length ** 2
        if bh == 0.0:
            S = pat["S0"]
        else:
            S = sp.csc_matrix((pat["S0"].data + 1j * bh * pat["SM"].data, pat["S0"].indices,
                               pat["S0"].indptr), shape=pat["S0"].shape)
        lu = splu(S, permc_spec="COLAMD")
        out = []
        for values in value_sets:
            if bh == 0.0:
                rhs = -np.concatenate([pat["K_ID"] @ values, pat["B_D"] @ values])
            else:
                rhs = -np.concatenate([(pat["K_ID"] + 1j * bh * pat["M_ID"]) @ values,
                                       (pat["B_D"] @ values).astype(complex)])
            x = lu.solve(rhs)
            x = x + lu.solve(rhs - S @ x)  # one step of iterative refinement
            U = np.zeros(self.nu, dtype=x.dtype)
            U[D] = values
            U[free] = x[:nI]
            P = np.zeros(self.np_, dtype=x.dtype)
            P[pfree] = x[nI:] / self.length
            out.append((U, P))
        return out

    def energies(self, U):
        """(U^H K U [m], U^H M U [m^3]) per radian, U per unit x'."""
        L = self.length
        return (L * float(np.real(np.vdot(U, self.K @ U))),
                L ** 3 * float(np.real(np.vdot(U, self.M @ U))))

    def reaction(self, beta: float, U, P):
        """U_D . R_D / eta [m] per radian: R = (eta K + i omega rho M) U + B^T P the discrete
        reaction at the Dirichlet dofs (P / eta [1/m] as from :meth:`solve`)."""
        D = self._pattern["D"]
        L = self.length
        R = (L * (self.K @ U + 1j * beta * L ** 2 * (self.M @ U)) + L ** 2 * (self.B.T @ P))[D]
        return complex(np.dot(U[D], R))


def surface_dofs(system, facets):
    """Scalar node indices (vertices and midside nodes) of the facets."""
    mesh = system.mesh
    nv = system.bu.nodal_dofs.shape[1]
    return np.unique(np.concatenate([mesh.facets[0, facets], mesh.facets[1, facets],
                                     nv + np.asarray(facets)]))


def _boundary_data(system, lm: LensMesh, lens: Lens, rates, tangentials):
    """(Dirichlet dofs, their values [-], the relative net flux of the data before balancing,
    the outward fluxes of the top and bottom data [m^2 per unit length scale^2])."""
    bu = system.bu
    nv = bu.nodal_dofs.shape[1]
    locs = system.mesh.doflocs  # scalar node k: vector dofs 2k (r), 2k + 1 (z)
    if not np.array_equal(bu.nodal_dofs[0], 2 * np.arange(nv)):
        raise SolverError("lens flow: unexpected dof numbering of scikit-fem's vector basis")
    splines = lens.splines()
    radii = (lens.top_radius, lens.bottom_radius)
    vals = {}
    normals = {}
    fluxes = []
    for facets, spl, radius, rate, vt in zip((lm.top, lm.bottom), splines, radii, rates,
                                             tangentials):
        nodes = surface_dofs(system, facets)
        r = locs[0, nodes]
        dz = spl.derivative()(np.minimum(r, radius))
        s2 = 1.0 + dz * dz
        w = rate(r)
        v = vt(r)
        inside = r < radius * (1.0 - 1e-12)
        ur = np.where(inside, -w * dz / s2 + v / np.sqrt(s2), 0.0)
        uz = np.where(inside, w / s2 + v * dz / np.sqrt(s2), 0.0)
        sign = 1.0 if spl is splines[0] else -1.0  # outward normal (-Z', 1) up, (Z', -1) down
        nr = np.where(inside, -sign * dz / np.sqrt(s2), 0.0)
        nz = np.where(inside, sign / np.sqrt(s2), 0.0)
        U = np.zeros(bu.N)
        U[2 * nodes], U[2 * nodes + 1] = ur, uz
        fluxes.append(-float(system.b0 @ U))
        for k, a, b, c, d in zip(nodes, ur, uz, nr, nz):
            vals[2 * k], vals[2 * k + 1] = a, b
            normals[2 * k], normals[2 * k + 1] = c, d
    for k in surface_dofs(system, lm.wall) if lm.wall.size else []:
        vals[2 * k] = vals[2 * k + 1] = 0.0
        normals[2 * k] = normals[2 * k + 1] = 0.0
    for k in surface_dofs(system, lm.axis):
        vals[2 * k] = 0.0  # u_r = 0 on the axis (regularity; overrides membrane data)
        normals[2 * k] = 0.0
    D = np.array(sorted(vals), dtype=np.int64)
    values = np.array([vals[k] for k in D])
    nvec = np.array([normals[k] for k in D])
    scale = float(np.sum(np.abs(system.b0[D] * values)))
    if not scale > 0.0:
        raise SolverError("lens flow: the membranes do not move")
    imbalance = -float(system.b0[D] @ values) / scale
    # a uniform outward normal velocity alpha on both membranes removes the discrete net flux
    alpha = -float(system.b0[D] @ values) / float(system.b0[D] @ nvec)
    values = values + alpha * nvec
    return D, values, imbalance, fluxes


# ----------------------------------------------------------------------------------------
# the impedance
# ----------------------------------------------------------------------------------------

def stokes_layer(omega, density, viscosity):
    """delta = sqrt(2 eta / (rho omega)) [m] (inf at omega = 0)."""
    omega = np.asarray(omega, float)
    with np.errstate(divide="ignore"):
        return np.where(omega > 0, np.sqrt(2.0 * viscosity / (density * np.where(
            omega > 0, omega, 1.0))), np.inf)


def _edge_quadrature(mesh, facets, element, order: int = 6):
    """Gauss quadrature on boundary facets of an (isoparametric) mesh, without scikit-fem's
    FacetBasis (whose Newton inversion of the map fails on the sliver elements at the rim).

    Returns a list of (basis, n, xq, corr) per local edge of the owning elements: a
    CellBasis of ``element`` with the quadrature placed on that reference edge, the outward
    unit normal n (2, nel, nq), the points xq (2, nel, nq) [m] and corr = ds / dx (nel, nq),
    so that int f ds = sum f corr basis.dx.
    """
    # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
    from skfem import CellBasis

    facets = np.asarray(facets, np.int64)
    if facets.size == 0:
        return []
    elem = mesh.f2t[0, facets]
    tv = mesh.t[:3, elem]
    fa, fb = mesh.facets[0, facets], mesh.facets[1, facets]
    refv = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    s, ws = np.polynomial.legendre.leggauss(order)
    s, ws = 0.5 * (s + 1.0), 0.5 * ws
    out = []
    for i, j in ((0, 1), (1, 2), (0, 2)):
        sel = ((tv[i] == fa) & (tv[j] == fb)) | ((tv[i] == fb) & (tv[j] == fa))
        if not np.any(sel):
            continue
        A, Bv = refv[i], refv[j]
        X = A[:, None] + (Bv - A)[:, None] * s[None, :]
        cb = CellBasis(mesh, element, quadrature=(X, ws), elements=elem[sel])
        DF = cb.mapping.DF(X, tind=elem[sel])  # (2, 2, nel, nq)
        tr = DF[:, 0] * (Bv - A)[0] + DF[:, 1] * (Bv - A)[1]
        ds = np.hypot(tr[0], tr[1])
        n = np.array([tr[1], -tr[0]]) / ds
        xq = np.asarray(cb.mapping.F(X, tind=elem[sel]))
        centre = np.asarray(cb.mapping.F(np.array([[1 / 3], [1 / 3]]), tind=elem[sel]))
        n = n * np.sign(np.sum(n * (xq - centre), axis=0))
        out.append((cb, n, xq, ds * ws[None, :] / cb.dx))
    return out


def _traction_power(system, facets_list, U, P, viscosity, order: int = 6):
    """2 pi int (sigma n) . u_b r ds over the facets [N s/m] (u_b = Re U there: the real
    data; U per unit x', P [Pa s/m] the pressure per unit x')."""
    # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
    from skfem import ElementTriP1, ElementTriP2, ElementVector

    facets = np.concatenate([np.asarray(f) for f in facets_list])
    total = 0.0 + 0.0j
    for cb, n, xq, corr in _edge_quadrature(system.mesh, facets, ElementVector(ElementTriP2()),
                                           order):
        cp = cb.with_element(ElementTriP1())
        ub = np.array(cb.interpolate(np.real(U)))
        for part, fac in ((np.real, 1.0), (np.imag, 1j)):
            uf = cb.interpolate(part(U))
            g, p = uf.grad, np.array(cp.interpolate(part(P)))
            srr = -p + 2.0 * viscosity * g[0][0]
            szz = -p + 2.0 * viscosity * g[1][1]
            srz = viscosity * (g[0][1] + g[1][0])
            integrand = (srr * n[0] + srz * n[1]) * ub[0] + (srz * n[0] + szz * n[1]) * ub[1]
            total += fac * float(np.sum(integrand * xq[0] * corr * cb.dx))
    return 2 * math.pi * total


def auto_wall_cell(height: float, delta_min: float, layers: int,
                   cells_per_delta: float = CELLS_PER_DELTA) -> float | None:
    """The wall-cell fraction of the automatic grading, delta_min / (cells_per_delta H)
    (H the largest gap [m], delta_min the thinnest Stokes layer [m]); None (uniform) where
    that is no thinner than the uniform cell 1/layers."""
    if not np.isfinite(delta_min):
        return None
    f1 = delta_min / (cells_per_delta * height)
    return None if f1 >= 1.0 / layers else float(f1)


def lens_impedance(lens: Lens, top_rate, bottom_rate, omegas, *, density: float,
                   viscosity: float, mesh=DEFAULT_MESH, top_tangential=None,
                   bottom_tangential=None, wall_cell="auto", refine: int = 0,
                   growth: float = GROWTH, cells_per_delta: float = CELLS_PER_DELTA,
                   sweep: str = "auto", sweep_tol: float = 1e-6, traction: bool = False,
                   return_fields: bool = False, also=()) -> dict:
    """The fluid's generalised impedance Z(omega) of the lens for the membranes' motion.

    Parameters
    ----------
    lens : Lens
        The deformed lens [m].
    top_rate, bottom_rate : callable of r [m], or array at the surface's nodes
        w(r) [-]: Eulerian vertical rate dZ/dx of each surface per unit stroke rate
        (zero at the ring). Their fluxes must balance (int w_top r dr = int w_bot r dr).
    omegas : array_like
        Angular frequencies omega [rad/s], >= 0.
    density : float
        rho [kg/m^3], >= 0.
    viscosity : float
        eta [Pa s], > 0.
    mesh : (int, int)
        (columns, layers) of :func:`lens_mesh` before grading and refinement.
    top_tangential, bottom_tangential : callable of r [m], or array at the surface's nodes
        v_t [-]: the membrane material velocity along the surface's unit tangent
        (1, Z')/sqrt(1 + Z'^2), per unit stroke rate. Default None: 0 (material moving along
        the normal). See :func:`tangential_from_material`, :func:`vertical_tangential`.
    wall_cell : "auto", float or None
        Wall grading: "auto" grades to ``cells_per_delta`` cells per Stokes-layer thickness
        (of the largest omega) at the largest gap, where that is finer than uniform; a
        float: the wall-cell fraction of the local gap; None: uniform layers.
    refine : int
        Uniform refinement levels of the mesh.
    growth : float
        Largest thickness ratio of neighbouring layers in the wall grading.
    cells_per_delta : float
        Wall cells per Stokes-layer thickness of the "auto" grading (at the largest gap).
    sweep : "auto", "exact" or "rational"
        "exact": one sparse LU per omega. "rational": exact solves at a few log-spaced
        frequencies, doubled until the AAA rational interpolant of the (Stieltjes)
        function G(i beta) = (Z / eta - c_0) / (i beta) [m^3] predicts the next ones to
        ``sweep_tol`` (relative), then evaluated at every omega. "auto": rational for more
        than 24 distinct positive omegas.
    sweep_tol : float
        Relative tolerance of the rational sweep.
    traction : bool
        Also compute the boundary-traction integral of the power (diagnostic; exact sweep).
    return_fields : bool
        Also return the system, mesh and the fields (U, P) of each omega (exact sweep).
    also : sequence of (top_rate, bottom_rate, top_tangential, bottom_tangential)
        More motions of the membranes on the same mesh and the same factorisations (one LU
        per omega serves all): their "damping", "added_mass", "impedance",
        "flux_imbalance" (and "model") are in ``out["also"]``, a list.

    Returns
    -------
    dict with arrays over omega:
        "omega" [rad/s]; "impedance" Z [N s/m] (complex); "damping" c = Re Z [N s/m];
        "added_mass" m = Im Z / omega [kg] (at omega = 0 its limit rho int |u_0|^2 dV);
        "impedance_reaction" [N s/m] (reaction at the Dirichlet dofs; = Z to round-off;
        exact sweep only, else NaN); "impedance_traction" [N s/m] (if ``traction``);
        "stokes_layer" delta [m]; "stokes_ratio" delta / H;
    and scalars: "lens_height" H [m] (largest gap); "flux_imbalance" [-] (net over absolute
        flux of the interpolated data, before balancing); "mesh_size" [m]; "wall_cell" [m];
        "elements"; "velocity_dofs"; "pressure_dofs"; "layers_used"; "columns_used";
        "sweep"; "solves" (sparse LU factorisations); "sweep_error" (largest relative
        miss of the last rational check, 0 for exact); "model" (rational sweep only: the
        interpolant, a callable Z(omega) for 0 <= omega <= the largest omega);
        "time_assembly" [s] (mesh, matrices, data); "time_solves" [s]; "time_per_omega" [s]
        (time_solves / number of omegas).
    """
    if not viscosity > 0.0:
        raise ConfigError(f"lens_impedance: viscosity must be > 0 Pa s (potential_flow for eta = 0), "
                          f"got {viscosity!r}")
    if not density >= 0.0:
        raise ConfigError(f"lens_impedance: density must be >= 0 kg/m^3, got {density!r}")
    om = np.atleast_1d(np.asarray(omegas, float))
    if om.ndim != 1 or np.any(~np.isfinite(om)) or np.any(om < 0):
        raise ConfigError("lens_impedance: omegas must be finite and >= 0 rad/s")
    if sweep not in ("auto", "exact", "rational"):
        raise ConfigError(f"sweep: 'auto', 'exact' or 'rational', got {sweep!r}")
    columns, layers = mesh
    t0 = time.perf_counter()
    delta = stokes_layer(om, density, viscosity) if density > 0 else np.full(om.shape, np.inf)
    if isinstance(wall_cell, str):
        if wall_cell != "auto":
            raise ConfigError(f"wall_cell: 'auto', a fraction or None, got {wall_cell!r}")
        h0 = lens_mesh(lens, columns, 1).height
        wall_cell = auto_wall_cell(h0, float(np.min(delta)), layers, cells_per_delta)
    lm = lens_mesh(lens, columns, layers, wall_cell=wall_cell, refine=refine, growth=growth)
    system = StokesSystem(lm.mesh)
    rates = (surface_function(top_rate, lens.top_r, "top_rate"),
             surface_function(bottom_rate, lens.bottom_r, "bottom_rate"))
    tangs = (surface_function(top_tangential, lens.top_r, "top_tangential"),
             surface_function(bottom_tangential, lens.bottom_r, "bottom_tangential"))
    D, values, imbalance, _ = _boundary_data(system, lm, lens, rates, tangs)
    sets, imbalances = [values], [imbalance]
    for tr, br, tt, bt in also:
        Dj, vj, ij, _ = _boundary_data(
            system, lm, lens, (surface_function(tr, lens.top_r, "top_rate"),
                               surface_function(br, lens.bottom_r, "bottom_rate")),
            (surface_function(tt, lens.top_r, "top_tangential"),
             surface_function(bt, lens.bottom_r, "bottom_tangential")))
        if not np.array_equal(Dj, D):
            raise SolverError("lens flow: the motions' Dirichlet dofs differ")
        sets.append(vj)
        imbalances.append(ij)
    system.prepare(D, pin_pressure=True)
    t1 = time.perf_counter()
    betas = om * density / viscosity
    positive = np.unique(betas[betas > 0])
    if sweep == "auto":
        sweep = "rational" if positive.size > 24 else "exact"
    if traction or return_fields:
        sweep = "exact"
    Zr = np.full(om.size, np.nan + 0j)
    Zt = np.full(om.size, np.nan + 0j)
    fields = []
    solves = 0
    err = 0.0
    models = [None] * len(sets)
    if sweep == "exact":
        eks = np.zeros((len(sets), om.size))
        ems = np.zeros((len(sets), om.size))
        for k, beta in enumerate(betas):
            solved = system.solve_many(beta, sets)
            solves += 1
            for j, (U, _) in enumerate(solved):
                eks[j, k], ems[j, k] = system.energies(U)
            U, P = solved[0]
            Zr[k] = 2 * math.pi * viscosity * system.reaction(beta, U, P)
            if traction:
                Zt[k] = _traction_power(system, (lm.top, lm.bottom), U, P * viscosity,
                                        viscosity)
            if return_fields:
                fields.append((U, P * viscosity))  # [-], [Pa s/m] per unit x'
    else:
        results, solves, err = _rational_sweep(system, sets, betas, sweep_tol)
        eks = np.array([r[0] for r in results])
        ems = np.array([r[1] for r in results])
        beta_max = float(betas.max())

        def make_model(energies):
            def model(omega):
                """Z(omega) [N s/m per unit data^2] of the interpolant, 0 <= omega <= the
                sweep's largest."""
                w = np.atleast_1d(np.asarray(omega, float))
                if np.any(w * density / viscosity > beta_max * (1 + 1e-9)):
                    raise ConfigError("lens impedance: a frequency above the rational sweep's")
                e_k, e_m = energies(w * density / viscosity)
                return 2 * math.pi * (viscosity * e_k + 1j * w * density * e_m)
            return model

        models = [make_model(r[2]) for r in results]
    cs = 2 * math.pi * viscosity * eks
    ms = 2 * math.pi * density * ems
    c, m = cs[0], ms[0]
    t2 = time.perf_counter()
    out = dict(omega=om, impedance=c + 1j * om * m, damping=c, added_mass=m,
               impedance_reaction=Zr, stokes_layer=delta, stokes_ratio=delta / lm.height,
               lens_height=lm.height, flux_imbalance=imbalance, mesh_size=lm.size,
               wall_cell=lm.wall_cell, elements=lm.elements, velocity_dofs=system.nu,
               pressure_dofs=system.np_, layers_used=lm.t.size - 1,
               columns_used=lm.radii.size - 1, sweep=sweep, solves=solves, sweep_error=err,
               time_assembly=t1 - t0, time_solves=t2 - t1, time_per_omega=(t2 - t1) / om.size)
    out["also"] = [{"damping": cs[j], "added_mass": ms[j], "impedance": cs[j] + 1j * om * ms[j],
                    "flux_imbalance": imbalances[j], "model": models[j]}
                   for j in range(1, len(sets))]
    if traction:
        out["impedance_traction"] = Zt
    if sweep == "rational":
        out["model"] = models[0]
    if return_fields:
        out.update(system=system, lens_mesh=lm, fields=fields)
    return out


def _rational_sweep(system, value_sets, betas, tol, n0: int = 5, max_solves: int = 80):
    """(U^H K U, U^H M U) per radian at every beta from rational interpolants, for each set
    of boundary values (one LU per sample serves them all): a list of (e_K, e_M,
    interpolant) per set, the LU factorisations and the last relative check error (the
    largest over the sets).

    G(s) = (e_K(beta) - e_K(0)) / s + e_M(beta), s = i beta, is a Stieltjes function of s
    (G = e_M(0) - sum_k g_k^2 s / (lambda_k + s) over the discrete Stokes eigenmodes), so
    AAA interpolation through a few exact solves converges fast; G(0) = e_M(0) (the
    creeping flow's, since e_K - e_K(0) = O(beta^2)) is a node, so an interpolant holds
    from beta = 0 up to the largest beta. An interpolant maps beta >= 0 to (e_K, e_M).
    """
    from scipy.interpolate import AAA  # lazy: scipy's submodules cost at import

    def aaa(x, y):
        with warnings.catch_warnings():  # spurious pole-zero pairs: AAA's clean-up removes them
            warnings.filterwarnings("ignore", ".*Froissart", RuntimeWarning)
            return AAA(x, y, rtol=1e-13, clean_up=False)

    zero = [system.energies(U) for U, _ in system.solve_many(0.0, value_sets)]
    pos = betas[betas > 0]
    lo, hi = math.log(pos.min()), math.log(pos.max())
    ref = math.exp(0.5 * (lo + hi))

    def exact(b):
        out = []
        for (U, _), (ek0, _) in zip(system.solve_many(b, value_sets), zero):
            ek, em = system.energies(U)
            out.append(em - 1j * (ek - ek0) / b)
        return out

    sample = np.exp(np.linspace(lo, hi, n0)) if hi > lo else np.array([pos.min()])
    G = np.array([exact(b) for b in sample])  # (samples, sets)
    solves = 1 + sample.size
    err = 0.0

    def fitted(sample, G, j):
        return aaa(1j * np.concatenate([[0.0], sample]) / ref,
                   np.concatenate([[zero[j][1]], G[:, j]]))

    while sample.size > 1:
        mids = np.sqrt(sample[1:] * sample[:-1])
        Gm = np.array([exact(b) for b in mids])
        solves += mids.size
        err = max(float(np.max(np.abs(fitted(sample, G, j)(1j * mids / ref) - Gm[:, j])
                               / np.abs(Gm[:, j]))) for j in range(len(value_sets)))
        order = np.argsort(np.concatenate([sample, mids]))
        sample = np.concatenate([sample, mids])[order]
        G = np.concatenate([G, Gm])[order]
        if err < tol or solves + 2 * sample.size > max_solves:
            break
    results = []
    for j, (ek0, em0) in enumerate(zero):
        fit = fitted(sample, G, j)

        def energies(beta, fit=fit, ek0=ek0):
            beta = np.atleast_1d(np.asarray(beta, float))
            Gb = fit(1j * beta / ref)
            return ek0 - beta * np.imag(Gb), np.real(Gb)

        ek, em = energies(betas)
        ek[betas == 0] = ek0
        em[betas == 0] = em0
        results.append((ek, em, energies))
    return results, solves, err


def inviscid_limit(lens: Lens, top_rate, bottom_rate, *, density: float, mesh=DEFAULT_MESH,
                   top_tangential=None, bottom_tangential=None, wall_cell=None,
                   refine: int = 0) -> dict:
    """The inviscid limit of :func:`lens_impedance`: the potential flow u = grad phi per unit
    x' on the same isoparametric mesh (the method of :func:`hcde.time.fluid.potential_flow`):
    div grad phi = 0, d phi/dn = w n_z on the membranes, 0 on the annulus, the data balanced
    by a uniform normal velocity.

    Parameters as :func:`lens_impedance` (density rho [kg/m^3]; mesh (columns, layers);
    wall_cell None: uniform layers).

    Returns dict: "added_mass" rho int |grad phi|^2 dV [kg]; "kinetic_integral"
    int |grad phi|^2 dV [m^3]; "slip_integral" S = int |u_t - V_t|^2 dS [m^2] over the
    membranes (V_t = v_t t, their material's tangential velocity) and the annulus (V = 0),
    whose Stokes layers give the impedance (1 + i) sqrt(rho eta omega / 2) S [N s/m];
    "flux_imbalance" [-]; "dofs".
    """
    # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
    from skfem import Basis, BilinearForm, ElementTriP2, LinearForm, asm, condense, solve

    lm = lens_mesh(lens, mesh[0], mesh[1], wall_cell=wall_cell, refine=refine)
    msh = lm.mesh
    el = ElementTriP2()
    basis = Basis(msh, el, intorder=6)
    rates = (surface_function(top_rate, lens.top_r, "top_rate"),
             surface_function(bottom_rate, lens.bottom_r, "bottom_rate"))
    tangs = (surface_function(top_tangential, lens.top_r, "top_tangential"),
             surface_function(bottom_tangential, lens.bottom_r, "bottom_tangential"))
    splines = lens.splines()

    @BilinearForm
    def laplace(u, v, w):
        return (u.grad[0] * v.grad[0] + u.grad[1] * v.grad[1]) * w.x[0]

    @LinearForm
    def load(v, w):
        return w["g"] * v * w.x[0] * w["corr"]

    K = asm(laplace, basis)
    f = np.zeros(basis.N)
    g1 = np.zeros(basis.N)
    q = []
    quads = []
    for facets, rate in zip((lm.top, lm.bottom), rates):
        quads.append(_edge_quadrature(msh, facets, el))
        qi = 0.0
        for cb, n, xq, corr in quads[-1]:
            fi = asm(load, cb, g=rate(xq[0]) * n[1], corr=corr)
            qi += float(fi.sum())
            f += fi
            g1 += asm(load, cb, g=np.ones_like(corr), corr=corr)
        q.append(qi)
    f -= (q[0] + q[1]) / float(g1.sum()) * g1
    phi = solve(*condense(K, f, D=np.array([0])))
    kinetic = 2 * math.pi * float(phi @ (K @ phi))
    slip = 0.0
    for quad, spl, vt in zip(quads, splines, tangs):
        for cb, n, xq, corr in quad:
            g = cb.interpolate(phi).grad
            gn = g[0] * n[0] + g[1] * n[1]
            dz = spl.derivative()(xq[0])
            s = np.sqrt(1.0 + dz * dz)
            v = vt(xq[0])
            val = (g[0] - gn * n[0] - v / s) ** 2 + (g[1] - gn * n[1] - v * dz / s) ** 2
            slip += 2 * math.pi * float(np.sum(val * xq[0] * corr * cb.dx))
    for cb, n, xq, corr in _edge_quadrature(msh, lm.wall, el):
        g = cb.interpolate(phi).grad
        gn = g[0] * n[0] + g[1] * n[1]
        val = (g[0] - gn * n[0]) ** 2 + (g[1] - gn * n[1]) ** 2
        slip += 2 * math.pi * float(np.sum(val * xq[0] * corr * cb.dx))
    return dict(added_mass=density * kinetic, kinetic_integral=kinetic, slip_integral=slip,
                flux_imbalance=(q[0] + q[1]) / (abs(q[0]) + abs(q[1])), dofs=int(basis.N))
