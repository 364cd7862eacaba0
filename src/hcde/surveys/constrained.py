"""The optimiser's evaluations, scipy's constrained methods over them, and the Pareto front.

A point of the optimiser is a point u of the unit box of the survey's ranges; a
:class:`Scorer` turns it into a design, evaluates the problem's ``objective`` metric
(:mod:`hcde.surveys.metrics`) once, and keeps every evaluation as a :class:`Candidate`,
so that the objective and the constraints of one point cost one evaluation, and the best
feasible design met can be returned whatever the optimiser's own answer.

At a target stroke each constraint is a number <= 0 where it holds, continuous across its
boundary (:data:`hcde.surveys.metrics.STROKE_CONSTRAINTS`), so that scipy's constrained
methods can follow it: SLSQP and trust-constr from the best survey points
(:func:`constrained_run`), differential evolution with a ``NonlinearConstraint``
(:func:`evolution_run`). The front of the holding force against the voltage needed
(:func:`pareto_front`) is that of the designs met which hold every constraint but the
supply's, refined on request at supply levels by the same constrained search.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field

import numpy as np

from hcde.surveys.metrics import evaluate_design, stroke_constraints
from hcde.surveys.problem import METRIC_NAME

#: constraint value that SLSQP and trust-constr are asked to keep below: a little inside
#: the boundary, so that their answer holds every constraint, not only to round-off
INSIDE = 1e-7
#: finite-difference step of the constrained methods' gradients, in the unit box (the
#: solutions are smooth to ~1e-9, so the gradients carry ~1e-4 relative error at most)
FD_STEP = 1e-5
#: a constraint within this of its bound at the optimum is reported active
ACTIVE = 1e-3


@dataclass
class Candidate:
    """One evaluated point: parameter values, objective, constraints and outputs (SI).

    Parameters
    ----------
    values : dict
        The point's parameter values: design-file key -> value (SI, material names).
    objective : float
        The value of the problem's objective (SI; NaN where it cannot be had).
    violation : float
        The largest constraint violation [-] (<= 0: every constraint holds; NaN where it
        cannot be had).
    status : str, default "ok"
        The evaluation's status: "ok", or why the metric (or the design) could not be had
        (:func:`hcde.surveys.metrics.evaluate_design`; ``"design: ..."`` for a design that
        cannot be built).
    constraints : dict, optional
        At a stroke: constraint key -> value [-] (<= 0: holds), the keys those of
        :data:`hcde.surveys.metrics.STROKE_CONSTRAINTS`.
    outputs : dict, optional
        The objective metric's outputs (SI), e.g. the voltage that reaches the stroke and
        the peak true field there.
    """

    values: dict  #: parameter values (SI, material names)
    objective: float  #: SI
    violation: float  #: <= 0 feasible
    status: str = "ok"
    constraints: dict = field(default_factory=dict)  #: key -> value (<= 0: holds)
    outputs: dict = field(default_factory=dict)  #: the objective metric's outputs (SI)

    @property
    def feasible(self) -> bool:
        """Whether the point is feasible: status "ok", a finite objective, violation <= 0."""
        return self.status == "ok" and math.isfinite(self.objective) and self.violation <= 0.0

    @property
    def voltage(self) -> float:
        """The voltage that reaches the stroke [V] (NaN where it is not reached)."""
        return float(self.outputs.get(METRIC_NAME + "_voltage", math.nan))

    def holds(self, keys, *, supply: float | None = None) -> bool:
        """Whether every constraint of ``keys`` holds at this point.

        A point whose evaluation failed, or whose objective cannot be had, holds none; a
        key the point has no value for does not hold.

        Parameters
        ----------
        keys : iterable of str
            Constraint keys (:data:`hcde.surveys.metrics.STROKE_CONSTRAINTS`).
        supply : float, optional
            Supply voltage [V]: the "supply" key then holds where the voltage that reaches
            the stroke is at most this (instead of the point's own supply constraint).

        Returns
        -------
        bool
            True where every constraint of ``keys`` holds.
        """
        if self.status != "ok" or not math.isfinite(self.objective):
            return False
        for key in keys:
            if key == "supply" and supply is not None:
                if not self.voltage <= supply:
                    return False
            elif not self.constraints.get(key, math.inf) <= 0.0:
                return False
        return True

    @classmethod
    def from_outputs(cls, values: dict, out: dict, status: str) -> Candidate:
        """The candidate of one evaluation of the objective metric.

        Parameters
        ----------
        values : dict
            The point's parameter values (SI, material names).
        out : dict
            The outputs of :func:`hcde.surveys.metrics.evaluate_design` with the
            objective metric (SI): the objective, its violation and, at a stroke, one
            ``objective_constraint_KEY`` per constraint.
        status : str
            The evaluation's status ("ok" or why not).

        Returns
        -------
        Candidate
            The point, its constraints keyed by KEY and its outputs those of the
            objective metric.
        """
        prefix = METRIC_NAME + "_constraint_"
        constraints = {k[len(prefix):]: v for k, v in out.items() if k.startswith(prefix)}
        return cls(values, out[METRIC_NAME], out[METRIC_NAME + "_violation"], status,
                   constraints, {k: v for k, v in out.items() if k.startswith(METRIC_NAME)})


class BudgetSpent(Exception):
    """The evaluations allowed to one run of the optimiser are spent."""


class Scorer:
    """The problem at points of the unit box; every evaluation kept (the best one wins).

    Each coordinate of a point u is one varied parameter of the survey's box (0 at its
    least value, 1 at its largest); the others keep their ``fixed`` values. Each design is
    evaluated once (``cache``, by parameter values) and kept in ``candidates`` in the
    order met. ``scale`` (default 1, set by the caller to the size of the objective)
    divides the objective, so that the optimisers see numbers near 1.

    Parameters
    ----------
    survey : Survey
        The survey whose box is searched: its base design, and its RK4 steps.
    problem : Problem
        Objective and constraints (its ``objective`` metric scores each design).
    params : sequence of Parameter
        The survey parameters varied, one per coordinate of u, in that order.
    fixed : dict
        The values of the other parameters (SI, material names).
    budget : int, optional
        Designs that may be evaluated (those met before cost nothing); past it an
        evaluation raises :class:`BudgetSpent`. None: no limit.
    """

    def __init__(self, survey, problem, params, fixed, *, budget: int | None = None):
        self.survey, self.problem = survey, problem
        self.params, self.fixed = params, fixed
        self.metric = problem.metric()
        self.scale = 1.0
        self.cache: dict = {}
        self.candidates: list[Candidate] = []
        self.budget = budget
        #: called after each new evaluation (a progress bar's update), or None
        self.on_evaluation = None

    def values_at(self, u) -> dict:
        """The parameter values at a point of the unit box.

        Parameters
        ----------
        u : array_like
            Unit coordinates, one per parameter of ``params`` (clipped to [0, 1]).

        Returns
        -------
        dict
            The fixed values with each varied parameter's value (SI).
        """
        values = dict(self.fixed)
        for p, uj in zip(self.params, np.clip(u, 0.0, 1.0), strict=True):
            values[p.name] = float(p.from_unit(uj))
        return values

    def unit(self, values: dict) -> np.ndarray:
        """The point of the unit box of given parameter values (the inverse of :meth:`values_at`).

        Parameters
        ----------
        values : dict
            Parameter values (SI), those of ``params`` at least.

        Returns
        -------
        numpy.ndarray
            Unit coordinates, one per parameter of ``params``.
        """
        return np.array([float(p.to_unit(values[p.name])) for p in self.params])

    def evaluate(self, values: dict) -> Candidate:
        """The candidate of given parameter values, evaluated once and kept.

        Parameters
        ----------
        values : dict
            Parameter values of a design (SI, material names).

        Returns
        -------
        Candidate
            The evaluation of the problem's objective metric; a design that cannot be
            built has a NaN objective and violation, and its status says why.

        Raises
        ------
        BudgetSpent
            If the values are new and the evaluations of ``budget`` are spent.
        """
        key = tuple(sorted((k, repr(v)) for k, v in values.items()))
        if key not in self.cache:
            if self.budget is not None and len(self.candidates) >= self.budget:
                raise BudgetSpent
            try:
                design = self.survey.design_at(values)
            except Exception as exc:  # noqa: BLE001 - an impossible design scores badly
                cand = Candidate(values, math.nan, math.nan, f"design: {exc}")
            else:
                out, status = evaluate_design(design, (self.metric,), steps=self.survey.steps)
                cand = Candidate.from_outputs(values, out, status)
            self.cache[key] = cand
            self.candidates.append(cand)
            if self.on_evaluation is not None:
                self.on_evaluation()
        return self.cache[key]

    def score(self, cand: Candidate) -> float:
        """The penalty score of a candidate, which Nelder-Mead and the penalty evolution minimise.

        Parameters
        ----------
        cand : Candidate
            An evaluated point.

        Returns
        -------
        float
            -objective / scale where the candidate is feasible; 1 + violation elsewhere
            (11 where the violation is not finite or not positive), so that a feasible
            candidate of positive objective beats every infeasible one, and among these
            the smaller violation wins.
        """
        if cand.feasible:
            return -cand.objective / self.scale
        v = cand.violation
        return 1.0 + (v if math.isfinite(v) and v > 0 else 10.0)

    def __call__(self, u) -> float:
        return self.score(self.evaluate(self.values_at(u)))

    # --- the constrained methods' view: a smooth objective and a vector of constraints
    def objective_at(self, u) -> float:
        """The objective that the constrained methods minimise, at a point of the unit box.

        Parameters
        ----------
        u : array_like
            Unit coordinates, one per parameter of ``params``.

        Returns
        -------
        float
            -objective / scale (0 where the objective cannot be had).

        Raises
        ------
        BudgetSpent
            If the point is new and the evaluations of ``budget`` are spent.
        """
        cand = self.evaluate(self.values_at(u))
        return -cand.objective / self.scale if math.isfinite(cand.objective) else 0.0

    def constraints_at(self, u, keys, *, supply: float | None = None) -> np.ndarray:
        """The constraint values of ``keys`` at a point of the unit box (:func:`constraint_vector`).

        Parameters
        ----------
        u : array_like
            Unit coordinates, one per parameter of ``params``.
        keys : sequence of str
            Constraint keys (:func:`problem_keys`).
        supply : float, optional
            Supply voltage [V]: the "supply" constraint is then the voltage that reaches
            the stroke / ``supply`` - 1 (the fold constraint where the stroke is not
            reached).

        Returns
        -------
        numpy.ndarray
            One value per key [-] (<= 0: holds; 1 where it cannot be had).

        Raises
        ------
        BudgetSpent
            If the point is new and the evaluations of ``budget`` are spent.
        """
        cand = self.evaluate(self.values_at(u))
        return constraint_vector(cand, keys, supply=supply)


def constraint_vector(cand: Candidate, keys, *, supply: float | None = None) -> np.ndarray:
    """The constraints of ``keys`` of a candidate (the supply's against ``supply`` [V] when
    given); 1 for one that cannot be had (a design without a rest state)."""
    out = []
    for key in keys:
        if key == "supply" and supply is not None:
            v = cand.voltage
            value = v / supply - 1.0 if math.isfinite(v) else cand.constraints.get("fold", 1.0)
        else:
            value = cand.constraints.get(key, math.nan)
        out.append(value if math.isfinite(value) else 1.0)
    return np.array(out)


def problem_keys(problem, *, supply: float | None = None) -> tuple[str, ...]:
    """The constraint keys of a stroke problem (with ``supply``, the supply's too)."""
    keys = list(stroke_constraints(problem.metric()))
    if supply is not None and "supply" not in keys:
        keys.insert(1, "supply")
    return tuple(keys)


def constrained_run(scorer: Scorer, u0, method: str, *, supply: float | None = None,
                    maxiter: int = 100) -> str:
    """SLSQP or trust-constr from u0 under the problem's constraints; the message.

    The run's evaluations land in ``scorer.candidates``; the caller takes the best
    feasible one (the optimiser's own answer may sit a round-off outside a constraint).
    The methods are asked to keep each constraint below -:data:`INSIDE`, with
    finite-difference gradients of step :data:`FD_STEP` in the unit box.

    Parameters
    ----------
    scorer : Scorer
        The problem at points of the unit box; it keeps every evaluation.
    u0 : array_like
        The starting point in the unit box, one coordinate per parameter of the scorer.
    method : str
        "slsqp" for SLSQP; any other ("trust-constr") for trust-constr.
    supply : float, optional
        Supply voltage [V]: the voltage that reaches the stroke must be at most this
        (the "supply" constraint taken against it; :func:`refine_front`). None: the
        problem's own constraints.
    maxiter : int, default 100
        Iterations of the method at most (the scorer's ``budget`` bounds its evaluations).

    Returns
    -------
    str
        scipy's message, or that the evaluations allowed to the run are spent.
    """
    # lazy: scipy's submodules cost at import, and only this path needs them
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    keys = problem_keys(scorer.problem, supply=supply)
    bounds = Bounds(np.zeros(len(scorer.params)), np.ones(len(scorer.params)))

    def cons(u):
        return scorer.constraints_at(u, keys, supply=supply)

    try:
        if method == "slsqp":
            res = minimize(scorer.objective_at, np.asarray(u0, float), method="SLSQP",
                           bounds=bounds,
                           constraints=[{"type": "ineq", "fun": lambda u: -INSIDE - cons(u)}],
                           options={"maxiter": maxiter, "ftol": 1e-10, "eps": FD_STEP})
        else:
            res = minimize(scorer.objective_at, np.asarray(u0, float), method="trust-constr",
                           bounds=bounds,
                           constraints=[NonlinearConstraint(cons, -np.inf, -INSIDE)],
                           options={"maxiter": maxiter, "finite_diff_rel_step": FD_STEP,
                                    "xtol": 1e-8, "gtol": 1e-8})
    except BudgetSpent:
        return "the evaluations allowed to this run are spent"
    return str(res.message)


def evolution_run(scorer: Scorer, population, maxiter: int) -> str:
    """Differential evolution over the unit box under the problem's constraints; the message.

    The constraints are a ``NonlinearConstraint`` (feasible beats infeasible; among
    infeasible the smaller violation). The population is ``population`` filled up to
    max(5, 2 n + 1) points (n parameters) with random ones (seed 0: a run is repeatable),
    and the best point is not polished.

    Parameters
    ----------
    scorer : Scorer
        The problem at points of the unit box; it keeps every evaluation.
    population : sequence of array_like
        Starting points in the unit box (the best survey points).
    maxiter : int
        Evaluations to spend, roughly: the generations are (maxiter // population size)
        minus 1, at least 1 (the scorer's ``budget`` bounds the evaluations exactly).

    Returns
    -------
    str
        scipy's message, or that the evaluations allowed to the run are spent.
    """
    # lazy: scipy's submodules cost at import, and only this path needs them
    from scipy.optimize import NonlinearConstraint, differential_evolution

    keys = problem_keys(scorer.problem)
    n = len(scorer.params)
    population = [np.asarray(u, float) for u in population]
    rng = np.random.default_rng(0)
    while len(population) < max(5, 2 * n + 1):
        population.append(rng.random(n))
    kwargs = {"rng" if "rng" in inspect.signature(differential_evolution).parameters
              else "seed": 0}
    generations = max(1, maxiter // len(population) - 1)
    try:
        res = differential_evolution(
            scorer.objective_at, [(0.0, 1.0)] * n, init=np.array(population),
            constraints=NonlinearConstraint(lambda u: scorer.constraints_at(u, keys), -np.inf,
                                            0.0),
            maxiter=generations, polish=False, tol=1e-8, **kwargs)
    except BudgetSpent:
        return "the evaluations allowed to this run are spent"
    return str(res.message)


def active_constraints(cand: Candidate) -> list[str]:
    """The constraints within :data:`ACTIVE` of their bound at a candidate."""
    return [k for k, v in cand.constraints.items() if math.isfinite(v) and -ACTIVE <= v <= 0.0]


#: relative gain in force that a design of the front must bring over the last one (the
#: optimiser's finite-difference neighbours would otherwise crowd the front)
FRONT_GAIN = 1e-4


def pareto_front(candidates, keys, *, keep: Candidate | None = None) -> list[Candidate]:
    """The Pareto front of the holding force against the voltage needed, by rising voltage.

    The designs that hold every constraint of ``keys`` and that no other such design
    beats in both holding force (more) and voltage needed (less). A design joins the
    front only with a force :data:`FRONT_GAIN` above the last one's (the optimiser's
    finite-difference neighbours would otherwise crowd it); ``keep`` (the optimum) is on
    the front whatever its neighbours, those it dominates and those within
    :data:`FRONT_GAIN` of it left out.

    Parameters
    ----------
    candidates : iterable of Candidate
        The designs met (the survey's points and the optimiser's evaluations).
    keys : sequence of str
        The constraint keys every design of the front must hold (the problem's, but the
        supply's: the voltage is the front's other axis).
    keep : Candidate, optional
        The optimum, put on the front where it holds the constraints and reaches the
        stroke.

    Returns
    -------
    list of Candidate
        The front, by rising voltage that reaches the stroke.
    """
    pool = sorted((c for c in candidates if c.holds(keys) and math.isfinite(c.voltage)),
                  key=lambda c: (c.voltage, -c.objective))
    front = []
    for cand in pool:
        if not front or cand.objective > front[-1].objective * (1.0 + FRONT_GAIN):
            front.append(cand)
    if keep is not None and keep.holds(keys) and math.isfinite(keep.voltage) \
            and keep not in front:
        front = [c for c in front if not (
            (c.voltage >= keep.voltage and c.objective <= keep.objective * (1.0 + FRONT_GAIN))
            or (abs(c.voltage / keep.voltage - 1.0) <= FRONT_GAIN  # a neighbour of the optimum
                and abs(c.objective / keep.objective - 1.0) <= FRONT_GAIN))]
        front = sorted([*front, keep], key=lambda c: c.voltage)
    return front


def refine_front(scorer_of, front, levels: int, top_voltage: float, *,
                 maxiter: int = 60) -> list[Candidate]:
    """The designs met refining the front at ``levels`` supply levels up to ``top_voltage``.

    The levels are equally spaced above the least voltage of ``front`` (excluded) up to
    ``top_voltage``: at each, SLSQP for the largest holding force with the voltage at
    most that, from the front's best design below it. Every design met joins the pool of
    the front (:func:`pareto_front`).

    Parameters
    ----------
    scorer_of : callable
        ``scorer_of()`` gives a fresh :class:`Scorer` (its own budget) for each level.
    front : list of Candidate
        The front so far, by rising voltage.
    levels : int
        Number of supply levels (0: none).
    top_voltage : float
        The highest supply level [V].
    maxiter : int, default 60
        Iterations of SLSQP per level at most.

    Returns
    -------
    list of Candidate
        Every design evaluated at the levels, in the order met (empty without a front or
        levels).
    """
    if not front or levels <= 0:
        return []
    met = []
    for level in np.linspace(front[0].voltage, top_voltage, levels + 1)[1:]:
        below = [c for c in front if c.voltage <= level]
        start = max(below, key=lambda c: c.objective) if below else front[0]
        scorer = scorer_of()
        scorer.scale = abs(start.objective) or 1.0
        constrained_run(scorer, scorer.unit(start.values), "slsqp", supply=float(level),
                        maxiter=maxiter)
        met += scorer.candidates
    return met


__all__ = ["ACTIVE", "BudgetSpent", "Candidate", "FD_STEP", "FRONT_GAIN", "INSIDE", "Scorer",
           "active_constraints", "constrained_run", "constraint_vector", "evolution_run",
           "pareto_front", "problem_keys", "refine_front"]
