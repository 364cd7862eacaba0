"""What every front end prints: JSON that every parser reads, and progress on stderr.

The command line and the explorer print their answers through :func:`print_json` (or
:func:`json_text`), so that ``hcde solve --json`` and ``GET /api/solve`` give the same
text to the byte; long work shows a :func:`progress_bar` on stderr.
"""

from __future__ import annotations

import json
import math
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


__all__ = ["NOTICES", "PROGRESS", "clean", "json_text", "notice", "print_json", "progress_bar",
           "progress_shown", "set_progress"]
