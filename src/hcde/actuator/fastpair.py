"""The free pair's Newton iteration compiled, for a state started close to its answer.

A state of a sweep, of a ramp or on a traced branch starts within ~1e-5 of its answer:
Newton then takes one exact Jacobian and one residual, and the kernel's shots are most of
the cost only when the iteration around them is compiled too. :func:`free_pair_newton`
runs the undamped iteration of :class:`~hcde.actuator.pair.PairProblem` (``st, p, sb``;
both clamps and the fluid volume) on the membranes' own compiled kernels, called by their
addresses (:func:`hcde.membrane.compiled.call_tangent`): one compiled function for every
pair of laws, cached on disk. Anything but a quick,
monotone convergence (a failed shot, a growing residual, a step beyond the Newton's
caps, more than a few iterations) hands the problem back to the damped Newton of
:func:`hcde.solvers.newton.newton`, which starts over: the answer is the same equilibrium
to the solver's tolerance either way.
"""

from __future__ import annotations

import functools
import importlib
import math

import numpy as np
from numba import njit
from numba import types as nbt

from hcde.membrane.compiled import (
    CONVERGED,
    GAVE_UP,
    call_integrate,
    call_tangent,
    compile_clone,
    kernel_addresses,
    source_stamp,
)
from hcde.solvers.newton import gauss_solve

#: the source of everything the compiled functions embed (this iteration, the compiled
#: linear solve, the kernel calls), in the cached functions' names
_F1, _F2 = nbt.float64[::1], nbt.float64[:, ::1]
_STAMP = source_stamp(__file__, importlib.import_module("hcde.solvers.newton").__file__,
                      importlib.import_module("hcde.membrane.compiled").__file__)

#: info slots: status, iterations, residual at x, x of the Jacobian (3), the point a ramp's
#: predictor keeps for x (3; see :func:`_kept_point`)
INFO_SIZE = 9


@njit(cache=True)
def _pair_residual(out_t, out_b, lam_t, lam_b, kv, total, vscale, F):
    """The pair's residual (both clamps, the fluid volume) from the two shots, into F;
    returns max |F|."""
    F[0] = out_t[0] - lam_t
    F[1] = out_b[0] - lam_b
    # the volume row summed in the order of PairProblem._linear_rows: the same residual
    F[2] = ((out_t[4] - total) + kv * out_b[4]) / vscale
    return max(abs(F[0]), abs(F[1]), abs(F[2]))


@njit(cache=True)
def _pair_jacobian(jac_t, jac_b, kp, kv, vscale, J):
    """The pair's 3 x 3 Jacobian in (st, p, sb) from the membranes' shot Jacobians, into J."""
    J[0, 0] = jac_t[0, 0]
    J[0, 1] = jac_t[0, 1]
    J[0, 2] = 0.0
    J[1, 0] = 0.0
    J[1, 1] = kp * jac_b[0, 1]
    J[1, 2] = jac_b[0, 0]
    J[2, 0] = jac_t[4, 0] / vscale
    J[2, 1] = (jac_t[4, 1] + kv * kp * jac_b[4, 1]) / vscale
    J[2, 2] = kv * jac_b[4, 0] / vscale


def _free_pair_newton_impl(kernels, mp_t, mp_b, n_t, n_b, lam_t, lam_b, kp, kv, total, vscale,
                           e2, same, field_column, x, tol, maxiter, out_t, out_b, jac_t, jac_b,
                           info):
    """Undamped Newton on (st, p, sb) in place in ``x``; see the module docstring.

    ``kernels`` holds the addresses of the membranes' kernels (top tangent, top
    integrate, bottom tangent, bottom integrate; :func:`kernel_addresses`).

    The volume equation is divided by ``vscale`` (1, or the large volume's scale: see
    :data:`hcde.actuator.pair.VOLUME_SCALE_FROM`). ``same``: the two membranes are one (an
    identical pair, kp = 1): where both start from the same point (no field, st = sb) the
    bottom's shot is the top's, copied.

    On return ``out_t``, ``out_b`` hold the shots at x, ``jac_t`` the top's 5 x 2 Jacobian
    (columns s, p), ``jac_b`` the bottom's 5 x 3 (s, p, e2: the field's column gives the
    branch's slope dx/de2 at no extra shot; it is taken only with ``field_column``, ~10 %
    of the bottom's tangent) at info[3:6], the point of the last Jacobian;
    info[0] is CONVERGED, GAVE_UP or a kernel status, info[1] the number of iterations,
    info[2] max |F| at x, info[6:9] the point a ramp's predictor keeps for a converged x
    (:func:`_kept_point`).
    """
    want = np.array([0, 1], dtype=np.int64)
    want_b = np.array([0, 1, 2], dtype=np.int64) if field_column else want
    xt = np.zeros(4)
    xb = np.zeros(4)
    xt[0] = x[0]
    xt[1] = x[1]
    xb[0] = x[2]
    xb[1] = kp * x[1]
    xb[2] = e2
    info[0] = GAVE_UP
    info[1] = 0
    st = _pair_tangents(kernels, mp_t, mp_b, n_t, n_b, e2, same, x, xt, xb, want, want_b, out_t,
                        out_b, jac_t, jac_b)
    if st != 0:
        info[0] = st
        return
    info[3] = x[0]
    info[4] = x[1]
    info[5] = x[2]
    F = np.empty(3)
    norm = _pair_residual(out_t, out_b, lam_t, lam_b, kv, total, vscale, F)
    info[2] = norm
    J = np.zeros((3, 3))
    dx = np.empty(3)
    xn = np.empty(3)
    Fn = np.empty(3)
    ot = np.empty(out_t.size)
    ob = np.empty(out_b.size)
    prof = np.empty((0, 6))
    apex = np.int64(0)  # APEX, and the doubling steps of an apex grid: int64, not literals
    fresh = True
    for it in range(maxiter + 1):
        if norm < tol:
            info[0] = CONVERGED
            info[1] = it
            if it == 0:  # converged at its start: its own Jacobian's step, for the predictor
                _pair_jacobian(jac_t, jac_b, kp, kv, vscale, J)
                _kept_point(x, J, F, info[6:9])
            else:
                for k in range(3):
                    info[6 + k] = x[k]
            return
        if it == maxiter:
            return
        if fresh:
            _pair_jacobian(jac_t, jac_b, kp, kv, vscale, J)
        if not _solve3(J, F, dx):
            return
        # the damped Newton's caps on a step (stretches 0.5) and its bounds (stretches > 1e-3)
        if abs(dx[0]) > 0.5 or abs(dx[2]) > 0.5 or not math.isfinite(dx[1]):
            return
        for i in range(3):
            xn[i] = x[i] - dx[i]
        if xn[0] <= 1e-3 or xn[2] <= 1e-3:
            return
        st = call_integrate(kernels[1], (mp_t, apex, xn[0], xn[1], 0.0, 0.0, n_t, apex, ot, prof))
        if st != 0:
            return
        if same and e2 == 0.0 and xn[2] == xn[0]:
            for j in range(ot.size):
                ob[j] = ot[j]
        else:
            st = call_integrate(kernels[3], (mp_b, apex, xn[2], kp * xn[1], e2, 0.0, n_b, apex, ob,
                                             prof))
            if st != 0:
                return
        nn = _pair_residual(ot, ob, lam_t, lam_b, kv, total, vscale, Fn)
        if not nn < norm:
            return
        contraction = nn / norm
        for i in range(3):
            x[i] = xn[i]
            F[i] = Fn[i]
        for j in range(out_t.size):
            out_t[j] = ot[j]
        for j in range(out_b.size):
            out_b[j] = ob[j]
        norm = nn
        info[2] = norm
        fresh = False
        if norm >= tol and contraction >= 1e-3:
            # not yet in the quadratic regime: a new Jacobian here (its shots are x's too)
            xt[0] = x[0]
            xt[1] = x[1]
            xb[0] = x[2]
            xb[1] = kp * x[1]
            st = _pair_tangents(kernels, mp_t, mp_b, n_t, n_b, e2, same, x, xt, xb, want, want_b,
                                out_t, out_b, jac_t, jac_b)
            if st != 0:
                return
            info[3] = x[0]
            info[4] = x[1]
            info[5] = x[2]
            fresh = True


#: how a compiled ramp ended: every level solved; Newton gave up at a level (the damped
#: Newton takes that level over); or the ramp's own stop at a level (the stroke stops
#: growing, or the answer lies far from its prediction: another branch)
RAMP_DONE, RAMP_HANDOVER, RAMP_STOP = 0, 1, 2
#: the solutions a ramp's predictor passes its polynomial through. On a sweep of 1650
#: states of the Table 1 actuator to 3 kV, 1572 converge at their prediction with six (one
#: pair of tangent shots, no Newton step and check), 371 with three; on sweeps of 400
#: states of four unlike designs, 56-85 % with six against 1-10 % with three, and no sweep
#: of 20 to 400 equal voltage steps takes more iterations; eight gain little on three of
#: the designs and lose on the fourth, a tall dome, whose answers' round-off they amplify
#: more. Uneven levels may drop the oldest (PREDICTION_GROWTH)
RAMP_HISTORY = 6


#: how much a ramp's prediction may grow its solutions' errors (the sum of the polynomial's
#: |weights| at the new level): beyond it the oldest solutions are dropped, down to three.
#: Equal steps in the voltage keep it below ~2e3 with six solutions; levels that jump after
#: a dense start (1e-6 ... 1e-2, then 0.05 of the maximum) raise it to 5e13, and the
#: solutions' ~1e-10 errors to a prediction off by ~4 in the stretch
PREDICTION_GROWTH = 1e4


@njit(cache=True)
def _lagrange_weight(done_e, first, n_done, e2, a):
    """The weight of solution ``a`` in the polynomial through solutions first .. n_done - 1
    at ``e2``."""
    w = 1.0
    for b in range(first, n_done):
        if b != a:
            w *= (e2 - done_e[b]) / (done_e[a] - done_e[b])
    return w


@njit(cache=True)
def ramp_prediction(done_e, done_x, n_done, e2, guess):
    """The polynomial in e2 through the last of the first ``n_done`` solutions (done_e[k],
    done_x[k]) of a ramp, at ``e2``, into ``guess``: the one predictor of a ramp's next
    state. It takes them all, or the fewest oldest dropped (down to three) that keep the
    errors' growth below :data:`PREDICTION_GROWTH`."""
    first = 0
    while n_done - first > 3:
        growth = 0.0
        for a in range(first, n_done):
            growth += abs(_lagrange_weight(done_e, first, n_done, e2, a))
        if growth <= PREDICTION_GROWTH:
            break
        first += 1
    for k in range(3):
        guess[k] = 0.0
    for a in range(first, n_done):
        w = _lagrange_weight(done_e, first, n_done, e2, a)
        for k in range(3):
            guess[k] += w * done_x[a, k]


#: the longest step (relative to 1 + |x|) by which _kept_point moves a converged
#: state: within the tolerance, its step is ~1e-12 to 1e-9 (the largest measured near the
#: maximum voltage of a tall dome)
KEPT_STEP = 1e-8


@njit(cache=True)
def _kept_point(x, J, F, kept):
    """The point a ramp's predictor keeps for a state x that converged at its start, into
    ``kept``: x moved by the Newton step of its own Jacobian J (residual F at x). x is
    within the tolerance only (~1e-10), an error the polynomial's extrapolation would grow
    ~30-fold and fail the next prediction; the step's point is ~1e-13 from the answer
    (quadratic convergence). x itself where the step fails or is longer than
    :data:`KEPT_STEP` (a nearly singular Jacobian: its step means nothing)."""
    dx = np.empty(3)
    ok = _solve3(J, F, dx)
    for k in range(3):
        ok = ok and abs(dx[k]) <= KEPT_STEP * (1.0 + abs(x[k]))
    for k in range(3):
        kept[k] = x[k] - dx[k] if ok else x[k]


@njit(cache=True)
def ramp_goes_on(x, guess, last_x, n_done, d, d_last):
    """Whether a ramp's new solution x continues it: the stroke d grows past ``d_last``,
    and from two solutions on (the prediction is close) x lies nearer its prediction than
    half the step from the last solution (an answer far from it is on another branch:
    past the maximum voltage, the snapped state)."""
    if not d > d_last:
        return False
    if n_done < 2:
        return True
    off = 0.0
    step = 0.0
    for k in range(3):
        off = max(off, abs(x[k] - guess[k]))
        step = max(step, abs(x[k] - last_x[k]))
    return not off > 0.5 * step + 1e-9


def _pair_ramp_impl(kernels, mp_t, mp_b, n_t, n_b, lam_t, lam_b, kp, kv, total, vscale, same,
                    levels, done_e, done_x, n_done, tol, maxiter, h0, d_last, xs, guesses, outs_t,
                    outs_b, jacs_t, jacs_b, infos, ended):
    """The free pair at each squared field of ``levels`` in turn, by :func:`free_pair_newton`
    from :func:`ramp_prediction` through the last ``n_done`` (<= RAMP_HISTORY) solutions
    ``done_e``, ``done_x`` (updated in place).

    Row i of the outputs is level i's: x, its prediction, the shots at x, the Jacobians and
    their point, the info of the iteration, with the point the predictor keeps for the
    level (x, or x moved by the Newton step of its own Jacobian where the prediction itself
    converged: the next predictions start from a point closer than the tolerance).
    Returns the number of levels solved and sets ``ended[0]`` to RAMP_DONE, RAMP_HANDOVER
    or RAMP_STOP (at the level after them) with :func:`ramp_goes_on` (the stroke: apex
    height h0 + z at the clamp).
    """
    x = np.empty(3)
    for i in range(levels.size):
        e2 = levels[i]
        ramp_prediction(done_e, done_x, n_done, e2, guesses[i])
        for k in range(3):
            x[k] = guesses[i, k]
        # the ramp predicts from its solutions alone: no field column
        _free_pair_newton(kernels, mp_t, mp_b, n_t, n_b, lam_t, lam_b, kp, kv, total, vscale, e2,
                          same, False, x, tol, maxiter, outs_t[i], outs_b[i], jacs_t[i], jacs_b[i],
                          infos[i])
        if infos[i, 0] != CONVERGED:
            ended[0] = RAMP_HANDOVER
            return i
        for k in range(3):
            xs[i, k] = x[k]
        d = h0 + outs_t[i, 1]
        if not ramp_goes_on(x, guesses[i], done_x[max(n_done - 1, 0)], n_done, d, d_last):
            ended[0] = RAMP_STOP
            return i
        d_last = d
        if n_done == done_e.size:
            for a in range(n_done - 1):
                done_e[a] = done_e[a + 1]
                for k in range(3):
                    done_x[a, k] = done_x[a + 1, k]
        else:
            n_done += 1
        done_e[n_done - 1] = e2
        for k in range(3):
            done_x[n_done - 1, k] = infos[i, 6 + k]
    ended[0] = RAMP_DONE
    return levels.size


def _pair_tangents(kernels, mp_t, mp_b, n_t, n_b, e2, same, x, xt, xb, want, want_b, out_t,
                   out_b, jac_t, jac_b):
    """Both membranes' shots with their Jacobians at x (xt, xb hold its start values); an
    identical pair from one point (no field, st = sb) shoots once, with the bottom's columns."""
    prof = np.empty((0, 6))
    apex = np.int64(0)
    if same and e2 == 0.0 and x[2] == x[0]:
        st = call_tangent(kernels[0], (mp_t, apex, xt[0], xt[1], xt[2], 0.0, n_t, apex, out_t, prof,
                                       want_b, jac_b))
        for j in range(out_t.size):
            out_b[j] = out_t[j]
        for i in range(jac_t.shape[0]):
            for j in range(2):
                jac_t[i, j] = jac_b[i, j]
        return st
    st = call_tangent(kernels[0], (mp_t, apex, xt[0], xt[1], xt[2], 0.0, n_t, apex, out_t, prof,
                                   want, jac_t))
    if st != 0:
        return st
    return call_tangent(kernels[2], (mp_b, apex, xb[0], xb[1], xb[2], 0.0, n_b, apex, out_b, prof,
                                     want_b, jac_b))


@njit(cache=True)
def _solve3(J, F, dx):
    """dx = J^-1 F (3 x 3); False if J is singular or the step is not finite."""
    if not gauss_solve(J, F, dx):
        return False
    return math.isfinite(dx[0]) and math.isfinite(dx[1]) and math.isfinite(dx[2])


_pair_tangents = njit(_pair_tangents, error_model="numpy")  # compiled into the iteration
_free_pair_newton = compile_clone(_free_pair_newton_impl, "free_pair_newton", _STAMP)
_free_pair_ramp = compile_clone(_pair_ramp_impl, "pair_ramp", _STAMP)
_BOUND: dict = {}

#: the argument types of the pair's compiled Newton as :class:`~hcde.actuator.pair.PairProblem`
#: calls it: its one specialisation, compiled ahead by :func:`precompile_newton`
PAIR_NEWTON_ARGS = (nbt.int64[::1], _F1, _F1, nbt.int64, nbt.int64, nbt.float64, nbt.float64,
                    nbt.float64, nbt.float64, nbt.float64, nbt.float64, nbt.float64,
                    nbt.boolean, nbt.boolean, _F1, nbt.float64, nbt.int64, _F1, _F1, _F2, _F2,
                    _F1)


def precompile_newton() -> None:
    """Compile (or load from the cache) the pair's Newton for :data:`PAIR_NEWTON_ARGS`
    (:mod:`hcde.actuator.warm`, a first run's second process)."""
    _free_pair_newton.compile(PAIR_NEWTON_ARGS)



def _compiled(top, bottom, what: str):
    # a membrane of another kind (a frozen viscous history) has no compiled exact shots
    if not (hasattr(top, "compiled_kernels") and hasattr(bottom, "compiled_kernels")):
        return None
    kt, kb = top.compiled_kernels(), bottom.compiled_kernels()
    if kt is None or kb is None:
        return None
    key = (kt["tangent"], kb["tangent"], what)
    fn = _BOUND.get(key)
    if fn is None:
        addresses = np.array(kernel_addresses(kt) + kernel_addresses(kb), dtype=np.int64)
        fn = _BOUND[key] = functools.partial(
            _free_pair_newton if what == "newton" else _free_pair_ramp, addresses)
    return fn


def free_pair_newton(top, bottom):
    """The compiled iteration for the membranes ``top`` and ``bottom``, or None where
    their shots have no compiled exact Jacobian on the RK4 grid (the generic path)."""
    return _compiled(top, bottom, "newton")


def free_pair_ramp(top, bottom):
    """The compiled ramp (:func:`_pair_ramp_impl`) for ``top`` and ``bottom``, or None
    as for :func:`free_pair_newton`."""
    return _compiled(top, bottom, "ramp")


__all__ = ["CONVERGED", "GAVE_UP", "INFO_SIZE", "PAIR_NEWTON_ARGS", "RAMP_DONE",
           "RAMP_HANDOVER", "RAMP_STOP", "free_pair_newton", "free_pair_ramp",
           "precompile_newton", "ramp_goes_on", "ramp_prediction"]
