"""The bench experiment of the paper's Fig. 2, and its loaded variant.

The protocol of Fig. 2, for each voltage Phi of a list:

(a) at rest, a rigid flat punch is brought to touch the top membrane with
    negligible force; (b) the voltage Phi is applied to the bottom membrane and
    both membranes move down; (c) the punch is brought down to touch the top
    membrane again with negligible force: its travel is the **free stroke**
    s(Phi), the apical displacement of the free actuator
    (``act.solve(voltage=Phi).apical_displacement``); (d) the voltage is turned
    off with the punch held at s(Phi): the top membrane pushes on the punch with
    the **blocking force** over a disc of contact
    (``act.solve(punch_displacement=s(Phi))``).

:func:`experiment` runs the protocol and returns one row per voltage. A voltage
above the actuator's maximum voltage (the snap-through fold) has no free stroke:
its row is kept, flagged ``status = "beyond_max_voltage"`` with the message, and
the other voltages are still measured. As in the paper, the force part may use
a second design (the paper fits mu = 12.5 kPa to the voltage curve and
mu = 15 kPa to the force curve): pass it as ``act_force``; the punch is then held
at the free stroke of the voltage design, measured from the rest apex.

:func:`force_stroke` is the variant a Braille display needs: the punch force
with the voltage kept on, as a force-stroke characteristic at each voltage, and
the mechanical work the actuator can deliver per voltage on/off cycle (defined
in its docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hcde.actuator.branches import trace_punch_branch
from hcde.analysis.paths import punch_path
from hcde.design import ActuatorDesign
from hcde.errors import ConfigError, FoldPassed, HCDEError, NoEquilibrium
from hcde.io.data import atomic_write_text
from hcde.results import CSV_FLOAT_FORMAT, State
from hcde.units import as_si_array, quoted, shown, shown_range

#: column labels of :attr:`ExperimentResult.frame`: (key, SI unit, normalised unit)
EXPERIMENT_COLUMNS = (
    ("voltage", "V", "H sqrt(mu/eps)"),
    ("stroke", "m", "A"),
    ("blocking_force", "N", "mu A H"),
    ("contact_radius", "m", "A"),
    ("pressure_actuated", "Pa", "mu H / A"),
    ("pressure_blocked", "Pa", "mu H / A"),
    ("max_true_field", "V/m", "sqrt(mu/eps)"),
)


#: columns of :attr:`ForceStrokeResult.work`: (key, SI unit, normalised unit)
WORK_COLUMNS = (
    ("voltage", "V", "H sqrt(mu/eps)"),
    ("stroke", "m", "A"),
    ("blocking_force", "N", "mu A H"),
    ("loaded_force", "N", "mu A H"),
    ("work_free", "J", "mu A^2 H"),
    ("work", "J", "mu A^2 H"),
)


def frame_records(frame, columns) -> list[dict]:
    """The rows of a frame as JSON records in hcde's one style: ``{key: SI value,
    key_normalized: normalised value, ...}`` for each (key, SI unit, normalised unit) of
    ``columns``, then the other columns (``stable``, ``status``, ``message``) as they are."""
    labelled = {}
    for key, si, nu in columns:
        labelled[si_label(key, si)] = key
        labelled[normalized_label(key, nu)] = f"{key}_normalized"
    return [{labelled.get(label, label): value for label, value in row.items()}
            for row in frame.to_dict(orient="records")]


def _overall_status(rows: list[dict]) -> tuple[str, str]:
    """("ok" | "partial" | "failed", message naming the failed voltages) of per-voltage rows."""
    failed = [r for r in rows if r["status"] != "ok"]
    if not failed:
        return "ok", ""
    status = "failed" if len(failed) == len(rows) else "partial"
    listed = "; ".join(f"{shown(r[si_label('voltage', 'V')], 'voltage')}: {r['status']}"
                       for r in failed)
    return status, f"{len(failed)} of {len(rows)} voltages failed ({listed})"


def si_label(key: str, unit: str) -> str:
    """``"stroke [m]"``."""
    return f"{key} [{unit}]"


def normalized_label(key: str, unit: str) -> str:
    """``"stroke / A"``, ``"voltage / (H sqrt(mu/eps))"``."""
    return f"{key} / ({unit})" if " " in unit else f"{key} / {unit}"


def _values(name: str, values, kind: str, normalized: bool) -> np.ndarray:
    """A non-empty 1-D array of loads in SI (normalised with ``normalized``): each value a
    float (SI), a string with a unit ("2 kV") or a pint Quantity (see io.units.as_si)."""
    if values is None:
        raise ConfigError(f"{name}: give a non-empty list of numbers, got None")
    arr = as_si_array(values, kind, name, normalized=normalized)
    if arr.size == 0:
        raise ConfigError(f"{name}: give a non-empty list of numbers")
    return arr


def _load(name: str, value, kind: str, normalized: bool) -> float:
    """One load in SI (normalised with ``normalized``); see :func:`_values`."""
    return float(as_si_array(value, kind, name, normalized=normalized)[0])


# --- the two measurements ----------------------------------------------------------------


def free_states(act, voltages, *, normalized: bool = False) -> list[State]:
    """Free actuator (punch touching with negligible force) at each voltage.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    voltages : array_like
        Voltages on the bottom membrane [V] (normalised: / (H sqrt(mu/eps))): SI
        floats, strings with units ("2 kV") or pint Quantities.
    normalized : bool, default False
        The voltages are normalised numbers instead of SI.

    Returns
    -------
    list of State
        The free state at each voltage, in order.

    Raises
    ------
    hcde.errors.FoldPassed
        For a voltage above the maximum voltage.
    hcde.errors.ConfigError
        For an empty list or a value that is not a voltage.
    """
    return [act.solve(voltage=float(v), normalized=normalized)
            for v in _values("voltages", voltages, "voltage", normalized)]


def free_stroke(act, voltages, *, normalized: bool = False) -> np.ndarray:
    """Free stroke s(Phi) at each voltage: apical displacement of the top membrane.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    voltages : array_like
        Voltages on the bottom membrane [V] (normalised: / (H sqrt(mu/eps))).
    normalized : bool, default False
        Voltages and strokes are normalised instead of SI.

    Returns
    -------
    numpy.ndarray
        Free stroke at each voltage [m] (normalised: / A), downward positive.

    Raises
    ------
    hcde.errors.FoldPassed
        For a voltage above the maximum voltage.

    Examples
    --------
    >>> from hcde import Actuator
    >>> from hcde.protocols.bench import free_stroke
    >>> (free_stroke(Actuator(), [0.0, 2500.0]) * 1e3).round(3).tolist()   # [mm]
    [0.0, 0.451]
    """
    key = "apical_displacement"
    return np.array([s.normalized(key) if normalized else s.si(key)
                     for s in free_states(act, voltages, normalized=normalized)])


def blocking_states(act, strokes, *, voltage: float = 0.0, normalized: bool = False) -> list[State]:
    """Punched actuator with the punch face held at each stroke below the rest apex.

    One punch branch is traced to the deepest stroke and gives the Newton guess
    of every state, so that a list costs little more than its deepest state. A
    stroke above the free stroke at ``voltage`` (no contact) gives the free state.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    strokes : array_like
        Punch displacements below the rest apex height [m] (normalised: / A), each
        in [0, h0).
    voltage : float, default 0.0
        Voltage kept on the bottom membrane [V] (0: the paper's protocol).
    normalized : bool, default False
        Strokes and voltage are normalised instead of SI.

    Returns
    -------
    list of State
        The state at each stroke, in order.

    Raises
    ------
    hcde.errors.ConfigError
        For a stroke outside [0, h0).
    hcde.errors.SolverError
        If a punched state cannot be solved (e.g. beyond the punch branch).
    """
    d = _values("strokes", strokes, "length", normalized)
    voltage = _load("voltage", voltage, "voltage", normalized)
    scale = 1.0 if normalized else act.design.top.length_unit
    h0 = act.rest().normalized("top_apex_height")
    dn = d / scale
    bad = (dn < 0) | (dn >= h0)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ConfigError(f"stroke {d[i]:g} must be in [0, {h0 * scale:g}) (the rest apex "
                          "height)")
    e2 = act.e2_of(voltage, normalized=normalized)
    h_min = h0 - float(dn.max())
    branch = None
    states = []
    for x in dn:
        h = h0 - float(x)
        state = None
        if x > 0:
            if branch is None:
                branch = trace_punch_branch(act, e2, stop=lambda hh, f, c: hh <= h_min)
            guess = branch.guess("height", h)
            if guess is not None:
                try:
                    state = act.solve_punch(e2, height=h, guess=guess)
                except HCDEError:
                    state = None  # retried below from the core's own guess
        if state is None:
            state = act.solve(voltage=voltage, punch_displacement=float(x), normalized=True) \
                if normalized else act.solve(voltage=voltage, punch_displacement=float(x) * scale)
        states.append(state)
    return states


def blocking_force(act, strokes, *, voltage: float = 0.0, normalized: bool = False) -> np.ndarray:
    """Blocking force with the punch held at each stroke (voltage off by default).

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    strokes : array_like
        Punch displacements below the rest apex height [m] (normalised: / A), each
        in [0, h0).
    voltage : float, default 0.0
        Voltage kept on [V]; 0 is the paper's protocol (Fig. 2(d)).
    normalized : bool, default False
        Strokes, voltage and forces are normalised instead of SI.

    Returns
    -------
    numpy.ndarray
        Force on the punch at each stroke [N] (normalised: / (mu A H)).

    Raises
    ------
    hcde.errors.ConfigError
        For a stroke outside [0, h0).
    hcde.errors.SolverError
        If a punched state cannot be solved.

    Examples
    --------
    >>> from hcde import Actuator
    >>> from hcde.protocols.bench import blocking_force
    >>> (blocking_force(Actuator(), [0.0, 0.5e-3]) * 1e3).round(2).tolist()  # [mN]
    [0.0, 32.09]
    """
    states = blocking_states(act, strokes, voltage=voltage, normalized=normalized)
    return np.array([s.normalized("force") if normalized else s.force for s in states])


# --- the protocol ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ExperimentResult:
    """The protocol of Fig. 2 at a list of voltages.

    Built by :func:`experiment`.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per voltage, in the given order: SI columns ``voltage [V]``,
        ``stroke [m]`` (free stroke), ``blocking_force [N]``, ``contact_radius [m]``
        (deformed radius of the contact under the blocking force),
        ``pressure_actuated [Pa]`` (fluid pressure with the voltage on),
        ``pressure_blocked [Pa]`` (voltage off, punch held), ``max_true_field
        [V/m]``, each with its normalised twin (``stroke / A``; voltages in the
        voltage design's units, forces in the force design's), then ``stable`` (the
        free state is stable under voltage control), ``status`` (``"ok"``,
        ``"beyond_max_voltage"`` or the name of the failure) and ``message``.
    status : str
        "ok", "partial" (some voltages failed) or "failed" (all did).
    message : str
        What failed ("" when nothing did).
    voltage_design : ActuatorDesign
        The design whose free stroke was measured.
    force_design : ActuatorDesign
        The design of the blocking force.
    free : tuple, default ()
        Free :class:`~hcde.State` per voltage (None where it failed).
    blocked : tuple, default ()
        Blocked :class:`~hcde.State` per voltage (None where it failed).
    """

    frame: object  #: pandas DataFrame, see the class docstring
    status: str  #: "ok", "partial" (some voltages failed) or "failed" (all did)
    message: str
    voltage_design: ActuatorDesign = field(repr=False)
    force_design: ActuatorDesign = field(repr=False)
    free: tuple = field(repr=False, default=())  #: free State per voltage (None if failed)
    blocked: tuple = field(repr=False, default=())  #: blocked State per voltage (None if failed)

    @property
    def success(self) -> bool:
        """True when every voltage was measured (``status`` "ok")."""
        return self.status == "ok"

    def column(self, key: str, *, normalized: bool = False) -> np.ndarray:
        """One quantity of the frame as an array, NaN where a row failed.

        Parameters
        ----------
        key : str
            A key of :data:`EXPERIMENT_COLUMNS`, e.g. "stroke" or "blocking_force".
        normalized : bool, default False
            The normalised twin instead of the SI column.

        Returns
        -------
        numpy.ndarray
            The values, one per voltage.

        Raises
        ------
        KeyError
            If ``key`` is not a column.
        """
        for k, si, nu in EXPERIMENT_COLUMNS:
            if k == key:
                label = normalized_label(k, nu) if normalized else si_label(k, si)
                return self.frame[label].to_numpy(dtype=float)
        raise KeyError(key)

    def to_records(self) -> list[dict]:
        """One JSON record per voltage.

        Returns
        -------
        list of dict
            ``voltage``, ``voltage_normalized``, ``stroke``, ..., ``stable``,
            ``status``, ``message`` (SI, NaN where a row failed).
        """
        return frame_records(self.frame, EXPERIMENT_COLUMNS)

    def to_csv(self, path) -> None:
        """Write the frame as CSV (atomically: a temporary file renamed into place).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        """

        atomic_write_text(path, self.frame.to_csv(index=False, float_format=CSV_FLOAT_FORMAT))


def _row(voltage_n, act_v, act_f, free: State | None, blocked: State | None, status, message):
    tv, bv, tf = act_v.design.top, act_v.design.bottom, act_f.design.top
    nan = math.nan
    vals = {
        "voltage": (voltage_n * bv.voltage_unit, voltage_n),
        "stroke": (nan, nan), "blocking_force": (nan, nan), "contact_radius": (nan, nan),
        "pressure_actuated": (nan, nan), "pressure_blocked": (nan, nan),
        "max_true_field": (nan, nan),
    }
    if free is not None:
        vals["stroke"] = (free.apical_displacement, free.apical_displacement / tv.length_unit)
        vals["pressure_actuated"] = (free.pressure, free.normalized("pressure"))
        vals["max_true_field"] = (free.max_true_field, free.normalized("max_true_field"))
    if blocked is not None:
        vals["blocking_force"] = (blocked.force, blocked.force / tf.force_unit)
        vals["contact_radius"] = (blocked.contact_radius, blocked.contact_radius / tf.length_unit)
        vals["pressure_blocked"] = (blocked.pressure, blocked.pressure / tf.pressure_unit)
    row = {}
    for key, si, nu in EXPERIMENT_COLUMNS:
        row[si_label(key, si)] = vals[key][0]
        row[normalized_label(key, nu)] = vals[key][1]
    row["stable"] = None if free is None else free.stable
    row["status"] = status
    row["message"] = message
    return row


def experiment(act_voltage, act_force=None, *, voltages, normalized: bool = False
               ) -> ExperimentResult:
    """Run the protocol of the paper's Fig. 2 at each voltage.

    Parameters
    ----------
    act_voltage : hcde.Actuator
        The actuator whose free stroke is measured.
    act_force : hcde.Actuator, optional
        A second model of the same actuator for the blocking force (e.g. with the
        shear modulus fitted to the force curve); default ``act_voltage``.
    voltages : array_like
        Voltages [V] (normalised: / (H sqrt(mu/eps)) of the voltage design), >= 0.
    normalized : bool, default False
        The voltages are normalised instead of SI.

    Returns
    -------
    ExperimentResult
        One row per voltage; a voltage that fails (above the maximum voltage:
        ``"beyond_max_voltage"``) is recorded in its row, not raised.

    Raises
    ------
    hcde.errors.ConfigError
        For a negative voltage or an empty list (a stroke the force design cannot
        hold is recorded in its row).
    """
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    act_force = act_force if act_force is not None else act_voltage
    volts = _values("voltages", voltages, "voltage", normalized)
    if np.any(volts < 0):
        raise ConfigError(f"voltages must be >= 0, got {volts[volts < 0][0]:g}")
    unit_v = act_voltage.design.bottom.voltage_unit
    vn = volts if normalized else volts / unit_v
    rows, frees, blocks = [], [], []
    free_list: list[State | None] = []
    status_list: list[tuple[str, str]] = []
    for v in vn:
        try:
            state = act_voltage.solve(voltage=float(v), normalized=True)
            free_list.append(state)
            # the state's one verdict: a flagged state is never a plain "ok" row
            status_list.append((state.verdict, state.message if state.verdict != "ok" else ""))
        except FoldPassed as exc:
            free_list.append(None)
            status_list.append(("beyond_max_voltage", " ".join(str(exc).split())))
        except HCDEError as exc:
            free_list.append(None)
            status_list.append((type(exc).__name__, " ".join(str(exc).split())))
    ok = [i for i, s in enumerate(free_list) if s is not None]
    blocked_list: list[State | None] = [None] * len(vn)
    if ok:
        strokes = np.array([free_list[i].apical_displacement for i in ok])
        h0f = act_force.rest().top_apex_height
        try:
            states = blocking_states(act_force, strokes)
        except (HCDEError, ValueError):
            states = None
        for j, i in enumerate(ok):
            if states is not None:
                blocked_list[i] = states[j]
                continue
            try:  # one by one, to find the stroke that fails
                if strokes[j] >= h0f:
                    raise ConfigError(f"the free stroke {quoted(strokes[j], 'length')} reaches "
                                      f"the rest apex height {quoted(h0f, 'length')} of the "
                                      "force design")
                blocked_list[i] = blocking_states(act_force, [strokes[j]])[0]
            except (HCDEError, ValueError) as exc:
                status_list[i] = (f"blocking_force: {type(exc).__name__}",
                                  " ".join(str(exc).split()))
    for v, free, blocked, (status, message) in zip(vn, free_list, blocked_list, status_list,
                                                   strict=True):
        rows.append(_row(float(v), act_voltage, act_force, free, blocked, status, message))
        frees.append(free)
        blocks.append(blocked)
    frame = pd.DataFrame(rows)
    status, message = _overall_status(rows)
    return ExperimentResult(frame, status, message, act_voltage.design, act_force.design,
                            tuple(frees), tuple(blocks))


# --- the loaded variant ------------------------------------------------------------------------


@dataclass(frozen=True)
class ForceStrokeResult:
    """Force-stroke characteristics with the voltage kept on, and the work per cycle.

    Built by :func:`force_stroke`.

    Parameters
    ----------
    curves : pandas.DataFrame
        Long format, one row per state: ``voltage [V]``, ``punch_displacement [m]``
        (below the rest apex), ``force [N]``, ``contact_radius [m]``, ``pressure
        [Pa]``, with normalised twins. Each voltage's curve starts at its free
        stroke (force 0) and ends at ``to_displacement``; the voltage-off curve
        (voltage 0) starts at 0.
    work : pandas.DataFrame
        One row per voltage: ``voltage [V]``, ``stroke [m]`` (free stroke s),
        ``blocking_force [N]`` (voltage off at s), ``loaded_force [N]`` (voltage on
        at ``to_displacement``), ``work_free [J]``, ``work [J]`` (see
        :func:`force_stroke`), normalised twins (work / (mu A^2 H)), ``status``,
        ``message``.
    to_displacement : float
        D, the deepest punch position below the rest apex [m].
    status : str
        "ok", "partial" or "failed".
    message : str
        What failed ("" when nothing did).
    design : ActuatorDesign
        The design.
    """

    curves: object  #: pandas DataFrame
    work: object  #: pandas DataFrame
    to_displacement: float  #: D [m]
    status: str  #: "ok", "partial" or "failed"
    message: str
    design: ActuatorDesign = field(repr=False)

    @property
    def success(self) -> bool:
        """True when every voltage was computed (``status`` "ok")."""
        return self.status == "ok"

    def work_records(self) -> list[dict]:
        """One JSON record per voltage of ``work`` (see :func:`frame_records`).

        Returns
        -------
        list of dict
            The columns of ``work`` by key (SI, with ``_normalized`` twins).
        """
        return frame_records(self.work, WORK_COLUMNS)

    def to_csv(self, curves_path, work_path) -> None:
        """Write ``curves`` and ``work`` as two CSV files (each atomically).

        Parameters
        ----------
        curves_path : str or os.PathLike
            The file of the characteristics.
        work_path : str or os.PathLike
            The file of the work per voltage.
        """

        atomic_write_text(curves_path, self.curves.to_csv(index=False, float_format=CSV_FLOAT_FORMAT))
        atomic_write_text(work_path, self.work.to_csv(index=False, float_format=CSV_FLOAT_FORMAT))


def _force_integral(act, vn: float, a: float, b: float, n: int) -> float:
    """Integral of the punch force from a to b at normalised voltage vn (all normalised).

    Gauss-Legendre in u with d = a + (b - a) u^2: the substitution smooths the
    start of contact at d = a, where the force grows like (d - a) / log(1/(d - a)).
    Nodes closer to first contact than the first traced punch state (contact
    radius B = 1e-3 A, where Newton has no room) take the force interpolated
    linearly from that state to first contact; it is ~1e-6 of the peak force
    there, over a ~1e-6 fraction of the interval.
    """
    if b <= a:
        return 0.0
    u, w = np.polynomial.legendre.leggauss(n)
    u, w = 0.5 * (u + 1.0), 0.5 * w
    d = a + (b - a) * u * u
    e2 = vn * vn
    h0 = act.rest().normalized("top_apex_height")
    h_end = h0 - b
    branch = trace_punch_branch(act, e2, stop=lambda hh, f, c: hh <= h_end)
    f = np.empty_like(d)
    for i, x in enumerate(d):
        h = h0 - float(x)
        if len(branch.height) > 1 and h > branch.height[1]:
            f[i] = np.interp(-h, -branch.height[:2], branch.force[:2])
            continue
        guess = branch.guess("height", h)
        if guess is None:
            raise NoEquilibrium(f"punch displacement {x:.6g} A cannot be reached at voltage "
                                f"{vn:.6g} (normalised): {branch.end_message}")
        f[i] = act.solve_punch(e2, height=h, guess=guess).normalized("force")
    return float(np.sum(w * f * 2.0 * u * (b - a)))


_CURVE_COLUMNS = (
    ("voltage", "V", "H sqrt(mu/eps)"),
    ("punch_displacement", "m", "A"),
    ("force", "N", "mu A H"),
    ("contact_radius", "m", "A"),
    ("pressure", "Pa", "mu H / A"),
)


def force_stroke(act, voltages, *, to_displacement: float | None = None, points: int = 41,
                 quad_points: int = 24, normalized: bool = False) -> ForceStrokeResult:
    """Punch force with the voltage kept on, and the work per voltage on/off cycle.

    With F_0(d) the force on a punch held at d with the voltage off, F_V(d) the
    force with voltage V kept on (zero above the free stroke s(V), where the
    punch does not touch), the **work per cycle** is

        work(V) = integral from 0 to D of [F_0(d) - F_V(d)] dd      [J]

    the area between the two characteristics: the net work delivered to the
    punch in one quasi-static cycle in which, with V on, the punch goes down
    from the rest apex to D (receiving the integral of F_V from the actuator's
    resistance), V is switched off at D, and the punch is pushed back up to the
    rest apex against F_0. ``work_free`` is the same cycle with D = s(V): the
    punch follows the free stroke at zero force, V is switched off, and the
    membrane pushes the punch back, i.e. the integral of F_0 from 0 to s(V), the
    work of the paper's protocol cycle. Both are >= 0 because F_0 >= F_V.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator.
    voltages : array_like
        Voltages kept on [V] (normalised: / (H sqrt(mu/eps))).
    to_displacement : float, optional
        D, the deepest punch position below the rest apex [m] (normalised: / A), in
        (0, h0); default 3/4 of the rest apex height h0.
    points : int, default 41
        States per characteristic in ``curves``, >= 5.
    quad_points : int, default 24
        Gauss-Legendre nodes of each work integral, >= 2 (relative error ~1e-9 with
        the default on the Table 1 actuator).
    normalized : bool, default False
        The loads are normalised instead of SI.

    Returns
    -------
    ForceStrokeResult
        The characteristics and the work per voltage; a voltage that fails is
        recorded in its row, not raised.

    Raises
    ------
    hcde.errors.ConfigError
        For ``points``, ``quad_points`` or ``to_displacement`` out of range.
    """
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    if not isinstance(points, int) or points < 5:
        raise ConfigError(f"points must be an integer >= 5, got {points!r}")
    volts = _values("voltages", voltages, "voltage", normalized)
    d = act.design
    A = d.top.length_unit
    h0n = act.rest().normalized("top_apex_height")
    if to_displacement is None:
        Dn = 0.75 * h0n
    else:
        Dn = _load("to_displacement", to_displacement, "length", normalized)
        Dn = Dn if normalized else Dn / A
        if not (math.isfinite(Dn) and 0.0 < Dn < h0n):
            raise ConfigError(f"to_displacement must be in "
                              f"{shown_range(0.0, h0n * A, 'length', low_open=True, high_open=True)}"
                              f" (the rest apex height), got "
                              + (f"{Dn:g} A" if normalized else quoted(Dn * A, "length")))
    work_unit = d.top.force_unit * A  # mu A^2 H [J]

    def path_rows(path, vn):
        rows = []
        for s in path.states:
            vals = {"voltage": (vn * d.bottom.voltage_unit, vn),
                    "punch_displacement": (s.apical_displacement, s.normalized("apical_displacement")),
                    "force": (s.force, s.normalized("force")),
                    "contact_radius": (s.contact_radius, s.normalized("contact_radius")),
                    "pressure": (s.pressure, s.normalized("pressure"))}
            row = {}
            for key, si, nu in _CURVE_COLUMNS:
                row[si_label(key, si)] = vals[key][0]
                row[normalized_label(key, nu)] = vals[key][1]
            rows.append(row)
        return rows

    if not isinstance(quad_points, int) or quad_points < 2:
        raise ConfigError(f"quad_points must be an integer >= 2, got {quad_points!r}")
    off = punch_path(act, voltage=0.0, to_displacement=Dn, points=points, normalized=True)
    f_off = off.array("force", normalized=True)
    curves = path_rows(off, 0.0)
    w_off = _force_integral(act, 0.0, 0.0, Dn, quad_points)  # integral of F_0 from 0 to D
    work_rows = []
    unit_v = d.bottom.voltage_unit
    for v in volts:
        vn = float(v) if normalized else float(v) / unit_v
        row = {"voltage [V]": vn * unit_v, "voltage / (H sqrt(mu/eps))": vn}
        status, message = "ok", ""
        sn = blocked_n = loaded_n = w_free = w = math.nan
        try:
            free = act.solve(voltage=vn, normalized=True)
            sn = free.normalized("apical_displacement")
            # the paper's protocol state (punch held at s(V), voltage off) and the
            # free-stroke cycle work depend on s only, whatever D is
            if sn < h0n:
                blocked_n = blocking_states(act, [sn], normalized=True)[0].normalized("force")
                w_free = _force_integral(act, 0.0, 0.0, sn, quad_points)
            else:
                status = "stroke_beyond_apex"
                message = (f"free stroke {shown(sn * A, 'length')} reaches the rest apex "
                           f"height {shown(h0n * A, 'length')}: no blocking state")
            if sn < Dn and vn > 0:
                on = punch_path(act, voltage=vn, to_displacement=Dn, points=points,
                                normalized=True)
                curves += path_rows(on, vn)
                loaded_n = float(on.array("force", normalized=True)[-1])
                w = w_off - _force_integral(act, vn, sn, Dn, quad_points)
            elif vn == 0:
                loaded_n, w = float(f_off[-1]), 0.0
            else:  # the free stroke reaches past D: no contact with V on
                loaded_n, w = 0.0, w_off
        except FoldPassed as exc:
            status, message = "beyond_max_voltage", " ".join(str(exc).split())
        except HCDEError as exc:
            status, message = type(exc).__name__, " ".join(str(exc).split())
        row.update({
            "stroke [m]": sn * A, "stroke / A": sn,
            "blocking_force [N]": blocked_n * d.top.force_unit,
            "blocking_force / (mu A H)": blocked_n,
            "loaded_force [N]": loaded_n * d.top.force_unit,
            "loaded_force / (mu A H)": loaded_n,
            "work_free [J]": w_free * work_unit, "work_free / (mu A^2 H)": w_free,
            "work [J]": w * work_unit, "work / (mu A^2 H)": w,
            "status": status, "message": message,
        })
        work_rows.append(row)
    work = pd.DataFrame(work_rows)
    status, message = _overall_status(work_rows)
    return ForceStrokeResult(pd.DataFrame(curves), work, Dn * A, status, message, d)


__all__ = [
    "EXPERIMENT_COLUMNS",
    "WORK_COLUMNS",
    "ExperimentResult",
    "ForceStrokeResult",
    "blocking_force",
    "blocking_states",
    "experiment",
    "force_stroke",
    "frame_records",
    "free_states",
    "free_stroke",
]
