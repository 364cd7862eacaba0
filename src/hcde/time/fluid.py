r"""Potential flow of the fluid in the deformed lens: added mass and viscous damping.

The fluid fills the lens between the two membranes, axisymmetric about the
z axis: the top membrane above its ring plane, the bottom one below its own.
Both ring planes are taken as the one plane z = 0 (a chamber wall of
negligible height). With rings of different radii the rings are stacked at
z = 0 and the smaller ring's frame closes the annulus between the radii: a
flat rigid wall there.

When the membranes move with the generalised velocity x' (the stroke rate),
the fluid's velocity is u = x' grad(phi), phi harmonic in the lens,

    div grad phi = 0,     d phi / dn = g   on each membrane,   0 on the wall,

g the outward normal velocity of the surface per unit x'. The fluid is
incompressible: the fluxes of the two membranes balance. Written with the
Eulerian vertical rate w(r) = dZ/dx at fixed r of a surface z = Z(r),
g dS = w n_z dS = w dr on both surfaces, so the flux balance reads
int w_top r dr = int w_bottom r dr.

Weak form, axisymmetric (the factor 2 pi dropped on both sides):
int grad phi . grad v r dr dz = int_membranes g v r ds. P2 Lagrange
elements (scikit-fem) on a mesh of straight triangles in columns of r
(:func:`lens_mesh`); phi is fixed at one node. The discrete fluxes are made
to balance exactly by a uniform normal velocity on the membranes (the
imbalance is O(h^2), reported as ``flux_imbalance``).

From phi (for x' = 1):

* added mass  m_f = rho_f int |grad phi|^2 dV  (kinetic energy m_f x'^2 / 2);
* bulk viscous dissipation of the irrotational flow (Lamb's dissipation
  method): power 2 mu_f int e:e dV with e = grad grad phi, so
  c_bulk = 2 mu_f int |grad grad phi|^2 dV, where in cylindrical
  coordinates |grad grad phi|^2 = phi_rr^2 + 2 phi_rz^2 + phi_zz^2 + (phi_r / r)^2;
* the slip integral S = int_walls |u_t - v_t|^2 dS of the tangential velocity
  of the potential flow against that of the no-slip wall (membrane material
  velocity, 0 on the rigid annulus). A Stokes layer of thickness
  delta = sqrt(2 nu / w) carries it: wall shear mu (1 + i) / delta per unit slip,
  so the layers add (1 + i) sqrt(rho_f mu_f w / 2) S to the generalised
  impedance (damping and an equal reactive part).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcde import limits
from hcde.errors import SolverError
from hcde.time.lens import Lens, column_radii, lens_grid, uniform_rate

__all__ = ["DEFAULT_MESH", "Lens", "LensMesh", "PotentialFlow", "lens_mesh", "potential_flow",
           "uniform_rate"]

#: columns and layers of the default lens mesh (P2; added mass within ~2e-4, see the tests)
DEFAULT_MESH = (32, 8)


@dataclass(frozen=True)
class LensMesh:
    """A triangulated lens: the scikit-fem mesh and its boundary facets by kind."""

    mesh: object  #: skfem.MeshTri, coordinates (r, z) [m]
    top: np.ndarray  #: facet indices on the top membrane
    bottom: np.ndarray  #: facet indices on the bottom membrane
    wall: np.ndarray  #: facet indices on the rigid annulus (rings of different radii)
    size: float  #: largest edge length [m]


def lens_mesh(lens: Lens, columns: int = DEFAULT_MESH[0], layers: int = DEFAULT_MESH[1]) -> LensMesh:
    """Straight triangles in columns of r, ``layers`` of them between the surfaces.

    The last column closes in a fan at the outer ring, where both surfaces
    meet the plane z = 0.
    """
    # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
    from skfem import MeshTri

    limits.check("mesh_columns", columns, "lens mesh columns")
    limits.check("mesh_layers", layers, "lens mesh layers")
    grid = lens_grid(lens, column_radii(lens.top_radius, lens.bottom_radius, columns),
                     np.arange(layers + 1) / layers)
    pts = grid.points
    mesh = MeshTri(pts.T.copy(), grid.triangles.T.copy())

    top_nodes, bot_nodes = grid.top_nodes.tolist(), grid.bottom_nodes.tolist()
    index = {tuple(sorted(f)): k for k, f in enumerate(mesh.facets.T.tolist())}

    def facets(nodes, radius):
        mem, wall = [], []
        for a, b in zip(nodes[:-1], nodes[1:]):
            k = index[tuple(sorted((a, b)))]
            mid = 0.5 * (pts[a, 0] + pts[b, 0])
            (mem if mid < radius else wall).append(k)
        return np.array(mem, dtype=np.int64), np.array(wall, dtype=np.int64)

    top, wall_t = facets(top_nodes, lens.top_radius)
    bottom, wall_b = facets(bot_nodes, lens.bottom_radius)
    p = mesh.p
    edges = p[:, mesh.facets[1]] - p[:, mesh.facets[0]]
    return LensMesh(mesh, top, bottom, np.concatenate([wall_t, wall_b]),
                    float(np.max(np.hypot(*edges))))


@dataclass(frozen=True)
class PotentialFlow:
    """The fluid's flow per unit stroke rate, and what follows from it (SI).

    added_mass : float  m_f = rho_f int |grad phi|^2 dV [kg]
    bulk_damping : float  c_bulk = 2 mu_f int |grad grad phi|^2 dV [N s/m]
    slip_integral : float  S = int_walls |u_t - v_t|^2 dS [m^2] (NaN without wall velocities)
    kinetic_integral : float  int |grad phi|^2 dV [m^3]
    dissipation_integral : float  int |grad grad phi|^2 dV [m]
    flux_imbalance : float  net outward flux of the data, before balancing, over its total
        absolute flux (sum of |f_i|) [-]
    volume : float  of the meshed lens [m^3]
    mesh_size : float  largest edge [m]
    dofs : int
    """

    added_mass: float
    bulk_damping: float
    slip_integral: float
    kinetic_integral: float
    dissipation_integral: float
    flux_imbalance: float
    volume: float
    mesh_size: float
    dofs: int
    phi: np.ndarray  #: nodal values of the P2 potential [m] (per unit stroke rate)


def potential_flow(lens: Lens, top_rate, bottom_rate, *, density: float = 1000.0,
                   viscosity: float = 1e-3, top_velocity=None, bottom_velocity=None,
                   columns: int = DEFAULT_MESH[0], layers: int = DEFAULT_MESH[1]) -> PotentialFlow:
    """Solve the lens's Neumann problem for the membranes' motion per unit stroke rate.

    Parameters
    ----------
    lens : Lens
        The deformed lens [m].
    top_rate, bottom_rate : callable
        w(r) [-]: Eulerian vertical rate dZ/dx of each surface at fixed r, per unit stroke
        (x' = 1 m/s gives w m/s); zero at the ring.
    density : float
        rho_f [kg/m^3].
    viscosity : float
        mu_f [Pa s].
    top_velocity, bottom_velocity : callable, optional
        r -> (v_r, v_z) [-]: the membranes' material velocity per unit stroke rate, for the
        slip of the Stokes layers. Without them ``slip_integral`` is NaN.
    columns, layers : int
        The mesh (:func:`lens_mesh`).
    """
    # lazy: scikit-fem costs ~0.3 s at import, and only the lens's flow needs it
    from skfem import (
        Basis,
        BilinearForm,
        ElementTriP2,
        FacetBasis,
        Functional,
        LinearForm,
        asm,
        condense,
        solve,
    )

    lm = lens_mesh(lens, columns, layers)
    mesh = lm.mesh
    element = ElementTriP2()
    basis = Basis(mesh, element, intorder=4)

    @BilinearForm
    def laplace(u, v, w):
        return (u.grad[0] * v.grad[0] + u.grad[1] * v.grad[1]) * w.x[0]

    K = asm(laplace, basis)

    def flux_form(rate):
        @LinearForm
        def form(v, w):
            return rate(w.x[0]) * w.n[1] * v * w.x[0]
        return form

    @LinearForm
    def unit(v, w):
        return v * w.x[0]

    fb_top = FacetBasis(mesh, element, facets=lm.top, intorder=6)
    fb_bot = FacetBasis(mesh, element, facets=lm.bottom, intorder=6)
    f_top, f_bot = asm(flux_form(top_rate), fb_top), asm(flux_form(bottom_rate), fb_bot)
    q_top, q_bot = float(f_top.sum()), float(f_bot.sum())  # outward fluxes / 2 pi
    scale = float(np.abs(f_top).sum() + np.abs(f_bot).sum())
    if not scale > 0.0:
        raise SolverError("potential flow: the membranes do not move")
    f = f_top + f_bot
    g1 = asm(unit, fb_top) + asm(unit, fb_bot)
    f = f - (q_top + q_bot) / float(g1.sum()) * g1  # a uniform normal velocity balances them
    phi = solve(*condense(K, f, D=np.array([0])))
    kinetic = 2 * math.pi * float(phi @ (K @ phi))

    hess, grad_r, r_q, dx = _hessian(basis, phi)
    d_int = 2 * math.pi * float(np.sum(
        ((hess[0] ** 2 + 2 * hess[1] ** 2 + hess[2] ** 2)[:, None] + (grad_r / r_q) ** 2) * r_q * dx))

    slip = math.nan
    if top_velocity is not None and bottom_velocity is not None:
        slip = 0.0
        for facets, vel in ((lm.top, top_velocity), (lm.bottom, bottom_velocity),
                            (lm.wall, None)):
            if facets.size == 0:
                continue
            fb = FacetBasis(mesh, element, facets=facets, intorder=6)

            @Functional
            def slip_form(w, vel=vel):
                n0, n1 = w.n[0], w.n[1]
                t0, t1 = -n1, n0
                ut = w["phi"].grad[0] * t0 + w["phi"].grad[1] * t1
                if vel is not None:
                    vr, vz = vel(w.x[0])
                    ut = ut - (vr * t0 + vz * t1)
                return ut ** 2 * w.x[0]

            slip += 2 * math.pi * float(asm(slip_form, fb, phi=fb.interpolate(phi)))
    volume = 2 * math.pi * float(np.sum(np.asarray(basis.global_coordinates())[0] * basis.dx))
    return PotentialFlow(
        added_mass=density * kinetic, bulk_damping=2.0 * viscosity * d_int, slip_integral=slip,
        kinetic_integral=kinetic, dissipation_integral=d_int,
        flux_imbalance=(q_top + q_bot) / scale, volume=volume, mesh_size=lm.size,
        dofs=int(basis.N), phi=phi)


def _hessian(basis, phi):
    """Per element: the (constant) Hessian (phi_rr, phi_rz, phi_zz) of the P2 field, and
    phi_r, r and the quadrature weights at the quadrature points."""
    dofs = basis.element_dofs  # (6, nel)
    loc = basis.doflocs[:, dofs]  # (2, 6, nel)
    c = loc.mean(axis=1, keepdims=True)
    s = np.max(np.abs(loc - c), axis=(0, 1))  # element scale, for conditioning
    x = ((loc[0] - c[0]) / s).T  # (nel, 6)
    y = ((loc[1] - c[1]) / s).T
    V = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1)  # (nel, 6, 6)
    coef = np.linalg.solve(V, phi[dofs].T[..., None])[..., 0]  # (nel, 6)
    hess = np.array([2 * coef[:, 3], coef[:, 4], 2 * coef[:, 5]]) / s ** 2
    field = basis.interpolate(phi)
    r_q = np.asarray(basis.global_coordinates())[0]
    return hess, field.grad[0], r_q, basis.dx



