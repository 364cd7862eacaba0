"""The allowed range of every count, duration and tolerance an input can set.

One table, :data:`RANGES`, bounds the work a single input can ask for: how many states,
output times, time steps, frequencies or mesh cells, how long a time run lasts and how
tight its tolerance is. The Python API checks its arguments against it
(:func:`check`), and the command line, the design and survey files and the explorer's
queries check theirs against the same entries, so that each refuses an input with the
same one-line message, naming the field and its range::

    points: must be an integer in [1, 10000], got 100000000
    --rtol: must be a number in [1e-12, 0.5], got 0.0

Voltages carry no sign anywhere in hcde: the ideal dielectric's stress depends on the
square of the voltage, so -V acts as +V, and every voltage (a load, a waveform, a bias, a
measured one) is taken >= 0 (a bipolar drive is given as its magnitude, e.g. a table).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from hcde import units
from hcde.errors import ConfigError


@dataclass(frozen=True)
class Range:
    """An allowed range of one input, low <= value <= high.

    Parameters
    ----------
    low, high : float
        The ends of the range (in ``unit``); ``high`` may be ``math.inf``.
    integer : bool, default False
        Whether the value is a count (an integer).
    unit : str, default ""
        The SI unit of the value, for the message ("s", "V", "Hz"); "" for a pure number.
    low_open : bool, default False
        Whether ``low`` itself is excluded.
    what : str, default ""
        What the value counts or measures, one line (for the docs).
    """

    low: float
    high: float
    integer: bool = False
    unit: str = ""
    low_open: bool = False
    what: str = ""

    def text(self) -> str:
        """The range in words.

        Returns
        -------
        str
            E.g. ``an integer in [1, 10000]``, ``a time in [1e-09 s, 1e+09 s]``.
        """
        noun = {"": "a number", "s": "a time", "V": "a voltage", "Hz": "a frequency",
                "V/m": "a field"}.get(self.unit, "a value")
        if self.integer:
            noun = "an integer"
        unit, factor = _text_unit(self.unit)
        u = f" {unit}" if unit else ""
        low, high = self.low * factor, self.high * factor
        if math.isinf(self.high):
            sign = ">" if self.low_open else ">="
            return f"{noun} {sign} {_number(low, self.integer)}{u}"
        left = "(" if self.low_open else "["
        return (f"{noun} in {left}{_number(low, self.integer)}{u}, "
                f"{_number(high, self.integer)}{u}]")

    def quoted(self, value) -> str:
        """A value of this range as a message quotes it: in the text unit (kV, MV/m) with
        the SI value beside it, a plain number as it was given."""
        kind = _KINDS.get(self.unit)
        if kind is None or isinstance(value, numbers.Integral):
            return _shown(value) + (f" {self.unit}" if self.unit else "")
        return units.quoted(float(value), kind)

    def contains(self, value: float) -> bool:
        """Whether a number lies in the range (and is whole, for a count).

        Parameters
        ----------
        value : float
            The number, in the range's unit.

        Returns
        -------
        bool
            True where the value is allowed.
        """
        if not math.isfinite(value):
            return False
        if self.integer and value != int(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        return above and value <= self.high


#: the kind of quantity of the SI units whose text unit differs (kV, MV/m): ranges and values
#: in messages are written as the text output writes them
_KINDS = {"V": "voltage", "V/m": "field"}


def _text_unit(unit: str) -> tuple[str, float]:
    kind = _KINDS.get(unit)
    return units.TEXT_UNITS[kind] if kind is not None else (unit, 1.0)


def _number(x: float, integer: bool) -> str:
    if float(x).is_integer() and (integer or abs(x) < 1e6):
        return str(int(x))
    return f"{x:.6g}"


#: every bounded input: its key -> its range. The API's argument, the design file's key,
#: the command line's option and the explorer's query value of that meaning use the entry.
RANGES: dict[str, Range] = {
    "steps": Range(8, 100_000, integer=True,
                   what="RK4 steps per membrane shot (the grid of each membrane)"),
    "points": Range(2, 100_000, integer=True,
                    what="states of a path: a voltage or punch sweep, a cycle, a diagram"),
    "time_points": Range(1, 10_000, integer=True,
                         what="output times of a time run (creep, relax, drive); each "
                              "keeps the membranes' internal variables"),
    "time_steps": Range(1, 100_000, integer=True,
                        what="time steps of one time run (a cyclic drive's cycles x "
                             "steps per cycle; the stepper's own limit)"),
    "stored_values": Range(0, 50_000_000, integer=True,
                           what="internal variables kept at a time run's output times "
                                "(output times x branches x 3 x both membranes' nodes): 400 MB"),
    "voltages": Range(1, 1_000, integer=True,
                      what="voltages of a snap map (a creep to its end each)"),
    "cycles": Range(0, 10_000, low_open=True, what="periods of a sine drive"),
    "repeat": Range(1, 10_000, integer=True, what="repetitions of a waveform table"),
    "steps_per_cycle": Range(4, 100_000, integer=True,
                             what="time steps per period of a cyclic drive (its largest "
                                  "step is the period over this)"),
    "frequencies": Range(1, 100_000, integer=True,
                         what="frequencies of a frequency response"),
    "coefficient_states": Range(1, 64, integer=True,
                                what="states along the static branch at which a dynamic "
                                     "drive's mass and fluid damping are tabulated (a "
                                     "small-signal model each)"),
    "mesh_columns": Range(2, 512, integer=True, what="columns of the fluid's lens mesh"),
    "mesh_layers": Range(1, 128, integer=True, what="layers of the fluid's lens mesh"),
    "per_decade": Range(1, 1_000, integer=True,
                        what="creep grid points per decade of time in a fit"),
    "bootstrap": Range(0, 10_000, integer=True, what="bootstrap resamples of a fit"),
    "max_nfev": Range(1, 100_000, integer=True, what="model evaluations of a fit"),
    "starts": Range(1, 1_000, integer=True, what="starts of an optimisation"),
    "maxiter": Range(1, 100_000, integer=True, what="iterations of an optimisation"),
    "pareto": Range(0, 50, integer=True,
                    what="supply levels at which an optimisation refines its Pareto front"),
    "workers": Range(1, 1_024, integer=True, what="worker processes"),
    "chunk_size": Range(1, 1_000_000, integer=True, what="designs per task of a survey"),
    "seed": Range(0, 2**32 - 1, integer=True, what="seed of a random generator"),
    "duration": Range(1e-9, 1e9, unit="s",
                      what="length of a time run, and every output time of one (1 ns to "
                           "about 32 years)"),
    "rtol": Range(1e-12, 0.5, what="local tolerance of the time stepper or of a fit's "
                                   "model"),
    "voltage": Range(0, math.inf, unit="V",
                     what="a voltage: a load, a waveform's value, a bias (no sign: the "
                          "ideal dielectric depends on its square)"),
    "breakdown_field": Range(0, math.inf, unit="V/m", low_open=True,
                             what="a breakdown field, the limit of the peak true field"),
    "fold_margin": Range(0, math.inf,
                         what="an optimisation's margin of the maximum voltage: it must be at "
                              "least (1 + margin) x the operating one"),
    "port": Range(0, 65_535, integer=True, what="a TCP port on 127.0.0.1 (0: a free one)"),
    "grid_tolerance": Range(1e-13, 1e-2, what="largest estimated discretisation error of a "
                                              "state (hcde.actuator.grid)"),
}


def check(key: str, value, name: str | None = None, *, within: Range | None = None):
    """A value checked against its range.

    ``value`` is returned if it lies in the range of ``RANGES[key]`` (or ``within``);
    else a one-line :class:`~hcde.errors.ConfigError` names ``name`` and the range.

    Parameters
    ----------
    key : str
        The entry of :data:`RANGES`.
    value : int or float
        The value, in the entry's SI unit.
    name : str, optional
        The field as the caller's user wrote it (``"--points"``, ``"points"``); the key
        by default.
    within : Range, optional
        A narrower range to check instead (a front end's own cap, e.g. the explorer's).

    Returns
    -------
    int or float
        The value: an int for a count, else a float.

    Raises
    ------
    hcde.errors.ConfigError
        ``"{name}: must be {range}, got {value!r}"``.
    """
    rng = RANGES[key] if within is None else within
    name = key if name is None else name
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name}: must be {rng.text()}, got {value!r}")
    if rng.integer and not isinstance(value, numbers.Integral):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise ConfigError(f"{name}: must be {rng.text()}, got {value!r}")
    if not rng.contains(float(value)):
        raise ConfigError(f"{name}: must be {rng.text()}, got {rng.quoted(value)}")
    return int(value) if rng.integer else float(value)


def _shown(value) -> str:
    if isinstance(value, numbers.Integral):
        return str(int(value))
    return repr(float(value))


def parse(key: str, text, name: str | None = None, *, within: Range | None = None):
    """A value of ``RANGES[key]`` read from text and checked.

    The text is a command-line option or a query value: an integer for a count, else a
    plain number; then :func:`check`.

    Parameters
    ----------
    key : str
        The entry of :data:`RANGES`.
    text : str
        The text, a plain number (no unit).
    name : str, optional
        The field as the user wrote it; the key by default.
    within : Range, optional
        A narrower range to check instead.

    Returns
    -------
    int or float
        The value.

    Raises
    ------
    hcde.errors.ConfigError
        For text that is not such a number (``got '1e3'`` for a count), or one out of range.
    """
    rng = RANGES[key] if within is None else within
    name = key if name is None else name
    s = str(text).strip()
    try:
        value = int(s, 10) if rng.integer else float(s)
    except ValueError:
        raise ConfigError(f"{name}: must be {rng.text()}, got {str(text)!r}") from None
    return check(key, value, name, within=within)


def check_times(times, name: str = "times"):
    """Output times [s] of a time run as a checked float array.

    At least one, at most the ``time_points`` count, each in the ``duration`` range,
    increasing.

    Parameters
    ----------
    times : array_like
        The output times [s].
    name : str, default "times"
        The field as the user wrote it.

    Returns
    -------
    numpy.ndarray
        The times, 1-D, float.

    Raises
    ------
    hcde.errors.ConfigError
        For too many or too few times, a time out of range, or times that do not increase.
    """
    t = np.asarray(times, float).ravel()
    check("time_points", int(t.size), f"{name} (how many)")
    bad = ~((t >= RANGES["duration"].low) & (t <= RANGES["duration"].high))
    if bad.any():
        check("duration", float(t[bad][0]), name)
    if t.size > 1 and np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0))
        raise ConfigError(f"{name}: must increase, got {t[i + 1]:g} s after {t[i]:g} s")
    return t


def table_rows() -> list[tuple[str, str, str]]:
    """The table of ranges as text, for the docs.

    Returns
    -------
    list of tuple of str
        (key, range in words, what it bounds) for every entry of :data:`RANGES`, in order.
    """
    return [(key, r.text(), r.what) for key, r in RANGES.items()]


__all__ = ["RANGES", "Range", "check", "check_times", "parse", "table_rows"]
