"""The kernel's extremes along a membrane where they lie inside the grid (issue 19.1): the
least value of the piecewise cubic through the nodes, O(h^4) off the field's own, continuous
as the least node moves, and differentiated exactly by the tangent.

The state is the bottom membrane at the end of the branch of a random Gent pair (seed 133
of tests/actuator/test_located_ends.random_design): its least s2 lies at R ~ 0.925, between
nodes, where s2 curves sharply (ds2/dl2 is large); the parabola through three nodes put the
extreme 1.3e-4 below the field's least value at 120 steps.
"""

import numpy as np
import pytest

from hcde.materials import Gent
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane
from hcde.membrane.outputs import OUT

MATERIAL = Gent(jm=77.56)
PRESTRETCH = 2.2138
STATE = (5.617537258346957, 1.2889977895241682, 0.06360064201841815)  # apex stretch, p, e2
NO_PROFILE = np.empty((0, 6))


def least_s2(steps, s=STATE[0], p=STATE[1], e2=STATE[2]):
    shot = Membrane(MATERIAL, PRESTRETCH, steps).shot(K.APEX, s, p, e2)
    assert shot.ok
    return shot.out[OUT.min_s2]


def test_the_least_s2_inside_the_membrane_converges_at_fourth_order():
    m = Membrane(MATERIAL, PRESTRETCH, 120)
    prof = m.profile(K.APEX, *STATE)
    i = int(np.argmin(prof.s2))
    assert 0.9 < prof.R[i] < 0.95 and 0 < i < prof.R.size - 1  # inside, between nodes
    reference = least_s2(3840)
    errors = [abs(least_s2(n) - reference) for n in (120, 240, 480)]
    # the least node value is 8e-4 above it, the parabola's vertex 1.3e-4 below
    assert prof.s2[i] - reference > 5e-4
    assert errors[0] < 5e-6
    # over a fourfold refinement: 256 at fourth order, 64 at third (the stage where the
    # least value falls between the nodes changes the constant from grid to grid)
    assert errors[0] / errors[2] > 150


def test_the_extreme_is_continuous_as_its_node_moves():
    """Along a sweep of the pressure the least node of s2 moves by three nodes while the
    field's least value stays at 3.7e-6 (the finest grid's); the extreme follows it without
    a jump where its node changes (a parabola per node jumped there by O(h^3)): every step
    of the sweep is of the size of the others, and every value within the O(h^4) error."""
    m = Membrane(MATERIAL, PRESTRETCH, 120)
    ps = STATE[1] * np.linspace(0.95, 1.0, 201)
    at = {int(np.argmin(m.profile(K.APEX, STATE[0], p, STATE[2]).s2)) for p in ps}
    assert len(at) >= 4
    values = np.array([least_s2(120, p=p) for p in ps])
    reference = np.array([least_s2(3840, p=p) for p in ps[::20]])
    assert np.ptp(reference) < 1e-11
    steps = np.abs(np.diff(values))
    assert steps.max() < 3.0 * np.median(steps)
    assert np.max(np.abs(values - reference[0])) < 5e-6


def test_derivatives_of_extremes_inside_the_grid():
    """Rows 5.. of the exact Jacobian are the derivatives of the extremes that value()
    returns: the least s2 and the largest l1 lie between nodes here (small difference
    steps: the extreme's step changes with larger ones, where its slope has a kink)."""
    m = Membrane(MATERIAL, PRESTRETCH, 120, jacobian="exact")
    x = np.array([*STATE, 0.0])
    prof = m.profile(K.APEX, *STATE)
    assert 0 < np.argmin(prof.s2) < prof.R.size - 1
    assert 0 < np.argmax(prof.l1) < prof.R.size - 1
    sh = m.shot(K.APEX, *STATE, 0.0, (0, 1, 2), extremes=True)

    def f(y):
        out = np.empty(K.N_OUT)
        assert K.integrate(m._derivs, m._mp, K.APEX, y[0], y[1], y[2], 0.0, m.steps, 0, out,
                           NO_PROFILE, scheme=m.scheme) == K.OK
        return out

    # Richardson-extrapolated central differences; the apex stretch moves the largest l1
    # across its step's kink beyond 1e-5 of itself
    for c, rel_step in enumerate((1e-5, 1e-4, 1e-4)):
        d = rel_step * abs(x[c])
        ref = (4 * central(f, x, c, d) - central(f, x, c, 2 * d)) / 3
        for row in (OUT.min_s1, OUT.min_s2, OUT.min_ds1_dl1, OUT.max_areal, OUT.max_l1,
                    OUT.max_l2):
            assert sh.jac[row, c] == pytest.approx(ref[row], rel=1e-6, abs=1e-9), (row, c)


def central(f, x, k, d):
    a, b = x.copy(), x.copy()
    a[k] += d
    b[k] -= d
    return (f(a) - f(b)) / (2 * d)
