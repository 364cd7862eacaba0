"""The grid's error control: every state's discretisation error, refined per membrane.

Each state's estimate is the Richardson estimate of its shots
(:mod:`hcde.membrane.gridcheck`: each membrane shot again at half the steps at the same
unknowns). Where a membrane's estimate is above the grid tolerance its grid is refined
(the other membrane keeps its own) and the state solved again from its unknowns, until
the estimate is below the tolerance or :data:`MAX_STEPS` is reached; a state that stays
above it is flagged by the builder (:mod:`hcde.actuator.states`) with its estimate. A
point of a curve problem (a node of a traced branch) is solved on the finer grid with the
unknown that moves most along the curve held (:func:`square_problem`).

The estimate costs about one shot of each membrane at half the steps, as much as a
warm Newton solve of the pair itself. A state in the same cell (:data:`COVER_RADIUS` wide, relative,
per unknown) as one already estimated on the same pair, whose estimate was below a
:data:`COVER_MARGIN`-th of the tolerance, is taken as below the tolerance without a
shot of its own (the estimate is a smooth function of the unknowns at fixed grid); its
own estimate is made when it is read (:attr:`hcde.results.State.grid_error`). On the
paper's designs nothing is refined, and a sweep pays for one estimate in tens of states.
"""

from __future__ import annotations

import functools
import math
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np

from hcde.actuator.pair import Pair, PairProblem, SolvedPoint
from hcde.design import DEFAULT_GRID_TOLERANCE, GRID_TOLERANCE_RANGE, check_grid_tolerance
from hcde.errors import ConfigError, HCDEError
from hcde.membrane.gridcheck import ORDERS, largest, pair_errors, plain, with_steps

#: the most steps a refined membrane takes (64 times the default 120)
MAX_STEPS = 7680
#: the most refinements of one state
ROUNDS = 4
#: how far a refined state may move from the state it refines (relative, per unknown)
#: before the refinement is taken to have left the branch
MOVE = 1e-2
#: a state in the same cell as an estimated one (cells COVER_RADIUS wide, relative to
#: each unknown above the floors of COVER_FLOORS, absolute below) shares its verdict on
#: the tolerance ...
COVER_RADIUS = 0.05
#: (st, p, B, sb, e2): the scale below which an unknown's cell is not relative
COVER_FLOORS = (1.0, 0.1, 0.05, 1.0, 0.1)
#: ... when the largest estimate made in the cell was below tolerance / COVER_MARGIN
COVER_MARGIN = 4.0
#: cells kept per pair, and pairs kept
COVER_CELLS, COVER_PAIRS = 4096, 32
_COVER: OrderedDict = OrderedDict()


@dataclass(frozen=True)
class GridCheck:
    """A state's grid: each membrane's steps and error estimate (see the module docstring)."""

    top_steps: int
    bottom_steps: int
    top_error: float  #: NaN where no estimate can be made (a membrane with a history)
    bottom_error: float
    tolerance: float
    note: str = ""  #: why a refinement stopped short ("" when none was needed or it succeeded)
    #: near a state estimated well below the tolerance: below it, without an estimate of
    #: its own (made when the state's ``grid_error`` is read)
    covered: bool = False

    #: the state's estimate: the larger of its membranes' (NaN when neither has one)
    error: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        # read several times by every state's builder
        object.__setattr__(self, "error", largest((self.top_error, self.bottom_error)))

    @property
    def flagged(self) -> bool:
        """The estimate is above the tolerance (a state without one is not flagged: its
        NaN estimate says so)."""
        return self.error > self.tolerance

    def message(self) -> str:
        """The flag's sentence for a state's message ("" when not flagged)."""
        if not self.flagged:
            return ""
        which = "top" if self.top_error == self.error else "bottom"
        steps = self.top_steps if which == "top" else self.bottom_steps
        text = (f"inaccurate: the grid's discretisation error estimate {self.error:.2g} "
                f"({which} membrane, {steps} steps) is above the grid tolerance "
                f"{self.tolerance:g}")
        return f"{text} ({self.note})" if self.note else text


def state_pair(pair: Pair, state) -> Pair:
    """``pair`` on the grid a state was solved on (its ``membrane_steps``)."""
    nt, nb = state.membrane_steps
    if (nt, nb) == (pair.top.steps, pair.bottom.steps) or not (plain(pair.top)
                                                              and plain(pair.bottom)):
        return pair
    top = with_steps(pair.top, nt)
    bottom = top if pair.bottom is pair.top and nt == nb else with_steps(pair.bottom, nb)
    return Pair(top, bottom, kp=pair.kp, kv=pair.kv, ar=pair.ar)


def _cell(B: float, values) -> tuple:
    """The cell of a state (st, p, B, sb, e2) in the cover: asinh(value / floor) in steps
    of COVER_RADIUS, about COVER_RADIUS relative above the floor, absolute below it."""
    return (B > 0.0,) + tuple(math.floor(math.asinh(v / f) / COVER_RADIUS)
                              for v, f in zip(values, COVER_FLOORS))


def _cover(pair: Pair) -> dict:
    """The cover of ``pair``: cell -> the largest estimate made in it."""
    cover = _COVER.get(pair)
    if cover is None:
        cover = _COVER[pair] = {}
        if len(_COVER) > COVER_PAIRS:
            _COVER.popitem(last=False)
    elif len(cover) > COVER_CELLS:
        cover.clear()
    return cover


@functools.lru_cache(maxsize=64)
def _covered_check(top_steps: int, bottom_steps: int, tolerance: float) -> GridCheck:
    return GridCheck(top_steps, bottom_steps, math.nan, math.nan, tolerance, covered=True)


def estimate(pair: Pair, problem: PairProblem, pt: SolvedPoint, tolerance: float, *,
             cover: bool = True) -> GridCheck:
    """The :class:`GridCheck` of a solved point of ``problem`` on ``pair``; with ``cover``,
    a state near one estimated below the tolerance's margin is not shot again
    (``covered``, see the module docstring)."""
    st, p, B, sb, e2 = values = problem.state_values(pt.x)
    cell = table = None
    if cover and plain(pair.top) and plain(pair.bottom):
        try:
            table = _cover(pair)
        except TypeError:  # a user's law that cannot be hashed: every state estimated
            table = None
        if table is not None:
            cell = _cell(B, values)
            if table.get(cell, math.inf) <= tolerance / COVER_MARGIN:
                return _covered_check(pair.top.steps, pair.bottom.steps, tolerance)
    e_t, e_b = pair_errors(pair.top, pair.bottom, pair.kp, pair.kv, st, p, B, sb, e2,
                           pt.top_out, pt.bottom_out)
    check = GridCheck(pair.top.steps, pair.bottom.steps, e_t, e_b, tolerance)
    if table is not None and math.isfinite(check.error):
        table[cell] = max(check.error, table.get(cell, 0.0))
    return check


def square_problem(problem: PairProblem, pair: Pair, x: np.ndarray):
    """(``problem`` posed on ``pair``, its start): a curve problem (one unknown more than
    equations) is made square by holding the unknown that moves most along the curve at
    ``x``, where the others are best determined."""
    if len(problem.unknowns) == len(problem.equations):
        return replace(problem, pair=pair), np.array(x, dtype=float)
    last = problem.last_jacobian
    ev = last[1] if last is not None and np.array_equal(last[0], x) else problem.evaluate(x)
    if ev.status != 0 or ev.J is None or not np.all(np.isfinite(ev.J)):
        raise ConfigError("the curve's tangent is not defined at the state")
    tangent = np.linalg.svd(np.asarray(ev.J, dtype=float))[2][-1]
    k = int(np.argmax(np.abs(tangent)))
    held = problem.unknowns[k]
    fixed, targets = dict(problem.fixed), dict(problem.targets)
    if held == "total":
        targets["volume"] = float(x[k])
    else:
        fixed[held] = float(x[k])
    unknowns = tuple(u for u in problem.unknowns if u != held)
    return (PairProblem(pair, unknowns, problem.equations, fixed=fixed, targets=targets),
            np.delete(np.asarray(x, dtype=float), k))


def grown(steps: int, error: float, tolerance: float, order: int) -> int:
    """The steps that should bring ``error`` below ``tolerance`` (a power-of-two multiple,
    two to sixteen times ``steps``, with a margin), at most :data:`MAX_STEPS`."""
    want = (error / tolerance) ** (1.0 / order) * 1.3 if math.isfinite(error) else 16.0
    factor = 2 ** min(4, max(1, math.ceil(math.log2(max(want, 2.0)))))
    return min(MAX_STEPS, steps * factor)


def refine(pair: Pair, problem: PairProblem, pt: SolvedPoint, check: GridCheck, solve,
           what: str):
    """(pair, problem, point, check) with every membrane's estimate below the tolerance,
    or the finest reached with the reason it stopped in ``check.note``.

    ``solve(problem, x0, what)`` solves a square problem to a checked point
    (:func:`hcde.actuator.states.solve_point`).
    """
    tol = check.tolerance
    for _ in range(ROUNDS):
        steps = []
        for membrane, error in ((pair.top, check.top_error), (pair.bottom, check.bottom_error)):
            order = ORDERS.get(membrane.scheme, 4)
            steps.append(grown(membrane.steps, error, tol, order)
                         if plain(membrane) and error > tol else membrane.steps)
        if steps == [pair.top.steps, pair.bottom.steps]:
            return pair, problem, pt, replace(check, note=f"refined to at most {MAX_STEPS} steps")
        top = with_steps(pair.top, steps[0])
        bottom = top if pair.bottom is pair.top and steps[0] == steps[1] else \
            with_steps(pair.bottom, steps[1])
        finer = Pair(top, bottom, kp=pair.kp, kv=pair.kv, ar=pair.ar)
        try:
            fine_problem, x0 = square_problem(problem, finer, pt.x)
            fine_pt = solve(fine_problem, x0, f"{what} on a grid of {steps[0]}/{steps[1]} steps")
        except HCDEError as exc:
            return pair, problem, pt, replace(check, note=f"refining the grid failed: {exc}")
        moved = max(abs(fine_problem.value(fine_pt.x, u) - problem.value(pt.x, u))
                    / max(1.0, abs(problem.value(pt.x, u))) for u in problem.unknowns)
        if moved > MOVE:
            return pair, problem, pt, replace(
                check, note=f"refining the grid moved the state by {moved:.2g}, off its branch")
        pair, problem, pt = finer, fine_problem, fine_pt
        check = estimate(pair, problem, pt, tol)
        if not check.flagged:
            return pair, problem, pt, check
    return pair, problem, pt, replace(check, note=f"after {ROUNDS} refinements")


__all__ = ["COVER_MARGIN", "COVER_RADIUS", "DEFAULT_GRID_TOLERANCE", "GRID_TOLERANCE_RANGE",
           "GridCheck", "MAX_STEPS", "check_grid_tolerance", "estimate", "grown", "refine",
           "square_problem", "state_pair"]
