r"""The 1-DOF Ritz model of the actuator and its frequency response.

The model (:mod:`hcde.time.smallsignal` derives m, k and b):

    [ k(w) - w^2 m + i w c + (i - 1) w^(3/2) s ] X = b V,

    k(w) = k_relaxed + sum_i k_glassy,i i w tau_i / (1 + i w tau_i),

with m the membranes' and the fluid's mass moving with the quasi-static mode,
c the bulk viscous damping of the fluid's potential flow, s = sqrt(rho_f mu_f / 2) S
the Stokes layers' coefficient (S the slip integral of :mod:`hcde.time.fluid`;
the layers' wall shear mu (1 + i)/delta per unit slip adds i w (1 + i) sqrt(w) s),
and the viscous branches relaxed at the bias (time notes). The gain is
G(w) = X / V = b / D(w) [m/V]; its phase is negative when the stroke lags.

What follows from G:

* static gain G(0) = b / k_relaxed; glassy gain b / (k_relaxed + sum k_glassy,i),
  the quasi-static limit w tau_i -> infinity (without inertia);
* resonance: the peak of |G| (the largest interior local maximum), located by
  a bounded 1-D maximisation in log w; for an undamped elastic model it is
  sqrt(k / m) itself, where |G| is infinite;
* -3 dB bandwidth: the lowest frequency at which |G| = G(0) / sqrt(2);
* quality factor: resonance over the width of the peak between the
  frequencies where |G| = |G|_peak / sqrt(2) (None undamped, or where the
  peak is too flat to reach that level on both sides).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.optimize import minimize_scalar

from hcde.errors import ConfigError
from hcde.solvers.roots import brentq
from hcde.time.vibration import complex_modulus_factor

HALF_POWER = 1.0 / math.sqrt(2.0)  #: -3.01 dB
#: points per decade of the internal scan that brackets peaks and crossings
SCAN_DENSITY = 40


def complex_stiffness(omega, relaxed: float, branches=()) -> np.ndarray:
    """k(w) = k_relaxed + sum_i k_glassy,i i w tau_i / (1 + i w tau_i) [N/m].

    Parameters
    ----------
    omega : float or ndarray
        Angular frequency w [rad/s], >= 0.
    relaxed : float
        k_relaxed [N/m], the equilibrium branch alone.
    branches : sequence of (k_glassy, tau)
        Each viscous branch's glassy stiffness [N/m] and relaxation time [s]; empty for an
        elastic actuator.
    """
    w = np.asarray(omega, float)
    if len(branches) == 0:
        return np.full(w.shape, complex(relaxed))
    kg, tau = np.asarray(branches, float).T
    return relaxed + complex_modulus_factor(w, kg, tau)


def _check_branches(branches) -> tuple[tuple[float, float], ...]:
    out = []
    for i, item in enumerate(branches):
        try:
            kg, tau = (float(v) for v in item)
        except (TypeError, ValueError):
            raise ConfigError(f"branch {i}: expected a pair (glassy stiffness [N/m], tau [s]), "
                              f"got {item!r}") from None
        if not (math.isfinite(kg) and kg >= 0.0 and math.isfinite(tau) and tau > 0.0):
            raise ConfigError(f"branch {i}: glassy stiffness must be >= 0 N/m and tau > 0 s, "
                              f"got ({kg!r}, {tau!r})")
        out.append((kg, tau))
    return tuple(out)


#: a peak of |G| is a resonance only where the inertia raises |G| by at least this fraction
#: over the same model without inertia (a peak of a viscoelastic stiffness alone is none)
RESONANCE_AMPLIFICATION = 1e-3


def scan(gain, low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
    """(w, |G(w)|) on a log grid of :data:`SCAN_DENSITY` points per decade [rad/s]."""
    lo, hi = math.log10(low), math.log10(high)
    w = np.logspace(lo, hi, max(int((hi - lo) * SCAN_DENSITY), 50))
    return w, np.abs(gain(w))


def peak(gain, w, g, *, without_inertia=None) -> float | None:
    """The angular frequency of the largest interior peak of |G| on the scan (w, g),
    refined by a bounded maximisation in log w [rad/s]; None without one. With
    ``without_inertia`` (the gain of the same model without its mass), a peak counts only
    where the inertia amplifies |G| by :data:`RESONANCE_AMPLIFICATION` or more."""
    interior = np.nonzero((g[1:-1] > g[:-2]) & (g[1:-1] >= g[2:]))[0] + 1
    best = None
    for i in interior[np.argsort(g[interior])[::-1]]:
        res = minimize_scalar(lambda lw: -abs(_scalar(gain, math.exp(lw))),
                              bounds=(math.log(w[i - 1]), math.log(w[i + 1])), method="bounded",
                              options={"xatol": 1e-10})
        wr = float(math.exp(res.x))
        if without_inertia is not None:
            ratio = abs(_scalar(gain, wr)) / abs(_scalar(without_inertia, wr))
            if not ratio >= 1.0 + RESONANCE_AMPLIFICATION:
                continue
        best = wr
        break
    return best


def _scalar(fn, w: float) -> complex:
    return complex(np.asarray(fn(np.array([w]))).ravel()[0])


def crossing(gain, w, g, level: float, w0: float, direction: int,
             stop_at_minimum: bool) -> float | None:
    """First w from w0 (up: direction 1, down: -1) where |G| = level on the scan (w, g),
    located by Brent's method in log w; None if none (or, with ``stop_at_minimum``, if |G|
    rises again first)."""
    if direction > 0:
        idx = np.nonzero(w > w0)[0]
    else:
        idx = np.nonzero(w < w0)[0][::-1]
    prev_w, prev_g = w0, abs(_scalar(gain, w0))
    for j in idx:
        if g[j] <= level:
            a, b = sorted((math.log(prev_w), math.log(w[j])))
            f = lambda lw: abs(_scalar(gain, math.exp(lw))) - level  # noqa: E731
            return float(math.exp(brentq(f, a, b, xtol=1e-12, rtol=1e-12)))
        if stop_at_minimum and g[j] > prev_g:
            return None
        prev_w, prev_g = w[j], g[j]
    return None


def half_power_width(gain, w, g, wr: float) -> float | None:
    """w_r / (w_2 - w_1) at |G(w_r)| / sqrt(2) around the peak w_r; None if the peak is too
    flat to reach that level on both sides."""
    level = HALF_POWER * abs(_scalar(gain, wr))
    w1 = crossing(gain, w, g, level, wr, -1, True)
    w2 = crossing(gain, w, g, level, wr, 1, True)
    if w1 is None or w2 is None:
        return None
    return wr / (w2 - w1)


@dataclass(frozen=True)
class Oscillator:
    """m x'' + (damping) + k(w) x = b v: the actuator's 1-DOF small-signal model (SI)."""

    mass: float  #: m_eff [kg], >= 0 (0: no inertia)
    stiffness: float  #: k_relaxed [N/m], > 0
    drive: float  #: b [N/V]
    damping: float = 0.0  #: c [N s/m], frequency independent
    boundary_layer: float = 0.0  #: s [N s^(1/2) / m]: the Stokes layers' (1 + i) sqrt(w) s
    branches: tuple = ()  #: ((k_glassy [N/m], tau [s]), ...)

    def __post_init__(self):
        for name in ("mass", "damping", "boundary_layer"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"oscillator {name} must be finite and >= 0, got {v!r}")
        if not (math.isfinite(self.stiffness) and self.stiffness > 0.0):
            raise ConfigError(f"oscillator stiffness must be > 0 N/m (a stable bias), "
                              f"got {self.stiffness!r}")
        object.__setattr__(self, "branches", _check_branches(self.branches))

    @property
    def undamped(self) -> bool:
        return self.damping == 0.0 and self.boundary_layer == 0.0 and not any(
            kg > 0.0 for kg, _ in self.branches)

    @property
    def natural_frequency(self) -> float | None:
        """sqrt(k_relaxed / m) [rad/s]; None without mass."""
        return math.sqrt(self.stiffness / self.mass) if self.mass > 0.0 else None

    @property
    def static_gain(self) -> float:
        return self.drive / self.stiffness

    @property
    def glassy_gain(self) -> float:
        return self.drive / (self.stiffness + sum(kg for kg, _ in self.branches))

    def dynamic_stiffness(self, omega) -> np.ndarray:
        """D(w) [N/m], complex."""
        w = np.asarray(omega, float)
        return (complex_stiffness(w, self.stiffness, self.branches) - w * w * self.mass
                + 1j * w * self.damping + (1j - 1.0) * w ** 1.5 * self.boundary_layer)

    def gain(self, omega) -> np.ndarray:
        """G(w) = X / V [m/V], complex (inf at an undamped resonance)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.drive / self.dynamic_stiffness(omega)

    # --- what follows from the gain ---------------------------------------------------
    def _scan(self):
        return self._scan_grid

    @cached_property
    def _scan_grid(self):
        lows = [1e-3]
        highs = [1e3]
        if self.natural_frequency is not None:
            lows.append(1e-4 * self.natural_frequency)
            highs.append(1e3 * self.natural_frequency)
        for _, tau in self.branches:
            lows.append(1e-3 / tau)
            highs.append(1e3 / tau)
        lo, hi = math.log10(min(lows)), math.log10(max(highs))
        w = np.logspace(lo, hi, max(int((hi - lo) * SCAN_DENSITY), 50))
        return w, np.abs(self.gain(w))

    def resonance(self) -> float | None:
        """The angular frequency of the peak of |G| [rad/s], None without one."""
        return self._resonance

    @cached_property
    def _resonance(self):
        if self.mass == 0.0:
            return None
        if self.undamped:
            return self.natural_frequency
        w, g = self._scan()
        return peak(self.gain, w, g)

    def bandwidth(self) -> float | None:
        """The lowest angular frequency where |G| falls to G(0)/sqrt(2) [rad/s], or None."""
        if self.drive == 0.0:
            return None
        w, g = self._scan()
        return crossing(self.gain, w, g, HALF_POWER * abs(self.static_gain), w[0], 1, False)

    def quality_factor(self) -> float | None:
        """w_r / (w_2 - w_1) at |G|_peak/sqrt(2); None undamped or without a resolved peak."""
        wr = self.resonance()
        if wr is None or self.undamped or self.drive == 0.0:
            return None
        w, g = self._scan()
        return half_power_width(self.gain, w, g, wr)


@dataclass
class FrequencyResponse:
    """The small-signal response of one biased actuator (SI; frequencies in Hz)."""

    bias: float  #: [V]
    frequency: np.ndarray  #: [Hz]
    gain: np.ndarray  #: complex G [m/V]
    oscillator: Oscillator
    static_gain_fd: float | None  #: the same by finite differences of the elastic solution [m/V]
    membrane_mass: float  #: [kg]
    fluid_mass: float  #: [kg]
    details: dict = field(default_factory=dict)  #: mesh, masses, boundary layer, ...
    messages: list = field(default_factory=list)

    @property
    def stroke_gain(self) -> np.ndarray:
        return np.abs(self.gain)

    @property
    def phase(self) -> np.ndarray:
        """[deg], continuous, negative when the stroke lags."""
        if self.frequency.size == 0:
            return np.zeros(0)
        if hasattr(self.oscillator, "phase"):
            return self.oscillator.phase(2 * math.pi * np.asarray(self.frequency, float))
        # from D (its imaginary part >= 0 with damping, +0 without): past an undamped
        # resonance the phase is -180, not +180
        D = self.oscillator.dynamic_stiffness(2 * math.pi * np.asarray(self.frequency, float))
        ph = np.unwrap(np.angle(self.oscillator.drive + 0j) - np.angle(D))
        return np.degrees(ph)

    def summary(self) -> dict:
        osc = self.oscillator
        if hasattr(osc, "summary"):
            return {**osc.summary(), "static_gain_fd": self.static_gain_fd}
        wr, wb, q = osc.resonance(), osc.bandwidth(), osc.quality_factor()
        wn = osc.natural_frequency
        return {
            "static_gain": osc.static_gain,
            "static_gain_fd": self.static_gain_fd,
            "glassy_gain": osc.glassy_gain,
            "resonance_frequency": None if wr is None else wr / (2 * math.pi),
            "natural_frequency": None if wn is None else wn / (2 * math.pi),
            "bandwidth_3db": None if wb is None else wb / (2 * math.pi),
            "quality_factor": q,
            "effective_mass": osc.mass,
            "membrane_mass": self.membrane_mass,
            "fluid_mass": self.fluid_mass,
            "stiffness": osc.stiffness,
            "drive": osc.drive,
            "damping": osc.damping,
            "boundary_layer": osc.boundary_layer,
            "glassy_stiffness": [kg for kg, _ in osc.branches],
            "relaxation_times": [tau for _, tau in osc.branches],
        }

    def to_dict(self) -> dict:
        """The JSON contract of ``hcde frequency-response --json`` (inf and NaN become null)."""
        with np.errstate(invalid="ignore"):
            gain = [None if not math.isfinite(g) else float(g) for g in self.stroke_gain]
            phase = [None if not math.isfinite(p) else float(p) for p in self.phase]
        return {"bias": self.bias, "frequency": [float(f) for f in self.frequency],
                "stroke_gain": gain, "phase": phase, **self.summary(),
                "details": self.details, "messages": list(self.messages)}
