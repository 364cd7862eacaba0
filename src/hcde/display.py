"""How results show themselves: a table in a notebook, a figure on request.

A result class that derives from :class:`Displayed` gets ``_repr_html_`` (a small table
with units, SI and normalised) and ``.plot(ax=None)``. The drawing is the plotting
layer's (matplotlib is imported only there): :mod:`hcde.plotting.results` registers one
function per kind of result in :data:`PLOTTERS` when it is imported, and the first
``.plot()`` imports it (:data:`PLOTTING_MODULE`) if nothing has yet.
"""

from __future__ import annotations

import html
import importlib
import math
from collections.abc import Callable
from typing import ClassVar

#: kind of result ("state", "path", "creep", ...) -> function ``(result, ax=None) -> Axes``,
#: filled by the plotting layer (:mod:`hcde.plotting.results`) when it is imported
PLOTTERS: dict[str, Callable] = {}

#: the module that fills :data:`PLOTTERS`; the first ``.plot()`` imports it when nothing has
#: (by name, as :mod:`hcde.lazy` imports the facade's names: results know no plotting code,
#: and importing them costs no matplotlib)
PLOTTING_MODULE = "hcde.plotting.results"


def register_plotter(kind: str, function: Callable) -> None:
    """Make ``function(result, ax=None) -> Axes`` draw the results of ``kind``.

    Parameters
    ----------
    kind : str
        The :attr:`Displayed.plot_kind` of a result type ("state", "path", ...).
    function : callable
        Draws the result on ``ax`` (a new figure when None) and returns the Axes.
    """
    PLOTTERS[kind] = function


def plot_result(kind: str, result, ax=None):
    """Draw ``result`` with the plotter registered for ``kind`` and return the Axes.

    Raises
    ------
    KeyError
        If no plotter is registered for ``kind``, even after the plotting layer's import.
    """
    if kind not in PLOTTERS:
        importlib.import_module(PLOTTING_MODULE)  # registers the plotting layer's functions
    try:
        function = PLOTTERS[kind]
    except KeyError:
        raise KeyError(f"no plotter for results of kind {kind!r}") from None
    return function(result, ax=ax)


def html_table(rows, *, caption: str = "", header=("", "value", "unit")) -> str:
    """A small HTML table: one row per ``(name, value, unit, ...)`` of texts.

    Parameters
    ----------
    rows : iterable of tuple
        The cells of each row, as texts (or numbers, shown with ``str``); escaped.
    caption : str, optional
        A caption above the table.
    header : tuple of str, default ("", "value", "unit")
        The column headings (as many as the cells of a row).

    Returns
    -------
    str
        ``<table>...</table>``, for a notebook's ``_repr_html_``.
    """
    def cells(tag, values):
        return "".join(f"<{tag} style=\"text-align:{'left' if i == 0 else 'right'}\">"
                       f"{html.escape(str(v))}</{tag}>" for i, v in enumerate(values))

    body = "".join(f"<tr>{cells('td', row)}</tr>" for row in rows)
    head = f"<tr>{cells('th', header)}</tr>"
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<thead>{head}</thead><tbody>{body}</tbody></table>"


def number_text(value, digits: int = 5) -> str:
    """``value`` with ``digits`` significant digits ("-" for None or NaN)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}"


class Displayed:
    """What every result type of hcde shows in a notebook.

    A subclass gives :attr:`plot_kind`, :meth:`summary_rows` (and a caption,
    :meth:`summary_title`); it then has ``_repr_html_`` (a table with units) and
    ``plot(ax=None)`` (drawn by the plotting layer, see :data:`PLOTTERS`).
    """

    #: the key of this type's plotter in :data:`PLOTTERS` ("" for a type that is not drawn)
    plot_kind: ClassVar[str] = ""

    def summary_rows(self) -> list[tuple]:
        """The rows of the table that ``_repr_html_`` shows.

        Returns
        -------
        list of tuple
            (quantity, value, unit[, normalised]) texts, one tuple per row.
        """
        raise NotImplementedError

    def summary_title(self) -> str:
        """The caption of the table that ``_repr_html_`` shows.

        Returns
        -------
        str
            The caption (by default the type's name).
        """
        return type(self).__name__

    def _repr_html_(self) -> str:
        rows = self.summary_rows()
        header = ("", "value", "unit", "normalised") if rows and len(rows[0]) == 4 else \
            ("", "value", "unit")
        return html_table(rows, caption=self.summary_title(), header=header)

    def plot(self, ax=None):
        """Draw this result (see the type's plotter in :mod:`hcde.plotting.results`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; a new figure when None.

        Returns
        -------
        matplotlib.axes.Axes
        """
        if not self.plot_kind:
            raise TypeError(f"a {type(self).__name__} is not drawn")
        return plot_result(self.plot_kind, self, ax)


__all__ = ["PLOTTERS", "PLOTTING_MODULE", "Displayed", "html_table", "number_text",
           "plot_result", "register_plotter"]
