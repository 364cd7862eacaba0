r"""Voltages that are functions of time, for :func:`hcde.time.drive.drive`.

Every waveform is a frozen dataclass with

* ``voltage(t, left=False)`` [V] at time t [s] (``left``: the value just before t,
  where the waveform jumps),
* ``breakpoints`` [s]: the times where it jumps or has a kink (the corners of a
  table, the end of a ramp); the stepper ends a step there and restarts, so that
  no step straddles a corner and its order is kept,
* ``duration`` [s]: the end of the drive,
* ``cycles``: the periods of a cyclic drive as (start, end) times [s] (empty for
  a ramp).

The load is applied at t = 0 from the rest state at 0 V: a waveform whose
``voltage(0)`` is not 0 starts with a step, as ``hcde creep`` does. Every voltage of a
waveform is >= 0, as everywhere in hcde (:mod:`hcde.limits`: the ideal dielectric depends
on the square of the voltage, so a bipolar drive is given as its magnitude).

========  ==================================================================
waveform  V(t)
========  ==================================================================
Step      ``to`` from t = 0+ (a jump from rest), held for ``duration``
Ramp      start + rate t up to ``to`` at t = (to - start) / rate
Sine      offset + amplitude sin(2 pi f t + phase), for ``cycles`` periods
Table     piecewise linear through (t_k, V_k); equal times make a jump
========  ==================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hcde import limits
from hcde.errors import ConfigError
from hcde.units import quoted


def _positive(name, value, unit=""):
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        u = f" {unit}" if unit else ""
        raise ConfigError(f"{name}: must be finite and > 0{u}, got {v:g}{u}")
    return v


def _finite(name, value):
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class Step:
    """A step of the voltage from rest at t = 0, held.

    to : float  the voltage from t = 0+ [V]
    duration : float  how long it is held: the end of the drive [s], > 0
    """

    to: float
    duration: float

    name = "step"
    breakpoints = ()
    cycles = ()

    def __post_init__(self):
        object.__setattr__(self, "to", limits.check("voltage", self.to, "to"))
        object.__setattr__(self, "duration", limits.check("duration", self.duration, "duration"))

    def voltage(self, t, left: bool = False):
        t = np.asarray(t, float)
        return np.full(t.shape, self.to) if t.ndim else float(self.to)

    def describe(self) -> dict:
        return {"waveform": "step", "to": self.to, "duration": self.duration}


@dataclass(frozen=True)
class Ramp:
    """A linear ramp of the voltage.

    rate : float  dV/dt [V/s], != 0
    to : float  the voltage where the ramp ends [V]; the drive ends there
    start : float  the voltage at t = 0+ [V] (default 0: from rest, no step)
    """

    rate: float
    to: float
    start: float = 0.0

    def __post_init__(self):
        rate = _finite("rate", self.rate)
        to, start = limits.check("voltage", self.to, "to"), limits.check("voltage", self.start, "start")
        if rate == 0 or (to - start) / rate <= 0:
            raise ConfigError(f"rate: a ramp at {rate * 1e-3:g} kV/s ({rate:g} V/s) from "
                              f"{quoted(start, 'voltage')} never reaches {quoted(to, 'voltage')}")
        object.__setattr__(self, "rate", rate)
        object.__setattr__(self, "to", to)
        object.__setattr__(self, "start", start)

    name = "ramp"

    @property
    def duration(self) -> float:
        return (self.to - self.start) / self.rate

    breakpoints = ()  # a kink only at the end, where the drive ends
    cycles = ()

    def voltage(self, t, left: bool = False):
        t = np.minimum(np.asarray(t, float), self.duration)
        return self.start + self.rate * t

    def describe(self) -> dict:
        return {"waveform": "ramp", "rate": self.rate, "to": self.to, "start": self.start}


@dataclass(frozen=True)
class Sine:
    """offset + amplitude sin(2 pi frequency t + phase), for ``cycles`` periods.

    amplitude : float  [V]
    frequency : float  [Hz], > 0
    offset : float  the bias [V]
    cycles : float  number of periods, > 0
    phase : float  [rad]; -pi/2 with offset = amplitude starts at 0 V (no step)
    """

    amplitude: float
    frequency: float
    offset: float = 0.0
    n_cycles: float = 1.0
    phase: float = 0.0

    name = "sine"

    def __post_init__(self):
        amplitude = limits.check("voltage", self.amplitude, "amplitude")
        offset = limits.check("voltage", self.offset, "offset")
        if offset < amplitude:
            raise ConfigError(f"offset: must be >= the amplitude ({quoted(amplitude, 'voltage')}), "
                              f"got {quoted(offset, 'voltage')}: the sine would go below 0 kV "
                              "(voltages are >= 0 "
                              "in hcde; the dielectric depends on the square of the voltage)")
        _finite("phase", self.phase)
        _positive("frequency", self.frequency, "Hz")
        limits.check("cycles", self.n_cycles)

    @property
    def period(self) -> float:
        return 1.0 / self.frequency

    @property
    def duration(self) -> float:
        return self.n_cycles * self.period

    @property
    def breakpoints(self) -> tuple:
        # the ends of the periods: steps end there, so every cycle is closed on a step
        k = int(math.floor(self.n_cycles + 1e-12))
        return tuple(i * self.period for i in range(1, k + 1) if i * self.period < self.duration)

    @property
    def cycles(self) -> tuple:
        k = int(math.floor(self.n_cycles + 1e-12))
        return tuple((i * self.period, (i + 1) * self.period) for i in range(k))

    def voltage(self, t, left: bool = False):
        t = np.asarray(t, float)
        return self.offset + self.amplitude * np.sin(2 * math.pi * self.frequency * t + self.phase)

    def describe(self) -> dict:
        return {"waveform": "sine", "amplitude": self.amplitude, "offset": self.offset,
                "frequency": self.frequency, "cycles": self.n_cycles,
                "phase_deg": math.degrees(self.phase)}


@dataclass(frozen=True)
class Table:
    """Piecewise linear through the points (times [s], voltages [V]).

    times must start at 0 and not decrease; two equal times make a jump (the
    first of them is the value from the left). A table that ends at its first
    voltage is one period of a cycle (``cyclic`` forces it), repeated ``repeat``
    times.
    """

    times: tuple
    voltages: tuple
    source: str = "table"
    repeat: int = 1
    cyclic: bool = False

    name = "table"

    def __post_init__(self):
        t = np.asarray(self.times, float).ravel()
        v = np.asarray(self.voltages, float).ravel()
        if t.size < 2 or t.size != v.size:
            raise ConfigError(f"{self.source}: a waveform table needs at least two rows of "
                              "time and voltage")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ConfigError(f"{self.source}: times and voltages must be finite")
        if t[0] != 0.0:
            raise ConfigError(f"{self.source}: the first time must be 0 s (the load starts "
                              f"at t = 0), got {t[0]:g} s")
        if np.any(np.diff(t) < 0):
            i = int(np.argmax(np.diff(t) < 0)) + 1
            raise ConfigError(f"{self.source}: times must not decrease (row {i + 1}: "
                              f"{t[i]:g} s after {t[i - 1]:g} s)")
        if t[-1] <= 0:
            raise ConfigError(f"{self.source}: the table spans no time")
        if np.any(v < 0):
            i = int(np.argmax(v < 0))
            raise ConfigError(f"{self.source}: row {i + 1}: voltage: must be "
                              f"{limits.RANGES['voltage'].text()}, got {quoted(v[i], 'voltage')} "
                              "(the dielectric depends on the square of the voltage: give its "
                              "magnitude)")
        limits.check("repeat", self.repeat)
        if self.repeat > 1 and v[0] != v[-1]:
            raise ConfigError(f"{self.source}: a repeated table must end at its first voltage "
                              f"({quoted(v[0], 'voltage')}), got {quoted(v[-1], 'voltage')}")
        object.__setattr__(self, "times", tuple(t.tolist()))
        object.__setattr__(self, "voltages", tuple(v.tolist()))
        object.__setattr__(self, "repeat", int(self.repeat))

    @property
    def period(self) -> float:
        return self.times[-1]

    @property
    def duration(self) -> float:
        return self.period * self.repeat

    @property
    def breakpoints(self) -> tuple:
        inner = sorted(set(self.times[1:-1]))
        out = []
        for k in range(self.repeat):
            out += [k * self.period + b for b in inner]
            if k + 1 < self.repeat:
                out.append((k + 1) * self.period)
        return tuple(b for b in out if 0 < b < self.duration)

    @property
    def closed(self) -> bool:
        """True when the table ends at its first voltage (one period of a cycle)."""
        return self.voltages[0] == self.voltages[-1] and len(set(self.voltages)) > 1

    @property
    def cycles(self) -> tuple:
        """Each repetition of a closed (or ``cyclic``) table is a cycle."""
        if not (self.cyclic or self.closed):
            return ()
        return tuple((k * self.period, (k + 1) * self.period) for k in range(self.repeat))

    def voltage(self, t, left: bool = False):
        t = np.asarray(t, float)
        tt = np.mod(t, self.period) if self.repeat > 1 else t
        if self.repeat > 1:
            # the end of a period is its last row, not the next period's first
            tt = np.where((t > 0) & (tt == 0) & left, self.period, tt)
        ts, vs = np.asarray(self.times), np.asarray(self.voltages)
        # np.interp takes the last of equal abscissae (the value after a jump); from the
        # left take the first
        right = np.interp(tt, ts, vs)
        if not left:
            return right
        lft = np.interp(-tt, -ts[::-1], vs[::-1])
        return lft

    def describe(self) -> dict:
        return {"waveform": "table", "source": self.source, "points": len(self.times),
                "duration": self.duration, "repeat": self.repeat}


WAVEFORMS = {"step": Step, "ramp": Ramp, "sine": Sine, "table": Table}
