"""Measured bench data in, result files out: CSV with units in the headers, atomic writes.

A data file is comma-separated text whose header names each column with its
unit in square brackets::

    # free stroke and blocking force of actuator 3 (lines starting with # are comments)
    voltage [kV], stroke [mm], force [mN]
    0.5, 0.012, 0.61
    1.0, 0.055, 2.9

The recognised columns are ``voltage`` (a voltage), ``stroke`` (a length; also
``free_stroke``, ``displacement``, ``apical_displacement``,
``punch_displacement``) and ``force`` (a force; also ``blocking_force``), in
any unit pint knows of the right kind (``V``, ``kV``; ``m``, ``mm``, ``um``;
``N``, ``mN``, ``gf``, ...). Other columns (a time stamp, a sample number) are
ignored, except ``status``: a file written by ``hcde experiment`` marks each row
``ok`` or the reason it failed. Rows that did not succeed are skipped and
counted (:attr:`MeasuredData.skipped`), not read: a row whose ``status`` is not
``ok``, and a row with an empty cell in a recognised column (``hcde experiment``
leaves the cells of a voltage above the maximum voltage empty). Two of the
three columns make a data set of one kind:

========================  =====================================================
columns                   kind
========================  =====================================================
voltage, stroke           ``"voltage_stroke"``: free stroke against voltage
stroke, force             ``"stroke_force"``: blocking force against stroke
voltage, force            ``"voltage_force"``: blocking force against voltage
voltage, stroke, force    ``"joint"``: the full protocol of the paper's Fig. 2
========================  =====================================================

Time series (:class:`TimeSeriesData`, :func:`read_time_series`): a ``time``
column (the time since a step applied at t = 0, > 0 and increasing) with
exactly one of ``stroke`` (creep under a held step voltage) and ``force``
(force relaxation under a punch pressed at t = 0 and held), and optionally a
``voltage`` column, which must then be constant. :func:`read_measurements`
reads either kind: a file with a time stamp beside two measured columns stays
bench data. Failed rows are skipped and counted in the same way.

Every problem is one line of :class:`~hcde.errors.DataError` naming the file,
the line and the column, e.g.
``bench.csv line 7, column 2 (stroke [mm]): cannot read 'O.12' as a number``.

Output files are never left half-written: :func:`atomic_write_text` writes a
temporary file next to the target and renames it, and :class:`StagedOutputs`
does the same for a set of files that belong together (a fit report), so that
either all of them appear or none.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hcde.errors import DataError, UnitError
from hcde.units import SI_UNITS, parse_quantity, quoted

#: canonical column -> (unit kind, accepted header names)
COLUMNS: dict[str, tuple[str, tuple[str, ...]]] = {
    "voltage": ("voltage", ("voltage",)),
    "stroke": ("length", ("stroke", "free_stroke", "displacement", "apical_displacement",
                          "punch_displacement")),
    "force": ("force", ("force", "blocking_force")),
}

#: kind of a data set from the columns it has
KINDS: dict[frozenset, str] = {
    frozenset({"voltage", "stroke"}): "voltage_stroke",
    frozenset({"stroke", "force"}): "stroke_force",
    frozenset({"voltage", "force"}): "voltage_force",
    frozenset({"voltage", "stroke", "force"}): "joint",
}

#: units written by :func:`write_data` unless told otherwise
DEFAULT_UNITS = {"voltage": "kV", "stroke": "mm", "force": "mN"}

#: the columns of a time series (:class:`TimeSeriesData`): the time, one measured quantity,
#: and optionally the held voltage
TIME_COLUMNS: dict[str, tuple[str, tuple[str, ...]]] = {
    "time": ("time", ("time", "elapsed_time")),
    **COLUMNS,
}

#: kind of a time series from its measured column
TIME_KINDS = {"stroke": "creep", "force": "relaxation"}

#: units written by :func:`write_time_series` unless told otherwise
TIME_DEFAULT_UNITS = {"time": "s", **DEFAULT_UNITS}
_DEFAULT_UNITS_ALL = TIME_DEFAULT_UNITS

_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[\s*(?P<unit>[^\[\]]*?)\s*\])?\s*$")


@dataclass(frozen=True)
class MeasuredData:
    """Bench measurements in SI, one entry per data row.

    Two or three of ``voltage``, ``stroke`` and ``force`` make a data set; which
    ones decide its :attr:`kind`.

    Parameters
    ----------
    voltage : numpy.ndarray or None, optional
        Voltage on the bottom membrane [V], >= 0.
    stroke : numpy.ndarray or None, optional
        Free stroke (apical displacement of the top membrane) [m]; for stroke-force
        data the punch position below the rest apex [m].
    force : numpy.ndarray or None, optional
        Blocking force on the punch [N] (voltage off, or at the row's voltage).
    source : str, default "data"
        File name (or a label), for messages.
    units : dict, optional
        Column -> unit as written in the file.
    lines : numpy.ndarray, optional
        Line number in the file of each row (1-based); 1, 2, ... by default.
    comments : tuple of str, default ()
        The comment lines of the file, without "#".
    skipped : tuple of (int, str), default ()
        Rows of the file that were not read: (line, reason) each, e.g. (9, "status
        beyond_max_voltage") or (11, "empty stroke").

    Raises
    ------
    hcde.errors.DataError
        If the columns do not make a data set, differ in length, are empty, hold
        non-finite values, or a voltage is negative.
    """

    voltage: np.ndarray | None = None
    stroke: np.ndarray | None = None
    force: np.ndarray | None = None
    source: str = "data"  #: file name (or a label), for messages
    units: dict = field(default_factory=dict)  #: column -> unit as written in the file
    lines: np.ndarray | None = None  #: line number in the file of each row (1-based)
    comments: tuple[str, ...] = ()  #: the comment lines of the file, without "#"
    #: rows of the file that were not read: (line, reason) each, e.g. (9, "status
    #: beyond_max_voltage") or (11, "empty stroke")
    skipped: tuple[tuple[int, str], ...] = ()

    def __post_init__(self):
        present = self.columns
        if frozenset(present) not in KINDS:
            raise DataError(
                f"{self.source}: needs two of the columns voltage, stroke, force "
                f"(got {', '.join(present) or 'none'})"
            )
        n = {len(getattr(self, c)) for c in present}
        if len(n) != 1:
            raise DataError(f"{self.source}: columns of different lengths")
        if next(iter(n)) == 0:
            raise DataError(f"{self.source}: no data rows")
        for c in present:
            values = np.asarray(getattr(self, c), dtype=float)
            if not np.all(np.isfinite(values)):
                raise DataError(f"{self.source}: column {c} has non-finite values")
            object.__setattr__(self, c, values)
        if self.voltage is not None and np.any(self.voltage < 0):
            i = int(np.argmax(self.voltage < 0))
            raise DataError(f"{self._where(i)}: voltage must be >= 0, got "
                            f"{quoted(self.voltage[i], 'voltage')}")
        if self.lines is None:
            object.__setattr__(self, "lines", np.arange(1, len(self) + 1))

    def _where(self, i: int) -> str:
        line = int(self.lines[i]) if self.lines is not None else i + 1
        return f"{self.source} line {line}"

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns present, in the order voltage, stroke, force."""
        return tuple(c for c in COLUMNS if getattr(self, c) is not None)

    @property
    def kind(self) -> str:
        """``"voltage_stroke"``, ``"stroke_force"``, ``"voltage_force"`` or ``"joint"``."""
        return KINDS[frozenset(self.columns)]

    def __len__(self) -> int:
        return len(getattr(self, self.columns[0]))

    def take(self, index) -> MeasuredData:
        """The rows at some indices, e.g. a bootstrap resample.

        Parameters
        ----------
        index : array_like of int
            Row indices (repeats allowed).

        Returns
        -------
        MeasuredData
            The rows, with their line numbers, source, units and comments.
        """
        index = np.asarray(index, dtype=int)
        cols = {c: getattr(self, c)[index] for c in self.columns}
        return MeasuredData(**cols, source=self.source, units=dict(self.units),
                            lines=self.lines[index], comments=self.comments,
                            skipped=self.skipped)

    def skipped_message(self) -> str:
        """One line counting the skipped rows by reason, with their lines.

        Returns
        -------
        str
            E.g. ``"skipped 3 rows with status beyond_max_voltage (lines 9-11)"``;
            ``""`` if none.
        """
        return skipped_message(self.skipped)


def skipped_message(skipped) -> str:
    """One line counting skipped rows by reason, with their lines."""
    if not skipped:
        return ""
    by_reason: dict[str, list[int]] = {}
    for line, reason in skipped:
        by_reason.setdefault(reason, []).append(int(line))
    parts = []
    for reason, lines in by_reason.items():
        # reasons are "status X" or "empty COLUMN[, COLUMN]"
        what = reason if reason.startswith("status ") else f"an {reason} cell"
        shown = ", ".join(str(n) for n in lines[:8]) + (", ..." if len(lines) > 8 else "")
        plural = "s" if len(lines) > 1 else ""
        parts.append(f"{len(lines)} row{plural} with {what} (line{plural} {shown})")
    total = len(skipped)
    return f"skipped {total} row{'s' if total > 1 else ''}: " + "; ".join(parts)


# --- reading -----------------------------------------------------------------------------


def _canonical(name: str, columns: dict = COLUMNS) -> str | None:
    key = re.sub(r"[\s\-]+", "_", name.strip().lower())
    for column, (_, names) in columns.items():
        if key in names:
            return column
    return None


def _check_misformed(cell: str, where: str, columns: dict = COLUMNS) -> None:
    """Raise for a known column name with its unit in a wrong form (``force (mN)``,
    ``Force_mN``, ``force [mN] peak``); other unknown columns are left alone."""
    names = sorted(((n, c) for c, (_, ns) in columns.items() for n in ns),
                   key=lambda nc: -len(nc[0]))
    for name, column in names:
        pattern = r"\s*" + r"[\s_\-]+".join(map(re.escape, name.split("_"))) + \
            r"(?![a-z])[\s_\-]*(?P<rest>.*?)\s*$"
        match = re.match(pattern, cell, flags=re.IGNORECASE)
        if match is None:
            continue
        rest = match["rest"]
        looks_like_unit = bool(rest) and rest[0] in "([{"
        if rest and not looks_like_unit:
            try:
                parse_quantity(f"1 {rest}", columns[column][0], column)
                looks_like_unit = True
            except Exception:  # noqa: BLE001 - any failure: not a unit
                looks_like_unit = False
        if looks_like_unit:
            raise DataError(
                f"{where}: looks like the {column} column, but the header is not "
                f"'NAME [UNIT]'; write it e.g. '{column} [{_DEFAULT_UNITS_ALL[column]}]'")
        return


def _parse_header(cells: list[str], source: str, line: int,
                  columns: dict = COLUMNS) -> dict[str, tuple[int, str, float]]:
    """column -> (index, unit text, SI factor) for the recognised columns."""
    found: dict[str, tuple[int, str, float]] = {}
    for j, cell in enumerate(cells):
        where = f"{source} line {line}, column {j + 1} ({cell.strip()})"
        match = _HEADER.match(cell)
        name = match["name"] if match else cell
        column = _canonical(name, columns)
        if column is None:
            _check_misformed(cell, where, columns)
            continue  # a column hcde does not use
        kind = columns[column][0]
        unit = match["unit"] if match else None
        if column in found:
            raise DataError(f"{where}: a second {column} column (the first is column "
                            f"{found[column][0] + 1})")
        if not unit:
            raise DataError(
                f"{where}: the header gives no unit; write it in brackets, e.g. "
                f"'{column} [{_DEFAULT_UNITS_ALL[column]}]'"
            )
        try:
            factor = parse_quantity(f"1 {unit}", kind, column)
        except UnitError as exc:
            message = str(exc)
            message = message[len(column) + 2:] if message.startswith(f"{column}: ") else message
            message = message.replace(f"'1 {unit}'", repr(unit))
            raise DataError(f"{where}: unit mismatch: {message}") from None
        found[column] = (j, unit, factor)
    return found


def read_data(path: str | os.PathLike) -> MeasuredData:
    """Read a measured-data CSV file (see the module docstring) into SI arrays.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file, with units in its header.

    Returns
    -------
    MeasuredData
        The data in SI; failed rows skipped and counted.

    Raises
    ------
    hcde.errors.DataError
        For a malformed file: one line naming the file, the line and the column.
    """
    path = Path(path)
    return parse_data(_read_text(path), source=path.name)


def _split_lines(text: str, source: str):
    """(header line, header cells, [(line, cells)], comments) of a data file's text."""
    header = None
    rows: list[tuple[int, list[str]]] = []
    comments: list[str] = []
    for number, raw in enumerate(io.StringIO(text), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            comments.append(line[1:].strip())
            continue
        try:
            cells = next(csv.reader([line], skipinitialspace=True))
        except csv.Error as exc:
            raise DataError(f"{source} line {number}: not valid CSV: {exc}") from None
        if header is None:
            header = (number, cells)
        else:
            rows.append((number, cells))
    if header is None:
        raise DataError(f"{source}: empty file (no header line such as "
                        "'voltage [kV], stroke [mm]')")
    return header[0], header[1], rows, comments


def parse_data(text: str, *, source: str = "data") -> MeasuredData:
    """Parse the text of a data file (see :func:`read_data`).

    Parameters
    ----------
    text : str
        The text of a data file.
    source : str, default "data"
        Names the text in errors.

    Returns
    -------
    MeasuredData
        The data in SI; failed rows skipped and counted.

    Raises
    ------
    hcde.errors.DataError
        For malformed text: one line naming the source, the line and the column.

    Examples
    --------
    >>> from hcde.io.data import parse_data
    >>> data = parse_data("voltage [kV], stroke [mm]\\n1.0, 0.1\\n2.0, 0.3\\n")
    >>> data.kind, data.voltage.tolist()
    ('voltage_stroke', [1000.0, 2000.0])
    """
    header_line, header_cells, rows, comments = _split_lines(text, source)
    found = _parse_header(header_cells, source, header_line)
    if frozenset(found) not in KINDS:
        have = ", ".join(f"{c!r}" for c in (h.strip() for h in header_cells) if c)
        missing = [c for c in COLUMNS if c not in found]
        raise DataError(
            f"{source} line {header_line}: needs two of the columns voltage, stroke, force "
            f"with units (missing {', '.join(missing)}; the header has {have})"
        )
    if not rows:
        raise DataError(f"{source}: no data rows after the header (line {header_line})")
    values, lines, skipped = _read_rows(rows, found, header_cells, header_line, source)
    return MeasuredData(
        **{c: np.array(v) for c, v in values.items()}, source=source,
        units={c: found[c][1] for c in found}, lines=np.array(lines, dtype=int),
        comments=tuple(comments), skipped=tuple(skipped),
    )


def _read_rows(rows, found: dict, header_cells: list[str], header_line: int, source: str):
    """({column: [SI values]}, [line], [(line, reason)]) of the data rows; rows that did not
    succeed (a status not ok, an empty cell in a recognised column) are skipped."""
    width = len(header_cells)
    status_column = _status_column(header_cells)
    values = {c: [] for c in found}
    lines: list[int] = []
    skipped: list[tuple[int, str]] = []
    for number, cells in rows:
        if len(cells) != width:
            raise DataError(f"{source} line {number}: {len(cells)} cells, but the header "
                            f"(line {header_line}) has {width} columns")
        reason = _skip_reason(cells, found, status_column)
        if reason:
            skipped.append((number, reason))
            continue
        lines.append(number)
        for column, (j, unit, factor) in found.items():
            where = f"{source} line {number}, column {j + 1} ({header_cells[j].strip()})"
            values[column].append(_cell_value(cells[j].strip(), where, column, unit) * factor)
    if not lines:
        raise DataError(f"{source}: no data rows to read ({skipped_message(skipped)})")
    return values, lines, skipped


def _status_column(header_cells: list[str]) -> int | None:
    """Index of a ``status`` column (as ``hcde experiment`` writes), or None."""
    for j, cell in enumerate(header_cells):
        if cell.strip().lower() == "status":
            return j
    return None


def _skip_reason(cells: list[str], found: dict, status_column: int | None) -> str:
    """Why a row is not a measurement ("status beyond_max_voltage", "empty stroke"), or ""."""
    if status_column is not None:
        status = cells[status_column].strip()
        if status.lower() != "ok":
            return f"status {status or '(empty)'}"
    empty = [column for column, (j, _, _) in found.items() if not cells[j].strip()]
    return f"empty {', '.join(empty)}" if empty else ""


def _cell_value(cell: str, where: str, column: str, unit: str) -> float:
    """The number in one cell (in the header's unit); a one-line DataError otherwise."""
    try:
        value = float(cell)
    except ValueError:
        hint = ""
        if re.match(r"^[+-]?\d+,\d+$", cell):
            hint = "; write a decimal point, not a decimal comma"
        elif re.match(r"^[+-]?[\d.]+(e[+-]?\d+)?\s*\S+$", cell, re.IGNORECASE):
            hint = f"; give the unit in the header ('{column} [{unit}]'), not in the cell"
        raise DataError(f"{where}: cannot read {cell!r} as a number{hint}") from None
    if not math.isfinite(value):
        raise DataError(f"{where}: {cell!r} is not a finite number")
    return value


# --- time series -------------------------------------------------------------------------


@dataclass(frozen=True)
class TimeSeriesData:
    """A measured time series in SI: creep or force relaxation after a step at t = 0.

    time : ndarray  time since the step [s], > 0 and increasing
    stroke : ndarray or None  creep: the stroke (apical displacement of the top membrane
        from the rest state before the step) under a step voltage held from t = 0 [m]
    force : ndarray or None  relaxation: the force on a punch pressed at t = 0 and held [N]
    voltage : float or None  the held voltage, from a ``voltage`` column constant in time
        [V]; None when the file has no such column (give it to the fit)

    Exactly one of ``stroke`` and ``force``. The other fields are those of
    :class:`MeasuredData` (``source``, ``units``, ``lines``, ``comments``, ``skipped``).
    """

    time: np.ndarray
    stroke: np.ndarray | None = None
    force: np.ndarray | None = None
    voltage: float | None = None
    source: str = "data"
    units: dict = field(default_factory=dict)
    lines: np.ndarray | None = None
    comments: tuple[str, ...] = ()
    skipped: tuple[tuple[int, str], ...] = ()

    def __post_init__(self):
        if (self.stroke is None) == (self.force is None):
            raise DataError(f"{self.source}: a time series needs exactly one of the columns "
                            "stroke (creep) and force (relaxation)")
        t = np.asarray(self.time, dtype=float).ravel()
        y = np.asarray(self.values, dtype=float).ravel()
        if t.size == 0:
            raise DataError(f"{self.source}: no data rows")
        if t.size != y.size:
            raise DataError(f"{self.source}: columns of different lengths")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
            raise DataError(f"{self.source}: non-finite values")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, self.quantity, y)
        if self.lines is None:
            object.__setattr__(self, "lines", np.arange(1, t.size + 1))
        if np.any(t <= 0):
            i = int(np.argmax(t <= 0))
            raise DataError(f"{self.source} line {int(self.lines[i])}: time must be > 0 (the "
                            f"step is applied at t = 0), got {t[i]:g} s; remove the rows "
                            "at or before the step")
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0)) + 1
            raise DataError(f"{self.source} line {int(self.lines[i])}: times must increase "
                            f"({t[i]:g} s after {t[i - 1]:g} s)")
        if self.voltage is not None:
            v = float(self.voltage)
            if not (math.isfinite(v) and v >= 0):
                raise DataError(f"{self.source}: voltage must be >= 0, got "
                                f"{quoted(v, 'voltage') if math.isfinite(v) else repr(v)}")
            object.__setattr__(self, "voltage", v)

    @property
    def quantity(self) -> str:
        """The measured column: ``"stroke"`` or ``"force"``."""
        return "stroke" if self.stroke is not None else "force"

    @property
    def values(self) -> np.ndarray:
        """The measured quantity [m or N]."""
        return self.stroke if self.stroke is not None else self.force

    @property
    def kind(self) -> str:
        """``"creep"`` (stroke) or ``"relaxation"`` (force)."""
        return TIME_KINDS[self.quantity]

    @property
    def window(self) -> tuple[float, float]:
        """(first, last) sample time [s]."""
        return float(self.time[0]), float(self.time[-1])

    def __len__(self) -> int:
        return int(self.time.size)

    def take(self, index) -> TimeSeriesData:
        """The rows at ``index`` (strictly increasing integers: the times must increase)."""
        index = np.asarray(index, dtype=int)
        return replace(self, time=self.time[index],
                       **{self.quantity: self.values[index]}, lines=self.lines[index])

    def skipped_message(self) -> str:
        """``"skipped 2 rows: ..."``; ``""`` if none."""
        return skipped_message(self.skipped)


class _VaryingVoltage(DataError):
    """A voltage column that changes: not a time series after a step."""


def _held_voltage(values, lines, source: str) -> float:
    """The one value of a voltage column that must be constant in time [V]."""
    v = np.asarray(values, float)
    spread = float(np.max(v) - np.min(v))
    if spread > 1e-9 * max(float(np.max(np.abs(v))), 1.0):
        i = int(np.argmax(np.abs(v - v[0]) > 1e-9 * max(abs(v[0]), 1.0)))
        raise _VaryingVoltage(f"{source} line {int(lines[i])}: the voltage of a time series must be "
                        f"held constant (a step at t = 0), but it changes from "
                        f"{quoted(v[0], 'voltage')} to {quoted(v[i], 'voltage')}")
    return float(v[0])


def time_series_columns(header_cells: list[str], source: str = "data",
                        line: int = 1) -> dict | None:
    """The recognised columns of a header if it is a time series, else None.

    A time series has a ``time`` column and exactly one of ``stroke`` and ``force``
    (a ``voltage`` column is allowed; it must be constant, which the reader checks).
    A file with a time stamp beside two measured columns is bench data, as before.
    """
    found = _parse_header(header_cells, source, line, TIME_COLUMNS)
    if "time" not in found:
        return None
    measured = [c for c in ("stroke", "force") if c in found]
    return found if len(measured) == 1 else None


def parse_time_series(text: str, *, source: str = "data") -> TimeSeriesData:
    """Parse the text of a time-series file (see :func:`read_time_series`)."""
    header_line, header_cells, rows, comments = _split_lines(text, source)
    found = time_series_columns(header_cells, source, header_line)
    if found is None:
        have = ", ".join(f"{c!r}" for c in (h.strip() for h in header_cells) if c)
        raise DataError(f"{source} line {header_line}: a time series needs the columns time "
                        f"and one of stroke, force, with units (the header has {have})")
    if not rows:
        raise DataError(f"{source}: no data rows after the header (line {header_line})")
    values, lines, skipped = _read_rows(rows, found, header_cells, header_line, source)
    quantity = "stroke" if "stroke" in found else "force"
    voltage = (_held_voltage(values["voltage"], lines, source) if "voltage" in found else None)
    return TimeSeriesData(time=np.array(values["time"]), **{quantity: np.array(values[quantity])},
                          voltage=voltage, source=source,
                          units={c: found[c][1] for c in found},
                          lines=np.array(lines, dtype=int), comments=tuple(comments),
                          skipped=tuple(skipped))


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise DataError(f"{path}: data file not found") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read data file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: data file is not UTF-8 text ({exc.reason} at byte "
                        f"{exc.start})") from None


def read_time_series(path: str | os.PathLike) -> TimeSeriesData:
    """Read a time-series CSV file into SI arrays::

        # creep of actuator 3 under a step of 2.8 kV at t = 0
        time [s], stroke [mm], voltage [kV]
        0.05, 0.467, 2.8
        0.1, 0.471, 2.8

    Columns: ``time`` (> 0, increasing: the time since the step), one of ``stroke``
    (creep) and ``force`` (force relaxation), optionally ``voltage`` (constant);
    rows with a status not ``ok`` or an empty cell are skipped and counted, as in
    :func:`read_data`.
    """
    path = Path(path)
    return parse_time_series(_read_text(path), source=path.name)


def read_measurements(path: str | os.PathLike) -> MeasuredData | TimeSeriesData:
    """A data file as :class:`TimeSeriesData` when it is a time series (a ``time`` column,
    one of stroke, force (:func:`time_series_columns`) and no voltage column that changes),
    else as :class:`MeasuredData` (:func:`read_data`)."""
    path = Path(path)
    text = _read_text(path)
    try:
        header_line, header_cells, _, _ = _split_lines(text, path.name)
        series = time_series_columns(header_cells, path.name, header_line) is not None
    except DataError:
        series = False  # let the bench reader give its own message
    if series:
        try:
            return parse_time_series(text, source=path.name)
        except _VaryingVoltage:
            pass  # a time stamp on a voltage sweep: bench data
    return parse_data(text, source=path.name)


def time_series_text(data: TimeSeriesData, *, units: dict | None = None, comments=()) -> str:
    """The CSV text of ``data`` (default units s, mm, mN, kV), readable by
    :func:`read_time_series`; a held voltage is written as a constant column."""
    units = {**TIME_DEFAULT_UNITS, **(units or {})}
    cols = ["time", data.quantity] + (["voltage"] if data.voltage is not None else [])
    factors = {c: parse_quantity(f"1 {units[c]}", TIME_COLUMNS[c][0], c) for c in cols}
    arrays = [data.time, data.values]
    if data.voltage is not None:
        arrays.append(np.full(len(data), data.voltage))
    out = io.StringIO()
    for line in comments:
        out.write(f"# {line}\n")
    out.write(", ".join(f"{c} [{units[c]}]" for c in cols) + "\n")
    for row in zip(*(a / factors[c] for a, c in zip(arrays, cols)), strict=True):
        out.write(", ".join(f"{v:.10g}" for v in row) + "\n")
    return out.getvalue()


def write_time_series(path, data: TimeSeriesData, *, units: dict | None = None,
                      comments=()) -> None:
    """Write ``data`` as a CSV file with units in the headers (atomically)."""
    atomic_write_text(path, time_series_text(data, units=units, comments=comments))


# --- writing -----------------------------------------------------------------------------


def data_text(data: MeasuredData, *, units: dict | None = None, comments=()) -> str:
    """The CSV text of ``data`` in ``units`` (default kV, mm, mN), readable by :func:`read_data`."""
    units = {**DEFAULT_UNITS, **(units or {})}
    factors = {c: parse_quantity(f"1 {units[c]}", COLUMNS[c][0], c) for c in data.columns}
    out = io.StringIO()
    for line in comments:
        out.write(f"# {line}\n")
    out.write(", ".join(f"{c} [{units[c]}]" for c in data.columns) + "\n")
    arrays = [getattr(data, c) / factors[c] for c in data.columns]
    for row in zip(*arrays, strict=True):
        out.write(", ".join(f"{v:.10g}" for v in row) + "\n")
    return out.getvalue()


def write_data(path, data: MeasuredData, *, units: dict | None = None, comments=()) -> None:
    """Write data as a CSV file with units in the headers (atomically).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write; it appears whole or not at all.
    data : MeasuredData
        The data, SI.
    units : dict, optional
        Column -> unit to write it in (default kV, mm, mN).
    comments : sequence of str, default ()
        Comment lines written first, each after "# ".
    """
    atomic_write_text(path, data_text(data, units=units, comments=comments))


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: never half a file."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path, payload: bytes) -> None:
    """Write ``payload`` to ``path`` through a temporary file in the same directory and a rename.

    A ``path`` that exists and is not a regular file (``/dev/stdout``, a named pipe,
    ``/dev/full``) is written straight through instead: renaming over it would replace
    the device. Either way every byte is flushed before this returns, so that a full
    disk (ENOSPC) raises here rather than being lost in a close at exit.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        _write_through(path, payload)
        return
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would make the file private
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _write_through(path: Path, payload: bytes) -> None:
    with open(path, "wb") as handle:
        handle.write(payload)
        handle.flush()
        with contextlib.suppress(OSError):  # EINVAL: a pipe or a terminal cannot fsync
            os.fsync(handle.fileno())


def _named(path, option: str):
    """``path`` unless it is empty (``Path("")`` is the current directory: an empty --out
    would write there, or nothing, without saying so)."""
    if not str(path).strip():
        raise DataError(f"{option}: must be a file or directory name, got {str(path)!r}")
    return path


def write_output(path, payload: str | bytes, *, option: str = "--out") -> None:
    """Write one output file (see :func:`atomic_write_bytes`); any OSError (a directory in
    the way, no permission, a full disk) becomes a one-line DataError naming ``option``."""
    path = Path(_named(path, option))
    data = payload.encode("utf-8") if isinstance(payload, str) else payload
    if str(path).endswith(("/", "\\")) or path.is_dir():
        raise DataError(f"{option}: give a file name, not a directory ({str(path)!r})")
    try:
        if not path.parent.exists():
            path.parent.mkdir(parents=True)
        atomic_write_bytes(path, data)
    except OSError as exc:
        raise DataError(f"{option}: cannot write {str(path)!r}: "
                        f"{exc.strerror or type(exc).__name__}") from None


def output_directory(path, *, option: str = "--out") -> Path:
    """The directory ``path``, created if needed; a one-line DataError naming ``option`` if
    it is a file, cannot be created or is not writable."""
    path = Path(_named(path, option))
    if path.exists() and not path.is_dir():
        raise DataError(f"{option}: {str(path)!r} exists and is not a directory; give a "
                        "directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DataError(f"{option}: cannot create the directory {str(path)!r}: "
                        f"{exc.strerror or type(exc).__name__}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise DataError(f"{option}: the directory {str(path)!r} is not writable")
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class StagedOutputs:
    """A set of output files written together: all appear in ``directory``, or none.

    >>> with StagedOutputs("out") as stage:
    ...     stage.write_text("fit.json", text)
    ...     figure.savefig(stage.path("fit.png"))

    Files are written into a hidden staging directory inside ``directory``; when
    the block ends without an exception they are renamed into place, otherwise
    the staging directory is removed and ``directory`` keeps what it had.
    ``directory`` is created if needed (and removed again on failure if it was
    created here and is empty).
    """

    def __init__(self, directory):
        self.directory = Path(directory)
        self._stage: Path | None = None
        self._names: list[str] = []
        self._created = False

    def __enter__(self) -> StagedOutputs:
        if self.directory.exists() and not self.directory.is_dir():
            raise DataError(f"{self.directory}: output path exists and is not a directory")
        if not self.directory.exists():
            try:
                self.directory.mkdir(parents=True)
            except OSError as exc:
                raise DataError(f"{self.directory}: cannot create the output directory: "
                                f"{exc.strerror or exc}") from None
            self._created = True
        try:
            self._stage = Path(tempfile.mkdtemp(prefix=".hcde-staging-", dir=self.directory))
        except OSError as exc:
            raise DataError(f"{self.directory}: cannot write in the output directory: "
                            f"{exc.strerror or exc}") from None
        return self

    def path(self, name: str) -> Path:
        """Where to write output ``name`` (a file name, no directories) while staging."""
        if Path(name).name != name:
            raise ValueError(f"output name must be a plain file name, got {name!r}")
        if name not in self._names:
            self._names.append(name)
        return self._stage / name

    def write_text(self, name: str, text: str) -> None:
        try:
            self.path(name).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise DataError(f"{self.directory}: cannot write {name}: "
                            f"{exc.strerror or exc}") from None

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                missing = [n for n in self._names if not (self._stage / n).exists()]
                if missing:
                    raise DataError(f"{self.directory}: outputs not written: {', '.join(missing)}")
                for name in self._names:
                    os.replace(self._stage / name, self.directory / name)
        except OSError as exc:
            raise DataError(f"{self.directory}: cannot move the outputs into place: "
                            f"{exc.strerror or exc}") from None
        finally:
            shutil.rmtree(self._stage, ignore_errors=True)
            if exc_type is not None and self._created:
                with contextlib.suppress(OSError):
                    self.directory.rmdir()
        return False


__all__ = [
    "COLUMNS",
    "DEFAULT_UNITS",
    "KINDS",
    "SI_UNITS",
    "MeasuredData",
    "StagedOutputs",
    "TIME_COLUMNS",
    "TIME_DEFAULT_UNITS",
    "TIME_KINDS",
    "TimeSeriesData",
    "atomic_write_bytes",
    "atomic_write_text",
    "data_text",
    "output_directory",
    "parse_data",
    "read_data",
    "read_measurements",
    "read_time_series",
    "skipped_message",
    "time_series_columns",
    "time_series_text",
    "write_data",
    "write_output",
    "write_time_series",
]
