r"""The fluid's domain: the deformed lens between the two membranes, and its motion.

The fluid fills the lens between the two membranes, axisymmetric about the z axis: the
top membrane z = Z_top(r) >= 0 above its ring plane, the bottom one z = Z_bottom(r) <= 0
below its own. Both ring planes are taken as the one plane z = 0 (a chamber wall of
negligible height). With rings of different radii the rings are stacked at z = 0 and the
smaller ring's frame closes the annulus between the radii: a flat rigid wall there.

The membranes move with a generalised velocity x' (a stroke rate, or a volume rate);
w(r) = dZ/dx is the Eulerian vertical rate of a surface per unit x' at fixed r, and v_t
the membrane material's velocity along the surface's unit tangent (1, Z')/sqrt(1 + Z'^2)
(the material may slide within its surface: the shape change does not fix it). The
fluxes of the two surfaces balance, int w_top r dr = int w_bottom r dr (incompressible).
Used by the potential flow (:mod:`hcde.time.fluid`) and the unsteady Stokes flow
(:mod:`hcde.time.stokes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcde.errors import ConfigError, SolverError


@dataclass(frozen=True)
class Lens:
    """The fluid's domain: two axisymmetric surfaces meeting the plane z = 0 at their rings (SI).

    top_r, top_z : arrays [m]
        The top surface z = Z_top(r) >= 0, r increasing from 0 to its ring radius.
    bottom_r, bottom_z : arrays [m]
        The bottom surface z = Z_bottom(r) <= 0, r increasing from 0 to its ring radius.
    """

    top_r: np.ndarray
    top_z: np.ndarray
    bottom_r: np.ndarray
    bottom_z: np.ndarray

    def __post_init__(self):
        for name in ("top", "bottom"):
            r = np.asarray(getattr(self, name + "_r"), float)
            z = np.asarray(getattr(self, name + "_z"), float)
            if r.shape != z.shape or r.ndim != 1 or r.size < 4:
                raise ConfigError(f"{name} surface: r and z must be 1-D arrays of equal length >= 4")
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(z))):
                raise ConfigError(f"{name} surface: non-finite coordinates")
            if abs(r[0]) > 1e-12 * r[-1] or np.any(np.diff(r) <= 0.0):
                raise SolverError(
                    f"{name} membrane: its profile is not a graph z(r) from the axis to the ring "
                    "(it overhangs its ring, beyond a hemisphere): the lens mesh of columns in r "
                    "does not cover it")
            object.__setattr__(self, name + "_r", r)
            object.__setattr__(self, name + "_z", z)

    @property
    def top_radius(self) -> float:
        return float(self.top_r[-1])

    @property
    def bottom_radius(self) -> float:
        return float(self.bottom_r[-1])

    def splines(self):
        """CubicSpline Z_top(r), Z_bottom(r) on [0, ring radius] (slope 0 at the axis)."""
        # lazy: scipy's submodules cost at import, and only this path needs it
        from scipy.interpolate import CubicSpline

        # z is even in r about the axis: the clamped-slope end condition there
        top = CubicSpline(self.top_r, self.top_z, bc_type=((1, 0.0), "not-a-knot"))
        bot = CubicSpline(self.bottom_r, self.bottom_z, bc_type=((1, 0.0), "not-a-knot"))
        return top, bot

    def surfaces(self):
        """Callables Z_top(r), Z_bottom(r) [m] of r [m], each 0 beyond its ring."""
        top, bot = self.splines()
        at, ab = self.top_radius, self.bottom_radius

        def z_top(r):
            r = np.asarray(r, float)
            return np.where(r < at, top(np.minimum(r, at)), 0.0)

        def z_bottom(r):
            r = np.asarray(r, float)
            return np.where(r < ab, bot(np.minimum(r, ab)), 0.0)

        return z_top, z_bottom

    def volume(self, n: int = 400) -> float:
        """Volume of the lens [m^3] (Gauss-Legendre on the splines, for checks)."""
        z_top, z_bottom = self.surfaces()
        total = 0.0
        for lo, hi in segments(self.top_radius, self.bottom_radius):
            x, w = np.polynomial.legendre.leggauss(n)
            r = lo + (hi - lo) * 0.5 * (x + 1.0)
            total += float(np.sum(0.5 * (hi - lo) * w * 2 * math.pi * r * (z_top(r) - z_bottom(r))))
        return total


def segments(at: float, ab: float):
    lo, hi = min(at, ab), max(at, ab)
    return [(0.0, lo)] + ([(lo, hi)] if hi > lo * (1 + 1e-12) else [])


def spherical_cap_lens(a_top: float, h_top: float, a_bottom: float, h_bottom: float,
                       n: int = 200) -> Lens:
    """Two spherical caps: the top of ring radius ``a_top`` [m] and apex height ``h_top`` [m]
    (upward), the bottom of ``a_bottom`` [m] and depth ``h_bottom`` [m] (downward)."""
    def cap(a, h):
        rr = np.linspace(0.0, a, n)
        big = (a * a + h * h) / (2 * h)
        return rr, np.sqrt(np.maximum(big * big - rr * rr, 0.0)) - (big - h)
    rt, zt = cap(a_top, h_top)
    rb, zb = cap(a_bottom, h_bottom)
    return Lens(rt, zt, rb, -zb)


def cap_height_rate(a: float, h: float):
    """dZ/dh at fixed r of a spherical cap Z(r; a, h) (ring radius a, apex height h) [-].

    Returns a callable of r [m]: 1 at the axis, 0 at the ring.
    """
    big = (a * a + h * h) / (2 * h)
    dbig = 0.5 - a * a / (2 * h * h)  # dR/dh

    def rate(r):
        r = np.asarray(r, float)
        s = np.sqrt(np.maximum(big * big - r * r, 1e-300))
        return np.where(r < a, 1.0 + dbig * (big / s - 1.0), 0.0)

    return rate


def surface_function(data, r_nodes, name):
    """A callable of r [m] from a callable or from values at the surface's nodes r_nodes."""
    if data is None:
        return lambda r: np.zeros_like(np.asarray(r, float))
    if callable(data):
        return lambda r: np.asarray(data(np.asarray(r, float)), float) * np.ones_like(
            np.asarray(r, float))
    arr = np.asarray(data, float)
    if arr.shape != r_nodes.shape:
        raise ConfigError(f"{name}: an array must have the surface's {r_nodes.size} nodes, got "
                          f"{arr.shape}")
    from scipy.interpolate import CubicSpline  # lazy: scipy's submodules cost at import

    return CubicSpline(r_nodes, arr)


def tangential_from_material(r, z, v_r, v_z):
    """The tangential rate v_t = (v_r + v_z Z') / sqrt(1 + Z'^2) [-] at the nodes r [m] of a
    surface z(r) [m] from its material velocity (v_r, v_z) per unit stroke rate [-]
    (e.g. ``hcde``'s ``MembraneMode.v_r, v_z`` at ``MembraneMode.r``)."""
    from scipy.interpolate import CubicSpline  # lazy: scipy's submodules cost at import

    r, z = np.asarray(r, float), np.asarray(z, float)
    dz = CubicSpline(r, z, bc_type=((1, 0.0), "not-a-knot")).derivative()(r)
    return (np.asarray(v_r, float) + np.asarray(v_z, float) * dz) / np.sqrt(1.0 + dz * dz)


def vertical_tangential(lens: Lens, top_rate, bottom_rate):
    """(top, bottom) tangential rates [-] of a purely vertical material motion (v_r = 0):
    v_t = w Z' / sqrt(1 + Z'^2), as arrays at the surfaces' nodes."""
    top, bot = lens.splines()
    out = []
    for rr, spl, rate in ((lens.top_r, top, top_rate), (lens.bottom_r, bot, bottom_rate)):
        w = surface_function(rate, rr, "rate")(rr)
        dz = spl.derivative()(rr)
        out.append(w * dz / np.sqrt(1.0 + dz * dz))
    return tuple(out)



def column_radii(at: float, ab: float, columns: int, refine: int = 0) -> np.ndarray:
    """Column radii of the lens meshes, from the axis to the outer ring [m].

    On each segment r = lo + (hi - lo) sin(pi s / 2): the arc length of a hemisphere stays
    uniform and the thin wedge at the ring of a shallow lens is refined. With two rings the
    inner one is a node. ``refine`` halves every column that many times.
    """
    segs = segments(at, ab)
    hi = segs[-1][1]
    out = [np.array([0.0])]
    for lo, up in segs:
        n = max(2, int(round(columns * (up - lo) / hi))) * 2 ** refine
        s = np.arange(1, n + 1) / n
        out.append(lo + (up - lo) * np.sin(0.5 * math.pi * s))
    r = np.concatenate(out)
    r[-1] = hi
    return r


@dataclass(frozen=True)
class LensGrid:
    """The straight triangles of a lens on a grid of columns and layers (both meshes' vertices).

    Node (i, j), column i at ``radii[i]`` and layer fraction ``t[j]`` (0 bottom, 1 top), is
    ``i * (t.size) + j``; the rim (the outer ring, where both surfaces meet z = 0) is the
    last node, closing the last column in a fan.
    """

    points: np.ndarray  #: (n, 2) vertex coordinates (r, z) [m]
    triangles: np.ndarray  #: (k, 3) vertex indices, counter-clockwise
    radii: np.ndarray  #: column radii, the rim's last [m]
    t: np.ndarray  #: layer fractions
    top_nodes: np.ndarray  #: the top surface's vertices, axis to rim
    bottom_nodes: np.ndarray  #: the bottom surface's vertices, axis to rim
    gap: np.ndarray  #: Z_top - Z_bottom at each column before the rim [m]

    @property
    def rim(self) -> int:
        return int(self.points.shape[0] - 1)


def lens_grid(lens: Lens, radii: np.ndarray, t: np.ndarray) -> LensGrid:
    """:class:`LensGrid` of ``lens`` at column ``radii`` (the rim's last) and layer
    fractions ``t``: (r, t) -> (r, Z_bottom(r) + t (Z_top(r) - Z_bottom(r)))."""
    z_top, z_bottom = lens.surfaces()
    r = np.asarray(radii, float)
    t = np.asarray(t, float)
    L = t.size - 1
    nc = len(r) - 1  # columns of nodes before the rim node
    zt, zb = z_top(r[:-1]), z_bottom(r[:-1])
    if np.any(zt - zb <= 0.0):
        raise SolverError("lens mesh: the membranes touch inside the rings (the lens has no "
                          "thickness)")
    Z = zb[:, None] + (zt - zb)[:, None] * t[None, :]
    pts = np.vstack([np.column_stack([np.repeat(r[:-1], L + 1), Z.ravel()]), [[r[-1], 0.0]]])
    rim = nc * (L + 1)

    def node(i, j):
        return i * (L + 1) + j

    tris = []
    for i in range(nc - 1):
        for j in range(L):
            a, b, c, d = node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)
            tris += [(a, b, c), (a, c, d)]
    for j in range(L):
        tris.append((node(nc - 1, j), rim, node(nc - 1, j + 1)))
    top = np.array([node(i, L) for i in range(nc)] + [rim], dtype=np.int64)
    bottom = np.array([node(i, 0) for i in range(nc)] + [rim], dtype=np.int64)
    return LensGrid(pts, np.array(tris, dtype=np.int64), r, t, top, bottom, zt - zb)


def uniform_rate(value: float = 1.0):
    """w(r) = value: a rigid vertical translation of a surface (for checks)."""
    return lambda r: np.full_like(np.asarray(r, float), value)


__all__ = ["Lens", "LensGrid", "cap_height_rate", "column_radii", "lens_grid", "segments",
           "spherical_cap_lens", "surface_function", "tangential_from_material", "uniform_rate",
           "vertical_tangential"]
