"""Voltage and punch paths: the states of a sweep, from rest or from first contact.

:func:`voltage_path` samples the free actuator's branch from rest (equally spaced in
voltage below the maximum, in arclength through it and past it to the branch's end);
:func:`punch_path` samples the punch branch at a fixed voltage. The branches themselves
are traced by :mod:`hcde.actuator.branches`.
"""

from __future__ import annotations

import math

import numpy as np

from hcde import limits
from hcde.actuator.branches import punch_guess
from hcde.actuator.ramps import ramp_states
from hcde.errors import ConfigError, NoEquilibrium, SolverError
from hcde.results import Path, State
from hcde.units import quoted, shown


def voltage_path(act, *, points: int = 100, to: float | None = None,
                 normalized: bool = False, progress=None) -> Path:
    """Voltage sweep from rest, through the maximum voltage when asked.

    With ``to`` at or below the maximum voltage: ``points`` states equally
    spaced in voltage from 0 to ``to`` on the stable branch. Otherwise (``to``
    above the maximum, or None) the whole branch: ``points`` states equally
    spaced in arclength from rest through the limit of the stable branch
    (inserted as a "fold" state) to the end of the branch; the states past the
    limit are unstable under voltage control, and ``status`` says why the path
    went there.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator to sweep.
    points : int, default 100
        Number of states, >= 2 (the whole branch has one more: the fold).
    to : float, optional
        Last voltage on the bottom membrane [V] (normalised, Phi / (H sqrt(mu/eps)),
        with ``normalized=True``); None for the whole branch.
    normalized : bool, default False
        ``to`` is normalised instead of SI.
    progress : callable, optional
        Called as ``progress(done, total)`` after each state, ``done`` rising (a sweep
        past the maximum, whose ramp stops there and whose states then come from the
        traced branch, counts on from where its ramp stopped).

    Returns
    -------
    Path
        The states. Its ``parameter`` is "voltage" for a sweep in voltage and
        "arclength" for the whole branch, whose ``folds`` hold the limit of the
        stable branch; ``status`` is "ok" or "beyond_max_voltage" (``to`` above the
        maximum), and ``message`` says where the branch ends.

    Raises
    ------
    hcde.errors.ConfigError
        If ``points`` is not an integer >= 2 or ``to`` is negative or not finite.
    hcde.errors.NoEquilibrium
        If there is no voltage branch from rest (an unstable rest state).

    Examples
    --------
    >>> from hcde import Actuator
    >>> from hcde.analysis.paths import voltage_path
    >>> path = voltage_path(Actuator(), points=5)       # the whole branch
    >>> path.parameter, [fold.kind for fold in path.folds]
    ('arclength', ['max_voltage'])
    >>> round(path.folds[0].si)                         # the maximum voltage [V]
    3047
    >>> sweep = voltage_path(Actuator(), points=3, to=2500.0)
    >>> [round(v) for v in sweep.array("voltage")]       # [V]
    [0, 1250, 2500]
    """
    points = limits.check("points", points)
    status, message = "ok", ""
    reported = [0]  # the count a progress bar was given: it never goes back

    def tick(done, total):
        if progress is not None and done > reported[0]:
            reported[0] = done
            progress(done, total)

    if to is not None:
        e2_to = act.e2_of(to, normalized=normalized)
        e_values = np.linspace(0.0, math.sqrt(e2_to), points)
        # a sweep costs its states: the ramp from rest needs no trace of the branch while
        # every state is clearly on its stable part; the branch takes over where one is not
        states = ramp_states(act, [e * e for e in e_values], progress=tick)
        if len(states) < points:
            fold = act.max_voltage()
            if fold is None:
                raise NoEquilibrium(f"no voltage branch from rest: "
                                    f"{act.voltage_branch(whole=False).end_message}")
            if e2_to <= fold.state.e2 * (1 + 1e-12):  # the maximum itself, to round-off, too
                for i in range(len(states), points):
                    states.append(act.solve_voltage(e_values[i] ** 2))
                    tick(i + 1, points)
        if len(states) == points:
            return Path(states, "voltage", [], "ok", "")
    branch = act.voltage_branch()
    fold = branch.fold
    if fold is None:
        raise NoEquilibrium(f"no voltage branch from rest: {branch.end_message}")
    if to is not None:
        vmax = fold.state
        status = "beyond_max_voltage"
        message = (f"requested voltage exceeds the maximum voltage "
                   f"{shown(vmax.voltage, 'voltage')} "
                   f"({vmax.normalized('voltage'):.6g} normalised); the path continues past "
                   "the limit on the branch that is unstable under voltage control")
    arc = branch.arc
    s_values = np.linspace(0.0, branch.length, points)
    fold_sigma = branch.fold_sigma
    states: list[State] = []
    for i, s in enumerate(s_values):
        if i == 0:
            states.append(act.rest())
        else:
            before = fold.kind == "branch_end" or s < fold_sigma
            last = i == len(s_values) - 1  # the end of the branch itself
            states.append(arc.node_state(branch.node_at(s),
                                         before_first_fold=before,
                                         status="end" if last else "ok",
                                         message=branch.end_message if last else ""))
        tick(i + 1, points)
    folds = [fold]
    if fold.kind != "branch_end":  # the end of the branch is already the last state
        # insert the limit between the states that bracket it in arclength
        k = int(np.searchsorted(s_values, fold_sigma))
        states.insert(k, fold.state)
    end_d = branch.end_displacement
    end_note = (f"the branch ends at displacement "
                f"{shown(end_d * act.design.top.length_unit, 'length')} "
                f"({end_d:.6g} A): {branch.end_message}")
    message = f"{message}; {end_note}" if message else end_note
    return Path(states, "arclength", folds, status, message)


def punch_path(act, *, voltage: float = 0.0, to_displacement: float | None = None,
               to_force: float | None = None, points: int = 50, normalized: bool = False,
               progress=None) -> Path:
    """Punch sweep at a fixed voltage, from first contact to a displacement or a force.

    The states are equally spaced in displacement (or in force); the first one
    is the free state at that voltage. Give exactly one of ``to_displacement``
    and ``to_force``.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator to press.
    voltage : float, default 0.0
        Voltage on the bottom membrane [V] (normalised with ``normalized=True``).
    to_displacement : float, optional
        Last punch displacement [m] (or / A), measured like ``punch_displacement`` of
        :meth:`hcde.Actuator.solve`: the punch face below the rest apex height. It
        must lie between the free stroke at this voltage and the rest apex height.
    to_force : float, optional
        Last punch force [N] (or / (mu A H)), > 0.
    points : int, default 50
        Number of states, >= 2.
    normalized : bool, default False
        The loads are normalised instead of SI.
    progress : callable, optional
        Called as ``progress(done, total)`` after each state.

    Returns
    -------
    Path
        The states, with ``parameter`` "punch_displacement" or "force".

    Raises
    ------
    hcde.errors.ConfigError
        If not exactly one target is given, ``points`` is not an integer >= 2, or
        the target is out of range.
    hcde.errors.FoldPassed
        If the target lies beyond the branch's own fold (above the maximum force, or
        past the displacement where the punch loses the branch).
    hcde.errors.SolverError
        If the sweep loses the branch.
    """
    if (to_displacement is None) == (to_force is None):
        raise ConfigError("punch sweep: give exactly one of to_displacement or to_force")
    points = limits.check("points", points)
    e2 = act.e2_of(voltage, normalized=normalized)
    top = act.design.top
    free = act.free_at(e2)
    h0 = act.rest().normalized("top_apex_height")
    h_free = free.normalized("top_apex_height")
    if to_displacement is not None:
        dn = to_displacement if normalized else to_displacement / top.length_unit
        if not (math.isfinite(dn) and h0 - h_free < dn < h0):
            raise ConfigError(
                f"to_displacement must lie between the free stroke at this voltage "
                f"({shown((h0 - h_free) * top.length_unit, 'length')}) and the rest apex "
                f"height ({shown(h0 * top.length_unit, 'length')}), got "
                + (f"{to_displacement!r} A" if normalized
                   else quoted(to_displacement, "length")))
        target_h = h0 - dn
        branch = act.punch_branch(e2)
        punch_guess(act, e2, height=target_h)  # beyond the branch's own fold: FoldPassed
        values = np.linspace(h_free, target_h, points)
        key, param = "height", "punch_displacement"
    else:
        fn = to_force if normalized else to_force / top.force_unit
        if not (math.isfinite(fn) and fn > 0):
            raise ConfigError("to_force must be a positive force, got "
                              + (f"{to_force!r}" if normalized else quoted(to_force, "force")))
        branch = act.punch_branch(e2)
        punch_guess(act, e2, force=fn)  # above the maximum force: FoldPassed
        values = np.linspace(0.0, fn, points)
        key, param = "force", "force"
    states: list[State] = [free]
    for i, v in enumerate(values[1:], start=2):
        # the control follows the branch from rest up to its own fold, never past it
        g = branch.guess(key, float(v), before={"height": "max_displacement",
                                                "force": "max_force"}[key])
        if g is None:
            raise SolverError(f"punch sweep lost the path at {key} = {v:.6g}")
        kw = {"height": float(v)} if key == "height" else {"force": float(v)}
        states.append(act.solve_punch(e2, guess=g, **kw))
        if progress is not None:
            progress(i, points)
    return Path(states, param, [], "ok", "")


__all__ = [
    "punch_path",
    "voltage_path",
]

