"""The failure envelope: margins of every state, the first failure of a sweep, failure maps.

Each mode of failure (Sec. 6 of the paper, physics notes) has a margin,
normalised so that it is 1 far from failure and <= 0 once failed:

========================  =======================================================
kind                      margin
========================  =======================================================
``breakdown``             1 - E / E_B, E the true field of the active membrane
                          (E = e l1 l2 sqrt(mu/eps)), E_B a constant or a function
                          of the areal stretch l1 l2 (:class:`BreakdownField`)
``loss_of_tension``       min(s1, s2) / s_p over both membranes, s_p the nominal
                          stress of the flat prestretched membrane (wrinkling <= 0)
``rupture``               (X - max stretch) / (X - 1) for a stretch limit X
``locking``               the material's own stretch margin (Gent: 1 - (I-3)/Jm)
``material_instability``  min ds1/dl1 / (ds1/dl1 of the flat prestretched membrane)
``snap_through``          S / (|k_top| + |k_bot|): the stability sum against the
                          two membranes' stiffnesses (negative when unstable)
========================  =======================================================

Each :class:`Margin` says where the margin is smallest: which membrane, the
reference radius R / A of that membrane, and the critical value in SI.

Along a voltage path a membrane that loses tension (s1 -> 0) or stability
(ds1/dl1 -> 0) cannot be integrated any further: the path *ends* there; that
end is reported as the failure if nothing failed before it.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import pickle
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from hcde import limits
from hcde.analysis.bifurcation import sigma_of, voltage_family
from hcde.analysis.equilibria import Load, design_total_volume, equilibria, stable_rest
from hcde.errors import ConfigError, HCDEError
from hcde.membrane import kernel as K
from hcde.results import CSV_FLOAT_FORMAT, Path, State

#: failure modes, in the order of the map's codes (0 is "none")
KINDS = ("breakdown", "loss_of_tension", "rupture", "locking", "material_instability",
         "snap_through")
#: names of the map's codes: "none" (no failure yet), the modes, and "no_equilibrium" (the
#: column could not be computed: no stable rest state at that volume, or the solver failed)
MODE_NAMES = ("none",) + KINDS + ("no_equilibrium",)
#: map code of each mode (0: no failure yet; len(KINDS) + 1: not computed)
CODES = {k: i for i, k in enumerate(MODE_NAMES)}


@dataclass(frozen=True)
class BreakdownField:
    """Breakdown field E_B [V/m] of the active membrane: ``e0 (l1 l2)^exponent``, or a function.

    Calling it with the areal stretch l1 l2 [-] (a number or an array) gives E_B
    [V/m].

    Parameters
    ----------
    e0 : float, optional
        Breakdown field of the undeformed membrane [V/m], > 0 (with ``exponent``);
        needed unless ``function`` is given.
    exponent : float, default 0.0
        Power of the areal stretch l1 l2 [-] (0: constant; VHB data are often
        fitted with a positive power).
    function : callable, optional
        E_B(l1 l2) -> V/m, used instead of the power law.

    Raises
    ------
    hcde.errors.ConfigError
        If ``e0`` is not a positive number (without ``function``), ``exponent`` is
        not finite, or ``function`` is not callable.
    """

    e0: float | None = None
    exponent: float = 0.0
    function: Callable | None = None

    def __post_init__(self):
        if self.function is None:
            if not (isinstance(self.e0, (int, float)) and math.isfinite(self.e0) and self.e0 > 0):
                raise ConfigError(f"breakdown field must be a positive number [V/m], got {self.e0!r}")
            if not math.isfinite(self.exponent):
                raise ConfigError(f"breakdown exponent must be finite, got {self.exponent!r}")
        elif not callable(self.function):
            raise ConfigError("breakdown function must be callable")

    def __call__(self, areal_stretch) -> np.ndarray:
        a = np.asarray(areal_stretch, float)
        if self.function is not None:
            return np.asarray(self.function(a), float) * np.ones_like(a)
        return self.e0 * a**self.exponent

    @classmethod
    def of(cls, value) -> BreakdownField | None:
        """A breakdown field from what a caller gives.

        Parameters
        ----------
        value : None or float or callable or BreakdownField
            None, a constant field [V/m], a callable E_B(l1 l2) -> V/m, or a
            BreakdownField (returned as it is).

        Returns
        -------
        BreakdownField or None
            The breakdown field; None for None.
        """
        if value is None or isinstance(value, BreakdownField):
            return value
        if callable(value):
            return cls(function=value)
        return cls(e0=float(value))


def _check_stretch_limit(x):
    if x is None:
        return None
    if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 1):
        raise ConfigError(f"stretch limit must be a number > 1, got {x!r}")
    return float(x)


@dataclass(frozen=True)
class Margin:
    """One failure mode's margin at one state (<= 0: failed)."""

    kind: str
    margin: float  #: normalised margin [-], 1 far from failure, <= 0 failed
    membrane: str  #: "top", "bottom", or "" for the structure (snap-through)
    R: float  #: reference radius / A of that membrane where the margin is smallest
    value: float  #: the critical quantity there, SI (V/m, Pa, stretch, -, Pa/m^3)
    limit: float  #: its limit, SI
    unit: str  #: unit of value and limit

    @property
    def failed(self) -> bool:
        return bool(self.margin <= 0.0)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "margin": self.margin, "membrane": self.membrane,
                "R_normalized": self.R, "value": self.value, "limit": self.limit,
                "unit": self.unit, "failed": self.failed}


@dataclass(frozen=True)
class Margins:
    """Every failure margin of one state; None for modes that do not apply."""

    breakdown: Margin | None
    loss_of_tension: Margin
    rupture: Margin | None
    locking: Margin | None
    material_instability: Margin
    snap_through: Margin | None

    def items(self) -> list[Margin]:
        return [m for m in (getattr(self, k) for k in KINDS) if m is not None]

    @property
    def critical(self) -> Margin:
        """The smallest margin."""
        return min(self.items(), key=lambda m: m.margin)

    @property
    def failed(self) -> list[Margin]:
        return [m for m in self.items() if m.failed]

    def to_dict(self) -> dict:
        return {k: (None if getattr(self, k) is None else getattr(self, k).to_dict())
                for k in KINDS}


# --- margins from the profiles -------------------------------------------------------------------


def _flat_references(mem):
    """(nominal stress, ds1/dl1) of the flat prestretched membrane without field."""
    lam = mem.prestretch
    w1, _, w11, _ = (float(v) for v in mem.material.derivatives(lam, lam))
    return w1, w11


def _profile_margins(act, top, bottom, *, breakdown, stretch_limit):
    """Normalised margins and locations from the two profiles: {kind: (margin, membrane, i)}."""
    pair = act.pair
    out = {}
    best = None
    for name, prof, mem in (("top", top, pair.top), ("bottom", bottom, pair.bottom)):
        s_ref, k_ref = _flat_references(mem)
        s = np.minimum(prof.s1, prof.s2) / s_ref
        i = int(np.argmin(s))
        if best is None or s[i] < best[0]:
            best = (float(s[i]), name, i, float(min(prof.s1[i], prof.s2[i])))
    out["loss_of_tension"] = best
    best = None
    for name, prof, mem in (("top", top, pair.top), ("bottom", bottom, pair.bottom)):
        _, k_ref = _flat_references(mem)
        k = prof.ds1_dl1 / k_ref
        i = int(np.argmin(k))
        if best is None or k[i] < best[0]:
            best = (float(k[i]), name, i, float(prof.ds1_dl1[i]))
    out["material_instability"] = best
    if stretch_limit is not None:
        best = None
        for name, prof in (("top", top), ("bottom", bottom)):
            lm = np.maximum(prof.l1, prof.l2)
            i = int(np.argmax(lm))
            m = (stretch_limit - lm[i]) / (stretch_limit - 1.0)
            if best is None or m < best[0]:
                best = (float(m), name, i, float(lm[i]))
        out["rupture"] = best
    best = None
    for name, prof, mem in (("top", top, pair.top), ("bottom", bottom, pair.bottom)):
        sm = np.asarray(mem.material.stretch_margin(prof.l1, prof.l2), float)
        if not np.any(np.isfinite(sm)):
            continue
        i = int(np.argmin(sm))
        if best is None or sm[i] < best[0]:
            best = (float(sm[i]), name, i, float(sm[i]))
    if best is not None:
        out["locking"] = best
    if breakdown is not None:
        fu = act.design.bottom.field_unit
        E = bottom.true_field * fu
        EB = breakdown(bottom.l1 * bottom.l2)
        m = 1.0 - E / EB
        i = int(np.argmin(m))
        out["breakdown"] = (float(m[i]), "bottom", i, float(E[i]), float(EB[i]))
    return out


def _profiles_of(act, st, p, B, sb, e2):
    kind = K.PUNCH if B > 0 else K.APEX
    top = act.pair.top.profile(kind, st, p, 0.0, B)
    bottom = act.pair.bottom.profile(K.APEX, sb, act.pair.kp * p, e2)
    return top, bottom


def _snap_margin(act, state: State) -> Margin | None:
    S = state.stability
    if not math.isfinite(S):
        return None
    pair = act.pair
    try:
        kb = pair.bottom.stiffness(K.APEX, state.bottom_stretch, pair.kp * state.pressure_n,
                                   state.e2) / (pair.kp * pair.kv)
    except HCDEError:
        return None
    kt = S - kb
    m = S / (abs(kt) + abs(kb)) if (abs(kt) + abs(kb)) > 0 else 0.0
    if state.stable is False and m > 0:
        m = -m  # S > 0 but a membrane is unstable at fixed volume
    top = state.design.top
    unit = top.pressure_unit / top.volume_unit
    return Margin("snap_through", float(m), "", math.nan, float(S * unit), 0.0, "Pa/m^3")


def margins(act, state: State, *, breakdown_field=None, stretch_limit: float | None = None,
            profiles=None) -> Margins:
    """Every failure margin of a state (see the module docstring for the normalisations).

    Parameters
    ----------
    act : hcde.Actuator
        The actuator that solved ``state``.
    state : State
        The state.
    breakdown_field : float or callable or BreakdownField, optional
        Breakdown field of the active membrane [V/m]; a callable takes l1 l2. No
        breakdown margin without it.
    stretch_limit : float, optional
        Largest allowed principal stretch [-], > 1. No rupture margin without it.
    profiles : tuple of hcde.membrane.model.Profile, optional
        The state's normalised (top, bottom) profiles, if already computed
        (:meth:`hcde.Actuator.raw_profiles`).

    Returns
    -------
    Margins
        One :class:`Margin` per mode (None for modes that do not apply), each
        normalised to 1 far from failure and <= 0 once failed, with where it is
        smallest and the critical value in SI.

    Raises
    ------
    hcde.errors.ConfigError
        If ``breakdown_field`` or ``stretch_limit`` is invalid.
    """
    bf = BreakdownField.of(breakdown_field)
    xl = _check_stretch_limit(stretch_limit)
    top, bottom = act.raw_profiles(state) if profiles is None else profiles
    raw = _profile_margins(act, top, bottom, breakdown=bf, stretch_limit=xl)
    d = act.design
    profs = {"top": top, "bottom": bottom}
    mus = {"top": d.top.shear_modulus, "bottom": d.bottom.shear_modulus}

    def where(entry):
        return entry[1], float(profs[entry[1]].R[entry[2]])

    lt = raw["loss_of_tension"]
    mem, R = where(lt)
    tension = Margin("loss_of_tension", lt[0], mem, R, lt[3] * mus[mem], 0.0, "Pa")
    mi = raw["material_instability"]
    mem, R = where(mi)
    instab = Margin("material_instability", mi[0], mem, R, mi[3] * mus[mem], 0.0, "Pa")
    rupture = None
    if "rupture" in raw:
        ru = raw["rupture"]
        mem, R = where(ru)
        rupture = Margin("rupture", ru[0], mem, R, ru[3], xl, "-")
    locking = None
    if "locking" in raw:
        lo = raw["locking"]
        mem, R = where(lo)
        locking = Margin("locking", lo[0], mem, R, 1.0 - lo[3], 1.0, "(I - 3) / Jm")
    breakdown = None
    if "breakdown" in raw:
        b = raw["breakdown"]
        mem, R = where(b)
        breakdown = Margin("breakdown", b[0], mem, R, b[3], b[4], "V/m")
    return Margins(breakdown, tension, rupture, locking, instab, _snap_margin(act, state))


# --- failures of states and paths ----------------------------------------------------------------


@dataclass(frozen=True)
class Failure:
    """The first failure met along a sweep (or at a state)."""

    kind: str
    margin: Margin | None  #: the failed margin, its value interpolated to the crossing
    position: float  #: fractional index along the path where the margin crossed zero
    load: dict  #: the load there (SI and ``_normalized``), interpolated between states
    message: str = ""

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "position": self.position, "load": self.load,
             "message": self.message}
        if self.margin is not None:
            m = self.margin.to_dict()
            d.update(membrane=m["membrane"], R_normalized=m["R_normalized"], value=m["value"],
                     limit=m["limit"], unit=m["unit"])
        return d


_LOAD_KEYS = ("voltage", "force", "apical_displacement", "top_apex_height", "max_true_field")


def _load_of(states: list[State], position: float) -> dict:
    i = int(math.floor(position))
    t = position - i
    i = min(max(i, 0), len(states) - 1)
    j = min(i + 1, len(states) - 1)
    out = {}
    for k in _LOAD_KEYS:
        a, b = states[i], states[j]
        out[k] = a.si(k) + t * (b.si(k) - a.si(k))
        out[k + "_normalized"] = a.normalized(k) + t * (b.normalized(k) - a.normalized(k))
    return out


def state_failure(act, state: State, *, breakdown_field=None, stretch_limit=None) -> dict | None:
    """The failure of one state as a dict (None if every margin is positive).

    With several failed margins the first is the one the load meets first on
    the way from rest; for a free state under voltage this is found on the
    voltage family from rest, otherwise the most violated margin is reported.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator that solved ``state``.
    state : State
        The state.
    breakdown_field : float or callable or BreakdownField, optional
        Breakdown field of the active membrane [V/m]; a callable takes l1 l2.
    stretch_limit : float, optional
        Largest allowed principal stretch [-], > 1.

    Returns
    -------
    dict or None
        The failed :class:`Margin` as a dict (``kind``, ``margin``, ``membrane``,
        ``R_normalized``, ``value``, ``limit``, ``unit``, ``failed``), plus ``load``
        (the state's loads in SI with ``_normalized`` twins) and ``also_failed`` (the
        other failed modes); None if nothing failed.

    Raises
    ------
    hcde.errors.ConfigError
        If ``breakdown_field`` or ``stretch_limit`` is invalid.
    """
    ms = margins(act, state, breakdown_field=breakdown_field, stretch_limit=stretch_limit)
    failed = ms.failed
    if not failed:
        return None
    first = min(failed, key=lambda m: m.margin)
    if len(failed) > 1 and state.reference_contact_radius_n == 0 and state.e2 > 0:
        try:

            onset = voltage_onsets(act, stable_rest(act)[0], e2_stop=state.e2 * (1 + 1e-9),
                                   breakdown_field=breakdown_field, stretch_limit=stretch_limit)
            cand = [(onset[m.kind], m) for m in failed if m.kind in onset
                    and math.isfinite(onset[m.kind])]
            if cand:
                first = min(cand, key=lambda c: c[0])[1]
        except HCDEError:
            pass
    d = first.to_dict()
    d["load"] = {k: state.si(k) for k in _LOAD_KEYS}
    d["load"].update({k + "_normalized": state.normalized(k) for k in _LOAD_KEYS})
    d["also_failed"] = [m.kind for m in failed if m is not first]
    return d


def path_failure(act, path: Path, *, breakdown_field=None, stretch_limit=None) -> Failure | None:
    """The first failure along a sweep: its kind, where on the membrane and at what load.

    Margins are evaluated at every state and the first zero crossing is
    interpolated linearly between neighbouring states (``position`` is the
    fractional state index); a fold of the path (snap-through under the
    path's control) counts as a failure where it is passed; if nothing failed
    and the path ended early because a membrane failed, that end is reported.
    """
    states = list(path.states)
    if not states:
        return None
    series = []
    for s in states:
        series.append(margins(act, s, breakdown_field=breakdown_field,
                              stretch_limit=stretch_limit))
    best: tuple[float, str, Margin | None] | None = None
    for kind in KINDS:
        vals = [getattr(m, kind) for m in series]
        for i, m in enumerate(vals):
            if m is None or not m.failed:
                continue
            pos = float(i)
            prev = vals[i - 1] if i > 0 else None
            if kind == "snap_through":
                pos = _fold_position(path, i)
            elif prev is not None and not prev.failed and prev.margin != m.margin:
                t = prev.margin / (prev.margin - m.margin)
                pos = i - 1 + t
                # the critical value where the margin crosses zero, not at the next state
                m = replace(m, margin=0.0, value=prev.value + t * (m.value - prev.value))
            if best is None or pos < best[0]:
                best = (pos, kind, m)
            break
    if best is None:
        if path.status not in ("ok", "beyond_max_voltage") or _ended_by_failure(path.message):
            kind = _kind_of_message(path.message)
            if kind:
                return Failure(kind, None, float(len(states) - 1), _load_of(states, len(states) - 1),
                               f"the path ends: {path.message}")
        return None
    pos, kind, m = best
    return Failure(kind, m, pos, _load_of(states, pos))


def _fold_position(path: Path, i: int) -> float:
    for k, s in enumerate(path.states):
        if s.status == "fold":
            return float(k)
    return float(i)


def _kind_of_message(message: str) -> str:
    m = message.lower()
    if "tension" in m:
        return "loss_of_tension"
    if "ds1/dl1" in m or "electromechanical" in m or "materialinstability" in m:
        return "material_instability"
    if "stretch limit" in m or "stretchlimit" in m:
        return "locking"
    return ""


def _ended_by_failure(message: str) -> bool:
    return bool(_kind_of_message(message))


# --- along a voltage family: the onset of every mode -------------------------------------------------


def voltage_onsets(act, start: State, *, e2_stop: float | None = None, breakdown_field=None,
                   stretch_limit=None, family=None) -> dict:
    """The normalised voltage e at which each mode first fails on the branch from ``start``.

    The branch is the voltage family up to its first fold (the snap-through,
    whose voltage is the onset of "snap_through"), or up to ``e2_stop``, or to
    its end (a membrane that can no longer be integrated: that mode's onset is
    the end's voltage). Modes that never fail get inf. Also returns
    "max_voltage" (inf when there is no fold before ``e2_stop``).
    """

    bf = BreakdownField.of(breakdown_field)
    xl = _check_stretch_limit(stretch_limit)
    fam = family if family is not None else voltage_family(act, start, until="fold",
                                                           e2_stop=e2_stop)
    names = fam.names
    xs = fam.curve.x
    e2i = fam.interp("e2")
    sig = fam.curve.sigma
    folds = [f for f in fam.folds if f.kind == "max_voltage"]
    fold = folds[0] if folds else None
    # the stable branch: the nodes before the first fold, then the fold itself
    pts = [(float(sig[i]), xs[i]) for i in range(len(xs))]
    if fold is not None:

        s_fold = sigma_of(fam, fold)
        f = fold.state
        pts = [q for q in pts if q[0] < s_fold]
        pts.append((s_fold, np.array([f.top_stretch, f.pressure_n, f.bottom_stretch, f.e2])))
    onset = {k: math.inf for k in KINDS}
    prev = None
    for i, (_, x) in enumerate(pts):
        st, p, sb, e2 = (float(x[names.index(n)]) for n in ("st", "p", "sb", "e2"))
        try:
            top, bottom = _profiles_of(act, st, p, 0.0, sb, e2)
        except HCDEError:
            break
        raw = _profile_margins(act, top, bottom, breakdown=bf, stretch_limit=xl)
        cur = {k: v[0] for k, v in raw.items()}
        for k, m in cur.items():
            if math.isfinite(onset[k]) or m > 0:
                continue
            if prev is not None and k in prev and prev[k] > 0:
                t = prev[k] / (prev[k] - m)
                s = pts[i - 1][0] + t * (pts[i][0] - pts[i - 1][0])
                onset[k] = math.sqrt(max(float(e2i(s)), 0.0))
            else:
                onset[k] = math.sqrt(max(e2, 0.0))
        prev = cur
    vmax = fold.value if fold is not None else math.inf
    onset["snap_through"] = vmax
    if fold is None and fam.status in ("loss_of_tension", "material_instability",
                                       "stretch_limit"):
        kind = "locking" if fam.status == "stretch_limit" else fam.status
        e_end = math.sqrt(max(float(fam.column("e2")[-1]), 0.0))
        onset[kind] = min(onset[kind], e_end)
    onset["max_voltage"] = vmax
    onset["branch_end"] = math.sqrt(max(float(fam.column("e2")[-1]), 0.0))
    return onset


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
    xl = _check_stretch_limit(stretch_limit)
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


__all__ = [
    "CODES",
    "KINDS",
    "MODE_NAMES",
    "BreakdownField",
    "Failure",
    "FailureMap",
    "Margin",
    "Margins",
    "failure_map",
    "margins",
    "path_failure",
    "state_failure",
    "voltage_onsets",
]
