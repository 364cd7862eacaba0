"""Newton iterations compiled with the kernels they call, for starts close to their answer.

A Newton iteration that calls the compiled kernels from Python pays tens of microseconds
of Python per iteration around a shot of 18 to 50 us. Compiled, it costs its shots. A
compiled iteration calls the kernels by their addresses (:func:`call_tangent`,
:func:`call_integrate`, :func:`kernel_address`), passed in as integers: it is compiled once
for every law (cached on disk), and the kernels' code is not compiled again inside it (a
call of a compiled function from another one links its code in and optimises it again,
inlined at every call site: that made a third of a first run's compile time).

:func:`free_membrane_newton` is the free membrane's iteration (apex stretch and pressure
from a volume or an apex height); :mod:`hcde.actuator.fastpair` holds the pair's. Each
runs the undamped iteration and gives up on anything but a quick, monotone convergence,
leaving the damped Newton of :func:`hcde.solvers.newton.newton` to start over.
"""

from __future__ import annotations

import functools
import hashlib
import math
import types
from pathlib import Path

import numpy as np
from numba import njit
from numba import types as nbt
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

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

_F1, _F2, _I1 = nbt.float64[::1], nbt.float64[:, ::1], nbt.int64[::1]
_OMITTED = nbt.Omitted(None)
#: the argument types of a state kernel's calls (mp, kind, s, p, e2, B, n, ngeo, out, prof),
#: those of a call from Python (:meth:`hcde.membrane.Membrane.shot`): one specialisation.
#: The march's last arguments (want, jac, hist) are left to their defaults.
INTEGRATE_ARGS = (_F1, nbt.int64, nbt.float64, nbt.float64, nbt.float64, nbt.float64,
                  nbt.int64, nbt.int64, _F1, _F2, _OMITTED, _OMITTED, _OMITTED)
#: and a tangent kernel's (..., want, jac)
TANGENT_ARGS = INTEGRATE_ARGS[:10] + (_I1, _F2, _OMITTED)


def kernel_address(kernel, args) -> int:
    """The address of ``kernel`` (a compiled kernel, see :func:`hcde.membrane.kernel.kernels`)
    compiled (or loaded from the cache) for the argument types ``args``, for
    :func:`call_tangent` or :func:`call_integrate`. The kernel must stay referenced while
    its address is in use (the law's kernels are kept for the process)."""
    kernel.compile(args)
    cres = kernel.overloads[args]
    if cres.signature.return_type != nbt.int64:
        raise TypeError(f"a kernel returns an int64 status, not {cres.signature.return_type}")
    return cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)


def _kernel_caller(expected):
    """An intrinsic ``call(addr, args)``: the kernel at ``addr`` (of argument types
    ``expected``) called with the tuple ``args``; returns its int64 status."""

    passed = tuple(t for t in expected if not isinstance(t, nbt.Omitted))

    @intrinsic
    def call(typingctx, addr, args):
        if not isinstance(addr, nbt.Integer) or not isinstance(args, nbt.BaseTuple):
            return None
        given = tuple(args.types)
        if len(given) != len(passed) or not all(
                typingctx.can_convert(g, e) for g, e in zip(given, passed)):
            raise TypingError(f"a kernel of arguments {passed} called with {given}")

        def codegen(context, builder, sig, llargs):
            fnty = context.call_conv.get_function_type(nbt.int64, expected)
            fn = builder.inttoptr(llargs[0], fnty.as_pointer())
            values = [context.cast(builder, builder.extract_value(llargs[1], i), g, e)
                      for i, (g, e) in enumerate(zip(given, passed))]
            # the arguments left to their defaults (no data)
            values += [cgutils.get_null_value(context.get_value_type(t))
                       for t in expected[len(passed):]]
            status, res = context.call_conv.call_function(builder, fn, nbt.int64, expected,
                                                          values)
            with cgutils.if_unlikely(builder, status.is_error):
                context.call_conv.return_status_propagate(builder, status)
            return res

        return nbt.int64(addr, args), codegen

    return call


#: call_integrate(addr, (mp, kind, s, p, e2, B, n, ngeo, out, prof)) -> status
call_integrate = _kernel_caller(INTEGRATE_ARGS)
#: call_tangent(addr, (mp, kind, s, p, e2, B, n, ngeo, out, prof, want, jac)) -> status
call_tangent = _kernel_caller(TANGENT_ARGS)


def kernel_addresses(kernels: dict) -> tuple[int, int]:
    """(tangent, integrate) addresses of a law's RK4 kernels (:func:`kernel_address`)."""
    return (kernel_address(kernels["tangent"], TANGENT_ARGS),
            kernel_address(kernels["integrate"], INTEGRATE_ARGS))


def source_stamp(*files: str) -> str:
    """A digest of ``files``, for the names of cached functions that embed code from other
    files: numba checks only a cached function's own file."""
    digest = hashlib.sha1()
    for name in files:
        digest.update(Path(name).read_bytes())
    return digest.hexdigest()[:12]


def compile_clone(py, name: str, stamp: str):
    """``py`` compiled and cached on disk under ``name`` and ``stamp`` (its own cache file,
    renewed when the code it embeds changes)."""
    clone = types.FunctionType(py.__code__, py.__globals__, py.__name__, py.__defaults__)
    clone.__qualname__ = f"{name}__{stamp}"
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


#: info slots of the free membrane's iteration: status, iterations, residual at x
FREE_INFO_SIZE = 3
#: iterations after which |F| above 1e-6 ends the iteration (the damped Newton's
#: ``slow_after`` in :meth:`hcde.membrane.Membrane.free_state`)
SLOW_AFTER = 6


def _free_membrane_newton_impl(tangent, integrate, mp, n, lam, row, sign, target, e2, x, tol,
                               maxiter, out, jac, info):
    """Undamped Newton on (s, p) in place in ``x``: r(1) = lam and sign * out[row] = target,
    by the law's kernels at the addresses ``tangent`` and ``integrate``.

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
    apex = np.int64(K.APEX)  # int64, not literals: the kernels' own specialisations
    zero = np.int64(0)
    st = call_tangent(tangent, (mp, apex, xs[0], xs[1], xs[2], 0.0, n, zero, out, prof, want, jac))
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
        st = call_integrate(integrate, (mp, apex, s_new, p_new, e2, 0.0, n, zero, trial, prof))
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
        for j in range(out.size):
            out[j] = trial[j]
        info[2] = norm
        fresh = False
        if norm >= tol and contraction >= 1e-3:
            # not yet in the quadratic regime: a new Jacobian here (its shot is x's too)
            xs[0] = x[0]
            xs[1] = x[1]
            st = call_tangent(tangent, (mp, apex, xs[0], xs[1], xs[2], 0.0, n, zero, out, prof,
                                        want, jac))
            if st != 0:
                return
            fresh = True


_free_membrane_newton = compile_clone(_free_membrane_newton_impl, "free_membrane_newton",
                                     source_stamp(__file__))


_BOUND: dict = {}


#: the argument types of the membrane's compiled Newton as :meth:`Membrane.free_state`
#: calls it (tangent and integrate addresses, mp, n, lam, row, sign, target, e2, x, tol,
#: maxiter, out, jac, info): its one specialisation, compiled ahead by
#: :func:`precompile_newton`
MEMBRANE_NEWTON_ARGS = (nbt.int64, nbt.int64, _F1, nbt.int64, nbt.float64, nbt.int64,
                        nbt.float64, nbt.float64, nbt.float64, _F1, nbt.float64, nbt.int64,
                        _F1, _F2, _F1)


def precompile_newton() -> None:
    """Compile (or load from the cache) the membrane's Newton for
    :data:`MEMBRANE_NEWTON_ARGS` (:mod:`hcde.actuator.warm`, a first run's second process)."""
    _free_membrane_newton.compile(MEMBRANE_NEWTON_ARGS)


def free_membrane_newton(kernels: dict):
    """The compiled free-membrane iteration for a law's ``kernels``
    (:meth:`hcde.membrane.Membrane.compiled_kernels`): :func:`_free_membrane_newton_impl`
    with the kernels' addresses bound."""
    fn = _BOUND.get(kernels["tangent"])
    if fn is None:
        fn = _BOUND[kernels["tangent"]] = functools.partial(_free_membrane_newton,
                                                            *kernel_addresses(kernels))
    return fn


__all__ = ["COARSE_STEPS", "COARSE_TOL", "CONVERGED", "FREE_INFO_SIZE", "GAVE_UP",
           "INTEGRATE_ARGS", "MEMBRANE_NEWTON_ARGS", "TANGENT_ARGS", "call_integrate",
           "call_tangent", "coarse_start", "compile_clone", "free_membrane_newton",
           "kernel_address", "kernel_addresses", "precompile_newton", "source_stamp"]
