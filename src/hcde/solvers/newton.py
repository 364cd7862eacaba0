"""Small dense Newton solver with a status, used by every equilibrium problem."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit

from hcde.jit import compile_without_vectorizers

compile_without_vectorizers()  # before any of this module's functions compiles


@njit(cache=True)
def gauss_solve(J, b, x):
    """x = J^-1 b by Gaussian elimination with partial pivoting, compiled (callable from
    compiled code); False if a pivot is 0."""
    n = b.size
    a = J.copy()
    y = b.copy()
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[piv, k]):
                piv = i
        if a[piv, k] == 0.0:
            return False
        if piv != k:
            for j in range(n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            y[k], y[piv] = y[piv], y[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            for j in range(k, n):
                a[i, j] -= f * a[k, j]
            y[i] -= f * y[k]
    for i in range(n - 1, -1, -1):
        t = y[i]
        for j in range(i + 1, n):
            t -= a[i, j] * x[j]
        x[i] = t / a[i, i]
    return True


def solve_small(J: np.ndarray, b: np.ndarray) -> np.ndarray:
    """J^-1 b for the few unknowns of an equilibrium (compiled: numpy's solve spends ~6 us
    on checks at this size); raises numpy's LinAlgError where J is singular."""
    if J.shape[0] > 8 or J.dtype != np.float64 or b.dtype != np.float64:
        return np.linalg.solve(J, b)
    x = np.empty(b.size)
    if not gauss_solve(J, b, x):
        raise np.linalg.LinAlgError("Singular matrix")
    return x


def max_abs(a) -> float:
    """max |a_i| of a short vector (a tenth of numpy's reduction overhead at this size)."""
    return max(map(abs, a.tolist())) if len(a) else 0.0


class NewtonResult(NamedTuple):
    """The outcome of :func:`newton` (a named tuple: every equilibrium makes one)."""

    x: np.ndarray
    converged: bool
    residual: float  #: max |F| at x
    iterations: int
    message: str
    jacobian: np.ndarray | None = None
    status: int = 0  #: last nonzero evaluation status met (a kernel failure), 0 if none


def newton(
    fun: Callable,
    x0: np.ndarray,
    *,
    tol: float = 1e-11,
    maxiter: int = 30,
    lower: np.ndarray | None = None,
    max_step: np.ndarray | None = None,
    slow_after: int = 8,
    max_halvings: int = 8,
    residual: Callable | None = None,
) -> NewtonResult:
    """Solve F(x) = 0 by damped Newton.

    ``fun(x)`` returns (F, J, status): residual vector, Jacobian and a kernel
    status (nonzero when the evaluation failed, e.g. a stretch limit). A failed
    evaluation or a growing residual halves the step (at most ``max_halvings`` times).
    ``lower`` keeps components above a bound (stretches stay positive);
    ``max_step`` caps the size of each component's update. Newton that has
    not reached |F| < 1e-6 after ``slow_after`` iterations is abandoned: from a
    guess that good it would converge quadratically, so slow progress means a
    singular point nearby (a fold of the parametrisation), not a far guess.

    ``residual(x)`` -> (F, status), when given, evaluates trial points without
    the Jacobian; the Jacobian is then computed only where another step is
    needed, so a converged answer costs one Jacobian less. The returned
    ``jacobian`` may then belong to the previous iterate.
    """
    x = np.array(x0, dtype=float)
    F, J, status = fun(x)
    if status != 0 or F is None:
        return NewtonResult(x, False, np.inf, 0, "evaluation failed at the initial guess",
                            None, status)
    norm = max_abs(F)
    last_status = 0
    # the bounded components only (stretches > 0; a pressure has none)
    bounded = [] if lower is None else [(i, b) for i, b in
                                        enumerate(np.asarray(lower, float).tolist()) if b > -math.inf]
    for it in range(1, maxiter + 1):
        if norm < tol:
            return NewtonResult(x, True, norm, it - 1, "converged", J)
        try:
            dx = solve_small(J, -F)
        except np.linalg.LinAlgError:
            return NewtonResult(x, False, norm, it, "singular Jacobian (a fold or branch point?)", J)
        if not all(map(math.isfinite, dx.tolist())):
            return NewtonResult(x, False, norm, it, "non-finite Newton step", J)
        if max_step is not None:
            scale = max(map(abs, (dx / max_step).tolist()))
            if scale > 1.0:
                dx = dx / scale
        t = 1.0
        accepted = False
        for _ in range(max_halvings):
            xn = x + t * dx
            xl = xn.tolist()
            if bounded and any(xl[i] <= b for i, b in bounded):
                t *= 0.5
                continue
            if residual is not None:
                Fn, st = residual(xn)
                Jn = None
            else:
                Fn, Jn, st = fun(xn)
            if st == 0 and Fn is not None:
                nn = max_abs(Fn)
                if nn < norm or nn < tol or t < 1e-3:
                    accepted = True
                    break
            else:
                last_status = st
            t *= 0.5
        if not accepted or (it >= slow_after and nn > 1e-6):
            if accepted:
                return NewtonResult(xn, False, nn, it, f"slow convergence (|F| = {nn:.3g} after "
                                    f"{it} iterations): near-singular Jacobian", Jn)
            return NewtonResult(x, False, norm, it, "line search failed", J, last_status)
        step = max_abs(xn - x)
        contraction = nn / norm if norm > 0 else 0.0
        x, F, norm = xn, Fn, nn
        if Jn is not None:
            J = Jn
        if norm < tol or (step < 1e-14 * (1.0 + max_abs(x)) and norm < 1e3 * tol):
            return NewtonResult(x, True, norm, it, "converged", J)
        # another step is needed; in the quadratic regime (|F| fell by 1e3 or more) the
        # Jacobian of the previous iterate is good enough (a chord step), else recompute it
        if Jn is None and not (t == 1.0 and contraction < 1e-3):
            F, J, st = fun(x)
            if st != 0 or F is None:
                return NewtonResult(x, False, norm, it, "evaluation failed", None, st)
    return NewtonResult(x, norm < tol, norm, maxiter, "converged" if norm < tol else
                        f"no convergence in {maxiter} iterations (|F| = {norm:.3g})", J)
