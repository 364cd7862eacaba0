"""The history kernel of a viscoelastic membrane: with zero moduli it is the elastic kernel
bit for bit, a field relaxed at a state leaves the state in equilibrium, and the contact
disc starts as the uniform disc."""

from __future__ import annotations

import numpy as np
import pytest

from hcde.materials.viscous import relaxed_target
from hcde.membrane import kernel as K
from hcde.membrane.history import HistoryMembrane, history_grid
from hcde.membrane.model import Membrane

STEPS = 60


@pytest.mark.parametrize("nb", [0, 2])
@pytest.mark.parametrize("kind, B", [(K.APEX, 0.0), (K.PUNCH, 0.3)])
def test_zero_moduli_give_the_elastic_kernel_bit_for_bit(nb, kind, B):
    # the history kernel differentiates by differences of its discrete map: compare like with like
    m = Membrane(steps=STEPS, jacobian="differences")
    free = m.free_state(apex_height=0.712)
    s = free.apex_stretch if kind == K.APEX else 4.0
    R = history_grid(STEPS)
    A = np.random.default_rng(1).uniform(0.05, 2.0, (nb, 3, R.size))  # any field: g = 0
    hm = HistoryMembrane(m, np.zeros(nb), R, A)
    for want in ((), (0, 1), (0, 1, 3) if kind == K.PUNCH else (0, 1, 2)):
        a = m.shot(kind, s, free.pressure, 0.05, B, want)
        b = hm.shot(kind, s, free.pressure, 0.05, B, want)
        assert a.status == b.status == K.OK
        assert np.array_equal(a.out, b.out[:K.N_OUT])
        assert np.array_equal(a.jac, b.jac)


def test_history_relaxed_at_a_state_leaves_it_in_equilibrium():
    """A field relaxed at an equilibrium carries no stress there: the same shot closes
    the clamp to the kernel's order (the midpoints' stretches are interpolated)."""
    m = Membrane(steps=STEPS)
    free = m.free_state(apex_height=0.712)
    R = history_grid(STEPS)
    zero = HistoryMembrane(m, np.zeros(0), R, np.zeros((0, 3, R.size)))
    l1, l2 = zero.stretches(K.APEX, free.apex_stretch, free.pressure)
    u = relaxed_target(l1, l2)
    hm = HistoryMembrane(m, np.array([3.0]), R, u[None])
    sh = hm.shot(K.APEX, free.apex_stretch, free.pressure)
    assert sh.ok
    assert abs(sh.r_end - m.prestretch) < 2e-7
    assert abs(sh.volume - free.volume) < 2e-6 * free.volume
    # the stretches at the grid nodes are the profile's own
    prof = m.profile(K.APEX, free.apex_stretch, free.pressure)
    assert np.allclose(l1[::2], prof.l1[1:], rtol=0, atol=1e-13)


def test_contact_disc_with_a_uniform_field_is_the_uniform_disc():
    """The CONTACT start (disc integrated from R = 0) on a history that does not vary
    along R gives the uniform-disc start: flat, equi-biaxial, b = s B."""
    from hcde.membrane import history_kernel as HK

    m = Membrane(steps=STEPS)
    R = history_grid(STEPS)
    hm = HistoryMembrane(m, np.array([1.5]), R, np.full((1, 3, R.size), 0.1))
    x = np.array([4.1, 0.6, 0.0, 0.3])
    a, b = np.empty(K.N_OUT + 1), np.empty(K.N_OUT + 1)
    for kind, out in ((K.PUNCH, a), (HK.CONTACT, b)):
        st = HK.shoot_history_impl(m._mp, kind, x, STEPS, np.zeros(0, np.int64), False, out,
                                   np.zeros((5, 0)), hm.radii, hm._Y, hm._dY)
        assert st == K.OK
    assert np.allclose(a[:K.N_OUT], b[:K.N_OUT], rtol=1e-12, atol=1e-12)
    assert b[K.N_OUT] == pytest.approx(4.1 * 0.3, rel=1e-13)
