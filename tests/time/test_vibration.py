"""Small signals: the complex modulus factor's limits; the flat membrane's Bessel mode and Ritz models."""

import math

import numpy as np
import pytest
from scipy.special import j0, j1

from hcde.errors import ConfigError
from hcde.time import (
    J01,
    bessel_frequency,
    complex_modulus_factor,
    parabolic_modes,
    parameter_set,
    ritz_frequencies,
)


@pytest.mark.parametrize("name", ["hossain2012", "wang2016"])
def test_complex_modulus_factor_limits(name):
    ps = parameter_set(name)
    g, tau = ps.viscoelastic().arrays(ps.shear_modulus)
    w = np.array([1e-9, 1e9])
    f = complex_modulus_factor(w, g, tau)
    # relaxed: f ~ i w sum g tau; glassy: f ~ sum g - i sum g / (w tau)
    assert f[0] == pytest.approx(1j * w[0] * np.sum(g * tau), rel=1e-6)
    assert f[1].real == pytest.approx(g.sum(), rel=1e-12)
    assert f[1].imag == pytest.approx(np.sum(g / (w[1] * tau)), rel=1e-6)
    # a loss modulus >= 0 at every frequency, storage rising from 0 to the glassy sum
    ws = np.logspace(-6, 6, 400)
    fs = complex_modulus_factor(ws, g, tau)
    assert np.all(fs.imag > 0) and np.all(np.diff(fs.real) > 0)


def test_single_branch_loss_peak():
    f = complex_modulus_factor(1 / 3.0, [2.0], [3.0])
    assert f == pytest.approx(1.0 + 1.0j, rel=1e-14)  # g/2 (1 + i) at w tau = 1


# --- flat prestretched membrane on its ring, no fluid ---------------------------------------------------

# the Table 1 membrane: clamped radius 10 mm, lambda_p = 4, mu = 12.5 kPa neo-Hookean, 960 kg/m^3
RADIUS, DENSITY = 0.01, 960.0
PRESTRESS = 12.5e3 * 4.0 * (4.0 - 4.0**-5)  # true stress lambda s [Pa]


def test_one_term_parabolic_ritz_gives_sqrt6_and_its_error():
    exact = bessel_frequency(RADIUS, PRESTRESS, DENSITY)
    assert J01 == pytest.approx(2.404825557695773, rel=1e-14)
    assert exact == pytest.approx(J01 / RADIUS * math.sqrt(PRESTRESS / DENSITY), rel=1e-15)
    ritz = ritz_frequencies(parabolic_modes(1), RADIUS, PRESTRESS, DENSITY)[0]
    assert ritz == pytest.approx(math.sqrt(6.0) / RADIUS * math.sqrt(PRESTRESS / DENSITY), rel=1e-13)
    error = ritz / exact - 1.0
    assert error == pytest.approx(math.sqrt(6.0) / J01 - 1.0, rel=1e-12)
    assert error == pytest.approx(0.018573, abs=1e-6)  # the Ritz model's error: 1.86 % high
    assert exact / (2 * math.pi) == pytest.approx(552.4, abs=0.1)  # Hz, for the record


def test_ritz_converges_to_bessel_from_above():
    exact = bessel_frequency(1.0, 1.0, 1.0)
    errs = [ritz_frequencies(parabolic_modes(n), 1.0, 1.0, 1.0)[0] - exact for n in (1, 2, 3, 4)]
    assert all(e > 0 for e in errs[:3]) and errs[-1] > -1e-12  # variational upper bounds
    assert all(e1 > 100 * e2 for e1, e2 in zip(errs[:3], errs[1:]))
    assert errs[-1] < 1e-9


def test_ritz_is_exact_for_the_bessel_mode():
    def bessel_mode(x):
        x = np.asarray(x)
        return j0(J01 * x)[None], (-J01 * j1(J01 * x))[None]

    w = ritz_frequencies(bessel_mode, 0.02, 3e5, 1100.0)[0]
    assert w == pytest.approx(bessel_frequency(0.02, 3e5, 1100.0), rel=1e-13)


def test_bad_inputs():
    with pytest.raises(ConfigError, match="radius"):
        bessel_frequency(0.0, 1.0, 1.0)
    with pytest.raises(ConfigError, match="density"):
        ritz_frequencies(parabolic_modes(1), 1.0, 1.0, -1.0)
    with pytest.raises(ConfigError, match="n_terms"):
        parabolic_modes(0)
