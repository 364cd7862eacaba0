"""Maps and line plots of a survey Dataset (matplotlib imported here only, and lazily).

Each function takes the Dataset of :func:`hcde.surveys.results.to_dataset`
(or :func:`~hcde.surveys.results.load_results`) and an optional Axes, and
returns the Axes. Without an Axes a new Figure is made on the Agg canvas
(no pyplot, no display needed). Failed points (status not "ok") are NaN in
the data and show as gaps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _axes(ax):
    if ax is not None:
        return ax
    # lazy: matplotlib costs ~0.3 s at import, and only figures need it
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    # lazy: matplotlib costs ~0.3 s at import, and only figures need it
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def _label(ds, name: str) -> str:
    units = ds[name].attrs.get("units", "")
    return f"{name} [{units}]" if units and units != "1" else name


def _select(da, keep: tuple[str, ...], where: dict):
    """Reduce to the dimensions ``keep``: ``where`` picks the others (default: the first)."""
    for dim in list(da.dims):
        if dim in keep:
            continue
        if dim in where:
            da = da.sel({dim: where[dim]}, method="nearest") \
                if da[dim].dtype.kind == "f" else da.sel({dim: where[dim]})
        else:
            da = da.isel({dim: 0})
    return da


def plot_map(ds, variable: str, *, x: str | None = None, y: str | None = None, ax=None,
             where: dict | None = None, cmap: str = "viridis"):
    """Filled map of ``variable`` over two grid parameters (``x``, ``y``; default the first two)."""
    da = ds[variable]
    dims = [d for d in da.dims if d != "point"]
    if len(dims) < 2:
        raise ValueError(f"{variable}: a map needs two grid dimensions, got {list(da.dims)}")
    x = x or dims[0]
    y = y or next(d for d in dims if d != x)
    da = _select(da, (x, y), where or {}).transpose(y, x)
    ax = _axes(ax)
    xs, ys = ds[x].values, ds[y].values
    if xs.dtype.kind in "fi" and ys.dtype.kind in "fi":
        mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(da.values), shading="nearest",
                             cmap=cmap)
    else:  # a text parameter (material): cells by index
        mesh = ax.pcolormesh(np.ma.masked_invalid(da.values), cmap=cmap)
        ax.set_xticks(np.arange(len(xs)) + 0.5, [str(v) for v in xs])
        ax.set_yticks(np.arange(len(ys)) + 0.5, [str(v) for v in ys])
    ax.figure.colorbar(mesh, ax=ax, label=_label(ds, variable))
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    ax.set_title(da.attrs.get("long_name", variable), fontsize="small")
    return ax


def plot_lines(ds, variable: str, *, x: str | None = None, hue: str | None = None, ax=None,
               where: dict | None = None):
    """``variable`` against parameter ``x``, one line per value of ``hue`` (default: none)."""
    da = ds[variable]
    dims = [d for d in da.dims if d != "point"]
    if not dims:
        raise ValueError(f"{variable}: a line plot needs a grid dimension")
    x = x or dims[0]
    keep = (x, hue) if hue else (x,)
    da = _select(da, keep, where or {})
    ax = _axes(ax)
    xs = ds[x].values
    if hue:
        for value in ds[hue].values:
            ax.plot(xs, da.sel({hue: value}).values, marker="o", ms=3, label=f"{hue} = {value:g}"
                    if np.ndim(value) == 0 and isinstance(value, float) else f"{hue} = {value}")
        ax.legend(fontsize="small")
    else:
        ax.plot(xs, da.values, marker="o", ms=3)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, variable))
    return ax


def plot_samples(ds, variable: str, *, x: str, y: str, ax=None, cmap: str = "viridis"):
    """Scatter of a sampled survey: points at (``x``, ``y``) coloured by ``variable``."""
    ax = _axes(ax)
    values = np.ma.masked_invalid(ds[variable].values.astype(float))
    sc = ax.scatter(ds[x].values, ds[y].values, c=values, cmap=cmap, s=18)
    failed = ds["status"].values != "ok"
    if failed.any():
        ax.scatter(ds[x].values[failed], ds[y].values[failed], marker="x", c="0.5", s=14,
                   label="failed")
        ax.legend(fontsize="small")
    ax.figure.colorbar(sc, ax=ax, label=_label(ds, variable))
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    return ax


def plot_pareto(voltage, force, *, ax=None, best=None, others=None, supply=None):
    """The Pareto front of the holding force against the voltage that reaches the stroke.

    Parameters
    ----------
    voltage, force : array_like
        The front, by rising voltage: the voltage needed [V] and the holding force [N]
        (:meth:`hcde.surveys.optimize.Optimum.front_table`, or ``pareto.csv``).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    best : (float, float), optional
        The constrained optimum (voltage [V], force [N]), marked.
    others : (array_like, array_like), optional
        Other designs met (voltage [V], force [N]), drawn faintly behind the front.
    supply : float, optional
        The supply's limit [V], a vertical line.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _axes(ax)
    if others is not None:
        ov, of = (np.asarray(a, float) for a in others)
        ax.scatter(ov * 1e-3, of * 1e3, s=10, c="0.75", label="designs met", zorder=1)
    v, f = np.asarray(voltage, float), np.asarray(force, float)
    ax.step(v * 1e-3, f * 1e3, where="post", color="C0", zorder=2)
    ax.plot(v * 1e-3, f * 1e3, "o", color="C0", ms=4, label="Pareto front", zorder=3)
    if best is not None:
        ax.plot(best[0] * 1e-3, best[1] * 1e3, "*", color="C3", ms=13, label="optimum",
                zorder=4)
    if supply is not None:
        ax.axvline(supply * 1e-3, color="k", ls="--", lw=1, label="supply limit")
    ax.set_xlabel("voltage that reaches the stroke [kV]")
    ax.set_ylabel("holding force at the stroke [mN]")
    ax.legend(fontsize="small")
    return ax


def save_figures(ds, out, *, fmt: str = "png") -> dict:
    """One figure per metric output in ``OUT``: a map, a line plot or a scatter; their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = [p for p in ds.attrs.get("parameters", "").split(", ") if p]
    gridded = "point" not in ds.dims
    paths = {}
    for name in ds.data_vars:
        if name == "status" or ds[name].dtype.kind != "f":
            continue
        if gridded and len(params) >= 2:
            ax = plot_map(ds, name)
        elif gridded and len(params) == 1:
            ax = plot_lines(ds, name)
        elif len(params) >= 2:
            ax = plot_samples(ds, name, x=params[0], y=params[1])
        else:
            continue
        path = out / f"{name}.{fmt}"
        ax.figure.savefig(path, dpi=110)
        paths[name] = path
    return paths
