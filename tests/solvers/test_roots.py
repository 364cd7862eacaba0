"""hcde's Brent root against scipy's: the same root to the tolerance, scipy's errors."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq as scipy_brentq

from hcde.solvers.roots import RTOL_MIN, brentq

CASES = [
    (lambda x: x * x - 2.0, 0.0, 2.0),
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: math.exp(x) - 1e3, 0.0, 20.0),
    (lambda x: (x - 1.0) ** 3, 0.0, 3.0),  # a triple root: slow for interpolation
    (lambda x: math.tanh(50.0 * (x - 0.3)), -1.0, 1.0),  # nearly a step
    (lambda x: x ** 9 - 1e-9, 0.0, 1.0),
    (lambda x: 1e-300 * (x - 0.7), 0.0, 1.0),  # tiny values
    (lambda x: math.atan(x - 1e6), 0.0, 1e7),  # a root far from the origin
]


@pytest.mark.parametrize("case", range(len(CASES)))
@pytest.mark.parametrize("xtol, rtol", [(2e-12, RTOL_MIN), (1e-14, 1e-14), (1e-6, 1e-10)])
def test_the_root_is_scipys_to_the_tolerance(case, xtol, rtol):
    f, a, b = CASES[case]
    calls = []

    def counted(x):
        calls.append(x)
        return f(x)

    ours = brentq(counted, a, b, xtol=xtol, rtol=rtol, maxiter=200)
    theirs, info = scipy_brentq(f, a, b, xtol=xtol, rtol=rtol, maxiter=200, full_output=True)
    assert a <= ours <= b
    assert abs(ours - theirs) <= 2.0 * (xtol + rtol * abs(theirs))
    # as few evaluations as scipy's, give or take the ends' two
    assert len(calls) <= info.function_calls + 2


def test_it_brackets_a_sign_change_not_just_a_small_value():
    root = brentq(lambda x: math.copysign(1.0, x - 0.25), 0.0, 1.0, xtol=1e-12)
    assert root == pytest.approx(0.25, abs=1e-12)


def test_a_zero_at_an_end_is_that_end():
    assert brentq(lambda x: x - 1.0, 1.0, 3.0) == 1.0
    assert brentq(lambda x: x - 3.0, 1.0, 3.0) == 3.0


def test_scipys_errors():
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="xtol"):
        brentq(lambda x: x, -1.0, 1.0, rtol=1e-17)
    with pytest.raises(ValueError, match="not finite"):
        brentq(lambda x: math.nan if x > 0.5 else x - 0.75, 0.0, 1.0)
    with pytest.raises(RuntimeError, match="no convergence in 3"):
        brentq(lambda x: (x - 1.0) ** 3, 0.0, 3.0, xtol=1e-15, maxiter=3)
