"""Newton iterations compiled around a law's kernels, for starts close to their answer.

A Newton iteration that calls the compiled kernels from Python pays tens of microseconds
of Python per iteration around a shot of 18 to 50 us. Compiled with the kernels it calls,
it costs its shots. A compiled iteration is written once, in Python, against module-level
names for the kernels (``TANGENT``, ``INTEGRATE``, ...); :func:`compile_clone` makes a clone
of it that sees one law's kernels under those names (numba reads globals when it
compiles), cached on disk for the built-in laws.

:func:`free_membrane_newton` is the free membrane's iteration (apex stretch and pressure
from a volume or an apex height); :mod:`hcde.actuator.fastpair` holds the pair's. Each
runs the undamped iteration and gives up on anything but a quick, monotone convergence,
leaving the damped Newton of :func:`hcde.solvers.newton.newton` to start over.
"""

from __future__ import annotations

import hashlib
import math
import types
from pathlib import Path

import numpy as np
from numba import njit

from hcde.materials import kernels as MK
from hcde.membrane import kernel as K

#: statuses of a compiled iteration besides the kernel's own
CONVERGED, GAVE_UP = 0, -1

#: RK4 steps of the coarse pre-solve of a far start (a ramp's one step from rest, a cap
#: guess): its answer lies within ~1e-7 of the default grid's (120 steps; up to ~1e-5 on
#: stiff Gent designs), from where one or two Newton iterations on the default grid
#: converge; each of its shots costs a quarter
COARSE_STEPS = 30
#: tolerance of the coarse pre-solve: well below the grids' difference
COARSE_TOL = 1e-9


def source_stamp(*files: str) -> str:
    """A digest of the kernels' source and of ``files``, for the cached clones' names:
    numba checks only a cached function's own file, and a clone embeds the kernels."""
    digest = hashlib.sha1(Path(K.__file__).read_bytes() + Path(MK.__file__).read_bytes())
    for name in files:
        digest.update(Path(name).read_bytes())
    return digest.hexdigest()[:12]


def compile_clone(py, namespace: dict, name: str, suffixes, stamp: str):
    """``py`` compiled with ``namespace`` as its globals (the kernels it calls bound there),
    cached on disk under ``name``, the laws' ``suffixes`` and ``stamp`` when every suffix
    is known (the built-in laws); a user's law is compiled in each process."""
    clone = types.FunctionType(py.__code__, namespace, py.__name__, py.__defaults__)
    if any(s is None for s in suffixes):
        return njit(clone, error_model="numpy")
    clone.__qualname__ = "__".join([name, *suffixes, stamp])
    return njit(clone, cache=True, error_model="numpy")


def coarse_start(run, x, steps: int, far: bool):
    """The start of a compiled iteration on its own grid of ``steps``: from a ``far`` start,
    the answer of the same iteration on the coarse grid (:data:`COARSE_STEPS`) where it
    converges there; otherwise ``x`` itself. ``run(coarse, x, tol)`` runs the iteration in
    place in x, on the coarse grid or its own, and says whether it converged."""
    if far and steps > COARSE_STEPS:
        coarse = x.copy()
        if run(True, coarse, COARSE_TOL):
            return coarse
    return x


_STAMP = source_stamp(__file__)  # the clone embeds the kernels and this file's iteration

#: the law's kernels, bound in each compiled clone of the iteration
TANGENT = INTEGRATE = None

#: info slots of the free membrane's iteration: status, iterations, residual at x
FREE_INFO_SIZE = 3
#: iterations after which |F| above 1e-6 ends the iteration (the damped Newton's
#: ``slow_after`` in :meth:`hcde.membrane.Membrane.free_state`)
SLOW_AFTER = 6


def _free_membrane_newton_impl(mp, n, lam, row, sign, target, e2, x, tol, maxiter, out, jac,
                               info):
    """Undamped Newton on (s, p) in place in ``x``: r(1) = lam and sign * out[row] = target.

    On return ``out`` holds the shot at x and ``jac`` the 5 x 2 Jacobian (columns s, p) of
    the last iterate where one was taken; info[0] is CONVERGED, GAVE_UP or a kernel status,
    info[1] the number of iterations, info[2] max |F| at x.
    """
    want = np.array([0, 1], dtype=np.int64)
    xs = np.zeros(4)
    xs[0] = x[0]
    xs[1] = x[1]
    xs[2] = e2
    info[0] = GAVE_UP
    info[1] = 0
    prof = np.empty((0, 6))
    st = TANGENT(mp, 0, xs[0], xs[1], xs[2], 0.0, n, 0, out, prof, want, jac)
    if st != 0:
        info[0] = st
        return
    f0 = out[0] - lam
    f1 = sign * out[row] - target
    norm = max(abs(f0), abs(f1))
    info[2] = norm
    trial = np.empty(out.size)
    a = b = c = d = 0.0
    fresh = True
    for it in range(maxiter + 1):
        if norm < tol:
            info[0] = CONVERGED
            info[1] = it
            return
        if it == maxiter:
            return
        if fresh:
            a, b = jac[0, 0], jac[0, 1]
            c, d = sign * jac[row, 0], sign * jac[row, 1]
        det = a * d - b * c
        if det == 0.0 or not math.isfinite(det):
            return
        ds = (d * f0 - b * f1) / det
        dp = (a * f1 - c * f0) / det
        # the damped Newton's cap on a stretch's step, and its bound (stretches > 1e-3)
        if not (abs(ds) <= 0.5 and math.isfinite(dp)):
            return
        s_new, p_new = x[0] - ds, x[1] - dp
        if s_new <= 1e-3:
            return
        st = INTEGRATE(mp, 0, s_new, p_new, e2, 0.0, n, 0, trial, prof)
        if st != 0:
            return
        g0 = trial[0] - lam
        g1 = sign * trial[row] - target
        nn = max(abs(g0), abs(g1))
        if not nn < norm:
            return
        if it + 1 >= SLOW_AFTER and nn > 1e-6:
            return  # the damped Newton's rule: slow progress means a singular point nearby
        contraction = nn / norm
        x[0], x[1] = s_new, p_new
        f0, f1, norm = g0, g1, nn
        out[:] = trial
        info[2] = norm
        fresh = False
        if norm >= tol and contraction >= 1e-3:
            # not yet in the quadratic regime: a new Jacobian here (its shot is x's too)
            xs[0] = x[0]
            xs[1] = x[1]
            st = TANGENT(mp, 0, xs[0], xs[1], xs[2], 0.0, n, 0, out, prof, want, jac)
            if st != 0:
                return
            fresh = True


_COMPILED: dict = {}


def free_membrane_newton(kernels: dict):
    """The compiled free-membrane iteration for a law's ``kernels``
    (:meth:`hcde.membrane.Membrane.compiled_kernels`)."""
    fn = _COMPILED.get(kernels["tangent"])
    if fn is None:
        namespace = dict(globals())
        namespace.update(TANGENT=kernels["tangent"], INTEGRATE=kernels["integrate"])
        fn = compile_clone(_free_membrane_newton_impl, namespace, "free_membrane_newton",
                           (kernels["suffix"],), _STAMP)
        _COMPILED[kernels["tangent"]] = fn
    return fn


__all__ = ["COARSE_STEPS", "COARSE_TOL", "CONVERGED", "FREE_INFO_SIZE", "GAVE_UP",
           "coarse_start", "compile_clone", "free_membrane_newton", "source_stamp"]
