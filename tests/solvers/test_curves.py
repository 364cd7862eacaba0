"""The curve tools of the continuation: the Hermite interpolant and the pseudo-arclength trace."""

import math

import numpy as np
import pytest

from hcde.solvers.curves import (
    Hermite,
    trace_curve,
)

# --- numerics ------------------------------------------------------------------------------


def test_hermite_reproduces_a_cubic_and_its_slope():
    x = np.array([0.0, 0.3, 1.1, 2.0])
    f = lambda v: 2 * v**3 - v**2 + 0.5 * v - 1  # noqa: E731
    df = lambda v: 6 * v**2 - 2 * v + 0.5  # noqa: E731
    h = Hermite(x, f(x), df(x))
    q = np.linspace(0, 2, 17)
    assert np.allclose(h(q), f(q), atol=1e-13)
    assert np.allclose(h.derivative(q), df(q), atol=1e-12)
    assert h.value(0.77) == pytest.approx(f(0.77), abs=1e-13)
    assert h.slope(1.7) == pytest.approx(df(1.7), abs=1e-12)


def test_arclength_continuation_passes_the_folds_of_a_circle():
    # x^2 + y^2 = 1 traced from (1, 0): both coordinates fold, the trace goes round
    def fun(x):
        F = np.array([x[0] ** 2 + x[1] ** 2 - 1.0])
        return 0, F, np.array([[2 * x[0], 2 * x[1]]]), x.copy(), np.eye(2)

    errors = []
    for step in (0.2, 0.1):
        c = trace_curve(fun, np.array([1.0, 0.0]), np.array([0.0, 1.0]), scales=np.ones(2),
                        max_step=step, first_step=step,
                        stop=lambda x, aux: x[1] < 0 and x[0] > 0, max_points=200)
        r = np.hypot(c.x[:, 0], c.x[:, 1])
        assert np.max(np.abs(r - 1)) < 1e-10
        assert c.x[:, 0].min() < -0.99  # past the fold of y at x = 0 and of x at (-1, 0)
        # sigma is the arclength of the Hermite curve: the angle of the last node
        angle = math.atan2(c.x[-1, 1], c.x[-1, 0]) % (2 * math.pi)
        errors.append(abs(c.sigma[-1] - angle) / angle)
    assert errors[0] < 1e-5
    assert errors[0] / errors[1] > 10  # fourth order: halving the step gains ~16
