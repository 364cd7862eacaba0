"""What every front end prints: JSON that every parser reads, and progress on stderr.

The command line and the explorer print their answers through :func:`print_json` (or
:func:`json_text`), so that ``hcde solve --json`` and ``GET /api/solve`` give the same
text to the byte; long work shows a :func:`progress_bar` on stderr.
"""

from __future__ import annotations

import json
import math
import os
import sys

import numpy as np


def clean(value):
    """``value`` made JSON-ready: numpy scalars and arrays as Python numbers and lists,
    NaN and inf as None (so that every parser reads it)."""
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    return value


def json_text(obj) -> str:
    """The JSON text :func:`print_json` prints (with its final newline)."""
    return json.dumps(clean(obj), indent=2, allow_nan=False) + "\n"


def print_json(obj) -> None:
    """JSON on stdout; NaN and inf become null so that every parser reads it."""
    sys.stdout.write(json_text(obj))


#: whether progress (bars and notices such as the first-compile message) is shown on stderr:
#: None on a terminal only (the default), True always, False never (``--no-progress``)
PROGRESS: dict[str, bool | None] = {"shown": None}


def set_progress(shown: bool | None) -> None:
    """Show progress on stderr always (True), never (False) or on a terminal only (None)."""
    PROGRESS["shown"] = shown


def progress_shown() -> bool:
    """Whether progress is shown now (see :func:`set_progress`)."""
    shown = PROGRESS["shown"]
    return sys.stderr.isatty() if shown is None else bool(shown)


def csv_text(columns: dict, *, float_format: str = "%.15g") -> str:
    """The CSV text of a table given as columns, as pandas' ``to_csv(index=False)`` writes it.

    A column at a time: a float column (a numpy array of floats) is formatted with
    ``float_format`` in one pass, NaN as an empty field; any other column is a sequence
    of bools, strings or None (an empty field). Fields are quoted where they must be
    (as csv.QUOTE_MINIMAL quotes them) and lines end with ``os.linesep``, as pandas ends
    them; the text is that of ``pandas.DataFrame(columns).to_csv(index=False, float_format=...)`` to the
    byte, without pandas.

    Parameters
    ----------
    columns : dict
        label -> column (numpy array of floats, or a sequence of bool, str or None), all
        of one length.
    float_format : str, default "%.15g"
        The format of a float.

    Returns
    -------
    str
    """
    labels = list(columns)
    if not labels:
        return ""
    lists, formats, floats, is_float = [], [], [], []
    for values in columns.values():
        is_float.append(isinstance(values, np.ndarray) and values.dtype.kind == "f")
        if is_float[-1]:
            lists.append(values.tolist())
            formats.append(float_format)
            floats.append(values)
        else:
            lists.append([_csv_field("" if v is None else str(v)) for v in values])
            formats.append("%s")
    # one format per row, all its fields at once; a row with a NaN field by field (empty)
    row = ",".join(formats)
    nan_rows = (np.flatnonzero(np.isnan(np.column_stack(floats)).any(axis=1)).tolist()
                if floats and len(floats[0]) else [])
    lines = [",".join(_csv_field(label) for label in labels)]
    lines += [row % fields for fields in zip(*lists)]
    for i in nan_rows:
        lines[i + 1] = ",".join(("" if v != v else float_format % v) if f else v
                                for f, v in zip(is_float, (column[i] for column in lists)))
    end = os.linesep
    return end.join(lines) + end


def _csv_field(text: str) -> str:
    """A CSV field quoted as csv.QUOTE_MINIMAL quotes it."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def progress_bar(total: int | None, desc: str, *, disable: bool | None = None,
                 unit: str = "it"):
    """A tqdm bar on stderr (``total`` None: a count without an end), shown as
    :func:`progress_shown` says unless ``disable`` is given."""
    from tqdm import tqdm  # lazy: tqdm costs ~50 ms at import, and most commands are quick

    if disable is None:
        disable = not progress_shown()
    # no monitor thread: hcde's bars are updated often, and a process with a second thread
    # cannot safely fork (hcde reproduce draws in a forked process)
    tqdm.monitor_interval = 0
    return tqdm(total=total, desc=desc, disable=disable, file=sys.stderr, leave=False, unit=unit)


def notice(text: str) -> None:
    """One line on stderr for a person waiting (e.g. "compiling the kernels, first run
    only"): written above any progress bar, and not at all when progress is hidden."""
    if not progress_shown():
        return
    from tqdm import tqdm  # lazy: tqdm costs ~50 ms at import, and most commands are quick

    tqdm.write(text.rstrip("\n"), file=sys.stderr)


class _Notices:
    """A text stream whose lines go to :func:`notice`."""

    def write(self, text: str) -> int:
        for line in text.splitlines():
            if line.strip():
                notice(line)
        return len(text)

    def flush(self) -> None:
        sys.stderr.flush()


#: a text stream for a message that should behave like progress (:func:`notice`): e.g.
#: ``print(message, file=NOTICES)``, or the first-compile message's stream
NOTICES = _Notices()


def with_normalized_twins(out: dict, design, units: dict, *, nested: bool = False) -> dict:
    """``out`` with ``name_normalized`` beside each key of ``units`` (a number or a list of
    numbers; None and non-finite values stay None), in the order of the keys.

    Parameters
    ----------
    out : dict
        The JSON-ready answer, SI.
    design : ActuatorDesign
        The design whose units normalise it.
    units : dict
        key -> function of the design giving the key's unit (its SI value per normalised one).
    nested : bool, default False
        Twin the keys of nested tables and of lists of tables too. A key whose twin is
        there already (a state's report) is left as it is.

    Returns
    -------
    dict
        A new dict; ``out`` is not changed.
    """

    def scaled(value, unit):
        if hasattr(value, "tolist"):  # a numpy array or scalar: its plain numbers
            value = value.tolist()
        if isinstance(value, (list, tuple)):
            return [scaled(v, unit) for v in value]
        if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
            return None
        return value / unit if math.isfinite(value) else None

    def twin(obj):
        if isinstance(obj, dict):
            return with_normalized_twins(obj, design, units, nested=True)
        if isinstance(obj, list) and obj and all(isinstance(v, dict) for v in obj):
            return [twin(v) for v in obj]
        return obj

    twinned = {}
    for key, value in out.items():
        twinned[key] = twin(value) if nested else value
        if key in units and key + "_normalized" not in out:
            twinned[key + "_normalized"] = scaled(value, units[key](design))
    return twinned


__all__ = ["NOTICES", "PROGRESS", "clean", "csv_text", "json_text", "notice", "print_json",
           "progress_bar", "progress_shown", "set_progress", "with_normalized_twins"]
