"""A bracketed scalar root by Brent's method, for every layer.

Brent's method (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973,
ch. 4) keeps a bracket [b, c] of the root, with b the best estimate, and steps by
inverse quadratic interpolation through the last three points (or by the secant through
two), falling back on bisection whenever the interpolated step would leave the bracket
or would not halve it fast enough; it never needs more than about twice the bisection's
evaluations, and converges superlinearly near a simple root.

hcde locates events on a branch, ends, folds and characteristic points this way. It is
written here rather than taken from :func:`scipy.optimize.brentq` because importing
``scipy.optimize`` costs ~0.2 s, a fifth of a warm ``hcde solve``, for this one function.
The arguments and the errors are scipy's; the root is within the same tolerance of the
true one (tested against scipy), not necessarily the same float.
"""

from __future__ import annotations

import math

#: the least relative tolerance: scipy's (four times the float's epsilon)
RTOL_MIN = 4.0 * 2.220446049250313e-16


def brentq(f, a: float, b: float, *, xtol: float = 2e-12, rtol: float = RTOL_MIN,
           maxiter: int = 100) -> float:
    """A root of ``f`` in [a, b], where f(a) and f(b) have opposite signs (or one is zero).

    Converged when the bracket's half-width is below ``(xtol + rtol |x|) / 2`` at the
    estimate x, as :func:`scipy.optimize.brentq` (xtol > 0, rtol >= 4 eps).

    Raises
    ------
    ValueError
        For f(a) and f(b) of the same sign, a non-finite end value or tolerance, or
        tolerances out of range.
    RuntimeError
        When ``maxiter`` iterations do not converge.
    """
    if not (xtol > 0.0) or not (rtol >= RTOL_MIN) or maxiter < 1:
        raise ValueError(f"brentq: xtol must be > 0 and rtol >= {RTOL_MIN:.3g}, maxiter >= 1; "
                         f"got xtol={xtol!r}, rtol={rtol!r}, maxiter={maxiter!r}")
    a, b = float(a), float(b)
    fa, fb = float(f(a)), float(f(b))
    if not (math.isfinite(fa) and math.isfinite(fb)):
        raise ValueError(f"brentq: f is not finite at an end of the bracket: f({a!r}) = {fa!r}, "
                         f"f({b!r}) = {fb!r}")
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        raise ValueError("f(a) and f(b) must have different signs")
    # b: the best estimate; c: the other end of the bracket; a: the previous estimate
    c, fc = a, fa
    step = last = b - a
    for _ in range(maxiter):
        if (fb > 0.0) == (fc > 0.0):  # the root left [b, c]: the bracket is [a, b] again
            c, fc = a, fa
            step = last = b - a
        if abs(fc) < abs(fb):  # b the end with the smaller residual
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 0.5 * (xtol + rtol * abs(b))
        half = 0.5 * (c - b)
        if abs(half) <= tol or fb == 0.0:
            return b
        if abs(last) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:  # two points: the secant
                p = 2.0 * half * s
                q = 1.0 - s
            else:  # three: inverse quadratic interpolation
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * half * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            # the interpolated step only inside the bracket and shrinking fast enough
            if 2.0 * p < min(3.0 * half * q - abs(tol * q), abs(last * q)):
                last, step = step, p / q
            else:
                step = last = half
        else:
            step = last = half
        a, fa = b, fb
        b += step if abs(step) > tol else math.copysign(tol, half)
        fb = float(f(b))
        if not math.isfinite(fb):
            raise ValueError(f"brentq: f is not finite at {b!r} inside the bracket")
    raise RuntimeError(f"brentq: no convergence in {maxiter} iterations")


__all__ = ["RTOL_MIN", "brentq"]
