"""Equilibrium states and paths of states, in SI and normalised.

A :class:`State` keeps the normalised solution of the pair (top membrane's
units: lengths / A, pressure / (mu H / A), force / (mu A H); voltage and field
in the active (bottom) membrane's H sqrt(mu/eps) and sqrt(mu/eps)) and turns it
into SI on request. :class:`Path` is an ordered list of states with the folds
found along it; it writes CSV with labelled columns.

In a notebook every result shows itself (:class:`Displayed`): ``_repr_html_`` is a small
table with units, and ``.plot(ax=None)`` draws it and returns the Axes. The drawing is
the plotting layer's (matplotlib is imported only there): :mod:`hcde.plotting.results`
registers one function per kind of result in :data:`PLOTTERS` when it is imported, and
the first ``.plot()`` imports it (:data:`PLOTTING_MODULE`) if nothing has yet.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hcde.design import ActuatorDesign
from hcde.display import (  # noqa: F401 (shown here as well: the results' own API)
    PLOTTERS,
    PLOTTING_MODULE,
    Displayed,
    html_table,
    number_text,
    plot_result,
    register_plotter,
)
from hcde.membrane.gridcheck import design_grid, largest, pair_errors
from hcde.membrane.model import design_membranes, state_profiles
from hcde.membrane.outputs import OUT

#: how every CSV of hcde writes its floats: 15 significant digits, so that a quantity read
#: back (and identities among quantities, such as F = pi b^2 p) holds to ~1e-15
CSV_FLOAT_FORMAT = "%.15g"

#: Every quantity a state reports, as (key, SI unit, normalised unit).
QUANTITIES = (
    ("voltage", "V", "H sqrt(mu/eps)"),
    ("pressure", "Pa", "mu H / A"),
    ("apical_displacement", "m", "A"),
    ("top_apex_height", "m", "A"),
    ("bottom_apex_height", "m", "A"),
    ("force", "N", "mu A H"),
    ("contact_radius", "m", "A"),
    ("reference_contact_radius", "m", "A"),
    ("max_true_field", "V/m", "sqrt(mu/eps)"),
    ("top_volume", "m^3", "A^3"),
    ("bottom_volume", "m^3", "A^3"),
)


def overhanging(top_out, bottom_out) -> tuple[str, ...]:
    """The membranes ("top", "bottom") whose profile reaches outside their ring.

    A meridian arrives at its clamp with slope theta(1); r' = l1 cos(theta), so where
    theta(1) > 90 degrees the radius falls into the clamp: just inside it the membrane
    lies farther out than its ring (r > ring radius), and the bulge overhangs its base.
    The test reads the kernel's end state only (the kernel reports no largest radius):
    it is exact for meridians whose slope rises monotonically from the apex (every free
    bulge under pressure in tension, the punched dome), which is what a cell must hold.

    Parameters
    ----------
    top_out, bottom_out : numpy.ndarray
        The kernel's outputs at the end of each membrane's shot.

    Returns
    -------
    tuple of str
    """
    return tuple(name for name, out in (("top", top_out), ("bottom", bottom_out))
                 if float(out[OUT.theta_end]) > 0.5 * math.pi)


def unit_scales(design: ActuatorDesign) -> dict[str, float]:
    """The SI factor of every quantity of :data:`QUANTITIES` for a design.

    A quantity in SI is its normalised value times its factor (the voltage: e times
    H sqrt(mu/eps) of the bottom membrane; lengths, pressure, force and volumes in the top
    membrane's units; the field in the bottom membrane's sqrt(mu/eps)).

    Parameters
    ----------
    design : ActuatorDesign
        The design whose unit factors are wanted.

    Returns
    -------
    dict
        key of :data:`QUANTITIES` -> SI factor.
    """
    top, bot = design.top, design.bottom
    return {
        "voltage": bot.voltage_unit,
        "pressure": top.pressure_unit,
        "apical_displacement": top.length_unit,
        "top_apex_height": top.length_unit,
        "bottom_apex_height": top.length_unit,
        "force": top.force_unit,
        "contact_radius": top.length_unit,
        "reference_contact_radius": top.length_unit,
        "max_true_field": bot.field_unit,
        "top_volume": top.volume_unit,
        "bottom_volume": top.volume_unit,
    }


#: The verdicts a state can carry: verdict -> (exit status, meaning).
#:
#: The exit status is that of ``hcde solve`` (and of every command that reports one
#: state) when a state carries the verdict.
VERDICTS = {
    "ok": (0, "a stable equilibrium, every membrane in tension"),
    "unstable": (3, "an equilibrium that is unstable under its control"),
    "undetermined": (3, "an equilibrium whose stability cannot be decided (see its message)"),
    "fold": (3, "the limit point of a branch itself: marginally stable"),
    "end": (3, "the end of a branch (see its message)"),
    "loss_of_tension": (3, "a membrane has s1 or s2 <= 0: it wrinkles, membrane theory fails"),
    "inaccurate": (3, "an equilibrium whose discretisation error estimate stays above the grid "
                      "tolerance on the finest grid tried (see its message and grid_error)"),
}


#: the quantities of a state's table: (key, label, SI unit shown, factor from SI)
STATE_ROWS = (
    ("voltage", "voltage", "kV", 1e-3),
    ("apical_displacement", "apical displacement", "mm", 1e3),
    ("pressure", "pressure", "Pa", 1.0),
    ("force", "force", "mN", 1e3),
    ("contact_radius", "contact radius", "mm", 1e3),
    ("top_apex_height", "top apex height", "mm", 1e3),
    ("bottom_apex_height", "bottom apex depth", "mm", 1e3),
    ("max_true_field", "largest true field", "MV/m", 1e-6),
)


@dataclass(frozen=True)
class State(Displayed):
    """One equilibrium of the actuator, normalised, with SI on request.

    States are built by :class:`~hcde.Actuator` (and everything that calls it), not by
    hand. The fields are normalised in the top membrane's units (lengths / A, pressure
    / (mu H / A), force / (mu A H)); the voltage and the field in the bottom (active)
    membrane's H sqrt(mu/eps) and sqrt(mu/eps). :meth:`si` and the properties
    (:attr:`voltage`, :attr:`apical_displacement`, ...) give SI.

    Parameters
    ----------
    design : ActuatorDesign
        The design this state belongs to (it carries the unit factors).
    control : str
        What held the state: "rest", "voltage", "displacement", "force",
        "contact_radius" or "path".
    top_stretch : float
        Apex stretch of the top membrane, or the stretch of its contact disc under a
        punch [-].
    pressure_n : float
        Fluid pressure / (mu H / A) in the top membrane's units [-].
    reference_contact_radius_n : float
        Reference radius B of the punch contact / A_top [-] (0 without contact).
    bottom_stretch : float
        Apex stretch of the bottom membrane [-].
    e2 : float
        Squared nominal field of the bottom membrane, (Phi / (H sqrt(mu/eps)))^2 [-].
    top_out, bottom_out : numpy.ndarray
        The kernel's outputs at the end of each membrane's shot (normalised, each in its
        own units; read by name through ``hcde.membrane.outputs.OUT``).
    rest_top_height_n : float, default 0.0
        Rest apex height of the top membrane / A_top [-]; the apical displacement is
        measured from it.
    residual : float, default 0.0
        Largest absolute residual of the equilibrium equations (normalised).
    converged : bool, default True
        Whether Newton reached its tolerance.
    stability : float, default nan
        dp_top/dV_top + dp_bot/dV_bot in top units, to ~1e-4 relative; > 0 is stable
        while both membranes are before the volume maxima of their characteristics.
    stable : bool or None, default None
        The stability verdict under ``control`` at fixed fluid volume; None when it
        cannot be decided (see ``message``).
    status : str, default "ok"
        "ok"; "fold" or "end" for the limit of a branch; "loss_of_tension" when s2 <= 0
        somewhere. :attr:`verdict` combines it with ``stable``.
    message : str, default ""
        Why the state is flagged or its stability undetermined ("" when nothing to say).
    steps : int, default 120
        RK4 steps per membrane of the actuator that solved this state.
    grid_steps : tuple of int, default ()
        (top, bottom) steps of the grid the state was solved on, where the grid's error
        control refined one (:attr:`membrane_steps`); () for the actuator's own.
    grid_estimate : float or None, default NaN
        The estimate of :attr:`grid_error` made when the state was built; None where it
        was taken from a near state's (then made when :attr:`grid_error` is read).
    grid_tolerance : float, default 1e-8
        The grid tolerance the state was refined to (:mod:`hcde.actuator.grid`).

    See Also
    --------
    hcde.results.QUANTITIES : the quantities of :meth:`si` and :meth:`normalized`.
    hcde.results.VERDICTS : the verdicts and what each means.
    """

    design: ActuatorDesign = field(repr=False)
    control: str  #: "rest", "voltage", "displacement", "force", "contact_radius", "path"
    top_stretch: float  #: apex stretch, or stretch of the contact disc under a punch
    pressure_n: float  #: fluid pressure / (mu H / A) of the top membrane
    reference_contact_radius_n: float  #: B / A_top (0 without contact)
    bottom_stretch: float  #: apex stretch of the bottom membrane
    e2: float  #: squared nominal field of the bottom membrane, (Phi / (H sqrt(mu/eps)))^2
    top_out: np.ndarray = field(repr=False)
    bottom_out: np.ndarray = field(repr=False)
    rest_top_height_n: float = 0.0  #: rest apex height of the top membrane / A_top
    residual: float = 0.0  #: max |residual| of the equilibrium equations (normalised)
    converged: bool = True
    #: dp_top/dV_top + dp_bot/dV_bot (top units), to ~1e-4 relative (from the Jacobian of the
    #: last Newton iterate; recomputed with central differences near a sign change)
    stability: float = math.nan
    stable: bool | None = None
    #: "ok"; "fold" or "end" for the limit of a branch; "loss_of_tension" when s2 <= 0 somewhere
    status: str = "ok"
    message: str = ""
    steps: int = 120  #: RK4 steps per membrane of the actuator that solved this state
    #: (top, bottom) steps of the grid the state was solved on: the actuator's, or finer
    #: where its error control refined a membrane's grid; () for the actuator's own
    grid_steps: tuple = ()
    #: the estimate of :attr:`grid_error` made when the state was built; None where the
    #: builder took it from a near state's (made when :attr:`grid_error` is first read)
    grid_estimate: float | None = math.nan
    grid_tolerance: float = 1e-8  #: the tolerance the grid was refined to

    plot_kind: ClassVar[str] = "state"

    def __repr__(self) -> str:
        return (f"State({self.design.name!r}, voltage={self.voltage:.6g} V, "
                f"apical_displacement={self.apical_displacement * 1e3:.6g} mm, "
                f"pressure={self.pressure:.6g} Pa, force={self.force * 1e3:.6g} mN, "
                f"control={self.control!r}, verdict={self.verdict!r})")

    def summary_title(self) -> str:
        return (f"State of {self.design.name!r} under {self.control} control: "
                f"{self.verdict}" + (f" ({self.message})" if self.message else ""))

    def summary_rows(self) -> list[tuple]:
        units = {key: n_unit for key, _, n_unit in QUANTITIES}
        rows = [(label, number_text(self.si(key) * factor), unit,
                 f"{number_text(self.normalized(key))} {units[key]}")
                for key, label, unit, factor in STATE_ROWS]
        rows.append(("stable", str(self.stable), "", ""))
        rows.append(("stability sum", number_text(self.stability), "", "mu H / A^4"))
        return rows

    # --- unit factors ----------------------------------------------------------------
    @functools.cached_property
    def _scales(self) -> dict[str, float]:
        # once per state (the design is frozen): SI = normalised x factor
        return unit_scales(self.design)

    def normalized(self, key: str) -> float:
        """A quantity of :data:`QUANTITIES` in the normalised units.

        Parameters
        ----------
        key : str
            A key of :data:`QUANTITIES`, e.g. "voltage" or "apical_displacement".

        Returns
        -------
        float
            The quantity in its normalised unit (the third entry of its row of
            :data:`QUANTITIES`; the voltage as e = Phi / (H sqrt(mu/eps)), not e2).

        Raises
        ------
        KeyError
            If ``key`` is not a quantity.
        """
        a_ratio = self.design.bottom.length_unit / self.design.top.length_unit
        if key == "voltage":
            return math.sqrt(max(self.e2, 0.0))
        if key == "pressure":
            return self.pressure_n
        if key == "top_apex_height":
            return -float(self.top_out[OUT.z_end])
        if key == "apical_displacement":
            return self.rest_top_height_n + float(self.top_out[OUT.z_end])
        if key == "bottom_apex_height":
            return -float(self.bottom_out[OUT.z_end]) * a_ratio
        if key == "force":
            b = self.top_stretch * self.reference_contact_radius_n
            return math.pi * b * b * self.pressure_n
        if key == "contact_radius":
            return self.top_stretch * self.reference_contact_radius_n
        if key == "reference_contact_radius":
            return self.reference_contact_radius_n
        if key == "max_true_field":
            return math.sqrt(max(self.e2, 0.0)) * float(self.bottom_out[OUT.max_areal])
        if key == "top_volume":
            return float(self.top_out[OUT.volume])
        if key == "bottom_volume":
            return float(self.bottom_out[OUT.volume]) * a_ratio**3
        raise KeyError(key)

    def si(self, key: str) -> float:
        """A quantity of :data:`QUANTITIES` in SI.

        Parameters
        ----------
        key : str
            A key of :data:`QUANTITIES`, e.g. "voltage" or "force".

        Returns
        -------
        float
            The quantity in its SI unit (the second entry of its row of
            :data:`QUANTITIES`: [V], [Pa], [m], [N], [V/m] or [m^3]).

        Raises
        ------
        KeyError
            If ``key`` is not a quantity.
        """
        return self.normalized(key) * self._scales[key]

    # convenient SI attributes
    voltage = property(lambda self: self.si("voltage"),
                       doc="Voltage on the bottom membrane [V].")
    pressure = property(lambda self: self.si("pressure"), doc="Fluid pressure [Pa].")
    apical_displacement = property(lambda self: self.si("apical_displacement"),
                                   doc="Apex of the top membrane below its rest height [m] "
                                       "(downward > 0).")
    top_apex_height = property(lambda self: self.si("top_apex_height"),
                               doc="Apex height of the top membrane above its ring [m].")
    bottom_apex_height = property(lambda self: self.si("bottom_apex_height"),
                                  doc="Apex depth of the bottom membrane below its ring [m].")
    force = property(lambda self: self.si("force"), doc="Punch force, F = pi b^2 p [N].")
    contact_radius = property(lambda self: self.si("contact_radius"),
                              doc="Deformed radius b of the punch contact [m] (0 when free).")
    max_true_field = property(lambda self: self.si("max_true_field"),
                              doc="Largest true field in the bottom membrane [V/m].")

    @property
    def verdict(self) -> str:
        """The one verdict of this state (a key of :data:`VERDICTS`).

        The status flags of the builder (loss of tension, fold, end) come
        first; an unflagged state is "ok" only when it is stable.
        """
        if self.status != "ok":
            return self.status
        return {True: "ok", False: "unstable"}.get(self.stable, "undetermined")

    @property
    def membrane_steps(self) -> tuple[int, int]:
        """(top, bottom) steps of the grid this state was solved on."""
        return tuple(self.grid_steps) if self.grid_steps else (self.steps, self.steps)

    @functools.cached_property
    def grid_error(self) -> float:
        """The Richardson estimate of this state's discretisation error (relative: the
        clamps and apex heights over the ring radius, the fluid volume over its own;
        :mod:`hcde.membrane.gridcheck`); NaN where none can be made (membranes that carry
        a viscous history)."""
        if self.grid_estimate is not None:
            return float(self.grid_estimate)
        d = self.design
        top, bottom = design_grid(d, *self.membrane_steps)
        return largest(pair_errors(top, bottom, d.top.pressure_unit / d.bottom.pressure_unit,
                               d.bottom.volume_unit / d.top.volume_unit, self.top_stretch,
                               self.pressure_n, self.reference_contact_radius_n,
                               self.bottom_stretch, self.e2, self.top_out, self.bottom_out))

    @property
    def grid_flagged(self) -> bool:
        """The state's discretisation error estimate is above its grid tolerance."""
        return bool(self.grid_error > self.grid_tolerance)

    @property
    def overhang(self) -> bool:
        """Whether a membrane's profile reaches outside its ring (r > ring radius
        somewhere): the bulge is wider than its base (:func:`overhanging`)."""
        return bool(overhanging(self.top_out, self.bottom_out))

    @property
    def overhang_membranes(self) -> tuple[str, ...]:
        """The membranes ("top", "bottom") that overhang their ring (:func:`overhanging`)."""
        return overhanging(self.top_out, self.bottom_out)

    @property
    def margins(self) -> dict[str, float]:
        """Normalised extremes along both membranes (min stresses / mu, min ds1/dl1, max stretch)."""
        t, b = self.top_out, self.bottom_out
        return {
            "min_s1": float(min(t[OUT.min_s1], b[OUT.min_s1])),
            "min_s2": float(min(t[OUT.min_s2], b[OUT.min_s2])),
            "min_ds1_dl1": float(min(t[OUT.min_ds1_dl1], b[OUT.min_ds1_dl1])),
            "max_stretch": float(max(t[OUT.max_l1], t[OUT.max_l2], b[OUT.max_l1], b[OUT.max_l2])),
        }

    def to_dict(self) -> dict:
        """Every quantity in SI with its ``_normalized`` twin, plus the status flags.

        Returns
        -------
        dict
            For each key of :data:`QUANTITIES` its SI value and ``key + "_normalized"``;
            then ``stable``, ``stability``, ``converged``, ``residual``, ``status``,
            ``verdict``, ``message``, ``control``, ``overhang`` (:attr:`overhang`), the
            two stretches and the :attr:`margins`.
        """
        d: dict = {}
        scales = self._scales
        for key, _, _ in QUANTITIES:
            value = self.normalized(key)
            d[key] = value * scales[key]
            d[key + "_normalized"] = value
        d.update(
            stable=self.stable,
            stability=self.stability,
            converged=bool(self.converged),
            residual=self.residual,
            status=self.status,
            verdict=self.verdict,
            message=self.message,
            control=self.control,
            overhang=self.overhang,
            grid_error=None if math.isnan(self.grid_error) else self.grid_error,
            grid_tolerance=self.grid_tolerance,
            grid_flagged=self.grid_flagged,
            grid_steps=list(self.membrane_steps),
            top_stretch=self.top_stretch,
            bottom_stretch=self.bottom_stretch,
            **self.margins,
        )
        return d

    def profiles(self, *, normalized: bool = False):
        """(top, bottom) :class:`MembraneProfile` of the fields along R, SI by default.

        Parameters
        ----------
        normalized : bool, default False
            Each membrane in its own normalised units instead of SI.

        Returns
        -------
        top, bottom : MembraneProfile
            The fields along the reference radius of each membrane.
        """
        d = self.design
        top, bottom = state_profiles(*design_membranes(d, *self.membrane_steps),
                                     d.top.pressure_unit / d.bottom.pressure_unit,
                                     self.top_stretch, self.pressure_n,
                                     self.reference_contact_radius_n, self.bottom_stretch, self.e2)
        return (MembraneProfile.from_normalized("top", top, self.design.top,
                                                normalized=normalized),
                MembraneProfile.from_normalized("bottom", bottom, self.design.bottom,
                                                normalized=normalized))


MARGIN_KEYS = ("min_s1", "min_s2", "min_ds1_dl1", "max_stretch")


def state_table(states) -> dict[str, np.ndarray]:
    """The numbers of :meth:`State.to_dict` over many states, a column at a time.

    Every column is computed in one pass over the states' fields and the kernel's
    outputs (no profile, no per-value unit lookup): the unit factors of a design are
    taken once (:func:`unit_scales`), and a quantity in SI is its normalised column
    times its factor, the same product as :meth:`State.si`, so that every value equals
    the state's own to the last bit.

    Parameters
    ----------
    states : sequence of State
        The states (of one design or of several).

    Returns
    -------
    dict
        key -> numpy.ndarray of float, one entry per state: for each key of
        :data:`QUANTITIES` the SI column and ``key + "_normalized"``; then
        ``stability``, ``residual``, ``top_stretch``, ``bottom_stretch`` and the
        :attr:`State.margins` (``min_s1``, ``min_s2``, ``min_ds1_dl1``, ``max_stretch``).
    """
    n = len(states)
    size = OUT.size
    top = np.empty((n, size))
    bottom = np.empty((n, size))
    fields = np.empty((n, 7))
    designs: dict[int, tuple] = {}
    factor = np.empty((n, len(QUANTITIES) + 2))
    for i, s in enumerate(states):
        # the named outputs (a viscous shot appends its own after them)
        top[i] = s.top_out[:size]
        bottom[i] = s.bottom_out[:size]
        fields[i] = (s.e2, s.pressure_n, s.top_stretch, s.reference_contact_radius_n,
                     s.rest_top_height_n, s.stability, s.residual)
        row = designs.get(id(s.design))
        if row is None:
            sc = unit_scales(s.design)
            a_ratio = s.design.bottom.length_unit / s.design.top.length_unit
            row = designs[id(s.design)] = (*(sc[key] for key, _, _ in QUANTITIES),
                                           a_ratio, a_ratio**3)
        factor[i] = row
    e2, p, st, ref, h_rest, stability, residual = fields.T
    a_ratio, a_ratio3 = factor[:, -2], factor[:, -1]
    e = np.sqrt(np.maximum(e2, 0.0))
    b = st * ref
    normalized = {
        "voltage": e,
        "pressure": p,
        "apical_displacement": h_rest + top[:, OUT.z_end],
        "top_apex_height": -top[:, OUT.z_end],
        "bottom_apex_height": -bottom[:, OUT.z_end] * a_ratio,
        "force": math.pi * b * b * p,
        "contact_radius": b,
        "reference_contact_radius": ref,
        "max_true_field": e * bottom[:, OUT.max_areal],
        "top_volume": top[:, OUT.volume],
        "bottom_volume": bottom[:, OUT.volume] * a_ratio3,
    }
    table: dict[str, np.ndarray] = {}
    for j, (key, _, _) in enumerate(QUANTITIES):
        table[key] = normalized[key] * factor[:, j]
        table[key + "_normalized"] = normalized[key]
    table["stability"] = stability
    table["residual"] = residual
    table["top_stretch"] = st
    table["bottom_stretch"] = np.array([s.bottom_stretch for s in states], float)
    table["min_s1"] = np.minimum(top[:, OUT.min_s1], bottom[:, OUT.min_s1])
    table["min_s2"] = np.minimum(top[:, OUT.min_s2], bottom[:, OUT.min_s2])
    table["min_ds1_dl1"] = np.minimum(top[:, OUT.min_ds1_dl1], bottom[:, OUT.min_ds1_dl1])
    table["max_stretch"] = np.max([top[:, OUT.max_l1], top[:, OUT.max_l2],
                                   bottom[:, OUT.max_l1], bottom[:, OUT.max_l2]], axis=0)
    return table


#: fields of a membrane profile: (name, SI unit, what the normalised value is divided by)
PROFILE_FIELDS = (
    ("R", "m", "A"),
    ("r", "m", "A"),
    ("z", "m", "A"),
    ("theta", "rad", "1"),
    ("l1", "1", "1"),
    ("l2", "1", "1"),
    ("s1", "Pa", "mu"),
    ("s2", "Pa", "mu"),
    ("sigma1", "Pa", "mu"),
    ("sigma2", "Pa", "mu"),
    ("true_field", "V/m", "sqrt(mu/eps)"),
    ("volume", "m^3", "A^3"),
    ("ds1_dl1", "Pa", "mu"),
)

_PROFILE_DOC = {
    "R": "reference radius", "r": "radius", "z": "height above the ring plane (the membrane's "
    "own side: up for the top, down for the bottom)", "theta": "slope",
    "l1": "meridional stretch", "l2": "hoop stretch", "s1": "nominal meridional stress",
    "s2": "nominal hoop stress", "sigma1": "true meridional stress (Maxwell stress included)",
    "sigma2": "true hoop stress (Maxwell stress included)", "true_field": "true electric field",
    "volume": "volume of the bulge above the slice", "ds1_dl1": "tangent modulus ds1/dl1",
}


@dataclass(frozen=True)
class MembraneProfile:
    """The fields along one membrane of a state, in SI (or normalised on request).

    Arrays over the reference radius, apex (or punch centre) first; see
    :data:`PROFILE_FIELDS` for the units. ``to_xarray()`` gives a Dataset whose
    variables carry their units.
    """

    membrane: str  #: "top" or "bottom"
    fields: dict = field(repr=False)  #: name -> array (SI, or normalised)
    contact_radius: float  #: reference radius of the punch contact [m] (0 when free)
    normalized: bool = False

    def __getattr__(self, name):
        fields = self.__dict__.get("fields", {})
        if name in fields:
            return fields[name]
        raise AttributeError(name)

    def as_dict(self) -> dict:
        return dict(self.fields)

    def to_xarray(self):
        """An xarray Dataset along R with a ``units`` attribute on every variable."""
        # lazy: xarray (with pandas) costs ~0.5 s at import, and only datasets need it
        import xarray as xr

        unit = {k: (n if self.normalized else si) for k, si, n in PROFILE_FIELDS}
        R = self.fields["R"]
        data = {k: ("R", v, {"units": unit[k], "long_name": _PROFILE_DOC[k]})
                for k, v in self.fields.items() if k != "R"}
        return xr.Dataset(data, coords={"R": ("R", R, {"units": unit["R"],
                                                        "long_name": _PROFILE_DOC["R"]})},
                          attrs={"membrane": self.membrane,
                                 "contact_radius": self.contact_radius,
                                 "normalized": int(self.normalized)})

    @classmethod
    def from_normalized(cls, membrane: str, profile, design_membrane, *,
                        normalized: bool = False) -> MembraneProfile:
        """From a membrane's normalised :class:`~hcde.membrane.model.Profile` and its design."""
        raw = profile.as_dict()
        if normalized:
            return cls(membrane, raw, float(profile.contact_radius), True)
        m = design_membrane
        scale = {"m": m.length_unit, "rad": 1.0, "1": 1.0, "Pa": m.shear_modulus,
                 "V/m": m.field_unit, "m^3": m.volume_unit}
        si = {k: np.asarray(raw[k]) * scale[unit] for k, unit, _ in PROFILE_FIELDS}
        return cls(membrane, si, float(profile.contact_radius) * m.length_unit, False)


def column_label(key: str, unit: str) -> str:
    return f"{key} [{unit}]"


def normalized_label(key: str, unit: str) -> str:
    return f"{key} / ({unit})" if " " in unit else f"{key} / {unit}"


#: the loads a limit point can be a limit of: (unit kind, SI factor from a design)
LIMIT_PARAMETERS = {
    "voltage": ("voltage", lambda d: d.bottom.voltage_unit),
    "force": ("force", lambda d: d.top.force_unit),
    "punch_height": ("length", lambda d: d.top.length_unit),
    "apical_displacement": ("length", lambda d: d.top.length_unit),
    "total_volume": ("volume", lambda d: d.top.volume_unit),
}


#: how a limit point's load is shown: parameter -> (SI unit shown, factor from SI)
LIMIT_DISPLAY = {"voltage": ("kV", 1e-3), "force": ("mN", 1e3), "punch_height": ("mm", 1e3),
                 "apical_displacement": ("mm", 1e3), "total_volume": ("mm^3", 1e9)}
#: the normalised unit of each limit point's load
LIMIT_NORMALIZED = {"voltage": "H sqrt(mu/eps)", "force": "mu A H", "punch_height": "A",
                    "apical_displacement": "A", "total_volume": "A^3"}


@dataclass(frozen=True)
class Fold(Displayed):
    """A limit point: where a branch's load turns back, branches, or ends.

    A fold of the load, a branch point of the fluid volume, or the end of a branch the
    load rises up to: the one type of a limit point in hcde, whichever module located
    it.

    Parameters
    ----------
    kind : str
        "max_voltage", "min_voltage", "max_force", "min_force", "min_height",
        "max_height", "pitchfork", "fold" (of the fluid volume), or "branch_end" (the
        load rises up to the end of the branch).
    state : State
        The equilibrium at the limit point.
    parameter : str
        The load: a key of :data:`LIMIT_PARAMETERS` ("voltage", "force",
        "punch_height", "apical_displacement", "total_volume").
    value : float
        The load there, normalised (the voltage as e = sqrt(e2), not e2); :attr:`si`
        gives it in SI.
    reason : str, default "snap-through"
        Why the limit is there: "snap-through" at a fold, else the name of the
        branch's end.
    stability : float, default nan
        The stability sum at the point (zero up to the solver's accuracy at a fold).
    """

    #: "max_voltage", "min_voltage", "max_force", "min_force", "min_height", "max_height",
    #: "pitchfork", "fold" (of the fluid volume), or "branch_end" (the load rises to the end)
    kind: str
    state: State
    parameter: str  #: the load: a key of :data:`LIMIT_PARAMETERS`
    value: float  #: the load there, normalised (the voltage as e = sqrt(e2), not e2)
    #: why the limit is there: "snap-through" at a fold, else the name of the branch's end
    reason: str = "snap-through"
    #: the stability sum at the point (zero up to the solver's accuracy at a fold)
    stability: float = math.nan

    @property
    def si(self) -> float:
        """The load in SI ([V], [N], [m] or [m^3])."""
        return self.value * LIMIT_PARAMETERS[self.parameter][1](self.state.design)

    plot_kind: ClassVar[str] = "state"  # a limit point draws as its state

    def __repr__(self) -> str:
        unit, factor = LIMIT_DISPLAY[self.parameter]
        return (f"Fold({self.kind!r}, {self.parameter}={self.si * factor:.6g} {unit}, "
                f"apical_displacement={self.state.apical_displacement * 1e3:.6g} mm, "
                f"reason={self.reason!r})")

    def summary_title(self) -> str:
        return (f"{self.kind.replace('_', ' ')} of {self.state.design.name!r}: "
                f"{self.reason}")

    def summary_rows(self) -> list[tuple]:
        unit, factor = LIMIT_DISPLAY[self.parameter]
        rows = [(self.parameter.replace("_", " ") + " at the limit", number_text(self.si * factor),
                 unit, f"{number_text(self.value)} {LIMIT_NORMALIZED[self.parameter]}")]
        return rows + [row for row in self.state.summary_rows() if row[0] != self.parameter]

    def plot(self, ax=None):
        """Draw the state at the limit point (:meth:`State.plot`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; a new figure when None.

        Returns
        -------
        matplotlib.axes.Axes
        """
        return self.state.plot(ax)

    def to_dict(self) -> dict:
        """The limit point as plain data.

        Returns
        -------
        dict
            ``kind``, ``parameter``, ``value`` (SI), ``value_normalized``, ``reason``,
            ``stability`` and ``state`` (its :meth:`State.to_dict`).
        """
        return {"kind": self.kind, "parameter": self.parameter, "value": self.si,
                "value_normalized": self.value, "reason": self.reason,
                "stability": self.stability, "state": self.state.to_dict()}


@dataclass
class Path(Displayed):
    """An ordered list of equilibria, with the folds passed and how the path ended.

    Parameters
    ----------
    states : list of State
        The equilibria, in the order of the continuation.
    parameter : str
        What the path was continued in (e.g. "apical_displacement").
    folds : list of Fold, optional
        The limit points passed along the path (empty by default).
    status : str, default "ok"
        "ok", or the reason the path stopped early.
    message : str, default ""
        A sentence on how the path ended ("" when it reached its target).
    """

    states: list[State]
    parameter: str  #: what the path was continued in (e.g. "apical_displacement")
    folds: list[Fold] = field(default_factory=list)
    status: str = "ok"  #: "ok", or the reason the path stopped early
    message: str = ""

    plot_kind: ClassVar[str] = "path"

    def __len__(self):
        return len(self.states)

    def __repr__(self) -> str:
        folds = ", ".join(repr(f) for f in self.folds)
        return (f"Path({self.parameter!r}, {len(self.states)} states, "
                f"folds=[{folds}], status={self.status!r})")

    def summary_title(self) -> str:
        design = self.states[0].design.name if self.states else "?"
        return (f"Path of {design!r} in {self.parameter}, {len(self.states)} states: "
                f"{self.status}" + (f" ({self.message})" if self.message else ""))

    def summary_rows(self) -> list[tuple]:
        if not self.states:
            return [("states", "0", "", "")]
        units = {key: n_unit for key, _, n_unit in QUANTITIES}
        rows = []
        for key, label, unit, factor in STATE_ROWS[:4]:
            si, n = self.array(key), self.array(key, normalized=True)
            rows.append((f"{label}, first to last",
                         f"{number_text(si[0] * factor)} to {number_text(si[-1] * factor)}", unit,
                         f"{number_text(n[0])} to {number_text(n[-1])} {units[key]}"))
        stable = sum(s.stable is True for s in self.states)
        rows.append(("stable states", f"{stable} of {len(self.states)}", "", ""))
        for fold in self.folds:
            unit, factor = LIMIT_DISPLAY[fold.parameter]
            rows.append((f"{fold.kind.replace('_', ' ')} ({fold.reason})",
                         number_text(fold.si * factor), unit,
                         f"{number_text(fold.value)} {LIMIT_NORMALIZED[fold.parameter]}"))
        return rows

    def __iter__(self):
        return iter(self.states)

    def array(self, key: str, *, normalized: bool = False) -> np.ndarray:
        """One quantity along the path.

        Parameters
        ----------
        key : str
            A key of :data:`QUANTITIES`.
        normalized : bool, default False
            Normalised values instead of SI.

        Returns
        -------
        numpy.ndarray
            The quantity of every state, in order (SI, or normalised).
        """
        if key not in {k for k, _, _ in QUANTITIES}:
            raise KeyError(key)
        if not self.states:
            return np.array([])
        return state_table(self.states)[key + "_normalized" if normalized else key]

    def to_frame(self):
        """The path as a table: SI columns and their normalised twins.

        Returns
        -------
        pandas.DataFrame
            One row per state: the columns ``key [unit]`` (SI) and ``key / (unit)``
            (normalised) of every quantity of :data:`QUANTITIES`, then ``stable``,
            ``stability``, ``status``, ``verdict``, ``overhang``, ``residual`` and the
            margins.
        """
        # lazy: pandas costs ~0.3 s at import, and only tables need it
        import pandas as pd

        return pd.DataFrame(self.columns())

    def columns(self, table: dict | None = None) -> dict:
        """The columns of :meth:`to_frame`, without pandas: label -> values.

        A column at a time from :func:`state_table` (the unit factors once per design,
        not once per value): the float columns as numpy arrays, ``stable``, ``status``,
        ``verdict`` and ``overhang`` as lists.

        Parameters
        ----------
        table : dict, optional
            The path's :func:`state_table`, if already computed.

        Returns
        -------
        dict
            The labels of :meth:`to_frame`, in its order, each with one value per state.
        """
        states = self.states
        if table is None:
            table = state_table(states) if states else {}
        none = np.array([], float)
        cols: dict[str, list | np.ndarray] = {}
        for key, si_unit, n_unit in QUANTITIES:
            cols[column_label(key, si_unit)] = table.get(key, none)
            cols[normalized_label(key, n_unit)] = table.get(key + "_normalized", none)
        cols["stable"] = [s.stable for s in states]
        cols["stability"] = table.get("stability", none)
        cols["status"] = [s.status for s in states]
        cols["verdict"] = [s.verdict for s in states]
        cols["overhang"] = [s.overhang for s in states]
        cols["residual"] = table.get("residual", none)
        for k in MARGIN_KEYS:
            cols[k] = table.get(k, none)
        return cols

    def to_csv(self, path) -> None:
        """Write :meth:`to_frame` as CSV (15 significant digits).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        """
        self.to_frame().to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT)
