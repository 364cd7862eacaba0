"""The one builder of a :class:`~hcde.results.State`, and the one check of a solved point.

Every path of the package (solve, branches, sweeps, all equilibria at a load,
protocols, surveys, time steps) solves its problem through :func:`solve_point`, which
accepts an answer only with a converged Newton, a clean evaluation at the answer and a
residual below :data:`ACCEPT_RESIDUAL`, and builds its states through
:func:`build_state`, which gives each state its stability verdict and its failure flags
once: one state has one verdict whichever command reports it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hcde.actuator.grid import DEFAULT_GRID_TOLERANCE, estimate, refine
from hcde.actuator.pair import PairProblem, SolvedPoint
from hcde.actuator.verdict import stability_of
from hcde.errors import NotConverged, SolverError
from hcde.membrane.model import status_error
from hcde.membrane.outputs import OUT
from hcde.results import State, overhanging
from hcde.solvers.newton import max_abs
from hcde.units import shown

#: residual above which a state is not accepted (normalised units)
ACCEPT_RESIDUAL = 1e-9
#: ds1/dl1 [mu] below which a stable-looking verdict is reported undetermined: near the
#: material's electromechanical instability the characteristics pass cusps (p and V turn at
#: once) and the parity count of unstable modes can no longer tell two modes from none
DEGENERATE_S11 = 0.05


def solve_point(problem: PairProblem, x0, what: str, **options) -> SolvedPoint:
    """Newton on ``problem`` from ``x0``, accepted only as a checked equilibrium.

    Parameters
    ----------
    problem : PairProblem
        The square problem to solve.
    x0 : array_like
        The start, in the problem's unknowns (normalised).
    what : str
        What is solved, for the error messages.
    **options
        Passed to :meth:`PairProblem.solve` (maxiter, far, quick, ...).

    Returns
    -------
    SolvedPoint
        The unknowns, both membranes' kernel outputs and the residual.

    Raises
    ------
    hcde.errors.NotConverged
        If Newton does not converge or the residual is above :data:`ACCEPT_RESIDUAL`.
    hcde.errors.SolverError
        If a membrane's shot fails at the answer (a subclass names why).
    """
    res = problem.solve(np.asarray(x0, float), **options)
    if not res.converged:
        if res.status:
            err = status_error(res.status, f"{what}")
            raise type(err)(f"{err} (Newton: {res.message})")
        raise NotConverged(f"{what}: {res.message}")
    last = problem.last
    # Newton's last evaluation was at its answer; evaluate anew only if it was not
    ev = last[1] if last is not None and last[0].tolist() == res.x.tolist() else None
    if ev is None:
        ev = problem.evaluate(res.x)
    if ev.status != 0:
        raise status_error(ev.status, f"{what} ({ev.failed_membrane} membrane)")
    residual = max_abs(ev.F)
    if residual > ACCEPT_RESIDUAL:
        raise NotConverged(f"{what}: residual {residual:.2e} above {ACCEPT_RESIDUAL:g}")
    bottom_out = ev.bottom_out
    if bottom_out is None:
        raise SolverError(f"{what}: the bottom membrane was not solved")
    return SolvedPoint(res.x, ev.top_out, bottom_out, residual)


def build_state(pair, design, steps: int, problem: PairProblem, pt: SolvedPoint, control: str, *,
                rest_height: float | None, stability: bool = True, status: str = "ok",
                message: str = "", before_first_fold: bool = False,
                grid_tolerance: float = DEFAULT_GRID_TOLERANCE) -> State:
    """The :class:`State` of a solved point, with its stability verdict and failure flags.

    Parameters
    ----------
    pair : hcde.actuator.pair.Pair
        The normalised pair the problem is posed on.
    design : ActuatorDesign
        The design, which the state carries for its SI values.
    steps : int
        Steps per membrane shot of the pair.
    problem : PairProblem
        The problem solved (its last Jacobian serves the verdict where close enough).
    pt : SolvedPoint
        The solved point (:func:`solve_point`).
    control : str
        What the load holds: "rest", "voltage", "displacement", "force", "contact_radius".
    rest_height : float or None
        The rest apex height of the top membrane / A, from which the stroke is measured;
        None for a rest state, which measures it from itself.
    stability : bool, default True
        Give the state its verdict; without, ``stable`` is None.
    status, message : str
        The state's status and message before the checks add to them.
    before_first_fold : bool, default False
        The state lies on the branch from rest before its first fold: no mode can have
        crossed zero, so a degenerate count near the material's instability stays stable.
    grid_tolerance : float, default 1e-8
        The largest discretisation error estimate of a state returned as it is
        (:mod:`hcde.actuator.grid`): above it the grid is refined per membrane and the
        point solved again, and a state that stays above it is flagged ("inaccurate"); a
        fold or end of a branch (``status`` other than "ok") is flagged without refining.

    Returns
    -------
    State
    """
    # the limit of a branch lies where the equations turn singular and the estimate changes
    # fast: it is estimated for itself, never by a near state's
    grid = estimate(pair, problem, pt, grid_tolerance, cover=status == "ok")
    if grid.flagged and status == "ok":
        # a branch's fold or end is located where its condition holds on this grid: solved
        # again on a finer one it would leave that condition, so it is flagged instead
        pair, problem, pt, grid = refine(pair, problem, pt, grid, solve_point,
                                         f"{control} state")
    elif grid.flagged:
        grid = replace(grid, note=f"the {status} of a branch, located on this grid")
    st, p, B, sb, e2 = problem.state_values(pt.x)
    rest_h = -float(pt.top_out[OUT.z_end]) if rest_height is None else rest_height
    if stability:
        try:
            stab, stable, why = stability_of(pair, problem, pt.x, st, p, B, sb, e2, control)
        except SolverError as exc:
            # the slopes' shots cross a boundary of the equations (a state located on it)
            stab, stable = math.nan, None
            why = f"stability undetermined: the state lies at a boundary of the equations ({exc})"
        s11 = float(min(pt.top_out[OUT.min_ds1_dl1], pt.bottom_out[OUT.min_ds1_dl1]))
        # on the branch from rest before its first fold no mode can have crossed zero:
        # the state is as stable as the rest, however degenerate the count becomes
        if stable and s11 < DEGENERATE_S11 and not before_first_fold:
            stable = None
            why = (f"stability undetermined: ds1/dl1 = {s11:.3g} mu, within "
                   f"{DEGENERATE_S11:g} mu of the material's electromechanical instability, "
                   "where the membrane equations degenerate and the count of unstable "
                   "modes is no longer reliable")
        if why:
            message = f"{message}; {why}" if message else why
    else:
        stab, stable = math.nan, None
    for name, out in (("top", pt.top_out), ("bottom", pt.bottom_out)):
        if out[OUT.min_s2] <= 0.0:
            # s1 <= 0 stops the kernel; hoop compression does not, but membrane theory
            # no longer holds there (the membrane wrinkles): flag the state
            why = (f"loss of tension: s2 <= 0 (min {out[OUT.min_s2]:.3g} mu) on the {name} "
                   "membrane; it wrinkles and membrane theory no longer holds")
            message = f"{message}; {why}" if message else why
            if status == "ok":
                status = "loss_of_tension"
    wide = overhanging(pt.top_out, pt.bottom_out)
    if wide:
        ring = {"top": design.top.ring_radius, "bottom": design.bottom.ring_radius}
        why = "; ".join(f"overhang: the {name} membrane bulges outside its ring (radius "
                        f"{shown(ring[name], 'length', 4)}): it arrives at its clamp at "
                        f"{math.degrees(float(out[OUT.theta_end])):.1f} deg, past vertical"
                        for name, out in (("top", pt.top_out), ("bottom", pt.bottom_out))
                        if name in wide)
        message = f"{message}; {why}" if message else why
    if grid.flagged:
        why = grid.message()
        message = f"{message}; {why}" if message else why
        if status == "ok":
            status = "inaccurate"
    return State(
        design=design, control=control, top_stretch=st, pressure_n=p,
        reference_contact_radius_n=B, bottom_stretch=sb, e2=e2, top_out=pt.top_out,
        bottom_out=pt.bottom_out, rest_top_height_n=rest_h, residual=pt.residual,
        converged=True, stability=stab, stable=stable, status=status, message=message,
        steps=steps, grid_steps=(grid.top_steps, grid.bottom_steps),
        grid_estimate=None if grid.covered else grid.error, grid_tolerance=grid_tolerance,
    )


__all__ = ["ACCEPT_RESIDUAL", "DEGENERATE_S11", "build_state", "solve_point"]
