"""Stretch energies: every derivative against finite differences, and the limits between laws."""

import numpy as np
import pytest
from numba import njit

from hcde.errors import ConfigError
from hcde.materials import (
    CustomMaterial,
    Gent,
    MooneyRivlin,
    NeoHookean,
    Ogden,
    Yeoh,
    make_material,
    nominal_stresses,
    stress_derivatives,
    true_stresses,
)

MATERIALS = [
    NeoHookean(),
    Gent(jm=60.0),
    MooneyRivlin(c2_fraction=0.25),
    Ogden(shares=(0.9, 0.2, -0.1), exponents=(1.3, 5.0, -2.0)),
    Yeoh(k2=-0.09242, k3=0.03652),  # the Elastosil Film 2030 set's constants
]
IDS = ["neo-hookean", "gent", "mooney-rivlin", "ogden", "yeoh"]

rng = np.random.default_rng(7)
L1 = rng.uniform(0.7, 4.0, 25)
L2 = rng.uniform(0.7, 4.0, 25)


def _fd(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.parametrize("mat", MATERIALS, ids=IDS)
def test_first_derivatives_match_energy(mat):
    w1, w2, _, _ = mat.derivatives(L1, L2)
    h = 1e-6
    np.testing.assert_allclose(w1, _fd(lambda a: mat.energy(a, L2), L1, h), rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(w2, _fd(lambda b: mat.energy(L1, b), L2, h), rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("mat", MATERIALS, ids=IDS)
def test_second_derivatives_match_first(mat):
    _, _, w11, w12 = mat.derivatives(L1, L2)
    h = 1e-6
    np.testing.assert_allclose(w11, _fd(lambda a: mat.derivatives(a, L2)[0], L1, h), rtol=1e-7)
    np.testing.assert_allclose(w12, _fd(lambda b: mat.derivatives(L1, b)[0], L2, h), rtol=1e-7,
                               atol=1e-8)


@pytest.mark.parametrize("mat", MATERIALS, ids=IDS)
def test_normalised_by_the_small_strain_shear_modulus(mat):
    w1, w2, w11, w12 = mat.derivatives(1.0, 1.0)
    assert abs(w1) < 1e-14 and abs(w2) < 1e-14
    # small strain, plane stress, incompressible: s1 = 2 mu (2 e1 + e2)
    assert float(w11) == pytest.approx(4.0, rel=1e-12)
    assert float(w12) == pytest.approx(2.0, rel=1e-12)
    # the energy is stationary and zero in the reference state
    assert float(mat.energy(1.0, 1.0)) == pytest.approx(0.0, abs=1e-14)


@pytest.mark.parametrize("mat", MATERIALS, ids=IDS)
@pytest.mark.parametrize("e2", [0.0, 0.02, 0.1])
def test_ideal_dielectric_stresses_are_derivatives_of_the_transformed_energy(mat, e2):
    def w_star(a, b):
        return mat.energy(a, b) - 0.5 * e2 * a**2 * b**2

    s1, s2 = nominal_stresses(mat, L1, L2, e2)
    h = 1e-6
    np.testing.assert_allclose(s1, _fd(lambda a: w_star(a, L2), L1, h), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(s2, _fd(lambda b: w_star(L1, b), L2, h), rtol=1e-6, atol=1e-7)
    d11, d12 = stress_derivatives(mat, L1, L2, e2)
    np.testing.assert_allclose(d11, _fd(lambda a: nominal_stresses(mat, a, L2, e2)[0], L1, h),
                               rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(d12, _fd(lambda b: nominal_stresses(mat, L1, b, e2)[0], L2, h),
                               rtol=1e-6, atol=1e-7)


def test_true_stress_contains_the_maxwell_stress():
    mat = NeoHookean()
    e2 = 0.05
    sig1, sig2 = true_stresses(mat, L1, L2, e2)
    passive1, passive2 = true_stresses(mat, L1, L2, 0.0)
    maxwell = e2 * (L1 * L2) ** 2  # eps E^2 / mu with E = e l1 l2
    np.testing.assert_allclose(passive1 - sig1, maxwell, rtol=1e-12)
    np.testing.assert_allclose(passive2 - sig2, maxwell, rtol=1e-12)


def test_paper_equations_24_25_29():
    mat = NeoHookean()
    l1, l2, e2 = 2.3, 3.1, 0.04
    s1, s2 = nominal_stresses(mat, l1, l2, e2)
    assert s1 == pytest.approx(l1 - l1**-3 * l2**-2 - e2 * l1 * l2**2, rel=1e-14)
    assert s2 == pytest.approx(l2 - l1**-2 * l2**-3 - e2 * l1**2 * l2, rel=1e-14)
    d11, d12 = stress_derivatives(mat, l1, l2, e2)
    assert d11 == pytest.approx(1 + 3 * l1**-4 * l2**-2 - e2 * l2**2, rel=1e-14)
    assert d12 == pytest.approx(2 * (l1**-3 * l2**-3 - e2 * l1 * l2), rel=1e-14)


def test_gent_tends_to_neo_hookean_as_jm_grows():
    nh = np.array(NeoHookean().derivatives(L1, L2))
    errors = []
    jms = [1e3, 1e4, 1e5, 1e6]  # asymptotic regime: I - 3 (up to ~30 here) << jm
    for jm in jms:
        gent = np.array(Gent(jm=jm).derivatives(L1, L2))
        errors.append(np.max(np.abs(gent - nh) / np.maximum(np.abs(nh), 1.0)))
    rate = np.polyfit(np.log(jms), np.log(errors), 1)[0]
    assert rate == pytest.approx(-1.0, abs=0.05)  # the difference is O(1/jm)
    assert errors[-1] < 1e-4


def test_gent_locks_with_nan_and_a_margin():
    gent = Gent(jm=10.0)
    lam = 2.3  # I - 3 = 2 * 5.29 + 1/28 - 3 > 7.6; lock at 10
    assert gent.stretch_margin(lam, lam) > 0
    assert np.all(np.isnan(gent.derivatives(3.0, 3.0)))  # I - 3 = 15 > 10
    assert gent.stretch_margin(3.0, 3.0) < 0


def test_laws_that_reduce_to_neo_hookean():
    nh = np.array(NeoHookean().derivatives(L1, L2))
    np.testing.assert_allclose(np.array(MooneyRivlin(c2_fraction=0.0).derivatives(L1, L2)), nh,
                               rtol=1e-13)
    np.testing.assert_allclose(np.array(Ogden(shares=(1.0,), exponents=(2.0,)).derivatives(L1, L2)),
                               nh, rtol=1e-13)


def test_make_material_by_name_and_errors():
    assert make_material("Neo-Hookean") == NeoHookean()
    assert make_material("gent", jm=80) == Gent(jm=80)
    with pytest.raises(ConfigError, match="material must be one of"):
        make_material("rubberish")
    with pytest.raises(ConfigError, match="jm"):
        Gent(jm=-1.0)
    with pytest.raises(ConfigError, match="jm"):
        Gent(jm=float("nan"))
    with pytest.raises(ConfigError, match="c2_fraction"):
        MooneyRivlin(c2_fraction=1.5)
    with pytest.raises(ConfigError, match="sum to 1"):
        Ogden(shares=(0.5,), exponents=(2.0,))


@njit
def _yeoh_derivs(l1, l2, mp):
    # Yeoh: W = c1 (I-3) + c2 (I-3)^2 with c1 = 1/2 (normalised by mu)
    d = 1.0 / (l1 * l1 * l2 * l2)
    i3 = l1 * l1 + l2 * l2 + d - 3.0
    n1 = l1 - d / l1
    n2 = l2 - d / l2
    g = 1.0 + 4.0 * mp[0] * i3  # 2 dW/dI
    w1 = g * n1
    w2 = g * n2
    w11 = 8.0 * mp[0] * n1 * n1 + g * (1.0 + 3.0 * d / (l1 * l1))
    w12 = 8.0 * mp[0] * n1 * n2 + g * (2.0 * d / (l1 * l2))
    return w1, w2, w11, w12


def _yeoh_energy(l1, l2, c2=0.02):
    i3 = l1**2 + l2**2 + (l1 * l2) ** -2 - 3.0
    return 0.5 * i3 + c2 * i3**2


def test_custom_material_derivatives_and_validation():
    mat = CustomMaterial(label="yeoh", derivs=_yeoh_derivs, params=(0.02,),
                         energy_function=_yeoh_energy)
    w1, w2, w11, w12 = mat.derivatives(L1, L2)
    h = 1e-6
    np.testing.assert_allclose(w1, _fd(lambda a: mat.energy(a, L2), L1, h), rtol=1e-7)
    np.testing.assert_allclose(w11, _fd(lambda a: mat.derivatives(a, L2)[0], L1, h), rtol=1e-7)
    np.testing.assert_allclose(w12, _fd(lambda b: mat.derivatives(L1, b)[0], L2, h), rtol=1e-7)

    @njit
    def twice_too_stiff(l1, l2, mp):
        a, b, c, d = _yeoh_derivs(l1, l2, mp)
        return 2 * a, 2 * b, 2 * c, 2 * d

    with pytest.raises(ConfigError, match="normalised by its shear modulus"):
        CustomMaterial(label="bad", derivs=twice_too_stiff, params=(0.0,))
    with pytest.raises(ConfigError, match="numba.njit"):
        CustomMaterial(label="bad", derivs=lambda a, b, c: (0, 0, 0, 0))


@njit
def _yeoh_derivs_stiffer(l1, l2, mp):
    w1, w2, w11, w12 = _yeoh_derivs(l1, l2, mp)
    return 1.5 * w1 - 0.5 * (l1 - 1.0 / (l1**3 * l2**2)), w2, w11, w12  # another law


def test_two_custom_laws_of_one_label_and_params_are_not_one_law():
    from dataclasses import replace

    from hcde import Actuator, ActuatorDesign, MembraneDesign

    a = CustomMaterial("mine", _yeoh_derivs, params=(0.02,))
    b = CustomMaterial("mine", _yeoh_derivs_stiffer, params=(0.02,))
    assert a == CustomMaterial("mine", _yeoh_derivs, params=(0.02,))  # the same function
    assert a != b
    top = MembraneDesign(ring_radius=5e-3, prestretch=4.0, thickness=60e-6, material=a,
                         shear_modulus=20e3)
    design = ActuatorDesign(top=top, bottom=replace(top, material=b), apex_height=1e-3)
    assert not design.identical  # each membrane keeps its own law
    pair = Actuator(design).pair
    assert pair.top.material.derivs is _yeoh_derivs
    assert pair.bottom.material.derivs is _yeoh_derivs_stiffer


def test_yeoh_third_derivatives_match_differences_of_the_second():
    mat = Yeoh(k2=-0.09242, k3=0.03652)
    w = mat.derivatives3(L1, L2)
    for a, b in zip(w[:4], mat.derivatives(L1, L2)):
        np.testing.assert_array_equal(a, b)
    h = 1e-6
    W22, W111, W112, W122 = w[4:]
    for exact, diff in ((W22, _fd(lambda b: mat.derivatives3(L1, b)[1], L2, h)),
                        (W111, _fd(lambda a: mat.derivatives3(a, L2)[2], L1, h)),
                        (W112, _fd(lambda b: mat.derivatives3(L1, b)[2], L2, h)),
                        (W112, _fd(lambda a: mat.derivatives3(a, L2)[3], L1, h)),
                        (W122, _fd(lambda b: mat.derivatives3(L1, b)[3], L2, h))):
        np.testing.assert_allclose(exact, diff, rtol=1e-7, atol=1e-7)


def test_yeoh_reduces_to_neo_hookean_and_to_the_two_term_custom_law():
    nh = np.array(NeoHookean().derivatives(L1, L2))
    np.testing.assert_allclose(np.array(Yeoh().derivatives(L1, L2)), nh, rtol=1e-13)
    # the custom law below is W = (I - 3)/2 + c2 (I - 3)^2: k2 = 2 c2, k3 = 0
    custom = CustomMaterial(label="yeoh", derivs=_yeoh_derivs, params=(0.02,))
    np.testing.assert_allclose(np.array(Yeoh(k2=0.04).derivatives(L1, L2)),
                               np.array(custom.derivatives(L1, L2)), rtol=1e-12)
    np.testing.assert_allclose(Yeoh(k2=0.04).energy(L1, L2), _yeoh_energy(L1, L2, 0.02),
                               rtol=1e-13)


def test_yeoh_by_name_and_its_errors():
    assert make_material("Yeoh", k2=-0.1, k3=0.04) == Yeoh(k2=-0.1, k3=0.04)
    assert Yeoh(k2=-0.1, k3=0.04).describe() == {"material": "yeoh", "k2": -0.1, "k3": 0.04}
    with pytest.raises(ConfigError, match="yeoh k3 must be a finite number"):
        Yeoh(k3=float("inf"))
