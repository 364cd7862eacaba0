"""Figures: every module of hcde that imports matplotlib is in this folder.

matplotlib is imported inside the drawing functions, so that importing these modules
costs nothing until a figure is drawn.

* :mod:`~hcde.plotting.paths`: paths, profiles and shapes (re-exported here).
* :mod:`~hcde.plotting.results`: what ``State.plot()``, ``Path.plot()`` and the time
  results' ``.plot()`` draw (registered in :data:`hcde.results.PLOTTERS`).
* :mod:`~hcde.plotting.figures`: the paper's figures (``hcde reproduce``).
* :mod:`~hcde.plotting.stability`, :mod:`~hcde.plotting.fit`,
  :mod:`~hcde.plotting.time`, :mod:`~hcde.plotting.frequency`,
  :mod:`~hcde.plotting.surveys`: the figures of the other commands.
"""

# the result types' .plot(): their drawing functions, registered in hcde.results.PLOTTERS
import hcde.plotting.results  # noqa: E402, F401, I001
from hcde.plotting.paths import (
    NORMALIZED_LABELS,
    PROFILE_LABELS,
    SI_AXES,
    add_si_axes,
    default_colors,
    new_axes,
    plot_curve,
    plot_path,
    plot_profiles,
    plot_shapes,
    save,
    sequential_colors,
)

__all__ = [
    "NORMALIZED_LABELS",
    "PROFILE_LABELS",
    "SI_AXES",
    "add_si_axes",
    "default_colors",
    "new_axes",
    "plot_curve",
    "plot_path",
    "plot_profiles",
    "plot_shapes",
    "save",
    "sequential_colors",
]
