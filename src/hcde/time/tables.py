"""What a time result's table shows in a notebook (``_repr_html_``): its limits, its end."""

from __future__ import annotations

import math

import numpy as np

from hcde.results import number_text

__all__ = ["number_text", "time_rows"]


def time_rows(result, key: str, label: str, unit: str, factor: float) -> list[tuple]:
    """(quantity, value, unit) texts of a result over time: ``key`` (an array of it over the
    output times and an attribute of its states) at the first and the last time, glassy
    (t = 0+) and relaxed (t -> inf), the snap-through time and the first failure.

    Parameters
    ----------
    result : CreepResult, RelaxResult, ForceResult or DriveResult
        The result (``time``, ``key``, ``status``, and the optional ``instantaneous``,
        ``relaxed``, ``snap_through_time``, ``first_failure``).
    key : str
        The quantity followed ("apical_displacement", "force").
    label, unit : str
        How it is named and the unit it is shown in.
    factor : float
        From SI to ``unit``.
    """
    values = np.asarray(getattr(result, key), float)
    time = np.asarray(result.time, float)
    rows = [(f"{label} at {number_text(time[0])} s", number_text(values[0] * factor), unit),
            (f"{label} at {number_text(time[-1])} s", number_text(values[-1] * factor), unit)]
    for name in ("instantaneous", "relaxed"):
        state = getattr(result, name, None)
        if state is not None:
            text = "glassy (t = 0+)" if name == "instantaneous" else "relaxed (t -> inf)"
            rows.append((f"{label}, {text}", number_text(getattr(state, key) * factor), unit))
    snap = getattr(result, "snap_through_time", None)
    rows.append(("snap-through time", "none" if snap is None else number_text(snap), "s"))
    failure = getattr(result, "first_failure", None)
    if failure:
        t = failure.get("time", math.nan)
        rows.append(("first failure", f"{failure['kind']} at {number_text(t)}", "s"))
    return rows
