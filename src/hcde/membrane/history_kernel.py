"""Compiled shooting of a membrane that carries a frozen viscous history.

The kernels are the variant of :mod:`hcde.membrane.kernel` whose stresses at a
point include the branch stresses of the frozen field (the equations, the apex
series with the branch terms and the CONTACT start are stated there): RK4, the
built-in laws dispatched on ``mp[0]``, Jacobians by finite differences of the
discrete map. With G = 0 they return the elastic kernel's outputs bit for bit
(tests/test_creep.py). Each is compiled on its first call.
"""

from __future__ import annotations

import numpy as np

from hcde.membrane.kernel import CONTACT, disc_steps, history_kernels
from hcde.membrane.kernel import grid_node as history_node
from hcde.membrane.kernel import node_count as history_node_count


def integrate_history_impl(mp, kind, s, p, e2, B, n, ngeo, out, prof, Rh, G, dG, lq):
    """Integrate from the start to R = 1 with the frozen history; return a status.

    ``Rh`` (m,) is the history grid; ``G`` and ``dG`` (3, m) the modulus-weighted
    frozen field sum_i g_i A_ik and its R-derivative there (the branch stress is
    linear in A, so the branches enter through these sums only); ``G`` of shape
    (3, 0) means no branches (the elastic kernel). ``out`` receives N_OUT values as
    in the elastic kernel; ``prof`` (empty, or (node_count, 6)) the profile; ``lq``
    (empty, or (2, m)) the stretches l1, l2 at the grid points Rh. For a CONTACT
    start, ``out`` of size N_OUT + 1 also receives the deformed contact radius b = r(B).
    """
    return history_kernels()["integrate"](mp, kind, s, p, e2, B, n, ngeo, out, prof, None, None,
                                          (Rh, G, dG, lq))


def shoot_history_impl(mp, kind, x, n, want, central, out, jac, Rh, G, dG):
    """One shot at x = (s, p, e2, B) and its finite-difference Jacobian (as kernel.shoot_impl)."""
    return history_kernels()["shoot"](mp, kind, x, n, want, central, out, jac,
                                      (Rh, G, dG, np.empty((0, Rh.size))))


__all__ = ["CONTACT", "disc_steps", "history_node", "history_node_count",
           "integrate_history_impl", "shoot_history_impl"]
