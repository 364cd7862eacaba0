"""Reports of a solved state or a sweep: all equilibria at the load and the first failure.

They stand above the analysis modules (:mod:`hcde.analysis.equilibria`,
:mod:`hcde.analysis.failure`) and below the command line, which prints them.
"""

from __future__ import annotations

import math

import numpy as np

from hcde.analysis.equilibria import equilibria, load_of
from hcde.analysis.failure import path_failure, state_failure
from hcde.errors import HCDEError, SolverError
from hcde.results import VERDICTS, State, state_table


def check_finite(values, what: str) -> None:
    """Refuse to report a NaN or infinite number of ``values`` (a mapping): a
    :class:`~hcde.errors.SolverError` naming the fields, never a "nan" on the screen."""
    bad = [(k, v) for k, v in values.items()
           if isinstance(v, (float, np.floating)) and not math.isfinite(v)]
    if bad:
        listed = ", ".join(f"{k} = {float(v)!r}" for k, v in bad[:4])
        more = f" and {len(bad) - 4} more" if len(bad) > 4 else ""
        raise SolverError(f"{what}: the model gave a non-finite result ({listed}{more}); the "
                          "design or the load is outside what it can compute")


def check_states(states, what: str, *, table: dict | None = None) -> None:
    """:func:`check_finite` on every state's SI and normalised values.

    The numbers are checked a column at a time (:func:`hcde.results.state_table`, or
    ``table``, that of ``states`` when none is None); a state with a non-finite one is
    then reported by :func:`check_finite` on its own :meth:`~hcde.results.State.to_dict`,
    which names the fields.
    """
    present = [(i, s) for i, s in enumerate(states) if s is not None]
    if not present:
        return
    if table is None or len(present) != len(states):
        table = state_table([s for _, s in present])
    finite = np.logical_and.reduce([np.isfinite(column) for column in table.values()])
    for k in np.flatnonzero(~finite):
        i, state = present[k]
        check_finite(state.to_dict(), what if len(states) == 1 else f"{what}, state {i}")


def state_report(act, state: State, *, breakdown_field=None) -> dict:
    """The report of ``hcde solve --json`` for one state of an actuator (SI with
    ``_normalized`` twins): the state, the design's maximum voltage and its kind, every
    equilibrium at the load and the first failure (:func:`solve_report`).

    Parameters
    ----------
    act : hcde.Actuator
        The actuator of the state.
    state : State
        The state reported.
    breakdown_field : float or callable or BreakdownField, optional
        Breakdown field for the failure margins [V/m].

    Returns
    -------
    dict
    """
    out = {"design": act.design.name, **state.to_dict()}
    fold = act.max_voltage()
    if fold is not None:
        out["max_voltage"] = fold.state.voltage
        out["max_voltage_normalized"] = fold.state.normalized("voltage")
        # snap_through: a fold of the voltage; branch_end: the voltage rises up to where the
        # branch ends, for the reason given
        out["max_voltage_kind"] = "snap_through" if fold.kind == "max_voltage" else "branch_end"
        out["max_voltage_reason"] = fold.reason
        out["max_voltage_message"] = fold.state.message
    out.update(solve_report(act, state, breakdown_field=breakdown_field))
    return out


def exit_status(state: State, report: dict | None = None) -> int:
    """The exit status of a command that reports one state: 0 only for the verdict "ok"
    with no failure margin crossed (e.g. the breakdown field a user gave), else 3.

    Parameters
    ----------
    state : State
        The state reported.
    report : dict, optional
        Its report (:func:`state_report`), whose ``first_failure`` counts too.

    Returns
    -------
    int
    """
    failure = (report or {}).get("first_failure")
    if failure and failure.get("failed"):
        return 3
    return VERDICTS.get(state.verdict, (3, ""))[0]


def solve_report(act, state: State, *, breakdown_field=None, stretch_limit=None) -> dict:
    """Stability and failure summary of one solved state (SI with ``_normalized`` twins).

    Returns {"max_voltage", "max_voltage_normalized" (the design's maximum
    voltage on the branch from rest; None without a fold), "all_states" (every
    equilibrium at the state's load and the design's fluid volume, each a
    State dict with "stable"), "first_failure" (:func:`hcde.analysis.failure.state_failure`;
    None when every margin is positive)}.

    breakdown_field : float | callable | BreakdownField  [V/m]; a callable takes l1 l2
    stretch_limit : float  largest allowed principal stretch [-]
    """
    fold = act.max_voltage()
    try:
        eq = equilibria(act, load_of(state))
        all_states, all_message = _with_the_state(eq.to_dicts(), state), eq.message
    except HCDEError as exc:  # the report is extra: its failure must not hide the state
        all_states, all_message = None, f"all equilibria at this load not found: {exc}"
    return {
        "max_voltage": fold.state.voltage if fold is not None else None,
        "max_voltage_normalized": fold.state.normalized("voltage") if fold is not None else None,
        "all_states": all_states,
        "all_states_message": all_message,
        "first_failure": state_failure(act, state, breakdown_field=breakdown_field,
                                       stretch_limit=stretch_limit),
    }


def _with_the_state(dicts: list[dict], state: State) -> list[dict]:
    """Every equilibrium at the load, the solved state among them with its own verdict.

    One state has one verdict: the entry that is the solved state (the same top volume,
    contact and stretch) is the solved state's own report; if the scan of the
    characteristics missed it, it is added.
    """
    mine = state.to_dict()
    mine["stable"] = state.stable

    def same(d):
        return (abs(d["top_volume_normalized"] - mine["top_volume_normalized"])
                <= 1e-7 * max(1.0, abs(mine["top_volume_normalized"]))
                and abs(d["top_stretch"] - mine["top_stretch"]) <= 1e-7)

    out = [({**mine, **{k: v for k, v in d.items() if k == "symmetric"}} if same(d) else d)
           for d in dicts]
    if not any(same(d) for d in dicts):
        out.append(mine)
    return out


def sweep_report(act, path, *, breakdown_field=None, stretch_limit=None) -> dict:
    """The report of a sweep (a :class:`~hcde.results.Path`), for ``hcde sweep``.

    {"max_voltage", "max_voltage_normalized", "all_states" (every equilibrium at
    the last state's load), "first_failure" (:func:`hcde.analysis.failure.path_failure`
    as a dict: kind, membrane, R / A, value, limit, load; None if nothing failed)}.
    """
    fold = act.max_voltage()
    out = {
        "max_voltage": fold.state.voltage if fold is not None else None,
        "max_voltage_normalized": fold.state.normalized("voltage") if fold is not None else None,
        "all_states": [],
        "first_failure": None,
    }
    if len(path.states):
        last = path.states[-1]
        try:
            eq = equilibria(act, load_of(last))
            out["all_states"] = _with_the_state(eq.to_dicts(), last)
            out["all_states_message"] = eq.message
        except HCDEError as exc:
            out["all_states"] = None
            out["all_states_message"] = f"all equilibria at this load not found: {exc}"
        failure = path_failure(act, path, breakdown_field=breakdown_field,
                               stretch_limit=stretch_limit)
        out["first_failure"] = None if failure is None else failure.to_dict()
    return out


__all__ = ["check_finite", "check_states", "exit_status", "solve_report", "state_report",
           "sweep_report"]
