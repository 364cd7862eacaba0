"""The failure map: over fluid volume and voltage, the first failure mode of each state.

Each column of the map is one fluid volume, traced along its voltage family by
:func:`hcde.analysis.failure.voltage_onsets`; the columns run in worker processes where
asked.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import pickle
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from hcde import limits
from hcde.analysis.equilibria import Load, design_total_volume, equilibria
from hcde.analysis.failure import (
    CODES,
    KINDS,
    MODE_NAMES,
    BreakdownField,
    check_stretch_limit,
    voltage_onsets,
)
from hcde.errors import ConfigError, HCDEError
from hcde.results import CSV_FLOAT_FORMAT

# --- the failure map -----------------------------------------------------------------------------


@dataclass(frozen=True)
class FailureMap:
    """Which failure mode comes first, over the fluid volume and the voltage (normalised).

    ``codes[i, j]`` is the :data:`CODES` value of the first mode failed at
    volume ``volumes[i]`` [A^3] once the voltage has risen to ``voltages[j]``
    [H sqrt(mu/eps)] along the branch from the stable rest state (0: none
    yet; ``CODES["no_equilibrium"]`` for every voltage of a column that could not
    be computed). ``onsets[i, k]`` is the voltage at which mode ``KINDS[k]`` first
    fails (inf: never before the branch ends or the largest voltage; NaN in a
    column that could not be computed).
    """

    design: object = field(repr=False)
    volumes: np.ndarray
    voltages: np.ndarray
    codes: np.ndarray
    onsets: np.ndarray
    start_heights: np.ndarray  #: top apex height of the rest state of each column / A
    settings: dict = field(default_factory=dict)

    def mode(self, i: int, j: int) -> str:
        return MODE_NAMES[int(self.codes[i, j])]

    @property
    def computed(self) -> np.ndarray:
        """Per volume: False where the column could not be computed (no equilibrium)."""
        return ~np.all(np.isnan(self.onsets), axis=1)

    def first(self, i: int) -> tuple[str, float]:
        """(mode, normalised voltage) of the first failure at volume index i: ("none", inf)
        if nothing fails, ("no_equilibrium", nan) if the column could not be computed."""
        row = self.onsets[i]
        if np.all(np.isnan(row)):
            return "no_equilibrium", math.nan
        if not np.any(np.isfinite(row)):
            return "none", math.inf
        k = int(np.nanargmin(np.where(np.isfinite(row), row, np.inf)))
        return KINDS[k], float(row[k])

    def to_frame(self):
        """Long table: one row per (volume, voltage) cell, SI with normalised twins."""
        # lazy: pandas costs ~0.3 s at import, and only tables need it
        import pandas as pd

        d = self.design
        names = MODE_NAMES
        V, E = np.meshgrid(self.volumes, self.voltages, indexing="ij")
        H = np.repeat(self.start_heights[:, None], self.voltages.size, axis=1)
        return pd.DataFrame({
            "total_volume [m^3]": V.ravel() * d.top.volume_unit,
            "total_volume / A^3": V.ravel(),
            "rest_apex_height [m]": H.ravel() * d.top.length_unit,
            "rest_apex_height / A": H.ravel(),
            "voltage [V]": E.ravel() * d.bottom.voltage_unit,
            "voltage / (H sqrt(mu/eps))": E.ravel(),
            "mode": [names[c] for c in self.codes.ravel()],
            "code": self.codes.ravel(),
        })

    def onsets_frame(self):
        """One row per volume: the onset voltage of every mode [V] and the first mode."""
        # lazy: pandas costs ~0.3 s at import, and only tables need it
        import pandas as pd

        d = self.design
        cols = {"total_volume [m^3]": self.volumes * d.top.volume_unit,
                "total_volume / A^3": self.volumes,
                "rest_apex_height [m]": self.start_heights * d.top.length_unit,
                "rest_apex_height / A": self.start_heights}
        for k, kind in enumerate(KINDS):
            cols[f"{kind} [V]"] = self.onsets[:, k] * d.bottom.voltage_unit
        firsts = [self.first(i) for i in range(self.volumes.size)]
        cols["first_mode"] = [f[0] for f in firsts]
        cols["first_voltage [V]"] = [f[1] * d.bottom.voltage_unit for f in firsts]
        return pd.DataFrame(cols)

    def to_csv(self, path) -> None:
        self.to_frame().to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT)


_WORKER: dict = {}


def failure_column(act, total, e2_stop, bf, xl, start):
    """Onsets (len(KINDS)) and the start state's top apex height at one total volume."""

    nan = np.full(len(KINDS), np.nan)
    try:
        stable = equilibria(act, Load(), total_volume=total).stable
    except HCDEError:
        return nan, math.nan
    if not stable:
        return nan, math.nan
    st = stable[0] if start == "up" else stable[-1]
    try:
        on = voltage_onsets(act, st, e2_stop=e2_stop, breakdown_field=bf, stretch_limit=xl)
    except HCDEError:
        return nan, st.normalized("top_apex_height")
    return np.array([on[k] for k in KINDS]), st.normalized("top_apex_height")


def _worker_init(actuator_class, design, steps):
    _WORKER["act"] = actuator_class(design, steps=steps)


def _worker_column(args):
    return failure_column(_WORKER["act"], *args)


def failure_map(act, *, volumes=None, voltages=None, points: int = 50, breakdown_field=None,
                stretch_limit: float | None = None, start: str = "up", workers: int = 1,
                progress=None) -> FailureMap:
    """The first failure mode over total fluid volume x voltage.

    volumes : array  total fluid volumes [A^3, top units]; default ``points`` values
        from 20 % to 200 % of the design's
    voltages : array  normalised voltages; default ``points`` values from 0 to 1.25
        times the largest maximum voltage of the columns
    start : "up" or "down"  which stable rest state a bistable column starts from
        (the higher or the lower top apex)
    workers : int  processes (each column, one voltage path, is independent)
    """
    if start not in ("up", "down"):
        raise ConfigError(f"start must be 'up' or 'down', got {start!r}")
    points = limits.check("points", points)
    bf = BreakdownField.of(breakdown_field)
    xl = check_stretch_limit(stretch_limit)
    if volumes is None:

        volumes = np.linspace(0.2, 2.0, points) * design_total_volume(act)
    volumes = np.asarray(volumes, float)
    if volumes.ndim != 1 or np.any(~np.isfinite(volumes)) or np.any(volumes <= 0):
        raise ConfigError("volumes must be positive total volumes")
    e2_stop = None if voltages is None else float(np.max(voltages)) ** 2 * (1 + 1e-9)
    tasks = [(float(v), e2_stop, bf, xl, start) for v in volumes]
    results = None
    if workers > 1 and len(tasks) > 1 and _picklable(bf):
        results = _parallel(act, tasks, workers, progress)
    if results is None:
        results = []
        for n, t in enumerate(tasks):
            results.append(failure_column(act, *t))
            if progress is not None:
                progress(n + 1, len(tasks))
    onsets = np.array([r[0] for r in results])
    heights = np.array([r[1] for r in results])
    if voltages is None:
        vm = onsets[:, KINDS.index("snap_through")]
        finite = onsets[np.isfinite(onsets)]
        top = np.max(vm[np.isfinite(vm)]) if np.any(np.isfinite(vm)) else (
            np.max(finite) if finite.size else 1.0)
        voltages = np.linspace(0.0, 1.25 * top, points)
    voltages = np.asarray(voltages, float)
    codes = np.zeros((volumes.size, voltages.size), dtype=int)
    for i in range(volumes.size):
        if np.all(np.isnan(onsets[i])):
            codes[i, :] = CODES["no_equilibrium"]
            continue
        row = np.where(np.isfinite(onsets[i]), onsets[i], np.inf)
        k = int(np.argmin(row))
        if math.isfinite(row[k]):
            codes[i, voltages >= row[k]] = k + 1
    settings = {"breakdown_field": None if bf is None else (bf.e0, bf.exponent),
                "stretch_limit": xl, "start": start}
    return FailureMap(act.design, volumes, voltages, codes, onsets, heights, settings)


def _picklable(obj) -> bool:
    try:
        pickle.dumps(obj)
        return True
    except Exception:  # noqa: BLE001 - any failure means: run serially
        return False


def _parallel(act, tasks, workers, progress):
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("fork" if "fork" in methods else "spawn")
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                 initargs=(type(act), act.design, act.steps)) as ex:
            out = []
            chunk = max(1, len(tasks) // (4 * workers))
            for n, r in enumerate(ex.map(_worker_column, tasks, chunksize=chunk)):
                out.append(r)
                if progress is not None:
                    progress(n + 1, len(tasks))
            return out
    except (OSError, pickle.PicklingError):
        return None


__all__ = ["FailureMap", "failure_column", "failure_map"]
