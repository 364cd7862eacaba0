"""Exact Jacobians of a shot: the tangent-linear of the discrete RK4 map.

Every derivative is checked against differences of the same discrete map, taken
from outside the kernel; Newton with them converges quadratically.
"""

import numpy as np
import pytest
from numba import njit

from hcde.errors import ConfigError
from hcde.materials import CustomMaterial, Gent, MooneyRivlin, NeoHookean, Ogden
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane

MATERIALS = [
    NeoHookean(),
    Gent(jm=60.0),
    MooneyRivlin(c2_fraction=0.25),
    Ogden(shares=(0.9, 0.2, -0.1), exponents=(1.3, 5.0, -2.0)),
]
IDS = ["neo-hookean", "gent", "mooney-rivlin", "ogden"]
NO_PROFILE = np.empty((0, 6))


def _frozen_map(m, kind, ngeo):
    """The discrete map x -> out with the grid topology held (as the kernel's Jacobian does)."""
    def f(x):
        out = np.empty(K.N_OUT)
        st = K.integrate(m._derivs, m._mp, kind, x[0], x[1], x[2], x[3], m.steps, ngeo, out,
                         NO_PROFILE, scheme=m.scheme)
        assert st == K.OK
        return out
    return f


def _richardson(f, x, k, d):
    """Central difference of f along x[k], extrapolated to fourth order in d."""
    def central(step):
        a, b = x.copy(), x.copy()
        a[k] += step
        b[k] -= step
        return (f(a) - f(b)) / (2 * step)
    return (4 * central(d) - central(2 * d)) / 3


@pytest.mark.parametrize("mat", MATERIALS, ids=IDS)
def test_third_derivatives_of_the_laws_match_differences_of_the_second(mat):
    rng = np.random.default_rng(3)
    l1, l2 = rng.uniform(0.7, 3.5, 30), rng.uniform(0.7, 3.5, 30)
    w = mat.derivatives3(l1, l2)
    for a, b in zip(w[:4], mat.derivatives(l1, l2)):
        np.testing.assert_array_equal(a, b)  # the same first four values, bit for bit
    h = 1e-6

    def d1(i):
        return (mat.derivatives3(l1 + h, l2)[i] - mat.derivatives3(l1 - h, l2)[i]) / (2 * h)

    def d2(i):
        return (mat.derivatives3(l1, l2 + h)[i] - mat.derivatives3(l1, l2 - h)[i]) / (2 * h)

    W22, W111, W112, W122 = w[4:]
    for exact, diff in ((W22, d2(1)), (W111, d1(2)), (W112, d2(2)), (W112, d1(3)),
                        (W122, d2(3)), (W122, d1(4))):
        np.testing.assert_allclose(exact, diff, rtol=1e-7, atol=1e-7)


CASES = [(K.APEX, 4.3, 0.6, 0.0), (K.PUNCH, 4.2, 0.4, 0.3), (K.PUNCH, 4.2, 0.4, 1e-3)]


@pytest.mark.parametrize("scheme,steps", [("rk4", 120), ("rk6", 20)])
@pytest.mark.parametrize("mat", MATERIALS, ids=IDS)
@pytest.mark.parametrize("kind,s,p,B", CASES, ids=["apex", "punch", "small-punch"])
def test_exact_jacobian_is_the_derivative_of_the_discrete_map(mat, kind, s, p, B, scheme, steps):
    m = Membrane(mat, 4.0, steps, jacobian="exact", scheme=scheme)
    want = (0, 1, 2, 3) if kind == K.PUNCH else (0, 1, 2)
    x = np.array([s, p, 0.02, B])
    sh = m.shot(kind, *x, want)
    plain = m.shot(kind, *x)
    np.testing.assert_array_equal(sh.out, plain.out)  # the state is not touched by the tangent
    f = _frozen_map(m, kind, K.geometric_start_steps(kind, B, m.steps))
    for c, k in enumerate(want):
        ref = _richardson(f, x, k, 1e-3 * max(abs(x[k]), 1e-2))[:5]
        assert np.max(np.abs(sh.jac[:, c] - ref)) < 1e-7 * np.max(np.abs(ref))


@pytest.mark.parametrize("scheme", ["rk4", "rk6"])
@pytest.mark.parametrize("B", [1e-3, 3e-4])
def test_jacobian_in_the_contact_radius_with_doubling_start_steps(B, scheme):
    """B below the first graded step: the doubling steps from B move with B too.

    A coarse grid (first graded step 1/16^2) puts a contact radius of 1e-3 in the
    doubling regime, where differences in B are still far above round-off.
    """
    m = Membrane(steps=16, jacobian="exact", scheme=scheme)
    ngeo = K.geometric_start_steps(K.PUNCH, B, m.steps)
    assert ngeo > 0
    x = np.array([4.2, 0.4, 0.02, B])
    sh = m.shot(K.PUNCH, *x, (0, 1, 2, 3))
    f = _frozen_map(m, K.PUNCH, ngeo)
    for c in range(4):
        ref = _richardson(f, x, c, 1e-2 * x[c] if c == 3 else 1e-3 * max(abs(x[c]), 1e-2))[:5]
        assert np.max(np.abs(sh.jac[:, c] - ref)) < 1e-7 * np.max(np.abs(ref))


def test_the_apex_column_of_B_is_zero():
    sh = Membrane(jacobian="exact").shot(K.APEX, 4.3, 0.6, 0.02, 0.0, (3,))
    assert sh.ok and np.all(sh.jac == 0.0)


@pytest.mark.parametrize("scheme,steps", [("rk4", 120), ("rk6", 20)])
@pytest.mark.parametrize("kind,s,p,B", CASES[:2], ids=["apex", "punch"])
def test_derivatives_of_the_extremes(kind, s, p, B, scheme, steps):
    """The extremes over the nodes are differentiated at their node (fixed under small moves)."""
    m = Membrane(Gent(jm=60.0), 4.0, steps, jacobian="exact", scheme=scheme)
    want = (0, 1, 2, 3) if kind == K.PUNCH else (0, 1, 2)
    x = np.array([s, p, 0.05, B])
    sh = m.shot(kind, *x, want, extremes=True)
    assert sh.jac.shape == (K.N_OUT, len(want))
    f = _frozen_map(m, kind, 0)
    for c, k in enumerate(want):
        ref = _richardson(f, x, k, 1e-4 * max(abs(x[k]), 1e-2))
        np.testing.assert_allclose(sh.jac[:, c], ref, rtol=1e-7,
                                   atol=1e-7 * np.max(np.abs(ref)))


def test_the_default_membrane_differentiates_exactly_and_differences_stay_on_request():
    m = Membrane(jacobian="differences")
    assert Membrane().jacobian == "exact"
    x = (4.3, 0.6, 0.02)
    forward = m.shot(K.APEX, *x, 0.0, (0, 1), extremes=True)
    exact = Membrane().shot(K.APEX, *x, 0.0, (0, 1))
    assert np.all(np.isnan(forward.jac[5:]))  # no extremes from differences
    assert not np.array_equal(forward.jac[:5], exact.jac)
    np.testing.assert_allclose(forward.jac[:5], exact.jac, rtol=1e-5, atol=1e-6)
    with pytest.raises(ConfigError, match="jacobian"):
        Membrane(jacobian="adjoint")


@njit
def _yeoh4(l1, l2, mp):
    d = 1.0 / (l1 * l1 * l2 * l2)
    i3 = l1 * l1 + l2 * l2 + d - 3.0
    n1, n2 = l1 - d / l1, l2 - d / l2
    g = 1.0 + 4.0 * mp[0] * i3
    return (g * n1, g * n2, 8.0 * mp[0] * n1 * n1 + g * (1.0 + 3.0 * d / (l1 * l1)),
            8.0 * mp[0] * n1 * n2 + g * (2.0 * d / (l1 * l2)))


@njit
def _yeoh8(l1, l2, mp):
    # W = (I - 3)/2 + c (I - 3)^2: dW/dI = 1/2 + 2 c (I - 3), d2W/dI2 = 2 c, dI/dl_a = 2 n_a
    c = mp[0]
    d = 1.0 / (l1 * l1 * l2 * l2)
    i3 = l1 * l1 + l2 * l2 + d - 3.0
    n1, n2 = l1 - d / l1, l2 - d / l2
    m11, m12, m22 = 1.0 + 3.0 * d / (l1 * l1), 2.0 * d / (l1 * l2), 1.0 + 3.0 * d / (l2 * l2)
    t111, t112, t122 = -12.0 * d / l1**3, -6.0 * d / (l1 * l1 * l2), -6.0 * d / (l1 * l2 * l2)
    g = 1.0 + 4.0 * c * i3  # 2 dW/dI
    w1, w2 = g * n1, g * n2
    w11 = 8.0 * c * n1 * n1 + g * m11
    w12 = 8.0 * c * n1 * n2 + g * m12
    w22 = 8.0 * c * n2 * n2 + g * m22
    w111 = 24.0 * c * m11 * n1 + g * t111
    w112 = 8.0 * c * (m11 * n2 + 2.0 * m12 * n1) + g * t112
    w122 = 8.0 * c * (m22 * n1 + 2.0 * m12 * n2) + g * t122
    return w1, w2, w11, w12, w22, w111, w112, w122


@pytest.mark.slow
def test_custom_laws_with_eight_values_get_exact_jacobians_and_four_fall_back():
    four = Membrane(CustomMaterial("yeoh4", _yeoh4, params=(0.02,)), 4.0, jacobian="exact")
    eight = Membrane(CustomMaterial("yeoh8", _yeoh8, params=(0.02,)), 4.0, jacobian="exact")
    assert eight.exact_jacobian and not four.exact_jacobian
    x = (4.3, 0.6, 0.02, 0.0)
    a = four.shot(K.APEX, *x, (0, 1, 2))
    b = eight.shot(K.APEX, *x, (0, 1, 2))
    np.testing.assert_array_equal(a.out, b.out)  # the same law, the same state
    # the four-valued law takes forward differences, exactly as with jacobian="differences"
    np.testing.assert_array_equal(a.jac, four.shot(K.APEX, *x, (0, 1, 2), exact=False).jac)
    f = _frozen_map(eight, K.APEX, 0)
    for c in range(3):
        ref = _richardson(f, np.array(x), c, 1e-3 * max(abs(x[c]), 1e-2))[:5]
        assert np.max(np.abs(b.jac[:, c] - ref)) < 1e-7 * np.max(np.abs(ref))
    mat = CustomMaterial("yeoh8", _yeoh8, params=(0.02,))
    np.testing.assert_allclose(mat.derivatives3(2.0, 1.5)[:4], mat.derivatives(2.0, 1.5),
                               rtol=0, atol=0)
    # the eight values against differences of the four
    l1, l2, h = np.array([1.3, 2.5]), np.array([2.0, 1.1]), 1e-6
    w = mat.derivatives3(l1, l2)
    for exact, i, d in ((w[4], 1, "l2"), (w[5], 2, "l1"), (w[6], 2, "l2"), (w[7], 3, "l2")):
        a = mat.derivatives(l1 + h, l2) if d == "l1" else mat.derivatives(l1, l2 + h)
        b = mat.derivatives(l1 - h, l2) if d == "l1" else mat.derivatives(l1, l2 - h)
        np.testing.assert_allclose(exact, (a[i] - b[i]) / (2 * h), rtol=1e-7)

    @njit
    def five(l1, l2, mp):
        return 0.0, 0.0, 4.0, 2.0, 0.0

    with pytest.raises(ConfigError, match="4 or 8 values"):
        CustomMaterial("five", five)


def _newton_residuals(m, target_volume, e2, x0, iterations=6):
    """max |F| along plain Newton (no damping) on the clamp and the volume."""
    x = np.array(x0, float)
    norms = []
    for _ in range(iterations):
        sh = m.shot(K.APEX, x[0], x[1], e2, 0.0, (0, 1))
        F = np.array([sh.out[K.R_END] - m.prestretch, sh.out[K.V_END] - target_volume])
        norms.append(float(np.max(np.abs(F))))
        if norms[-1] < 1e-13:
            break
        x = x + np.linalg.solve(sh.jac[[K.R_END, K.V_END]], -F)
    return np.array(norms)


@pytest.mark.parametrize("scheme,steps", [("rk4", 120), ("rk6", 20)])
@pytest.mark.parametrize("mat", MATERIALS[:2], ids=IDS[:2])
def test_newton_with_exact_jacobians_is_quadratic(mat, scheme, steps):
    m = Membrane(mat, 4.0, steps, jacobian="exact", scheme=scheme)
    exact_state = m.free_state(volume=15.0, e2=0.02)
    x0 = (exact_state.apex_stretch * 1.2, exact_state.pressure * 0.9)
    norms = _newton_residuals(m, 15.0, 0.02, x0)
    assert norms[-1] < 1e-12
    # orders q of e_{k+1} = C e_k^q between residuals clear of the start and of round-off
    e = norms[(norms > 1e-12) & (norms < 1.0)]
    assert e.size >= 3
    q = np.log(e[2:] / e[1:-1]) / np.log(e[1:-1] / e[:-2])
    assert np.all(q > 1.8)


def test_exact_stiffness_is_the_slope_of_the_pressure_volume_curve():
    m = Membrane(jacobian="exact")
    st = m.free_state(volume=15.0, e2=0.02)
    dv = 1e-4
    plus = m.free_state(volume=15.0 + dv, e2=0.02).pressure
    minus = m.free_state(volume=15.0 - dv, e2=0.02).pressure
    assert m.stiffness(K.APEX, st.apex_stretch, st.pressure, 0.02) == pytest.approx(
        (plus - minus) / (2 * dv), rel=1e-7)
    # the same state as with differences: Newton converges to the same discrete solution
    fd = Membrane().free_state(volume=15.0, e2=0.02)
    assert st.pressure == pytest.approx(fd.pressure, rel=1e-12)
    assert st.apex_stretch == pytest.approx(fd.apex_stretch, rel=1e-12)


@pytest.mark.slow
def test_a_custom_law_traced_to_a_boundary_of_the_equations_ends_the_path_with_a_verdict():
    """A four-value custom law (differences): its voltage branch ends where s1 reaches 0, a
    boundary of the kernel; the end state is built (stability undetermined there, its slopes'
    shots cross the boundary) and the path's last state says it is the end."""
    from hcde import Actuator, table1_design
    from hcde.analysis.paths import voltage_path

    act = Actuator(table1_design().with_membranes(
        material=CustomMaterial("yeoh4", _yeoh4, params=(0.005,))))
    branch = act.voltage_branch()
    assert branch.end_status in ("loss_of_tension", "material_instability")
    path = voltage_path(act, points=12)
    assert path.states[-1].status == "end" and path.states[-1].verdict == "end"
    assert branch.end_message in path.states[-1].message
