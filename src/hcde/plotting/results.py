"""How the result types draw themselves: ``State.plot()``, ``Path.plot()``, ``CreepResult.plot()``...

Importing this module registers one function per kind of result in
:data:`hcde.results.PLOTTERS` (the result types know no plotting code: their
``.plot(ax=None)`` looks their kind up there, and imports this module on first use).
Every function draws on ``ax`` (a new figure when None) and returns the Axes; lengths in
mm, voltages in kV, forces in mN.
"""

from __future__ import annotations

from hcde.plotting.paths import new_axes, plot_curve
from hcde.plotting.time import (
    plot_creep,
    plot_drive,
    plot_held_force,
    plot_relaxation,
    plot_snap_map,
)
from hcde.results import register_plotter

#: how a path's parameter is drawn: parameter -> (x key, y key) of the states
PATH_AXES = {"punch_displacement": ("apical_displacement", "force"),
             "force": ("apical_displacement", "force")}
#: axis label and factor from SI of the quantities a path is drawn in
AXIS = {"voltage": ("voltage [kV]", 1e-3), "apical_displacement": ("apical displacement [mm]", 1e3),
        "force": ("punch force [mN]", 1e3), "pressure": ("pressure [Pa]", 1.0)}
AXIS_UNITS = {"voltage": "kV", "apical_displacement": "mm", "force": "mN", "pressure": "Pa"}


def plot_state(state, ax=None):
    """Both membranes of a state in section [mm]: the top one above the ring plane, the bottom
    one below it, the punch (if any) on the top one and the rings as squares."""
    if ax is None:
        ax = new_axes((5.6, 3.4))[1]
    top, bottom = state.profiles()
    (line,) = ax.plot(top.r * 1e3, top.z * 1e3, "C0-", lw=1.6, label="top (passive)")
    ax.plot(-top.r * 1e3, top.z * 1e3, "C0-", lw=1.6)
    (line_b,) = ax.plot(bottom.r * 1e3, -bottom.z * 1e3, "C1-", lw=1.6, label="bottom (active)")
    ax.plot(-bottom.r * 1e3, -bottom.z * 1e3, "C1-", lw=1.6)
    d = state.design
    for ring in {d.top.ring_radius, d.bottom.ring_radius}:
        ax.plot([-ring * 1e3, ring * 1e3], [0.0, 0.0], "s", color="0.3", ms=5)
    if state.contact_radius > 0:
        b, h = state.contact_radius * 1e3, state.top_apex_height * 1e3
        half = b + 0.15 * d.top.ring_radius * 1e3
        ax.plot([-half, half], [h, h], color="0.4", lw=4, alpha=0.6, solid_capstyle="butt",
                label=f"punch, {state.force * 1e3:.4g} mN")
    ax.axhline(0.0, color="0.6", lw=0.6, ls=":")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("radius r [mm]")
    ax.set_ylabel("height z [mm]")
    ax.set_title(f"{state.design.name}: {state.voltage * 1e-3:.4g} kV, stroke "
                 f"{state.apical_displacement * 1e3:.4g} mm ({state.verdict})", fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    return ax


def plot_path(path, ax=None):
    """A path's curve (stroke [mm] and voltage [kV]; stroke and punch force [mN] for a punch
    path): solid where stable, dashed where not, its folds and its two ends marked."""
    if ax is None:
        ax = new_axes((5.6, 4.0))[1]
    x, y = PATH_AXES.get(path.parameter, ("apical_displacement", "voltage"))
    (xl, xf), (yl, yf) = AXIS[x], AXIS[y]
    xs, ys = path.array(x) * xf, path.array(y) * yf
    plot_curve(xs, ys, stable=[s.stable is not False for s in path.states], ax=ax,
               label=path.states[0].design.name if path.states else None)
    if len(xs):
        ax.plot([xs[0]], [ys[0]], "o", mfc="white", color="k", ms=6, zorder=5, label="start")
        ax.plot([xs[-1]], [ys[-1]], "x", color="k", ms=7, zorder=5,
                label=f"end ({path.status})")
    for fold in path.folds:
        fx, fy = fold.state.si(x) * xf, fold.state.si(y) * yf
        ax.plot([fx], [fy], "o", color="C3", ms=6, zorder=6,
                label=f"{fold.kind.replace('_', ' ')}: {fx:.4g} {AXIS_UNITS[x]}, "
                      f"{fy:.4g} {AXIS_UNITS[y]}")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    return ax


def _plot_drive(result, ax=None):
    return plot_drive(result, axes=ax)


#: the plotter of each kind of result (:attr:`hcde.results.Displayed.plot_kind`)
PLOTTERS = {"state": plot_state, "path": plot_path, "creep": plot_creep,
            "relaxation": plot_relaxation, "held_force": plot_held_force, "drive": _plot_drive,
            "snap_map": plot_snap_map}

for kind, function in PLOTTERS.items():
    register_plotter(kind, function)

__all__ = ["PLOTTERS", "plot_path", "plot_state"]
