"""One membrane: convergence of the kernel, analytic limits and exact identities."""

import math

import numpy as np
import pytest

from hcde.errors import ConfigError, StretchLimit
from hcde.materials import Gent, NeoHookean, Ogden
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane

LAMBDA = 4.0


def _rate(steps, values):
    """Observed order of convergence from successive differences."""
    values = np.asarray(values)
    diffs = np.abs(np.diff(values, axis=0)).max(axis=1)
    return np.polyfit(np.log(steps[1:]), np.log(diffs), 1)[0], diffs


@pytest.mark.parametrize("kind,B", [(K.APEX, 0.0), (K.PUNCH, 0.3), (K.PUNCH, 1e-5)])
def test_kernel_is_fourth_order(kind, B):
    steps = np.array([60, 120, 240, 480, 960])
    finals = np.array([Membrane(NeoHookean(), LAMBDA, int(n)).shot(kind, 4.3, 0.6, 0.01, B).out[:5]
                       for n in steps])
    rate, diffs = _rate(steps, finals[:, :4])  # r, z, theta, l1
    assert rate == pytest.approx(-4.0, abs=0.35)
    assert diffs[-1] < 1e-11
    # the volume is a quadrature that the stiff apex start does not damp: order 3 to 4
    rate_v, diffs_v = _rate(steps, finals[:, 4:])
    assert -4.5 < rate_v < -2.8
    assert diffs_v[-1] / finals[-1, 4] < 1e-11


def test_sixth_order_scheme_converges_at_sixth_order():
    """Butcher's RK6 on the graded grid: the converged state and a punch shot, rate -6."""
    steps = np.array([8, 12, 16, 24])

    def states(n, **target):
        return Membrane(steps=int(n), scheme="rk6", jacobian="exact").free_state(**target)

    # pressure at a fixed volume (voltage on), volume at the paper's rest height
    for target, name in (({"volume": 15.0, "e2": 0.02}, "pressure"),
                         ({"apex_height": 0.712}, "volume")):
        ref = getattr(states(160, **target), name)
        err = np.array([abs(getattr(states(n, **target), name) / ref - 1) for n in steps])
        assert np.polyfit(np.log(steps), np.log(err), 1)[0] == pytest.approx(-6.0, abs=0.5)
    ref = states(160, volume=15.0, e2=0.02)
    # the default RK4's accuracy (~1e-9 here) with 20 steps
    twenty = Membrane(steps=20, scheme="rk6").free_state(volume=15.0, e2=0.02)
    assert abs(twenty.pressure / ref.pressure - 1) < 5e-10
    # a shot from a contact edge away from the apex singularity converges at order 6 too
    finals = np.array([Membrane(steps=int(n), scheme="rk6").shot(K.PUNCH, 4.3, 0.6, 0.01, 0.3)
                       .out[:4] for n in (10, 14, 20, 28, 40)])
    rate, _ = _rate(np.array([10, 14, 20, 28, 40]), finals)
    assert rate == pytest.approx(-6.0, abs=0.5)


def test_apex_series_start_is_consistent_with_a_finer_grid():
    # the same state from 120 steps and from 3840 steps (series start moves from 7e-5 to 7e-8)
    coarse = Membrane(steps=120).shot(K.APEX, 4.5, 1.0, 0.02).out[:5]
    fine = Membrane(steps=3840).shot(K.APEX, 4.5, 1.0, 0.02).out[:5]
    np.testing.assert_allclose(coarse, fine, rtol=2e-8, atol=1e-9)


@pytest.mark.parametrize("mat", [NeoHookean(), Gent(jm=100.0)], ids=["nh", "gent"])
def test_small_deflection_limit(mat):
    """h = p a^2 / (4 T) for a shallow membrane under uniform tension T."""
    m = Membrane(mat, LAMBDA)
    s0 = float(mat.derivatives(LAMBDA, LAMBDA)[0])
    tension = s0 / LAMBDA  # true stress x thickness, in units of mu H: (lambda s0) (1 / lambda^2)
    heights = np.array([0.04, 0.02, 0.01, 0.005])
    errors = []
    for h in heights:
        state = m.free_state(apex_height=h)
        errors.append(abs(state.pressure / (4 * tension * h / LAMBDA**2) - 1))
    rate = np.polyfit(np.log(heights), np.log(errors), 1)[0]
    assert rate == pytest.approx(2.0, abs=0.1)  # corrections are O(h^2)
    assert errors[-1] < 1e-5


def test_spherical_cap_limit():
    """A shallow bulge of a highly prestretched membrane is a spherical cap."""
    m = Membrane(NeoHookean(), 6.0, 240)
    deviations = []
    heights = [0.4, 0.2, 0.1]
    for h in heights:
        st = m.free_state(apex_height=h)
        prof = m.profile(K.APEX, st.apex_stretch, st.pressure)
        a = 6.0
        rho = (a**2 + h**2) / (2 * h)
        # distance of the points from the sphere through the rim and the apex
        dist = np.hypot(prof.r, prof.z - (h - rho)) - rho
        deviations.append(np.max(np.abs(dist)) / h)
        cap_volume = math.pi * h * (3 * a**2 + h**2) / 6
        assert st.volume == pytest.approx(cap_volume, rel=2 * deviations[-1] + 1e-6)
    assert deviations[-1] < 1e-3
    assert deviations[0] > deviations[1] > deviations[2]


def test_global_vertical_balance_of_a_free_bulge():
    """Integrating Eq. (3) over the membrane: s1(1) sin(theta(1)) = p lambda^2 / 2."""
    m = Membrane()
    st = m.free_state(apex_height=0.712)
    prof = m.profile(K.APEX, st.apex_stretch, st.pressure)
    lhs = prof.s1[-1] * math.sin(prof.theta[-1])
    assert lhs == pytest.approx(st.pressure * LAMBDA**2 / 2, rel=1e-8)


def test_vertical_balance_under_a_punch():
    """Ring, fluid and punch: F = pi lambda^2 p - 2 pi s1(1) sin theta(1) equals pi b^2 p."""
    m = Membrane()
    B, lc, p = 0.3, 4.2, 0.4
    prof = m.profile(K.PUNCH, lc, p, 0.0, B)
    ring = 2 * math.pi * prof.s1[-1] * math.sin(prof.theta[-1])
    # (not clamped here, so the outer radius is r(1), not lambda)
    fluid = math.pi * prof.r[-1] ** 2 * p
    assert fluid - ring == pytest.approx(math.pi * (lc * B) ** 2 * p, rel=1e-8)


def test_volume_matches_an_independent_quadrature_of_the_shape():
    m = Membrane(steps=400)
    st = m.free_state(apex_height=0.9)
    prof = m.profile(K.APEX, st.apex_stretch, st.pressure)
    # slices pi r^2 dz from the apex down to the ring plane, on the profile's own nodes
    z = prof.z
    slice_volume = -np.trapezoid(math.pi * prof.r**2, z)
    assert slice_volume == pytest.approx(st.volume, rel=1e-4)  # trapezoid error on 400 nodes


def test_volume_and_height_parametrisations_agree():
    m = Membrane()
    by_h = m.free_state(apex_height=0.712)
    by_v = m.free_state(volume=by_h.volume)
    assert by_v.apex_height == pytest.approx(0.712, rel=1e-10)
    assert by_v.pressure == pytest.approx(by_h.pressure, rel=1e-10)


@pytest.mark.parametrize("e2", [0.0, 0.02])
def test_stiffness_is_the_slope_of_the_pressure_volume_curve(e2):
    m = Membrane()
    st = m.free_state(volume=15.0, e2=e2)
    dv = 1e-4
    plus = m.free_state(volume=15.0 + dv, e2=e2).pressure
    minus = m.free_state(volume=15.0 - dv, e2=e2).pressure
    assert m.stiffness(K.APEX, st.apex_stretch, st.pressure, e2) == pytest.approx(
        (plus - minus) / (2 * dv), rel=1e-6)


def test_pressure_volume_curve_has_a_maximum_for_neo_hookean():
    """The classic balloon: p(V) rises, peaks and falls; the stiffness changes sign there."""
    m = Membrane(NeoHookean(), 2.0)
    volumes = np.linspace(2.0, 120.0, 40)
    slopes = [m.stiffness(K.APEX, s.apex_stretch, s.pressure)
              for s in (m.free_state(volume=v) for v in volumes)]
    assert slopes[0] > 0 and slopes[-1] < 0


def test_stretch_limit_is_a_typed_error():
    m = Membrane(Gent(jm=30.0), 4.0)
    with pytest.raises(StretchLimit, match="stretch limit"):
        m.free_state(apex_height=2.0)


def test_other_laws_integrate_and_converge():
    ogden = Ogden(shares=(0.9, 0.2, -0.1), exponents=(1.3, 5.0, -2.0))
    states = [Membrane(ogden, 3.0, n).free_state(apex_height=0.8).pressure for n in (60, 120, 240)]
    assert abs(states[2] - states[1]) < abs(states[1] - states[0]) / 10


def test_bad_membrane_options():
    with pytest.raises(ConfigError, match="steps"):
        Membrane(steps=3)
    with pytest.raises(ConfigError, match="prestretch"):
        Membrane(prestretch=0.9)
    with pytest.raises(ConfigError, match="scheme"):
        Membrane(scheme="euler")


@pytest.mark.parametrize("kind,s,p,B", [(K.APEX, 4.3, 0.6, 0.0), (K.PUNCH, 4.2, 0.4, 0.3)])
def test_shot_jacobians_match_independent_differences(kind, s, p, B):
    """The kernel's forward and central Jacobians against differences taken from outside."""
    m = Membrane()
    want = (0, 1, 2, 3) if kind == K.PUNCH else (0, 1, 2)
    base = np.array([s, p, 0.02, B])
    forward = m.shot(kind, *base, want).jac
    central = m.shot(kind, *base, want, central=True).jac
    for c, k in enumerate(want):
        h = 1e-5 * max(abs(base[k]), 1e-2)
        plus, minus = base.copy(), base.copy()
        plus[k] += h
        minus[k] -= h
        outside = (m.shot(kind, *plus).out[:5] - m.shot(kind, *minus).out[:5]) / (2 * h)
        scale = np.max(np.abs(outside))
        assert np.max(np.abs(central[:, c] - outside)) < 1e-8 * scale
        assert np.max(np.abs(forward[:, c] - outside)) < 1e-5 * scale
