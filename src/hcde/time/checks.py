"""Failure checks at every accepted time step, and a status for every output time.

Each accepted step of a time integration (creep, relaxation, drive) is an
elastic equilibrium of the pair with that step's frozen history. Its failure
margins are those of :func:`hcde.analysis.failure.margins` on the step's own
:class:`~hcde.time.creep.FrozenActuator` (the branch stresses are in
its profiles, so loss of tension counts them). Between steps each margin is
interpolated linearly in time: an output time gets the status of the most
violated margin there (``"ok"`` when none is <= 0), ``"snapped"`` after a
snap-through (its numbers are NaN), and the first failure is the earliest
zero crossing of any margin, located by that interpolation between the two
steps that bracket it (to the step size; the steps are under error control).
A run that ends early (a snap-through: the stepper's t*) reports that end as
the first failure when no margin failed before it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde.analysis.failure import KINDS, margins
from hcde.errors import LossOfTension, MaterialInstability, StretchLimit

OK = "ok"
SNAPPED = "snapped"
NO_CONTACT = "no_contact"
SNAP_THROUGH = "snap_through"
#: why a time integration found no equilibrium beyond a time: the exception of the failed
#: step's solve -> the cause reported
END_CAUSES = {LossOfTension: "loss_of_tension", MaterialInstability: "material_instability",
              StretchLimit: "stretch_limit"}


def end_cause(exc: BaseException) -> str:
    """The cause of a failed step: a membrane that cannot be integrated (the kernel's
    typed error behind the NoEquilibrium) or, by default, the fold (snap-through)."""
    inner = exc.__cause__ if exc.__cause__ is not None else exc
    for cls, name in END_CAUSES.items():
        if isinstance(inner, cls):
            return name
    return SNAP_THROUGH


#: the statuses an output time may carry, with what they mean
STATUS_MEANINGS = {
    OK: "every failure margin is positive",
    SNAPPED: "after the snap-through: no equilibrium on the branch followed (values NaN)",
    NO_CONTACT: "the punch does not touch the top membrane (values NaN)",
    **{k: f"the {k.replace('_', ' ')} margin is <= 0 here" for k in KINDS},
}


@dataclass
class FailureTrack:
    """Margins at the accepted steps and the status of each output time.

    Attributes
    ----------
    step_time : ndarray
        Times of the checked steps [s].
    step_margins : dict
        kind -> ndarray of that margin at each step [-] (NaN where it does not apply).
    status : list of str
        One per output time (see :data:`STATUS_MEANINGS`).
    first_failure : dict or None
        ``{"kind", "time", "membrane", "R_normalized", "value", "limit", "unit"}`` of the
        earliest margin to reach 0 (time [s], interpolated), or None.
    """

    step_time: np.ndarray
    step_margins: dict
    status: list
    first_failure: dict | None = None
    critical: np.ndarray = field(default=None, repr=False)  #: least margin at each output time

    def to_dict(self) -> dict:
        return {"status": self.status, "first_failure": self.first_failure}


def row_status(status, *columns) -> list:
    """The status of each output time as printed: ``status`` (empty when the run was not
    checked), with every row where a value of ``columns`` is not finite marked
    ``"snapped"`` unless its status says what failed. A row of NaN never reads ``"ok"`` or
    blank."""
    values = [np.asarray(c, float) for c in columns]
    n = values[0].size if values else len(status)
    out = list(status) if status else [""] * n
    for i in range(n):
        if out[i] in ("", OK) and not all(math.isfinite(v[i]) for v in values):
            out[i] = SNAPPED
    return out


def step_margins(act, state, *, breakdown_field=None, stretch_limit=None):
    """{kind: Margin} of one step's state (the modes that apply)."""
    ms = margins(act, state, breakdown_field=breakdown_field, stretch_limit=stretch_limit)
    return {m.kind: m for m in ms.items()}


def track(steps, out_t, *, snap_time=None, breakdown_field=None, stretch_limit=None,
          at_once: bool = False, end_kind: str = "snap_through") -> FailureTrack:
    """Check every step and flag every output time.

    steps : sequence of (t [s], act, state)  the accepted steps, in time order
    out_t : array  the output times [s]
    snap_time : float or None  t* [s]; output times at or after it are ``"snapped"``
    at_once : bool  the load snapped at t = 0: every output time is ``"snapped"``
    end_kind : str  the failure reported at ``snap_time`` when no margin failed before it
        (``"snap_through"``, or e.g. ``"loss_of_tension"`` for a membrane the kernel cannot
        integrate any further)
    """
    out_t = np.asarray(out_t, float)
    ts, rows, where = [], [], []
    for t, act, state in steps:
        ms = step_margins(act, state, breakdown_field=breakdown_field,
                          stretch_limit=stretch_limit)
        ts.append(float(t))
        rows.append({k: (ms[k].margin if k in ms else math.nan) for k in KINDS})
        where.append(ms)
    ts = np.array(ts)
    by_kind = {k: np.array([r[k] for r in rows]) for k in KINDS}
    status = []
    critical = np.full(out_t.size, np.nan)
    for i, te in enumerate(out_t):
        if at_once or (snap_time is not None and te >= snap_time) or not ts.size:
            status.append(SNAPPED)
            continue
        worst, kind = math.inf, OK
        for k, m in by_kind.items():
            if np.all(np.isnan(m)):
                continue
            v = float(np.interp(te, ts, m))
            if v < worst:
                worst, kind = v, k
        critical[i] = worst
        status.append(kind if worst <= 0.0 else OK)
    first = None
    for j in range(len(ts)):
        failed = [k for k in KINDS if rows[j][k] <= 0.0]
        if not failed:
            continue
        best = None
        for k in failed:
            if j == 0:
                tk = ts[0]
            else:
                m0, m1 = rows[j - 1][k], rows[j][k]
                frac = m0 / (m0 - m1) if m0 > 0 and m0 != m1 else 0.0
                tk = ts[j - 1] + frac * (ts[j] - ts[j - 1])
            if best is None or tk < best[0]:
                best = (float(tk), k)
        m = where[j][best[1]]
        first = {"kind": best[1], "time": best[0], "membrane": m.membrane,
                 "R_normalized": m.R, "value": m.value, "limit": m.limit, "unit": m.unit}
        break
    if snap_time is not None and (first is None or first["time"] > snap_time):
        first = {"kind": end_kind, "time": float(snap_time), "membrane": "",
                 "R_normalized": math.nan, "value": math.nan, "limit": math.nan, "unit": ""}
    return FailureTrack(ts, by_kind, status, first, critical)
