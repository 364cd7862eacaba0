"""The unsteady Stokes flow in the lens: closed forms (lubrication, an exact creeping
solution), mesh convergence, the inviscid and the creeping limits, the rational sweep."""

import math

import numpy as np
import pytest

from hcde.time.lens import (
    Lens,
    cap_height_rate,
    spherical_cap_lens,
    tangential_from_material,
    vertical_tangential,
)
from hcde.time.stokes import (
    StokesSystem,
    inviscid_limit,
    lens_impedance,
    stokes_layer,
    surface_dofs,
)

A, H_CAP = 0.01, 1.78e-3  # Table 1: ring radius, apex heights [m]
RHO_W, ETA_W = 998.0, 1e-3  # water
RHO_G, ETA_G = 1100.0, 100.0  # silicone grease


@pytest.fixture(scope="module")
def table1():
    """The Table 1 lens at rest and its volume-conserving stroke mode (both apexes down)."""
    lens = spherical_cap_lens(A, H_CAP, A, H_CAP)
    w = cap_height_rate(A, H_CAP)
    rate = lambda r: -w(r)  # noqa: E731
    return lens, rate


def _rates(values):
    d = np.abs(np.diff(np.asarray(values)))
    return [math.log2(d[i] / d[i + 1]) for i in range(len(d) - 1)]


# ------------------------------------------------------------------------------------------
# 1. thin-gap squeeze flow against lubrication theory
# ------------------------------------------------------------------------------------------

def _parabolic_lens(eps):
    """Gap h(r) = H (1 - r^2/a^2), H = eps a, symmetric about z = 0."""
    H = eps * A
    r = np.linspace(0.0, A, 120)
    prof = 0.5 * H * (1.0 - (r / A) ** 2)
    return Lens(r, prof, r, -prof), H


def test_closed_lens_squeeze_matches_reynolds():
    """Top membrane w = (1 - s^2)(1 - 3 s^2) (zero net flux), bottom still, creeping flow:
    Reynolds gives c = pi eta a^4 / (2 H^3); the error is O((H/a)^2)."""
    w_top = lambda r: (1 - (r / A) ** 2) * (1 - 3 * (r / A) ** 2)  # noqa: E731
    errors = []
    for eps in (0.04, 0.02):
        lens, H = _parabolic_lens(eps)
        out = lens_impedance(lens, w_top, lambda r: 0 * r, [0.0], density=1000.0,
                             viscosity=1.0, mesh=(64, 4))
        exact = math.pi * 1.0 * A ** 4 / (2 * H ** 3)
        errors.append(out["damping"][0] / exact - 1.0)
        assert abs(out["flux_imbalance"]) < 1e-6
    assert all(abs(e) < 0.01 for e in errors), errors
    # second order in H/a: halving H/a divides the error by ~4
    assert 3.0 < errors[0] / errors[1] < 5.0, errors


def test_open_rim_discs_squeeze():
    """Flat discs of radius a, gap h, the top one moving down at 1 m/s, the fluid leaving
    through a traction-free rim r = a: F = 3 pi eta a^4 / (2 h^3) (lubrication)."""
    from skfem import MeshTri, MeshTri2

    eta = 1.0
    errs = []
    for eps in (0.04, 0.02):
        h = eps * A
        r = A * np.sin(0.5 * np.pi * np.linspace(0.0, 1.0, 81))
        mesh = MeshTri2.from_mesh(MeshTri.init_tensor(r, np.linspace(0.0, h, 5)))
        sy = StokesSystem(mesh)
        top = mesh.facets_satisfying(lambda x, h=h: np.isclose(x[1], h))
        bot = mesh.facets_satisfying(lambda x: np.isclose(x[1], 0.0))
        axis = mesh.facets_satisfying(lambda x: np.isclose(x[0], 0.0))
        vals = {}
        for k in surface_dofs(sy, axis):
            vals[2 * k] = 0.0
        for k in surface_dofs(sy, bot):
            vals[2 * k] = vals[2 * k + 1] = 0.0
        for k in surface_dofs(sy, top):
            vals[2 * k], vals[2 * k + 1] = 0.0, -1.0
        D = np.array(sorted(vals))
        sy.prepare(D, pin_pressure=False)  # the outlet fixes the pressure
        U, P = sy.solve(0.0, np.array([vals[k] for k in D]))
        c = 2 * math.pi * eta * sy.energies(U)[0]
        errs.append(c / (3 * math.pi * eta * A ** 4 / (2 * h ** 3)) - 1.0)
    assert all(abs(e) < 0.01 for e in errs), errs
    assert abs(errs[1]) < abs(errs[0])


# ------------------------------------------------------------------------------------------
# 2. mesh convergence
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("fluid", ["grease", "water"])
def test_mesh_convergence(table1, fluid):
    """Three levels of uniform refinement of (columns, layers) = (8, 2) (the wall grading
    refined with them): the last step changes c and m by < 1 %, at an observed rate > 2."""
    lens, rate = table1
    if fluid == "grease":
        omega, rho, eta, kw = 2 * math.pi * 100, RHO_G, ETA_G, dict(wall_cell=None)
    else:
        omega, rho, eta = 2 * math.pi * 10, RHO_W, ETA_W
        d = float(stokes_layer(omega, rho, eta))
        kw = dict(wall_cell=d / H_CAP, growth=1.5)  # wall cell delta/2 at level 0, delta/8 at 2
    c, m = [], []
    for ref in (0, 1, 2):
        o = lens_impedance(lens, rate, rate, [omega], density=rho, viscosity=eta, mesh=(8, 2),
                           refine=ref, **kw)
        c.append(o["damping"][0])
        m.append(o["added_mass"][0])
    for v in (c, m):
        assert abs(v[2] / v[1] - 1) < 0.01, v
        assert _rates(v)[0] > 2.0, (v, _rates(v))


def test_reaction_equals_energy_and_traction_close(table1):
    """The reaction at the Dirichlet dofs equals the discrete energy to round-off; the
    boundary-traction integral agrees to the discretisation error."""
    lens, rate = table1
    o = lens_impedance(lens, rate, rate, [0.0, 2 * math.pi * 100], density=RHO_G,
                       viscosity=1.0, mesh=(32, 8), traction=True)
    assert np.allclose(o["impedance_reaction"], o["impedance"], rtol=1e-9)
    assert np.allclose(o["impedance_traction"], o["impedance"], rtol=0.05)


# ------------------------------------------------------------------------------------------
# 3. the inviscid limit
# ------------------------------------------------------------------------------------------

def test_inviscid_limit(table1):
    """eta -> 0 at fixed omega: m -> the potential-flow added mass, with an O(delta/H)
    correction, and c -> sqrt(rho eta omega / 2) S (the Stokes layers on the potential
    flow's slip S), so c / sqrt(omega eta rho) tends to a constant."""
    lens, rate = table1
    pf = inviscid_limit(lens, rate, rate, density=RHO_W, mesh=(64, 8))
    omega = 2 * math.pi * 100
    dm, cr = [], []
    for eta in (1e-3, 1e-4):  # delta / H = 0.016, 0.005; a cheaper grading than the default
        o = lens_impedance(lens, rate, rate, [omega], density=RHO_W, viscosity=eta,
                           mesh=(32, 8), growth=1.5, cells_per_delta=1.0)
        dm.append(o["added_mass"][0] / pf["added_mass"] - 1.0)
        cr.append(o["damping"][0] / (math.sqrt(RHO_W * eta * omega / 2) * pf["slip_integral"]))
    assert 0 < dm[1] < dm[0] < 0.005, dm
    assert 2.5 < dm[0] / dm[1] < 3.8, dm  # O(delta): sqrt(10) = 3.16
    assert abs(cr[1] - 1) < 0.02 and abs(cr[1] - 1) < abs(cr[0] - 1), cr


# ------------------------------------------------------------------------------------------
# 4. the creeping limit
# ------------------------------------------------------------------------------------------

def test_creeping_limit(table1):
    """omega -> 0: c -> c_0 (real, proportional to eta), m -> rho int |u_0|^2 dV, which is
    finite and >= the potential-flow added mass (Kelvin); corrections O(omega^2)."""
    lens, rate = table1
    om = np.array([0.0, 2 * math.pi * 1.0, 2 * math.pi * 10.0])
    o1 = lens_impedance(lens, rate, rate, om, density=RHO_G, viscosity=ETA_G, mesh=(32, 8))
    o2 = lens_impedance(lens, rate, rate, om, density=RHO_G, viscosity=2 * ETA_G, mesh=(32, 8))
    c0, m0 = o1["damping"][0], o1["added_mass"][0]
    assert o1["impedance"][0].imag == 0.0
    assert o2["damping"][0] == pytest.approx(2 * c0, rel=1e-9)
    assert o2["added_mass"][0] == pytest.approx(m0, rel=1e-9)
    # convergence to the omega = 0 values, O(omega^2): the change scales by 100 for 10x omega
    dc = np.abs(o1["damping"][1:] / c0 - 1)
    dmm = np.abs(o1["added_mass"][1:] / m0 - 1)
    assert dc[1] < 1e-3 and dmm[1] < 1e-3
    assert 80 < dc[1] / dc[0] < 120 and 80 < dmm[1] / dmm[0] < 120, (dc, dmm)
    pf = inviscid_limit(lens, rate, rate, density=RHO_G, mesh=(32, 8))
    assert m0 > pf["added_mass"]


def test_exact_creeping_translation():
    """A parabolic lens h(r) = H (1 - s^2) translating down with its membranes' material
    moving vertically, w = -(1 - s^2) on both: the creeping flow is exactly u = (0, w(r)),
    p = 4 eta z / a^2 (grad^2 w = 4 / a^2): c_0 = eta int w'^2 dV = 2 pi eta H / 3 and
    m_0 = rho int w^2 dV = pi rho H a^2 / 4. The field is polynomial (P2/P1), so the only
    error is that of the curved (isoparametric) interior elements, ~2e-8."""
    H = 2 * H_CAP
    r = np.linspace(0.0, A, 60)
    prof = 0.5 * H * (1.0 - (r / A) ** 2)
    lens = Lens(r, prof, r, -prof)
    rate = lambda r: -(1.0 - (r / A) ** 2)  # noqa: E731

    def vt(sign):  # v_t = w Z' / sqrt(1 + Z'^2) of the vertical motion, Z' = -+ H r / a^2
        return lambda r: rate(r) * (-sign * H * r / A ** 2) / np.sqrt(1 + (H * r / A ** 2) ** 2)

    o = lens_impedance(lens, rate, rate, [0.0], density=RHO_G, viscosity=ETA_G,
                       top_tangential=vt(1.0), bottom_tangential=vt(-1.0), mesh=(16, 4))
    assert o["damping"][0] == pytest.approx(2 * math.pi * ETA_G * H / 3, rel=1e-6)
    assert o["added_mass"][0] == pytest.approx(math.pi * RHO_G * H * A ** 2 / 4, rel=1e-6)


# ------------------------------------------------------------------------------------------
# 5. the realistic lens, the rational sweep, rings of different radii
# ------------------------------------------------------------------------------------------

def test_table1_lens_grease_and_water(table1):
    """Silicone grease is creeping at every frequency of interest (c ~ const, m ~ m_0);
    water is in the thin-layer regime (m within 1 % of the potential added mass)."""
    lens, rate = table1
    om = 2 * math.pi * np.array([1.0, 10.0, 100.0, 1000.0])
    g = lens_impedance(lens, rate, rate, om, density=RHO_G, viscosity=ETA_G)
    assert np.all(g["stokes_ratio"] > 1.5)
    assert np.all(np.abs(g["damping"][:3] / g["damping"][0] - 1) < 1e-4)
    assert abs(g["damping"][3] / g["damping"][0] - 1) < 0.01
    w = lens_impedance(lens, rate, rate, om[1:3], density=RHO_W, viscosity=ETA_W, mesh=(32, 8),
                       growth=1.5, cells_per_delta=1.0)
    pf = inviscid_limit(lens, rate, rate, density=RHO_W, mesh=(32, 8))
    assert np.all(np.abs(w["added_mass"] / pf["added_mass"] - 1) < 0.01)
    assert np.all(np.diff(w["damping"]) > 0)


def test_rational_sweep_matches_exact(table1):
    lens, rate = table1
    om = 2 * math.pi * np.logspace(0, 3, 60)
    r = lens_impedance(lens, rate, rate, om, density=RHO_G, viscosity=1.0, mesh=(32, 8),
                       sweep="rational")
    idx = [0, 17, 41, 59]
    e = lens_impedance(lens, rate, rate, om[idx], density=RHO_G, viscosity=1.0, mesh=(32, 8),
                       sweep="exact")
    assert r["solves"] < 40
    assert np.allclose(r["damping"][idx], e["damping"], rtol=1e-5)
    assert np.allclose(r["added_mass"][idx], e["added_mass"], rtol=1e-5)


def test_rings_of_different_radii():
    """A rigid annulus between the rings (top ring 10 mm, bottom 8 mm): the flow runs, the
    data balance, and c, m are positive with m >= the potential added mass."""
    lens = spherical_cap_lens(0.010, 1.5e-3, 0.008, 1.2e-3)
    wt0, wb0 = cap_height_rate(0.010, 1.5e-3), cap_height_rate(0.008, 1.2e-3)
    # volume-conserving: dV_cap/dh = pi (a^2 + h^2) / 2
    k = (0.010 ** 2 + 1.5e-3 ** 2) / (0.008 ** 2 + 1.2e-3 ** 2)
    wt = lambda r: -wt0(r)  # noqa: E731
    wb = lambda r: -k * wb0(r)  # noqa: E731
    o = lens_impedance(lens, wt, wb, [0.0, 2 * math.pi * 100], density=RHO_G, viscosity=ETA_G,
                       mesh=(32, 8))
    assert abs(o["flux_imbalance"]) < 1e-6
    assert np.all(o["damping"] > 0)
    pf = inviscid_limit(lens, wt, wb, density=RHO_G, mesh=(32, 8))
    assert o["added_mass"][0] > pf["added_mass"] > 0


def test_tangential_helpers_agree(table1):
    """v_r = 0, v_z = w through tangential_from_material is vertical_tangential; and a
    tangential rate passed as an array or as a callable gives the same impedance."""
    lens, rate = table1
    tv = vertical_tangential(lens, rate, rate)
    tm = tangential_from_material(lens.top_r, lens.top_z, 0 * lens.top_r, rate(lens.top_r))
    assert np.allclose(tm, tv[0], atol=1e-12)
    from scipy.interpolate import CubicSpline

    f = CubicSpline(lens.top_r, tv[0])
    a = lens_impedance(lens, rate, rate, [0.0], density=RHO_G, viscosity=ETA_G, mesh=(16, 4),
                       top_tangential=tv[0])
    b = lens_impedance(lens, rate, rate, [0.0], density=RHO_G, viscosity=ETA_G, mesh=(16, 4),
                       top_tangential=f)
    assert a["damping"][0] == pytest.approx(b["damping"][0], rel=1e-12)
