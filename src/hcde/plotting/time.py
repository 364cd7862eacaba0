"""Figures of time-dependent responses: creep, force relaxation, drives, hysteresis, t* maps.

Like :mod:`hcde.plotting.paths`, matplotlib is imported only inside the functions
and figures are rendered with Agg; every ``plot_*`` function draws on ``ax``
(a new figure when None) and returns the Axes.
"""

from __future__ import annotations

import numpy as np

from hcde.plotting.paths import new_axes, save  # noqa: F401 - save is re-exported for the CLI


def plot_creep(result, *, ax=None):
    """Apical displacement [mm] against time [s] (log axis), with the glassy and relaxed
    limits as dashed lines and the snap-through time marked."""
    if ax is None:
        ax = new_axes((5.8, 4.2))[1]
    t = np.asarray(result.time)
    d = np.asarray(result.apical_displacement) * 1e3
    ax.semilogx(t, d, "C0.-", ms=3, lw=1.2, label="creep")
    for state, name, color in ((result.instantaneous, "glassy (t = 0+)", "C2"),
                               (result.relaxed, "relaxed (t -> inf)", "C3")):
        if state is not None:
            ax.axhline(state.apical_displacement * 1e3, ls="--", color=color, lw=1, label=name)
    if result.snap_through_time:
        ax.axvline(result.snap_through_time, color="k", lw=1, ls=":",
                   label=f"snap-through t* = {result.snap_through_time:.4g} s")
    ax.set_xlabel("time  t [s]")
    ax.set_ylabel("apical displacement [mm]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_relaxation(result, *, ax=None):
    """Punch force [mN] against time [s] (log axis), with the glassy and relaxed limits."""
    if ax is None:
        ax = new_axes((5.8, 4.2))[1]
    t = np.asarray(result.time)
    ax.semilogx(t, np.asarray(result.force) * 1e3, "C0.-", ms=3, lw=1.2, label="force")
    for state, name, color in ((result.instantaneous, "glassy (t = 0+)", "C2"),
                               (result.relaxed, "relaxed (t -> inf)", "C3")):
        if state is not None:
            ax.axhline(state.force * 1e3, ls="--", color=color, lw=1, label=name)
    ax.set_xlabel("time  t [s]")
    ax.set_ylabel("punch force [mN]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_drive(result, *, axes=None):
    """Voltage [kV] and apical displacement [mm] against time [s], the snap-through and the
    first failure marked; returns the displacement Axes (its twin carries the voltage)."""
    if axes is None:
        ax = new_axes((6.2, 4.2))[1]
    else:
        ax = axes
    t = np.asarray(result.time)
    ax.plot(t, np.asarray(result.apical_displacement) * 1e3, "C0-", lw=1.4,
            label="apical displacement")
    ax.set_xlabel("time  t [s]")
    ax.set_ylabel("apical displacement [mm]", color="C0")
    tw = ax.twinx()
    tw.plot(t, np.asarray(result.voltage) * 1e-3, "C1--", lw=1.0, label="voltage")
    tw.set_ylabel("voltage [kV]", color="C1")
    if result.snap_through_time is not None:
        ax.axvline(result.snap_through_time, color="k", ls=":", lw=1,
                   label=f"snap-through {result.snap_through_voltage:.5g} V "
                         f"at {result.snap_through_time:.4g} s")
    if result.first_failure is not None:
        ff = result.first_failure
        ax.axvline(ff["time"], color="C3", ls="-.", lw=1,
                   label=f"first failure: {ff['kind']} at {ff['time']:.4g} s")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, alpha=0.3)
    return ax


def plot_hysteresis(result, *, ax=None):
    """Stroke [mm] against voltage [kV] at the accepted steps, one line per cycle, each
    labelled with the energy it dissipates [µJ]."""
    if ax is None:
        ax = new_axes((5.8, 4.4))[1]
    t = np.asarray(result.step_time)
    v = np.asarray(result.step_voltage) * 1e-3
    d = np.asarray(result.step_displacement) * 1e3
    for k, c in enumerate(result.cycles):
        sel = (t >= c.start) & (t <= c.end)
        ax.plot(v[sel], d[sel], "-", lw=1.2, color=f"C{k % 10}",
                label=f"cycle {k + 1}: {c.dissipation * 1e6:.4g} µJ dissipated")
    if not result.cycles:
        ax.plot(v, d, "C0-", lw=1.2)
    ax.set_xlabel("voltage [kV]")
    ax.set_ylabel("apical displacement [mm]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    return ax


def plot_snap_map(smap, *, ax=None):
    """t* [s] (log axis) against the step voltage [kV], with the relaxed and glassy maxima."""
    if ax is None:
        ax = new_axes((5.8, 4.2))[1]
    v = np.asarray(smap.voltage) * 1e-3
    ax.semilogy(v, np.asarray(smap.snap_time), "C0o-", ms=4, lw=1.2, label="snap-through time t*")
    ax.axvline(smap.relaxed_max_voltage * 1e-3, color="C3", ls="--", lw=1,
               label="relaxed maximum voltage")
    ax.axvline(smap.glassy_max_voltage * 1e-3, color="C2", ls="--", lw=1,
               label="glassy maximum voltage")
    ax.set_xlabel("step voltage [kV]")
    ax.set_ylabel("snap-through time  t* [s]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_held_force(result, *, ax=None):
    """Stroke [mm] under a held punch force against time [s] (log axis), with its limits."""
    if ax is None:
        ax = new_axes((5.8, 4.2))[1]
    t = np.asarray(result.time)
    ax.semilogx(t, np.asarray(result.apical_displacement) * 1e3, "C0.-", ms=3, lw=1.2,
                label=f"stroke at {result.force * 1e3:.4g} mN")
    for state, name, color in ((result.instantaneous, "glassy (t = 0+)", "C2"),
                               (result.relaxed, "relaxed (t -> inf)", "C3")):
        if state is not None:
            ax.axhline(state.apical_displacement * 1e3, ls="--", color=color, lw=1, label=name)
    ax.set_xlabel("time  t [s]")
    ax.set_ylabel("punch stroke [mm]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, which="both", alpha=0.3)
    return ax
