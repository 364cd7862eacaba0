"""The figures of the paper's Sec. 6, reproduced on the Table 1 actuator.

:func:`compute` solves everything the panels need (a :class:`Sec6`),
:func:`frames` turns it into one pandas DataFrame per panel (SI columns
``key [unit]`` beside their normalised twins ``key / unit``), and
:func:`reproduce` writes ``fig5a.png`` + ``fig5a.csv`` ... ``fig7b.png`` +
``fig7b.csv`` with ``summary.txt`` and ``summary.json``. Nothing here imports
matplotlib; the drawing is delegated to :mod:`hcde.plotting.paths`.

The panels (normalised as in the paper, lambda_p = 4, h0/A = 0.712):

- 5a  voltage vs apical displacement of the top membrane, through the maximum
  voltage (sqrt(mu/eps) = 1.73e7 V/m, mu = 12.5 kPa);
- 5b  blocking force vs apical displacement: voltage off, punch held at the
  displacement (mu = 15 kPa for the SI columns), up to the free stroke at the
  maximum voltage;
- 5c  pressure vs apical displacement, under voltage and under the punch;
- 6a-f  shapes of the actuator, and true field, stretches and true stresses in
  the active (bottom) membrane, at fractions of the maximum voltage;
- 7a  shapes of the actuator at several contact radii of the punch, voltage off;
- 7b  contact area / ring area, (b/a)^2, vs apical displacement under the punch.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from hcde import plotting
from hcde import plotting as P
from hcde.actuator import Actuator
from hcde.analysis.paths import punch_path, voltage_path
from hcde.design import table1_design
from hcde.errors import HCDEError
from hcde.io.data import output_directory
from hcde.io.output import progress_bar
from hcde.membrane.model import DEFAULT_STEPS
from hcde.results import CSV_FLOAT_FORMAT, Fold, Path, State

#: states per path (voltage, punch, blocking force)
DEFAULT_POINTS = 100
#: fractions of the maximum voltage of the Fig. 6 states
VOLTAGE_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 0.95, 1.0)
#: reference contact radii B/A of the Fig. 7a states
CONTACT_RADII = (0.1, 0.2, 0.3, 0.4, 0.5)
#: the paper's fit of mu to the blocking force [Pa]
FORCE_SHEAR_MODULUS = 15.0e3
#: the internal volume of Table 1 [mm^3]
TABLE1_VOLUME_MM3 = 563.53
#: the panels, in order
PANELS = ("fig5a", "fig5b", "fig5c", "fig6a", "fig6b", "fig6c", "fig6d", "fig6e", "fig6f",
          "fig7a", "fig7b")
#: Fig. 6b-f: the field of the bottom membrane's Profile, its SI unit and normalised unit
FIELD_PANELS = {
    "fig6b": ("true_field", "V/m", "sqrt(mu/eps)"),
    "fig6c": ("l1", "-", ""),
    "fig6d": ("l2", "-", ""),
    "fig6e": ("sigma1", "Pa", "mu"),
    "fig6f": ("sigma2", "Pa", "mu"),
}
_TITLES = {
    "fig5a": "Fig. 5a  voltage vs apical displacement",
    "fig5b": "Fig. 5b  blocking force vs apical displacement",
    "fig5c": "Fig. 5c  pressure vs apical displacement",
    "fig6a": "Fig. 6a  deformed shapes under voltage",
    "fig6b": "Fig. 6b  true field in the active membrane",
    "fig6c": "Fig. 6c  longitudinal stretch, active membrane",
    "fig6d": "Fig. 6d  latitudinal stretch, active membrane",
    "fig6e": "Fig. 6e  longitudinal true stress, active membrane",
    "fig6f": "Fig. 6f  latitudinal true stress, active membrane",
    "fig7a": "Fig. 7a  deformed shapes under the punch (voltage off)",
    "fig7b": "Fig. 7b  contact area vs apical displacement",
}
_VOLTAGE_N = "voltage / (H sqrt(mu/eps))"
# fixed margins (faster than constrained layout): panels with SI axes on top and right
_MARGINS_SI = dict(left=0.13, right=0.86, bottom=0.11, top=0.84)
_MARGINS_SI_X = dict(left=0.13, right=0.96, bottom=0.11, top=0.84)
_MARGINS = dict(left=0.13, right=0.96, bottom=0.11, top=0.92)
_MARGINS_SHAPES = dict(left=0.1, right=0.98, bottom=0.13, top=0.91)
_MARGINS_SI_TWO = dict(left=0.13, right=0.74, bottom=0.11, top=0.84)
#: where the second right axis of Fig. 5c (the punch curve's SI pressure) sits, in axes
#: fractions
FIG5C_PUNCH_AXIS = 1.22
#: where each field panel's legend goes (Figs. 6e and 6f: their stresses fill the upper
#: left and the lower right, so the legend goes above the curves, in the room that
#: LEGEND_HEADROOM makes)
LEGEND_PLACES = {"fig6a": dict(loc="upper center", ncols=3),
                 "fig6e": dict(loc="upper center", ncols=3),
                 "fig6f": dict(loc="upper center", ncols=3)}
#: the y range of a panel as a multiple of its curves' range, for the legend above them
LEGEND_HEADROOM = {"fig6e": 1.45, "fig6f": 1.45}
_LAYOUT = {"fig5a": _MARGINS_SI, "fig5b": _MARGINS_SI, "fig5c": _MARGINS_SI_TWO,
           "fig6a": _MARGINS_SHAPES, "fig7a": _MARGINS_SHAPES, "fig7b": _MARGINS_SI_X}
_FIGSIZE = {"fig6a": (7.0, 3.6), "fig7a": (7.0, 3.6)}


@dataclass
class Sec6:
    """Everything the Sec. 6 panels show (states normalised in the top membrane's units)."""

    act: Actuator  #: the voltage design (sqrt(mu/eps) = 1.73e7 V/m)
    act_force: Actuator  #: the same actuator with mu = 15 kPa (Fig. 5b)
    fold: Fold  #: the maximum voltage
    voltage_path: Path  #: rest -> maximum voltage -> end of the branch
    punch_path: Path  #: voltage off, punch from first contact (voltage design)
    blocking_path: Path  #: voltage off, punch to the maximum free stroke (mu = 15 kPa)
    field_states: list[tuple[float, State]]  #: (fraction of the maximum voltage, state)
    field_profiles: list[tuple]  #: (top, bottom) Profile of each field state
    contact_states: list[State]  #: Fig. 7a
    contact_profiles: list[tuple]
    skipped_contacts: list[tuple[float, str]] = field(default_factory=list)  #: (B, why)
    timings: dict[str, float] = field(default_factory=dict)  #: [s]

    @property
    def unstable(self) -> np.ndarray:
        """Per voltage-path state: True where the state is unstable under voltage control.

        The core's verdict (:meth:`hcde.actuator.Actuator.stability`) changes
        only where the voltage turns along the branch: unstable from the maximum
        voltage on, stable again on the short rising stretch between the next
        minimum and maximum of the voltage near the end of the branch.
        """
        return np.array([s.stable is False for s in self.voltage_path.states])

    @property
    def past_fold(self) -> np.ndarray:
        """Per voltage-path state: True past the maximum voltage along the branch."""
        states = self.voltage_path.states
        k = next((i for i, s in enumerate(states) if s.status == "fold"), None)
        if k is None:  # the fold is not a member of the path: place it by displacement
            d = self.voltage_path.array("apical_displacement", normalized=True)
            return d > self.fold.state.normalized("apical_displacement")
        return np.arange(len(states)) > k


def total_steps(points: int = DEFAULT_POINTS, fractions=VOLTAGE_FRACTIONS,
                radii=CONTACT_RADII, *, panels: bool = True) -> int:
    """Progress steps of :func:`compute` (and of :func:`reproduce` with ``panels``)."""
    n = 2 + 3 * points + len(fractions) + len(radii)
    return n + (len(PANELS) + 1 if panels else 0)


class _Ticks:
    """Adapts ``progress`` (an object with ``update(n)``, or None) to the paths' callbacks."""

    def __init__(self, bar):
        self.bar = bar

    def __call__(self, n: int = 1):
        if self.bar is not None:
            self.bar.update(n)

    def path(self):
        if self.bar is None:
            return None
        last = [0]

        def cb(i, total):
            self.bar.update(i - last[0])
            last[0] = i

        return cb


def compute(*, points: int = DEFAULT_POINTS, steps: int = DEFAULT_STEPS,
            fractions=VOLTAGE_FRACTIONS, radii=CONTACT_RADII, progress=None,
            design=None, force_design=None) -> Sec6:
    """Solve the states of every Sec. 6 panel on the Table 1 actuator, or on ``design``.

    design : ActuatorDesign, optional  the actuator (default the paper's Table 1);
    force_design : ActuatorDesign, optional  the same actuator as the force curve sees it
        (default: Table 1 with the paper's force fit mu = 15 kPa, else ``design`` itself);
    points : int  states per path; steps : int  RK4 steps per membrane;
    fractions : fractions of the maximum voltage for Fig. 6;
    radii : reference contact radii B/A for Fig. 7a (those that cannot be
    reached are skipped and listed in ``skipped_contacts``);
    progress : an object with ``update(n)`` (e.g. a tqdm bar), or None.
    """

    tick = _Ticks(progress)
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name):
        nonlocal clock
        now = time.perf_counter()
        timings[name] = now - clock
        clock = now

    if force_design is None:
        force_design = (table1_design(shear_modulus=FORCE_SHEAR_MODULUS) if design is None
                        else design)
    design = table1_design() if design is None else design
    act = Actuator(design, steps=steps)
    act_force = Actuator(force_design, steps=steps)
    act.rest()
    tick()
    branch = act.voltage_branch()  # the whole branch: Fig. 5a goes past the maximum to its end
    fold = act.max_voltage()
    if fold is None:
        raise HCDEError(f"the voltage path of {design.name!r} has no limit: {branch.end_message}")
    tick()
    lap("rest_and_max_voltage")

    vpath = voltage_path(act, points=points, progress=tick.path())
    lap("voltage_path")

    fields, field_profiles = [], []
    e_max = fold.state.normalized("voltage")
    for f in fractions:
        if f >= 1.0:
            state = fold.state
        else:
            state = act.solve(voltage=f * e_max, normalized=True)
        fields.append((float(f), state))
        field_profiles.append(act.raw_profiles(state))
        tick()
    lap("field_states")

    contacts, contact_profiles, skipped = [], [], []
    for B in radii:
        try:
            state = act.solve(reference_contact_radius=B, normalized=True)
        except HCDEError as exc:
            skipped.append((float(B), " ".join(str(exc).split())))
        else:
            contacts.append(state)
            contact_profiles.append(act.raw_profiles(state))
        tick()
    lap("contact_states")

    # the punch path of Figs. 5c and 7b reaches the free stroke at the maximum voltage and
    # the deepest Fig. 7a state, so that both panels show their whole range
    stroke = fold.state.normalized("apical_displacement")
    deepest = max([stroke] + [s.normalized("apical_displacement") for s in contacts])
    ppath = punch_path(act, voltage=0.0, to_displacement=deepest, points=points,
                       normalized=True, progress=tick.path())
    lap("punch_path")
    # Fig. 5b, the paper's protocol: voltage off, punch held at the displacement, up to the
    # free stroke at the maximum voltage (the same length on both designs)
    bpath = punch_path(act_force, voltage=0.0, to_displacement=fold.state.apical_displacement,
                       points=points, progress=tick.path())
    lap("blocking_path")
    return Sec6(act, act_force, fold, vpath, ppath, bpath, fields, field_profiles, contacts,
                contact_profiles, skipped, timings)


# --- the data of each panel ------------------------------------------------------------


def _branch_column(data: Sec6) -> list[str]:
    unstable = data.unstable
    return ["fold" if s.status == "fold" else ("unstable" if u else "stable")
            for s, u in zip(data.voltage_path.states, unstable)]


def _voltage_columns(state: State, fraction: float) -> dict:
    return {"voltage_fraction": fraction, "voltage [V]": state.voltage,
            _VOLTAGE_N: state.normalized("voltage")}


def _shape_rows(state: State, profiles, extra: dict) -> list:
    """Rows (dicts of arrays) of the (top, bottom) sections, lengths in the top's A."""
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    design = state.design
    A = design.top.length_unit
    ratio = design.bottom.length_unit / A
    top, bottom = profiles
    out = []
    for name, prof, sign, k in (("top", top, 1.0, 1.0), ("bottom", bottom, -1.0, ratio)):
        r, z = prof.r * k, sign * prof.z * k
        out.append(pd.DataFrame({
            **extra, "membrane": name,
            "R [m]": prof.R * k * A, "R / A": prof.R * k,
            "r [m]": r * A, "r / A": r, "z [m]": z * A, "z / A": z,
        }))
    return out


def fig5a_frame(data: Sec6):
    df = data.voltage_path.to_frame()
    df.insert(0, "branch", _branch_column(data))
    return df


def fig5b_frame(data: Sec6):
    df = data.blocking_path.to_frame()
    df.insert(0, "shear_modulus [Pa]", data.act_force.design.top.shear_modulus)
    return df


def fig5c_frame(data: Sec6):
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    v = data.voltage_path.to_frame()
    v.insert(0, "branch", _branch_column(data))
    v.insert(0, "loading", "voltage")
    # under the punch, voltage off: the force design's path (Fig. 5b's), so that its SI
    # pressure is at the shear modulus of its forces
    p = data.blocking_path.to_frame()
    p.insert(0, "branch", ["stable" if s.stable is not False else "unstable"
                           for s in data.blocking_path.states])
    p.insert(0, "loading", "punch")
    return pd.concat([v, p], ignore_index=True)


def fig6a_frame(data: Sec6):
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    parts = []
    for (f, state), prof in zip(data.field_states, data.field_profiles):
        parts += _shape_rows(state, prof, _voltage_columns(state, f))
    return pd.concat(parts, ignore_index=True)


def field_frame(data: Sec6, panel: str):
    """Fig. 6b-f: one field of the active membrane against R at each voltage."""
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    key, si_unit, n_unit = FIELD_PANELS[panel]
    bottom = data.act.design.bottom
    scale = {"V/m": bottom.field_unit, "Pa": bottom.shear_modulus, "-": 1.0}[si_unit]
    parts = []
    for (f, state), (_, prof) in zip(data.field_states, data.field_profiles):
        values = getattr(prof, key)
        cols = {**_voltage_columns(state, f), "R [m]": prof.R * bottom.length_unit,
                "R / A": prof.R, "r [m]": prof.r * bottom.length_unit, "r / A": prof.r,
                f"{key} [{si_unit}]": values * scale}
        if n_unit:
            cols[f"{key} / {n_unit}"] = values
        parts.append(pd.DataFrame(cols))
    return pd.concat(parts, ignore_index=True)


def fig7a_frame(data: Sec6):
    # lazy: pandas costs ~0.3 s at import, and only tables need it
    import pandas as pd

    parts = []
    for state, prof in zip(data.contact_states, data.contact_profiles):
        extra = {
            "reference_contact_radius [m]": state.si("reference_contact_radius"),
            "reference_contact_radius / A": state.normalized("reference_contact_radius"),
            "contact_radius [m]": state.si("contact_radius"),
            "contact_radius / A": state.normalized("contact_radius"),
            "punch_height [m]": state.si("top_apex_height"),
            "punch_height / A": state.normalized("top_apex_height"),
            "force [N]": state.force, "force / (mu A H)": state.normalized("force"),
        }
        parts += _shape_rows(state, prof, extra)
    return pd.concat(parts, ignore_index=True)


def contact_area_ratio(path: Path) -> np.ndarray:
    """(b/a)^2: contact area pi b^2 over the ring's area pi a^2, along a punch path."""
    a = path.states[0].design.top.ring_radius
    return (path.array("contact_radius") / a) ** 2


def fig7b_frame(data: Sec6):
    df = data.punch_path.to_frame()
    a = data.act.design.top.ring_radius
    b = df["contact_radius [m]"].to_numpy()
    df.insert(0, "ring_area [m^2]", math.pi * a * a)
    df.insert(0, "contact_area [m^2]", math.pi * b * b)
    df.insert(0, "contact_area / ring_area", contact_area_ratio(data.punch_path))
    return df


def frames(data: Sec6) -> dict:
    """One DataFrame per panel, keyed by the panel's name (``fig5a`` ...)."""
    out = {"fig5a": fig5a_frame(data), "fig5b": fig5b_frame(data), "fig5c": fig5c_frame(data),
           "fig6a": fig6a_frame(data)}
    for panel in FIELD_PANELS:
        out[panel] = field_frame(data, panel)
    out["fig7a"] = fig7a_frame(data)
    out["fig7b"] = fig7b_frame(data)
    return out


# --- drawing ---------------------------------------------------------------------------------


def _voltage_label(fraction: float, state: State) -> str:
    return f"{state.normalized('voltage'):.4f}  ({fraction:g} max)"


def _si_factors(design):
    top, bot = design.top, design.bottom
    return {"length_mm": top.length_unit * 1e3, "voltage_kV": bot.voltage_unit * 1e-3,
            "pressure_Pa": top.pressure_unit, "force_mN": top.force_unit * 1e3}


def _legend_styles(ax):
    ax.plot([], [], "k-", lw=1.2, label="stable")
    ax.plot([], [], "k--", lw=1.2, label="unstable")


def draw(panel: str, data: Sec6, ax=None):
    """Draw one panel on ``ax`` (a new figure when None); returns the Axes."""

    ax = P.new_axes()[1] if ax is None else ax
    design = data.act.design
    si = _si_factors(design)
    fs = data.fold.state
    if panel == "fig5a":
        what = ("maximum voltage" if data.fold.kind == "max_voltage"
                else f"branch end ({data.fold.reason.replace('_', ' ')})")
        text = (f"{what} {fs.normalized('voltage'):.4f}\n"
                f"({fs.voltage / 1e3:.3f} kV) at Δ/A = "
                f"{fs.normalized('apical_displacement'):.4f}")
        P.plot_path(data.voltage_path, y="voltage", ax=ax, stable=~data.unstable,
                    annotate=text, color="C0")
        _legend_styles(ax)
        ax.legend(loc="upper left", fontsize=8, title="under voltage control",
                  title_fontsize=8)
        P.add_si_axes(ax, x=("apical displacement [mm]", si["length_mm"]),
                      y=("voltage [kV]", si["voltage_kV"]))
        # the unstable part is short: a zoom on the fold
        d0 = fs.normalized("apical_displacement")
        e0 = fs.normalized("voltage")
        dd = data.voltage_path.array("apical_displacement", normalized=True)
        span = max(float(dd.max()) - d0, 1e-4)
        inset = ax.inset_axes([0.5, 0.12, 0.45, 0.36])
        P.plot_path(data.voltage_path, y="voltage", ax=inset, stable=~data.unstable,
                    annotate=False, color="C0")
        inset.set_xlim(d0 - 4 * span, d0 + 1.5 * span)
        inset.set_ylim(e0 * (1 - 2e-3), e0 * (1 + 4e-4))
        inset.set_xlabel("")
        inset.set_ylabel("")
        inset.tick_params(labelsize=6)
        inset.set_title("near the maximum", fontsize=7)
        ax.set_ylim(bottom=0.0)
    elif panel == "fig5b":
        P.plot_path(data.blocking_path, y="force", ax=ax, color="C3",
                    label="voltage off, punch held at the displacement")
        si_f = _si_factors(data.act_force.design)
        P.add_si_axes(ax, x=("apical displacement [mm]", si_f["length_mm"]),
                      y=(f"blocking force [mN] (μ = "
                         f"{data.act_force.design.top.shear_modulus / 1e3:g} kPa)",
                         si_f["force_mN"]))
        ax.legend(loc="upper left", fontsize=8)
    elif panel == "fig5c":
        P.plot_path(data.voltage_path, y="pressure", ax=ax, stable=~data.unstable,
                    annotate=False, color="C0", label="under voltage (no punch)")
        # the punch curve of the force design (Fig. 5b's forces): its SI pressure at its μ
        P.plot_path(data.blocking_path, y="pressure", ax=ax, color="C3",
                    label="under the punch (voltage off)")
        mu_v = design.top.shear_modulus
        mu_f = data.act_force.design.top.shear_modulus
        si_f = _si_factors(data.act_force.design)
        same = math.isclose(si_f["pressure_Pa"], si["pressure_Pa"], rel_tol=1e-12)
        P.add_si_axes(ax, x=("apical displacement [mm]", si["length_mm"]),
                      y=(f"pressure [Pa] (μ = {mu_v / 1e3:.4g} kPa"
                         + (")" if same else ", voltage curve)"), si["pressure_Pa"]))
        if not same:
            k = si_f["pressure_Pa"]
            sec = ax.secondary_yaxis(FIG5C_PUNCH_AXIS,
                                     functions=(lambda v, k=k: v * k, lambda v, k=k: v / k))
            sec.set_ylabel(f"pressure [Pa] (μ = {mu_f / 1e3:.4g} kPa, punch curve)",
                           fontsize=9, color="C3")
            sec.tick_params(axis="y", colors="C3")
        ax.legend(fontsize=8)
    elif panel == "fig6a" or panel in FIELD_PANELS:
        colors = P.sequential_colors(len(data.field_states))
        labels = [_voltage_label(f, s) for f, s in data.field_states]
        if panel == "fig6a":
            P.plot_shapes(data.field_profiles, labels=labels, colors=colors, ax=ax,
                          a_ratio=data.act.a_ratio)
        else:
            key = FIELD_PANELS[panel][0]
            P.plot_profiles([b for _, b in data.field_profiles], key, labels=labels,
                            colors=colors, ax=ax)
        where = LEGEND_PLACES.get(panel, {})
        ax.legend(fontsize=7, title="voltage Φ / (H √(μ/ε))",
                  title_fontsize=7, **where)
        if panel in LEGEND_HEADROOM:  # room above the curves for the legend
            low, high = ax.get_ylim()
            ax.set_ylim(low, low + (high - low) * LEGEND_HEADROOM[panel])
    elif panel == "fig7a":
        colors = P.sequential_colors(len(data.contact_states), "plasma")
        labels = [f"B/A = {s.normalized('reference_contact_radius'):.2f}, "
                  f"b/A = {s.normalized('contact_radius'):.3f}" for s in data.contact_states]
        punch = [(s.normalized("contact_radius"), s.normalized("top_apex_height"))
                 for s in data.contact_states]
        P.plot_shapes(data.contact_profiles, labels=labels, colors=colors, ax=ax, punch=punch,
                      a_ratio=data.act.a_ratio)
        ax.legend(fontsize=7, title="punch contact (bars: punch face)", title_fontsize=7,
                  loc="upper center", ncols=3)
    elif panel == "fig7b":
        d = data.punch_path.array("apical_displacement", normalized=True)
        P.plot_curve(d, contact_area_ratio(data.punch_path), ax=ax, color="C3",
                     stable=[s.stable is not False for s in data.punch_path.states],
                     label="voltage off")
        a = design.top.ring_radius
        for s in data.contact_states:
            ax.plot([s.normalized("apical_displacement")], [(s.contact_radius / a) ** 2], "o",
                    color="k", ms=4)
        ax.plot([], [], "o", color="k", ms=4, label="states of Fig. 7a")
        ax.set_xlabel(P.NORMALIZED_LABELS["apical_displacement"])
        ax.set_ylabel("contact area / ring area  (b/a)² = πb²/(πa²)")
        P.add_si_axes(ax, x=("apical displacement [mm]", si["length_mm"]))
        ax.legend(fontsize=8)
    else:
        raise KeyError(panel)
    ax.set_title(_TITLES[panel], fontsize=10)
    return ax


# --- the summary -----------------------------------------------------------------------------


def summary(data: Sec6) -> dict:
    """Key numbers of the reproduction: every quantity ``name`` in SI with its normalised
    twin ``name_normalized`` beside it (the JSON style of every hcde command)."""
    act, d = data.act, data.act.design
    top = d.top
    rest, fs = act.rest(), data.fold.state
    volume = act.total_volume * top.volume_unit
    past = data.past_fold
    restabilised = int(sum(1 for s, p in zip(data.voltage_path.states, past) if p and s.stable))
    last_block = data.blocking_path.states[-1]
    end = data.voltage_path.states[-1]

    def both(name: str, state, key: str | None = None) -> dict:
        key = key or name
        return {name: state.si(key), f"{name}_normalized": state.normalized(key)}

    rest_height = d.apex_height if d.apex_height is not None else rest.si("top_apex_height")

    return {
        "design": {
            "name": d.name,
            "ring_radius": top.ring_radius,
            "ring_radius_normalized": top.ring_radius / top.length_unit,
            "prestretch": top.prestretch,
            "thickness": top.thickness,
            "undeformed_thickness": top.undeformed_thickness,
            "undeformed_radius": top.length_unit,
            "material": type(top.material).__name__,
            "relative_permittivity": top.relative_permittivity,
            "shear_modulus": top.shear_modulus,
            "field_unit": top.field_unit,
            "force_shear_modulus": data.act_force.design.top.shear_modulus,
            # a design given by its fluid volume: the apex height its rest state reaches
            "apex_height": rest_height,
            "apex_height_normalized": rest_height / top.length_unit,
            "fluid_given_by": "apex_height" if d.apex_height is not None else "volume",
        },
        **both("max_voltage", fs, "voltage"),
        **both("displacement_at_max_voltage", fs, "apical_displacement"),
        **both("max_true_field_at_max_voltage", fs, "max_true_field"),
        "fold_stability_sum": fs.stability,
        **both("rest_pressure", rest, "pressure"),
        **both("rest_apex_height", rest, "top_apex_height"),
        "fluid_volume": volume,
        "fluid_volume_normalized": act.total_volume,
        "table1_fluid_volume": TABLE1_VOLUME_MM3 * 1e-9,
        "fluid_volume_relative_difference": volume / (TABLE1_VOLUME_MM3 * 1e-9) - 1.0,
        "free_stroke": [{"voltage_fraction": f, **both("voltage", s),
                         **both("stroke", s, "apical_displacement")}
                        for f, s in data.field_states],
        "blocking_force_at_max_stroke": {
            **both("force", last_block),
            **both("stroke", last_block, "apical_displacement"),
            **both("contact_radius", last_block),
            "shear_modulus": data.act_force.design.top.shear_modulus,
        },
        "voltage_path": {
            "states": len(data.voltage_path),
            "states_past_max_voltage": int(past.sum()),
            "stable_again_past_max_voltage": restabilised,
            **both("end_displacement", end, "apical_displacement"),
            "status": data.voltage_path.status,
            "message": data.voltage_path.message,
        },
        **both("punch_path_end_displacement", data.punch_path.states[-1],
               "apical_displacement"),
        "contact_states_skipped": [{"reference_contact_radius_normalized": B, "reason": why}
                                   for B, why in data.skipped_contacts],
        "timings": dict(data.timings),  #: [s]
    }


def summary_text(s: dict) -> str:
    """The summary as a short human-readable text (mm, kV, mN where handier)."""
    d = s["design"]
    bf, vp = s["blocking_force_at_max_stroke"], s["voltage_path"]
    lines = [
        "hcde reproduce: the paper's Sec. 6 on the Table 1 actuator",
        "",
        f"design {d['name']}: ring radius {d['ring_radius'] * 1e3:g} mm, prestretch "
        f"{d['prestretch']:g}, thickness {d['thickness'] * 1e6:g} um prestretched "
        f"(H = {d['undeformed_thickness'] * 1e3:.4g} mm), {d['material']}, eps_r "
        f"{d['relative_permittivity']:g}",
        f"  mu = {d['shear_modulus'] / 1e3:.4g} kPa (sqrt(mu/eps) = {d['field_unit']:.4g} "
        f"V/m) for the voltage curves, mu = {d['force_shear_modulus'] / 1e3:.4g} kPa for the "
        "force",
        f"  rest apex height h0 = {d['apex_height'] * 1e3:g} mm = "
        f"{d['apex_height_normalized']:.4g} A"
        + (" (reached by the fluid volume given)" if d.get("fluid_given_by") == "volume" else ""),
        "",
        f"maximum voltage        {s['max_voltage_normalized']:.6f} H sqrt(mu/eps) = "
        f"{s['max_voltage'] / 1e3:.4f} kV",
        f"  at displacement      {s['displacement_at_max_voltage_normalized']:.6f} A = "
        f"{s['displacement_at_max_voltage'] * 1e3:.4f} mm",
        f"  max true field       {s['max_true_field_at_max_voltage_normalized']:.4f} "
        f"sqrt(mu/eps) = {s['max_true_field_at_max_voltage'] / 1e6:.4g} MV/m",
        f"  stability sum there  {s['fold_stability_sum']:.3e} (zero at the fold)",
        f"rest pressure          {s['rest_pressure']:.4f} Pa = "
        f"{s['rest_pressure_normalized']:.6f} mu H / A",
        f"rest apex height       {s['rest_apex_height'] * 1e3:.4f} mm = "
        f"{s['rest_apex_height_normalized']:.4f} A",
        f"fluid volume           {s['fluid_volume'] * 1e9:.2f} mm^3 "
        f"({s['fluid_volume_normalized']:.4f} A^3); Table 1: "
        f"{s['table1_fluid_volume'] * 1e9:.2f} mm^3 "
        f"({100 * s['fluid_volume_relative_difference']:+.2f} %)",
        "free stroke:",
    ]
    for row in s["free_stroke"]:
        lines.append(f"  {row['voltage_fraction']:4.2f} Vmax = {row['voltage'] / 1e3:.4f} kV "
                     f"({row['voltage_normalized']:.4f}): {row['stroke'] * 1e3:.4f} mm = "
                     f"{row['stroke_normalized']:.4f} A")
    lines += [
        f"blocking force at the maximum stroke ({bf['stroke'] * 1e3:.4f} mm, mu = "
        f"{bf['shear_modulus'] / 1e3:g} kPa): {bf['force'] * 1e3:.3f} mN = "
        f"{bf['force_normalized']:.5f} mu A H, contact radius "
        f"{bf['contact_radius'] * 1e3:.3f} mm",
        f"voltage path: {vp['states']} states, {vp['states_past_max_voltage']} past the maximum "
        f"voltage, ends at {vp['end_displacement_normalized']:.6f} A",
        f"  {vp['message']}",
    ]
    if vp["stable_again_past_max_voltage"]:
        lines.append(f"  note: {vp['stable_again_past_max_voltage']} state(s) past the maximum "
                     "are stable again: between a minimum and a second, lower maximum of the "
                     "voltage near the end of the branch")
    for row in s["contact_states_skipped"]:
        lines.append(f"Fig. 7a: B/A = {row['reference_contact_radius_normalized']:g} skipped: "
                     f"{row['reason']}")
    lines.append("timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in s["timings"].items()))
    return "\n".join(lines) + "\n"


# --- the files -----------------------------------------------------------------------------


def reproduce(out_dir="hcde-figures", *, progress=True, points: int = DEFAULT_POINTS,
              steps: int = DEFAULT_STEPS, dpi: int = 120, design=None,
              force_design=None) -> dict:
    """Write every Sec. 6 panel (PNG + CSV), ``summary.txt`` and ``summary.json`` to out_dir.

    progress : True for a bar on stderr (shown on a terminal), False for none, or an
    object with ``update(n)``. Returns the summary dict, with ``out_dir`` and ``files``.
    """

    start = time.perf_counter()

    out = output_directory(out_dir, option="out_dir")  # a file in the way: one line, at once
    bar, own_bar = progress, False
    if progress is True:
        bar, own_bar = progress_bar(total_steps(points), "hcde reproduce"), True
    elif progress is False:
        bar = None
    child = _start_child()  # forked now: its imports overlap the compute
    try:
        data = compute(points=points, steps=steps, progress=bar, design=design,
                       force_design=force_design)
        tick = _Ticks(bar)
        t0 = time.perf_counter()
        csv_seconds, beside = _write_files(data, out, dpi, tick, child)
        files_seconds = time.perf_counter() - t0
    finally:
        if child is not None:
            child.shutdown(cancel_futures=True)
        if own_bar:
            bar.close()
    # csv: the tables' own time; plots: the panels' (the whole of writing the files where the
    # tables were written beside the panels, by a second process)
    plots = files_seconds if beside else max(files_seconds - csv_seconds, 0.0)
    data.timings.update(csv=csv_seconds, plots=plots, total=time.perf_counter() - start)
    s = summary(data)
    files = [f"{n}.{ext}" for n in PANELS for ext in ("png", "csv")]
    files += ["summary.txt", "summary.json"]
    s["out_dir"] = str(out)
    s["files"] = files
    (out / "summary.txt").write_text(summary_text(s))
    (out / "summary.json").write_text(json.dumps(_finite(s), indent=2, allow_nan=False) + "\n")
    return s


def _write_panel(name: str, data: Sec6, out, dpi: int) -> None:
    fig, ax = plotting.new_axes(_FIGSIZE.get(name, (5.6, 4.2)), margins=_LAYOUT.get(name, _MARGINS))
    draw(name, data, ax)
    plotting.save(fig, out / f"{name}.png", dpi=dpi)


def _write_tables(data: Sec6, out) -> float:
    """Every panel's CSV table; returns the seconds it took (pandas' import included)."""
    t = time.perf_counter()
    for name, df in frames(data).items():
        df.to_csv(out / f"{name}.csv", index=False, float_format=CSV_FLOAT_FORMAT)
    return time.perf_counter() - t


def _write_forked(data: Sec6, out, dpi: int, names) -> tuple[int, float]:
    """The child's share: the CSV tables, then the panels ``names``; (panels, CSV seconds)."""
    seconds = _write_tables(data, out)
    for name in names:
        _write_panel(name, data, out, dpi)
    return len(names), seconds


def _prepare_child() -> None:
    """The child's first task, run while the parent computes: the imports of the tables
    and the panels, and matplotlib's first text (the font cache)."""
    import pandas  # noqa: F401

    # lazy: matplotlib costs ~0.3 s at import, and only figures need it
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig, ax = plotting.new_axes(margins=_MARGINS)
    ax.set_title("hcde")
    FigureCanvasAgg(fig).draw()


def _fork_helps() -> bool:
    """Whether writing a share of the files in a forked process pays: a second core that is
    free, fork available, and no reason against forking here (a daemonic process may not
    have children; a process with other threads may deadlock a forked child)."""

    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return ((usable or 1) >= 2 and _other_running() < (usable or 1) - 1
            and "fork" in multiprocessing.get_all_start_methods()
            and not multiprocessing.current_process().daemon
            and threading.active_count() == 1)


def _other_running() -> float:
    """How many other processes run now: on Linux the kernel's count of runnable tasks at
    this instant, less this one; elsewhere the one-minute load average. The average is not
    used where the count is known: it still holds the work that just ended (a cold run's
    compile, ``pip install``), and kept the second process from starting on an idle machine."""
    try:
        with open("/proc/loadavg") as f:
            return max(int(f.read().split()[3].split("/")[0]) - 1, 0)
    except (OSError, ValueError, IndexError):
        return os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0


def _start_child():
    """A forked process (a one-worker pool) that imports what the files need while this
    one computes, or None where :func:`_fork_helps` says no. It is forked before the
    compute, so it receives the data (pickled, ~0.5 MB, 30 ms) instead of inheriting it."""
    if not _fork_helps():
        return None

    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))
    pool.submit(_prepare_child)
    return pool


#: the panels the child draws besides the CSV tables, about half of the drawing: the
#: parent imports matplotlib (~0.4 s) after its compute, while the child has it imported
_CHILD_PANELS = ("fig5b", "fig5c", "fig6a", "fig6c", "fig6e", "fig6f", "fig7b")


def _write_files(data: Sec6, out, dpi: int, tick, child=None) -> tuple[float, bool]:
    """Every panel's CSV and PNG; returns the seconds the CSV tables took, and whether they
    were written beside the panels (by the ``child`` of :func:`_start_child`).

    With a child, it writes the tables and its share of the panels while this process
    draws the rest: rendering text is most of a reproduction's time (11 figures, 0.1 to
    0.25 s each). A child that fails (killed, out of memory, data that does not pickle)
    leaves its files to this process.
    """
    pending = None
    if child is not None:
        try:
            pending = child.submit(_write_forked, data, out, dpi, _CHILD_PANELS)
        except Exception:  # noqa: BLE001 - a broken pool: this process writes everything
            pending = None
    mine = PANELS if pending is None else tuple(n for n in PANELS if n not in _CHILD_PANELS)
    for name in mine:
        _write_panel(name, data, out, dpi)
        tick()
    if pending is not None:
        try:
            drawn, seconds = pending.result()
            tick(drawn + 1)
            return seconds, True
        except Exception:  # noqa: BLE001 - the child died, or its data did not pickle: its
            # share is written here (an error of the writing itself then shows here)
            for name in _CHILD_PANELS:
                _write_panel(name, data, out, dpi)
                tick()
    seconds = _write_tables(data, out)
    tick()
    return seconds, False


def _finite(value):
    """JSON-safe copy: NaN/inf -> None, numpy scalars -> Python."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value
