"""Named specifications a design is held to: the geometry and force of a Braille cell.

A specification is data kept apart from the model, each number with where it comes from
and how far that was checked (:class:`Source`): ``"primary"`` (read in the source
itself), ``"quoted"`` (read in a verbatim quote of it, not in the source), or
``"not verified"``. A design file names the specifications it is held to in a
``[spec]`` table (``braille = "standard"``); ``hcde cell DESIGN --spec braille`` reports
a design against one (:mod:`hcde.analysis.cell`).

>>> from hcde.specs import named_spec
>>> spec = named_spec("braille")           # the same as "braille/standard"
>>> round(spec.dot_height * 1e3, 2), spec.columns, spec.rows
(0.48, 2, 3)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from hcde.errors import ConfigError

#: how far a number of a specification was checked
CHECKS = ("primary", "quoted", "not verified")


@dataclass(frozen=True)
class Source:
    """Where a number comes from, and how far that was checked.

    Parameters
    ----------
    citation : str
        The source, as it can be found.
    check : str
        One of :data:`CHECKS`: read in the source itself, in a verbatim quote of it only,
        or not verified.
    note : str, default ""
        What the source does not say, or where the number was read.
    """

    citation: str
    check: str
    note: str = ""

    def __post_init__(self):
        if self.check not in CHECKS:
            raise ConfigError(f"source check must be one of {', '.join(CHECKS)}, got "
                              f"{self.check!r}")

    def describe(self) -> dict:
        """The source as plain data.

        Returns
        -------
        dict
            ``citation``, ``check`` and ``note``.
        """
        return {"citation": self.citation, "check": self.check, "note": self.note}


@dataclass(frozen=True)
class BrailleSpec:
    """A Braille cell: its dot, the spacing of its dots, its layout and the force a pin holds.

    Parameters
    ----------
    name : str
        The specification's name within its kind, e.g. "standard".
    dot_height : float
        Height of a raised dot [m]: the stroke a dot travels.
    base_diameter : float
        Diameter of a dot's base [m].
    dot_pitch : float
        Centre-to-centre spacing of neighbouring dots within a cell, horizontal and
        vertical [m].
    cell_pitch : float
        Spacing of corresponding dots of neighbouring cells in a line [m].
    line_pitch : float
        Spacing of corresponding dots of cells in neighbouring lines [m].
    min_holding_force : float
        The least force a raised pin must hold against the fingertip [N].
    columns, rows : int
        The cell's dots: 2 columns of 3 (the six-dot cell).
    sources : Mapping
        Quantity name -> :class:`Source`.
    """

    name: str
    dot_height: float  #: [m]
    base_diameter: float  #: [m]
    dot_pitch: float  #: [m], within a cell
    cell_pitch: float  #: [m], corresponding dots of neighbouring cells
    line_pitch: float  #: [m], corresponding dots of neighbouring lines
    min_holding_force: float  #: [N]
    columns: int = 2
    rows: int = 3
    sources: Mapping = field(default_factory=dict, compare=False)

    kind = "braille"

    @property
    def dots(self) -> int:
        """Dots of a cell."""
        return self.columns * self.rows

    def dot_positions(self) -> list[tuple[int, int, float, float]]:
        """The centre of each dot of the cell, in the order of the dots' numbers.

        Returns
        -------
        list of tuple of (int, int, float, float)
            (row, column, x [m], y [m]) of each dot's centre, rows and columns from 0, dot 1
            at the origin, x to the right and y down the cell, both at the dot pitch (dots
            1-2-3 in the first column, 4-5-6 in the second).
        """
        return [(r, c, c * self.dot_pitch, r * self.dot_pitch)
                for c in range(self.columns) for r in range(self.rows)]

    def describe(self) -> dict:
        """The specification as plain data (SI), with its sources.

        Returns
        -------
        dict
            ``kind``, ``name``, the lengths ``dot_height``, ``base_diameter``,
            ``dot_pitch``, ``cell_pitch`` and ``line_pitch`` [m], ``columns``, ``rows``,
            ``min_holding_force`` [N] and ``sources`` (quantity name -> the
            :meth:`Source.describe` of its source).
        """
        return {
            "kind": self.kind, "name": self.name, "dot_height": self.dot_height,
            "base_diameter": self.base_diameter, "dot_pitch": self.dot_pitch,
            "cell_pitch": self.cell_pitch, "line_pitch": self.line_pitch,
            "columns": self.columns, "rows": self.rows,
            "min_holding_force": self.min_holding_force,
            "sources": {k: s.describe() for k, s in self.sources.items()},
        }


_SPEC800 = Source(
    "NLS Specification 800, Braille Books and Pamphlets (National Library Service for the "
    "Blind and Print Disabled, Library of Congress, February 2008), section 3.2, paper "
    "braille: dot height 0.019 in (0.48 mm, 3.2.1), base diameter 0.057 in (1.44 mm, 3.2.2), "
    "dot-to-dot spacing within a cell 0.092 in (2.340 mm, 3.2.3.1), cell-to-cell spacing "
    "0.245 in (6.2 mm, 3.2.3.2), line spacing 0.400 in (1.000 cm, 3.2.4)",
    "quoted",
    "read in the Braille Authority of North America's word-for-word quote of section 3.2 "
    "('Size and Spacing of Braille Characters', brailleauthority.org), not in the Spec 800 "
    "document itself; nominal values only, its tolerances were not verified")
_ICCHP = Source(
    "a chapter of Computers Helping People with Special Needs, ICCHP 2018, Lecture Notes in "
    "Computer Science 10897 (Springer), doi:10.1007/978-3-319-94274-2_43, section 2 "
    "'Requirements': 'a minimum force of 200 mN (for a single pin pressing against the skin "
    "of the fingertip)' is named, with a dot spacing of about 2.5 mm, among the "
    "'quasi-standards' that are 'readily agreed upon'",
    "primary",
    "the sentence was read in the chapter; the chapter cites no source for the 200 mN, and "
    "its title and authors were not verified. No NLS, BANA or ISO requirement for the force, "
    "travel or refresh of a refreshable-Braille pin was found")
_CELL = Source(
    "the six-dot Braille cell: two columns of three dots, at the dot-to-dot spacing of NLS "
    "Specification 800 section 3.2.3.1 (horizontal or vertical)",
    "quoted", "as for the spacings (BANA's quote of section 3.2)")

#: the named specifications, by (kind, name)
SPECS: dict[tuple[str, str], BrailleSpec] = {
    ("braille", "standard"): BrailleSpec(
        name="standard", dot_height=0.48e-3, base_diameter=1.44e-3, dot_pitch=2.34e-3,
        cell_pitch=6.2e-3, line_pitch=10.0e-3, min_holding_force=0.2,
        sources={"dot_height": _SPEC800, "base_diameter": _SPEC800, "dot_pitch": _SPEC800,
                 "cell_pitch": _SPEC800, "line_pitch": _SPEC800, "layout": _CELL,
                 "min_holding_force": _ICCHP}),
}
#: the name a kind stands for when given alone ("braille" is "braille/standard")
DEFAULT_NAMES = {"braille": "standard"}


def named_spec(kind: str, name: str | None = None) -> BrailleSpec:
    """The specification ``kind`` / ``name`` (``name`` defaults to :data:`DEFAULT_NAMES`).

    Parameters
    ----------
    kind : str
        "braille"; also "braille/standard" or "braille = standard" with the name in it.
    name : str, optional
        The specification within its kind.

    Returns
    -------
    BrailleSpec

    Raises
    ------
    hcde.errors.ConfigError
        For an unknown kind or name, naming those there are.
    """
    text = str(kind).strip()
    for sep in ("/", "="):
        if name is None and sep in text:
            text, name = (part.strip().strip('"') for part in text.split(sep, 1))
    kinds = sorted({k for k, _ in SPECS})
    if text not in kinds:
        raise ConfigError(f"spec: unknown kind {text!r}; known: {', '.join(kinds)}")
    name = DEFAULT_NAMES[text] if name is None else name
    if (text, name) not in SPECS:
        names = sorted(n for k, n in SPECS if k == text)
        raise ConfigError(f"spec {text}: unknown name {name!r}; known: {', '.join(names)}")
    return SPECS[(text, name)]


def specs_from_table(table) -> tuple[tuple[str, str], ...]:
    """The ``[spec]`` table of a design file as (kind, name) pairs, each checked.

    Parameters
    ----------
    table : Mapping
        The table as read from the design file: kind -> name of a specification, e.g.
        ``{"braille": "standard"}``.

    Returns
    -------
    tuple of tuple of (str, str)
        (kind, name) of each specification, in the table's order, as :func:`named_spec`
        knows them.

    Raises
    ------
    hcde.errors.ConfigError
        For a table that is not a mapping, a value that is not a name, or an unknown kind
        or name.
    """
    if not isinstance(table, Mapping):
        raise ConfigError(f"[spec]: must be a table such as braille = \"standard\", got {table!r}")
    out = []
    for kind, name in table.items():
        if not isinstance(name, str):
            raise ConfigError(f"[spec] {kind}: must be the name of a specification, such as "
                              f"\"standard\", got {name!r}")
        try:
            spec = named_spec(kind, name)
        except ConfigError as exc:
            raise ConfigError(f"[spec] {kind}: {str(exc).split(': ', 1)[1]}") from None
        out.append((spec.kind, spec.name))
    return tuple(out)


__all__ = ["BrailleSpec", "CHECKS", "DEFAULT_NAMES", "SPECS", "Source", "named_spec",
           "specs_from_table"]
