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
``snap_through``          the distance to the fold that the state's control snaps
                          through at, as a fraction of the load there:
                          1 - V / V_max for a free state under voltage (V_max the
                          maximum voltage of the branch from rest), 1 - F / F_max
                          under a held force, 1 - d / d_max under a held punch
                          displacement; <= 0 past the fold (an unstable state);
                          None where the control has no fold to snap through
========================  =======================================================

Beside them, not a failure mode of its own, ``stability_sum`` is the stability sum
S = dp_top/dV_top + dp_bot/dV_bot against the two membranes' stiffnesses,
S / (|k_top| + |k_bot|): > 0 where the pair is stable at fixed fluid volume. It says
*whether* the state is stable, not how far it is from the fold: it stays near 1 far
below the maximum voltage and drops to 0 only close to it.

Each :class:`Margin` says where the margin is smallest: which membrane, the
reference radius R / A of that membrane, and the critical value in SI.

Along a voltage path a membrane that loses tension (s1 -> 0) or stability
(ds1/dl1 -> 0) cannot be integrated any further: the path *ends* there; that
end is reported as the failure if nothing failed before it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hcde.analysis.bifurcation import sigma_of, voltage_family
from hcde.analysis.equilibria import stable_rest
from hcde.errors import ConfigError, HCDEError
from hcde.materials import Gent, Material
from hcde.membrane import kernel as K
from hcde.membrane.outputs import OUT
from hcde.results import LIMIT_PARAMETERS, Fold, Path, State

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


def check_stretch_limit(x):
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
    #: the stability sum S / (|k_top| + |k_bot|) (see the module docstring): not a failure
    #: mode of its own, so not among :meth:`items`
    stability_sum: Margin | None = None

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
                for k in (*KINDS, "stability_sum")}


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


#: the loads a control snaps through at: (load, its unit, the fold of the punch branch)
_FOLD_LOADS = {"voltage": ("voltage", "V", None),
               "force": ("force", "N", "max_force"),
               "apical_displacement": ("apical_displacement", "m", "max_displacement")}
#: the load of each control that can snap through (a free state is under voltage control)
_CONTROL_LOADS = {"voltage": "voltage", "rest": "voltage", "path": "voltage",
                  "force": "force", "displacement": "apical_displacement"}


def snap_limit(act, state: State):
    """The load and its value at the fold that ``state``'s control snaps through at.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator that solved ``state``.
    state : State
        The state.

    Returns
    -------
    tuple of (str, float) or None
        ("voltage", e at the maximum voltage) for a free state (the branch from rest:
        :meth:`hcde.Actuator.max_voltage`, when it is a fold); ("force", F_max) under a
        held force and ("apical_displacement", d_max) under a held displacement, from
        the folds of the punch branch at the state's voltage; loads normalised. None
        where the control has no fold (a branch that rises to its end, a held contact
        radius, or no branch).
    """
    free = state.reference_contact_radius_n == 0.0
    load = _CONTROL_LOADS.get(state.control)
    if load is None or free != (load == "voltage"):
        return None
    try:
        if load == "voltage":
            fold = act.max_voltage()
            return None if fold is None or fold.kind != "max_voltage" else ("voltage", fold.value)
        branch = act.punch_branch(state.e2)
    except HCDEError:
        return None
    i = branch.folds.get(_FOLD_LOADS[load][2])
    if i is None:
        return None
    if load == "force":
        return "force", float(branch.force[i])
    return "apical_displacement", state.rest_top_height_n - float(branch.height[i])


def _snap_margin(act, state: State, fold) -> Margin | None:
    """The distance to the fold as a fraction of the load there (see the module docstring)."""
    if fold is None:
        return None
    if fold == "auto":
        limit = snap_limit(act, state)
    elif isinstance(fold, Fold) and fold.parameter in _FOLD_LOADS:
        limit = (fold.parameter, fold.value)
    else:
        raise ConfigError(f"fold must be 'auto', None or a Fold of the voltage, the force or the "
                          f"apical displacement, got {fold!r}")
    if limit is None:
        return None
    key, at_fold = limit
    now = state.normalized(key)
    m = 1.0 - now / at_fold if at_fold != 0 else 0.0
    if state.stable is False:
        m = -abs(m)  # past the fold: on the branch the control cannot hold
    scale = LIMIT_PARAMETERS[key][1](state.design)  # the load's SI unit
    return Margin("snap_through", float(m), "", math.nan, float(state.si(key)),
                  float(at_fold * scale), _FOLD_LOADS[key][1])


def _stability_margin(act, state: State) -> Margin | None:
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
    return Margin("stability_sum", float(m), "", math.nan, float(S * unit), 0.0, "Pa/m^3")


def margins(act, state: State, *, breakdown_field=None, stretch_limit: float | None = None,
            profiles=None, fold="auto") -> Margins:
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
    fold : "auto", None or Fold, default "auto"
        What the snap-through margin measures the distance to: "auto", the fold that
        the state's control snaps through at (:func:`snap_limit`: the maximum voltage
        of the branch from rest for a free state, the punch branch's maximum force or
        displacement under a held force or displacement); a :class:`~hcde.results.Fold`
        of the voltage, the force or the apical displacement; None for no snap-through
        margin (e.g. where the fold of every step would have to be traced).

    Returns
    -------
    Margins
        One :class:`Margin` per mode (None for modes that do not apply), each
        normalised to 1 far from failure and <= 0 once failed, with where it is
        smallest and the critical value in SI (for ``snap_through``, the load now and
        at the fold); and ``stability_sum`` beside them.

    Raises
    ------
    hcde.errors.ConfigError
        If ``breakdown_field``, ``stretch_limit`` or ``fold`` is invalid.

    Examples
    --------
    >>> from hcde import Actuator
    >>> from hcde.analysis.failure import margins
    >>> act = Actuator()
    >>> m = margins(act, act.solve(voltage=2500.0)).snap_through
    >>> round(m.margin, 3), round(m.limit)   # 2.5 kV is 18 % below the 3047 V fold
    (0.179, 3047)
    """
    bf = BreakdownField.of(breakdown_field)
    xl = check_stretch_limit(stretch_limit)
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
    return Margins(breakdown, tension, rupture, locking, instab, _snap_margin(act, state, fold),
                   _stability_margin(act, state))


# --- margins from the kernel's extremes ---------------------------------------------------------

#: a margin from the kernel's extremes at or below this sends its state to the profiles.
#: The kernel's extremes are the fields at the nodes of the shot's grid, the profiles' the
#: same nodes and the start before them: the apex (R = 0), added here from the apex
#: stretch, or the contact disc inside a punch's rim, whose fields are the rim's. What
#: is left is round-off (the same formulas, compiled and in numpy: ~1e-15)
SCREEN_MARGIN = 1e-9


#: areal stretches at which a breakdown field given as a function (or a power of the areal
#: stretch above 1) is read, from 1 to the largest along the membrane, geometrically: its
#: margin is least at one end of that range wherever the margin is monotone in the stretch
BREAKDOWN_SAMPLES = 257


def kernel_margins(act, states, *, breakdown_field=None,
                   stretch_limit: float | None = None) -> dict[str, np.ndarray | None]:
    """Each mode's margin at every state from the kernel's extremes (no profile).

    The shots that solved a state track the least s1, s2 and ds1/dl1 and the largest
    stretches and areal stretch along each membrane (:data:`hcde.membrane.outputs.OUT`);
    with the apex's own fields (from its stretch) the margins of the modes that depend
    only on them follow, normalised as :func:`margins` normalises them, and equal those
    from the profiles to round-off (see :data:`SCREEN_MARGIN`).

    Two modes depend on more than one extreme, and their margins here are lower bounds,
    equal to the profiles' where the extremes decide them: the locking of a Gent membrane,
    1 - (I - 3) / Jm with I bounded from the largest l1, l2 and areal stretch (I rises with
    both stretches wherever the membrane is in tension, so no node's I is above the bound;
    equal where all three are largest at one node, as at an inflated apex), and a breakdown
    field that is a function of the areal
    stretch (or a power above 1), the least of its margin over the areal stretches from 1
    (the least a membrane in tension has: l1 l2 > 1 where s1, s2 > 0) to the largest
    (equal where the margin falls as the stretch rises). A state whose membranes are not
    both in tension gets NaN there: the bound needs it.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator that solved the states.
    states : sequence of State
        The states.
    breakdown_field : float or callable or BreakdownField, optional
        Breakdown field of the active membrane [V/m].
    stretch_limit : float, optional
        Largest allowed principal stretch [-], > 1.

    Returns
    -------
    dict
        kind -> numpy.ndarray of the margins (one per state) for "loss_of_tension",
        "material_instability", "rupture" (None without a stretch limit), "breakdown"
        (None without a breakdown field) and "locking" (inf for laws without a stretch
        limit; None where a membrane's law has one the extremes cannot bound: a law
        other than Gent).
    """
    bf = BreakdownField.of(breakdown_field)
    xl = check_stretch_limit(stretch_limit)
    pair = act.pair
    # the named outputs (a viscous shot appends its own after them)
    top = np.array([s.top_out[:OUT.size] for s in states]).reshape(len(states), OUT.size)
    bottom = np.array([s.bottom_out[:OUT.size] for s in states]).reshape(len(states), OUT.size)
    out: dict[str, np.ndarray | None] = {}
    e2 = np.array([s.e2 for s in states], float)
    # the apex of a membrane that starts there (the top under a punch starts on its rim)
    apexes = ((top, pair.top, np.array([s.top_stretch for s in states], float), 0.0,
               np.array([s.reference_contact_radius_n == 0.0 for s in states], bool)),
              (bottom, pair.bottom, np.array([s.bottom_stretch for s in states], float), e2,
               np.ones(len(states), bool)))
    tension, instability, stretch, locking = [], [], [], []
    for outs, mem, lam, e2_m, at_apex in apexes:
        s_ref, k_ref = _flat_references(mem)
        # the apex is equi-biaxial: l1 = l2 = lam, l1 l2^2 = lam^3
        w1, w2, w11, _ = (np.asarray(w, float) for w in mem.material.derivatives(lam, lam))
        s_apex = np.minimum(w1, w2) - e2_m * lam**3
        least_s = np.minimum(outs[:, OUT.min_s1], outs[:, OUT.min_s2])
        least_k = outs[:, OUT.min_ds1_dl1]
        l1_max = np.where(at_apex, np.maximum(outs[:, OUT.max_l1], lam), outs[:, OUT.max_l1])
        l2_max = np.where(at_apex, np.maximum(outs[:, OUT.max_l2], lam), outs[:, OUT.max_l2])
        least_s = np.where(at_apex, np.minimum(least_s, s_apex), least_s)
        least_k = np.where(at_apex, np.minimum(least_k, w11 - e2_m * lam * lam), least_k)
        stretch.append(np.maximum(l1_max, l2_max))
        tension.append(least_s / s_ref)
        instability.append(least_k / k_ref)
        areal = np.where(at_apex, np.maximum(outs[:, OUT.max_areal], lam * lam),
                         outs[:, OUT.max_areal])
        locking.append(_locking_bound(mem.material, l1_max, l2_max, areal))
    out["loss_of_tension"] = np.minimum(*tension)
    out["material_instability"] = np.minimum(*instability)
    in_tension = out["loss_of_tension"] > 0.0
    out["rupture"] = None
    if xl is not None:
        out["rupture"] = (xl - np.maximum(*stretch)) / (xl - 1.0)
    out["locking"] = None
    if locking[0] is not None and locking[1] is not None:
        both = np.minimum(*locking)
        out["locking"] = np.where(np.isinf(both) | in_tension, both, np.nan)
    out["breakdown"] = None
    if bf is not None:
        lam = apexes[1][2]
        areal = np.maximum(bottom[:, OUT.max_areal], lam * lam)
        # the true field is the nominal one (e sqrt(mu/eps), the same all along the active
        # membrane) times the areal stretch
        nominal = np.sqrt(np.maximum(e2, 0.0)) * act.design.bottom.field_unit
        if bf.function is None and bf.exponent <= 1.0:
            # 1 - e a sqrt(mu/eps) / (e0 a^k) falls as the areal stretch a rises (k <= 1)
            out["breakdown"] = 1.0 - nominal * areal / bf(areal)
        else:
            a = np.geomspace(1.0, np.maximum(areal, 1.0), BREAKDOWN_SAMPLES, axis=-1)
            m = 1.0 - nominal[:, None] * a / bf(a)
            least = np.min(m, axis=-1)
            out["breakdown"] = np.where(in_tension, least, np.nan)
    return out


def _locking_bound(material, l1_max, l2_max, areal_max):
    """A lower bound of a membrane's locking margin from its largest stretches and areal
    stretch: inf for a law without a stretch limit, None for a limit the extremes cannot
    bound (a law other than Gent)."""
    if type(material).stretch_margin is Material.stretch_margin:
        return np.full(np.shape(l1_max), np.inf)
    if not isinstance(material, Gent):
        return None
    # A node has l1 <= L1, l2 <= L2 and 1 < a = l1 l2 <= A (l1 l2 > 1 where s1, s2 > 0).
    # At a given a, l1^2 + l2^2 is largest at an end of l1 in [a / L2, L1]; each end's
    # I = l1^2 + l2^2 + a^-2 is convex in a^2, so largest at a = 1 or a = A. Equal to the
    # node's I where the largest stretches are at one node (A = L1 L2), as at an apex
    L1, L2, A = (np.asarray(v, float) for v in (l1_max, l2_max, areal_max))
    excess = -np.inf
    for a in (np.ones_like(A), np.minimum(A, L1 * L2)):
        ends = np.maximum(L1**2 + (a / L1) ** 2, L2**2 + (a / L2) ** 2)
        excess = np.maximum(excess, ends + a**-2 - 3.0)
    return 1.0 - excess / material.jm


def may_fail(act, states, *, breakdown_field=None,
             stretch_limit: float | None = None) -> dict[str, np.ndarray]:
    """Per mode, the states whose margin may be failed (a superset of those failed).

    From the kernel's extremes (:func:`kernel_margins`, within :data:`SCREEN_MARGIN` of
    zero or below: its margins are exact or lower bounds) and the stability sum (a
    snap-through margin is failed where the sum is <= 0 or the state is unstable); a mode
    the extremes cannot bound (the locking of a law with a stretch limit other than
    Gent) marks every state.

    Parameters
    ----------
    act : hcde.Actuator
        The actuator that solved the states.
    states : sequence of State
        The states.
    breakdown_field : float or callable or BreakdownField, optional
        Breakdown field of the active membrane [V/m].
    stretch_limit : float, optional
        Largest allowed principal stretch [-], > 1.

    Returns
    -------
    dict
        kind of :data:`KINDS` -> numpy.ndarray of bool, one per state.
    """
    n = len(states)
    est = kernel_margins(act, states, breakdown_field=breakdown_field,
                         stretch_limit=stretch_limit)
    flags = {}
    for kind in ("loss_of_tension", "material_instability", "rupture", "breakdown", "locking"):
        if est[kind] is not None:
            flags[kind] = ~(est[kind] > SCREEN_MARGIN)  # NaN: to the profiles
        elif kind == "rupture" and stretch_limit is None:
            flags[kind] = np.zeros(n, bool)
        elif kind == "breakdown" and breakdown_field is None:
            flags[kind] = np.zeros(n, bool)
        else:
            flags[kind] = np.ones(n, bool)
    S = np.array([s.stability for s in states], float)
    unstable = np.array([s.stable is False for s in states], bool)
    with np.errstate(invalid="ignore"):
        flags["snap_through"] = np.isfinite(S) & ((S <= 0.0) | unstable)
    return flags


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

    Margins are screened at every state from the kernel's extremes of the shots that
    solved it (:func:`may_fail`); the states where a mode may have failed get their
    margins from the profiles (:func:`margins`), and the first zero crossing is
    interpolated linearly between neighbouring states (``position`` is the
    fractional state index); a fold of the path (snap-through under the
    path's control) counts as a failure where it is passed; if nothing failed
    and the path ended early because a membrane failed, that end is reported.
    """
    states = list(path.states)
    if not states:
        return None
    bf = BreakdownField.of(breakdown_field)
    xl = check_stretch_limit(stretch_limit)
    # the margins of a state from its profiles only where the kernel's extremes say that
    # a mode may have failed there (and at the state before it, for the crossing)
    suspects = may_fail(act, states, breakdown_field=bf, stretch_limit=xl)
    series: dict[int, Margins] = {}

    def at(i: int) -> Margins:
        if i not in series:
            series[i] = margins(act, states[i], breakdown_field=bf, stretch_limit=xl)
        return series[i]

    best: tuple[float, str, Margin | None] | None = None
    for kind in KINDS:
        for i in np.flatnonzero(suspects[kind]):
            i = int(i)
            m = getattr(at(i), kind)
            if m is None or not m.failed:
                continue
            pos = float(i)
            prev = getattr(at(i - 1), kind) if i > 0 else None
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
    xl = check_stretch_limit(stretch_limit)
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


__all__ = [
    "CODES",
    "KINDS",
    "MODE_NAMES",
    "BreakdownField",
    "Failure",
    "Margin",
    "Margins",
    "BREAKDOWN_SAMPLES",
    "SCREEN_MARGIN",
    "check_stretch_limit",
    "kernel_margins",
    "margins",
    "may_fail",
    "path_failure",
    "snap_limit",
    "state_failure",
    "voltage_onsets",
]
