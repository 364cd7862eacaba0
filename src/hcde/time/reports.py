"""Reports of the time-dependent runs, in the form every front end prints.

``hcde creep --json`` and the explorer's ``GET /api/creep`` both answer with
:func:`creep_report`; the glassy and relaxed limit states of every run are reported as
``hcde solve --json`` reports a state (:func:`limit_reports`).
"""

from __future__ import annotations

from hcde import limits
from hcde.analysis.reports import check_states, state_report
from hcde.membrane.model import DEFAULT_STEPS
from hcde.time.checks import row_status
from hcde.time.creep import ViscoelasticActuator


def limit_reports(va: ViscoelasticActuator, result, command: str, *,
                  breakdown_field=None) -> dict:
    """``instantaneous`` and ``relaxed`` in the form of ``hcde solve --json`` (None where a
    limit state does not exist), after checking both are finite.

    Parameters
    ----------
    va : ViscoelasticActuator
        The actuator of the run.
    result : CreepResult or another time result
        The run, with its ``instantaneous`` (glassy) and ``relaxed`` states.
    command : str
        The command's name, for the error message of a non-finite state.
    breakdown_field : float, optional
        Breakdown field for the failure margins [V/m].

    Returns
    -------
    dict
    """
    check_states([result.instantaneous, result.relaxed], command)

    def report(act, state):
        return None if state is None else state_report(act, state, breakdown_field=breakdown_field)

    return {"instantaneous": report(va.glassy_actuator(), result.instantaneous),
            "relaxed": report(va.elastic, result.relaxed)}


def creep_report(design, voltage: float, times, *, rtol: float = 1e-5, method: str = "bdf2",
                 breakdown_field=None, steps: int | None = None) -> tuple[dict, object]:
    """(the JSON-ready answer of ``hcde creep --json``, the CreepResult).

    Parameters
    ----------
    design : ActuatorDesign
        A design whose membranes carry viscous branches.
    voltage : float
        The step voltage held from t = 0 [V], >= 0.
    times : array_like
        Output times [s], increasing, each in the ``duration`` range and at most the
        ``time_points`` count of :data:`hcde.limits.RANGES`.
    rtol : float, default 1e-5
        Local tolerance of the time stepper, in the ``rtol`` range of :data:`hcde.limits.RANGES`.
    method : str, default "bdf2"
        "bdf2" or "be" (backward Euler).
    breakdown_field : float, optional
        Breakdown field for the failure margins [V/m].
    steps : int, optional
        Steps per membrane shot (default 120).

    Returns
    -------
    report : dict
    result : CreepResult
    """
    limits.check("voltage", voltage)
    va = ViscoelasticActuator(design, steps=DEFAULT_STEPS if steps is None else steps)
    times = va.checked_times(times, rtol)
    result = va.creep(voltage, times, rtol=rtol, method=method, breakdown_field=breakdown_field)
    out = {
        "design": design.name,
        "voltage": voltage,
        "time": result.time,
        "apical_displacement": result.apical_displacement,
        "pressure": result.pressure,
        "max_true_field": result.max_true_field,
        "top_apex_height": result.top_apex_height,
        # the rows as hcde creep prints them (hcde.cli.timecommon.finish), for every front end
        "status": row_status(result.status, result.apical_displacement, result.pressure),
        "first_failure": result.first_failure,
        **limit_reports(va, result, "creep", breakdown_field=breakdown_field),
        "snap_through_time": result.snap_through_time,
        "snap_bracket": None if result.snap_bracket is None else list(result.snap_bracket),
        "end_cause": result.end_cause,
        "rest_top_apex_height": result.rest.top_apex_height,
        "method": method,
        "rtol": rtol,
        "time_steps": result.run.n_steps,
        "rejected_steps": result.run.n_rejected,
        "run_status": result.run.status,
        "message": result.run.message,
    }
    return out, result


__all__ = ["creep_report", "limit_reports"]
