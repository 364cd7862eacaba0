"""The best design of a survey's box for an objective under constraints.

The problem (``[optimize]`` of the survey file, or the ``hcde optimize`` options):

objective : "free_stroke" [m], "blocking_force" [N] or "work" [J], at the operating
    voltage. The blocking force is that of the paper's protocol: the punch held at
    the free-stroke position, the voltage off. The work is free stroke x blocking
    force / 2, the area under a linear force-stroke line. Or "holding_force" [N]:
    the punch held at ``stroke``, the voltage off (what a raised dot pushes back with
    when pressed down by its height).
stroke : the free stroke the design must reach [m] (with "holding_force"); the
    constraints below then apply at the voltage that reaches it.
voltage : the operating voltage [V]; default ``max_voltage`` (none with a stroke).
max_voltage : the voltage limit of the supply [V]; the operating voltage may not exceed it.
fold_margin : the design's maximum (snap-through) voltage must be at least
    (1 + fold_margin) x the operating voltage (default 0.05).
breakdown_field : the peak true field at the operating voltage must stay below it [V/m].
stable : the free state (and, for force and work, the blocked state) must be stable
    (default true).
overhang : allow a membrane to reach outside its ring, at rest or in the operating
    state (default false: no overhang).
pareto : at a stroke, refine the front of holding force against the voltage needed at
    this many supply levels (default 0: the front of the designs met).
parameters : the survey parameters to vary continuously (default: every numeric
    parameter; a ``values`` list spans its least to its largest value); the others
    (materials) stay at the starting point's values.
starts, maxiter, method, xatol : the best ``starts`` feasible survey points start
    a run each (``maxiter`` evaluations at most): ``"nelder-mead"`` (bounded, on a
    penalty score; ``xatol`` in the unit box; the default without a stroke),
    ``"slsqp"`` or ``"trust-constr"`` (scipy's constrained methods on the constraint
    values, the default at a stroke: the optimum of a Braille dot sits on its voltage,
    field and geometry limits, which a penalty blurs), or ``"differential-evolution"``
    over the box, seeded with those points (with the constraints as a
    ``NonlinearConstraint`` at a stroke).

The survey is first run (or resumed) with an extra metric ``objective`` (the
objective, ``objective_violation`` <= 0 where every constraint holds, and
``objective_peak_true_field``; at a stroke also ``objective_voltage`` and one
``objective_constraint_KEY`` per constraint). The optimiser works in the unit box of the
survey's ranges (:mod:`hcde.surveys.constrained`). The result is the best feasible design
met, the best survey point included, so it is never worse than the survey and always
satisfies the constraints; ``optimum.json`` says which constraints are active there. At a
stroke the optimiser also gives the Pareto front of the holding force against the
voltage needed (``pareto.csv``; ``hcde optimize`` draws ``pareto.png``).
"""

from __future__ import annotations

import inspect
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hcde.errors import ConfigError, DataError, NoEquilibrium
from hcde.io.config import dump_design
from hcde.io.output import progress_bar
from hcde.surveys.constrained import (
    BudgetSpent,
    Candidate,
    Scorer,
    active_constraints,
    constrained_run,
    evolution_run,
    pareto_front,
    problem_keys,
    refine_front,
)
from hcde.surveys.metrics import MetricSpec, evaluate_design
from hcde.surveys.problem import METRIC_NAME, Problem, problem_from_survey
from hcde.surveys.run import run_survey
from hcde.surveys.spec import design_identity

# the problem's table and its parsing live below the optimiser (surveys.problem), so that a
# survey file can be checked without importing the engine that runs it


@dataclass
class Optimum:
    """The best design found, the survey's best point it started from, and how.

    Built by :func:`optimize`.

    Parameters
    ----------
    problem : Problem
        The problem solved.
    best : Candidate
        The best feasible point met: parameter values (SI), objective (SI), violation.
    survey_best : Candidate or None
        The best feasible point of the survey itself (None: the survey had none, and a
        constrained method started from its least infeasible points).
    design : ActuatorDesign
        The design of the best point.
    evaluations : int
        Designs evaluated by the optimiser.
    runs : list, optional
        One summary per start.
    details : dict, optional
        Metrics of the best design (SI).
    files : dict, optional
        The files written, by kind.
    front : list of Candidate, optional
        At a stroke: the Pareto front of holding force against the voltage needed.
    units : dict, optional
        Survey parameter name -> the SI unit of its values ("" for text and pure
        numbers), for the headers of ``pareto.csv``.
    """

    problem: Problem
    best: Candidate
    survey_best: Candidate | None
    design: object  #: ActuatorDesign of the best point
    evaluations: int
    runs: list = field(default_factory=list)  #: one summary per start
    details: dict = field(default_factory=dict)  #: metrics of the best design (SI)
    files: dict = field(default_factory=dict)
    front: list = field(default_factory=list)  #: the Pareto front (at a stroke)
    units: dict = field(default_factory=dict)  #: SI unit of each survey parameter

    @property
    def improvement(self) -> float:
        """Relative gain of the objective over the survey's best point, best / survey best - 1 [-]."""
        sb = self.survey_best.objective if self.survey_best is not None else math.nan
        return self.best.objective / sb - 1.0 if sb else math.nan

    @property
    def active(self) -> list[str]:
        """The constraints active at the optimum (within
        :data:`hcde.surveys.constrained.ACTIVE` of their bound; at a stroke)."""
        return active_constraints(self.best)

    def front_table(self) -> list[dict]:
        """The Pareto front as rows, by rising voltage (what ``pareto.csv`` holds).

        Returns
        -------
        list of dict
            One row per design of :attr:`front`: its parameter values (SI, material
            names), ``voltage_at_stroke`` (the voltage that reaches the stroke [V]),
            ``holding_force`` [N] and ``peak_true_field`` (the peak true field there
            [V/m], NaN where it was not had). Empty without a stroke.
        """
        return [{**c.values, "voltage_at_stroke": c.voltage, "holding_force": c.objective,
                 "peak_true_field": c.outputs.get(METRIC_NAME + "_peak_true_field", math.nan)}
                for c in self.front]

    def to_dict(self) -> dict:
        """The optimum as plain data (SI), as ``optimum.json`` holds it.

        Returns
        -------
        dict
            ``problem``, ``best``, ``survey_best``, ``improvement``, ``evaluations``,
            ``runs``, ``details`` and ``files``.
        """
        best = {"parameters": self.best.values, "objective": self.best.objective,
                "violation": self.best.violation, "feasible": self.best.feasible}
        if self.problem.at_stroke:
            top, bottom = self.design.top, self.design.bottom
            v = self.best.voltage
            e = self.best.outputs.get(METRIC_NAME + "_peak_true_field", math.nan)
            best.update({
                "objective_normalized": self.best.objective / top.force_unit,
                "stroke": self.problem.stroke,
                "stroke_normalized": self.problem.stroke / top.length_unit,
                "voltage_at_stroke": v, "voltage_at_stroke_normalized": v / bottom.voltage_unit,
                "peak_true_field": e, "peak_true_field_normalized": e / bottom.field_unit,
                "constraints": dict(self.best.constraints),
                "active_constraints": self.active,
            })
        sb = self.survey_best
        return {
            "problem": self.problem.describe(),
            "best": best,
            "survey_best": None if sb is None else {
                "parameters": sb.values, "objective": sb.objective, "violation": sb.violation},
            "improvement": self.improvement,
            "evaluations": self.evaluations,
            "runs": self.runs,
            "details": self.details,
            "pareto_front": self.front_table() if self.problem.at_stroke else None,
            "files": {k: str(v) for k, v in self.files.items()},
        }


def optimize(survey, problem: Problem | None = None, out: str | os.PathLike | None = None, *,
             workers: int | None = None, scheduler: str | None = None,
             local_cluster: int | None = None, progress: bool | None = None) -> Optimum:
    """Run (or resume) the survey with the objective metric, then optimise from its best points.

    Writes ``OUT/survey.nc``, ``OUT/survey.csv`` (the survey with the objective),
    ``OUT/optimum.json`` and ``OUT/optimum.toml`` (the best design as a design file).

    Parameters
    ----------
    survey : Survey
        The survey whose box is searched.
    problem : Problem, optional
        Objective and constraints; by default the survey's ``[optimize]`` table.
    out : str or os.PathLike, optional
        Directory of the checkpoint and results (None: in memory).
    workers : int, optional
        Local processes of the survey (see :func:`~hcde.surveys.run_survey`).
    scheduler : str, optional
        Address of a Dask scheduler.
    local_cluster : int, optional
        Number of workers of a Dask cluster started on loopback.
    progress : bool, optional
        Show progress bars of the survey and of the optimisation's evaluations (on
        stderr; None: when stderr is a terminal).

    Returns
    -------
    Optimum
        The best feasible design met (never worse than the survey's best point).

    Raises
    ------
    hcde.errors.ConfigError
        For an invalid problem or survey options.
    hcde.errors.NoEquilibrium
        If no survey point satisfies the constraints.
    hcde.errors.DataError
        If the results cannot be written to ``out``.
    """

    problem = problem or problem_from_survey(survey)
    augmented = survey.with_metrics((*survey.metrics, problem.metric()))
    result = run_survey(augmented, out, workers=workers, scheduler=scheduler,
                        local_cluster=local_cluster, progress=progress)
    if not result.complete:  # pragma: no cover - run_survey completes without max_points
        raise NoEquilibrium("the survey did not complete")
    points = augmented.points()
    survey_candidates = [Candidate.from_outputs(points[i], values, status)
                         for i, (values, status) in sorted(result.records.items())]
    feasible = sorted((c for c in survey_candidates if c.feasible), key=lambda c: -c.objective)
    constrained = problem.at_stroke and problem.method != "nelder-mead"
    if not feasible and not constrained:
        raise NoEquilibrium(
            f"no survey point satisfies the constraints ({len(survey_candidates)} points): widen "
            "the ranges, lower the voltage or relax fold_margin / breakdown_field"
        )
    params = [p for p in survey.parameters if p.name in problem.parameters]
    # at most maxiter evaluations per start and per level of the Pareto front
    total = problem.maxiter * (len(_starting_points(feasible, params, problem.starts))
                               if feasible else problem.starts) \
        + (problem.maxiter * problem.pareto if problem.at_stroke else 0)
    with progress_bar(total, "optimize", disable=None if progress is None else not progress) \
            as bar:
        optimum = _search(survey, problem, params, feasible, survey_candidates,
                          on_evaluation=bar.update)
    optimum.files.update(result.files)
    if out is not None:
        try:
            optimum.files.update(save_optimum(optimum, out))
        except OSError as exc:
            raise DataError(f"{exc.filename or out}: cannot write the optimum: "
                            f"{exc.strerror or type(exc).__name__}") from exc
    return optimum


def _starting_points(feasible, params, starts):
    """The best feasible points, skipping duplicates in the varied parameters."""
    chosen, seen = [], set()
    for cand in feasible:
        key = tuple(repr(cand.values[p.name]) for p in params)
        if key in seen:
            continue
        seen.add(key)
        chosen.append(cand)
        if len(chosen) == starts:
            break
    return chosen


def _step(p, survey) -> float:
    """Initial simplex size in the unit box: one grid spacing (or sample spacing)."""
    if survey.is_grid and len(p.values) > 1:
        return 1.0 / (len(p.values) - 1)
    n = survey.sampling.samples or 2
    return min(0.5, n ** (-1.0 / max(1, len(survey.parameters))))


def _search(survey, problem, params, feasible, survey_candidates, *,
            on_evaluation=None) -> Optimum:

    def scorer_of(fixed):
        scorer = Scorer(survey, problem, params, fixed, budget=problem.maxiter)
        scorer.on_evaluation = on_evaluation
        return scorer

    best_survey = feasible[0] if feasible else None
    if feasible:
        starts = _starting_points(feasible, params, problem.starts)
    else:  # a constrained method may start outside: from the least infeasible points
        pool = sorted((c for c in survey_candidates
                       if c.status == "ok" and math.isfinite(c.violation)),
                      key=lambda c: c.violation)
        if not pool:
            raise NoEquilibrium(f"no survey point has a rest state and a holding force "
                                f"({len(survey_candidates)} points): widen the ranges")
        starts = _starting_points(pool, params, problem.starts)
    scale = abs(best_survey.objective) if best_survey is not None else abs(starts[0].objective)
    runs, met = [], []
    for start in starts:
        fixed = {k: v for k, v in start.values.items() if k not in problem.parameters}
        scorer = scorer_of(fixed)
        scorer.scale = scale or 1.0
        message = _run(scorer, scorer.unit(start.values), problem, survey, feasible)
        found = [c for c in scorer.candidates if c.feasible]
        top = max(found, key=lambda c: c.objective) if found else None
        runs.append({
            "start": start.values, "start_objective": start.objective,
            "objective": top.objective if top else math.nan,
            "evaluations": len(scorer.candidates), "message": message,
        })
        met += scorer.candidates
    evaluations = len(met)
    pool = [c for c in (*survey_candidates, *met) if c.feasible]
    if not pool:
        raise NoEquilibrium(f"no design met satisfies the constraints ({len(survey_candidates)} "
                            f"survey points, {evaluations} evaluations): widen the ranges or "
                            "relax max_voltage / breakdown_field / fold_margin")
    best = max(pool, key=lambda c: c.objective)
    front = []
    if problem.at_stroke:
        keys = tuple(k for k in problem_keys(problem) if k != "supply")
        front = pareto_front((*survey_candidates, *met), keys, keep=best)
        if problem.pareto:
            top_v = problem.max_voltage or (front[-1].voltage if front else math.nan)
            fixed = {k: v for k, v in best.values.items() if k not in problem.parameters}
            extra = refine_front(lambda: scorer_of(fixed), front, problem.pareto, top_v)
            evaluations += len(extra)
            front = pareto_front((*survey_candidates, *met, *extra), keys, keep=best)
    design = survey.design_at(best.values)
    return Optimum(problem, best, best_survey, design, evaluations, runs,
                   details=_details(design, problem, survey.steps), front=front,
                   units={p.name: p.units for p in survey.parameters})


def _run(scorer, u0, problem, survey, feasible) -> str:
    """One run of the problem's method from u0; its message."""
    # lazy: scipy's submodules cost at import, and only this path needs them
    from scipy.optimize import minimize

    if problem.method in ("slsqp", "trust-constr") and problem.at_stroke:
        return constrained_run(scorer, u0, problem.method, maxiter=problem.maxiter)
    population = [scorer.unit(c.values) for c in feasible[: max(5, problem.starts)]] or [u0]
    if problem.method == "differential-evolution" and problem.at_stroke:
        return evolution_run(scorer, population, problem.maxiter)
    if problem.method == "differential-evolution":
        return _penalty_evolution(scorer, population, problem)
    # nelder-mead on the penalty score (and the constrained methods' fallback without a
    # stroke, whose single violation has no constraint values to follow)
    simplex = [u0]
    for j, p in enumerate(scorer.params):
        h = _step(p, survey)
        vertex = u0.copy()
        vertex[j] = u0[j] + h if u0[j] + h <= 1.0 else u0[j] - h
        simplex.append(vertex)
    try:
        res = minimize(scorer, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(u0),
                       options={"maxfev": problem.maxiter, "xatol": problem.xatol,
                                "fatol": 1e-9, "initial_simplex": np.array(simplex)})
    except BudgetSpent:
        return "the evaluations allowed to this run are spent"
    return str(res.message)


def _penalty_evolution(scorer, population, problem) -> str:
    # lazy: scipy's submodules cost at import, and only this path needs it
    from scipy.optimize import differential_evolution

    n = len(scorer.params)
    rng = np.random.default_rng(0)
    population = list(population)
    while len(population) < max(5, 2 * n + 1):
        population.append(rng.random(n))
    kwargs = {"rng" if "rng" in inspect.signature(differential_evolution).parameters
              else "seed": 0}
    generations = max(1, problem.maxiter // len(population) - 1)
    try:
        res = differential_evolution(scorer, [(0.0, 1.0)] * n, init=np.array(population),
                                     maxiter=generations, polish=False, tol=1e-8,
                                     x0=population[0], **kwargs)
    except BudgetSpent:
        return "the evaluations allowed to this run are spent"
    return str(res.message)


def _details(design, problem, steps) -> dict:
    """Free stroke, maximum voltage, blocking force and peak field of the best design (SI);
    at a stroke: the voltage that reaches it, the peak field there, the holding force,
    the maximum voltage and whether a membrane overhangs its ring."""
    if problem.at_stroke:
        d = problem.stroke
        metrics = (
            MetricSpec("voltage_at_stroke", "voltage_at_stroke", stroke=d),
            MetricSpec("max_voltage", "max_voltage"),
            MetricSpec("holding_force", "blocking_force", stroke=d),
            MetricSpec("peak_true_field", "peak_true_field", stroke=d),
            MetricSpec("overhang", "overhang", stroke=d),
        )
        values, status = evaluate_design(design, metrics, steps=steps)
        values.pop("voltage_at_stroke_largest_stroke", None)
        return {**{k: (float(x) if math.isfinite(x) else None) for k, x in values.items()},
                "status": status}
    v = problem.voltage
    metrics = (
        MetricSpec("free_stroke", "free_stroke", voltage=v),
        MetricSpec("max_voltage", "max_voltage"),
        MetricSpec("blocking_force", "blocking_force", voltage=v),
        MetricSpec("peak_true_field", "peak_true_field", voltage=v),
    )
    values, status = evaluate_design(design, metrics, steps=steps)
    return {**{k: (float(x) if math.isfinite(x) else None) for k, x in values.items()},
            "status": status}


#: the columns of ``pareto.csv`` beside the parameters: (key of a front row, SI unit)
PARETO_COLUMNS = (("voltage_at_stroke", "V"), ("holding_force", "N"), ("peak_true_field", "V/m"))


def save_pareto(optimum: Optimum, path) -> None:
    """Write the Pareto front as CSV: the parameters and :data:`PARETO_COLUMNS`, with
    ``name [unit]`` headers, by rising voltage."""
    # lazy: the csv module only for this file
    import csv

    names = [n for n in optimum.units]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow([f"{n} [{optimum.units[n]}]" if optimum.units[n] not in ("", "1")
                         else n for n in names] + [f"{k} [{u}]" for k, u in PARETO_COLUMNS])
        for row in optimum.front_table():
            writer.writerow([row.get(n, "") for n in names]
                            + [f"{row[k]:.15g}" for k, _ in PARETO_COLUMNS])


def save_optimum(optimum: Optimum, out) -> dict:
    """Write ``OUT/optimum.json``, ``OUT/optimum.toml`` and, at a stroke,
    ``OUT/pareto.csv``; their paths."""

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"optimum_json": out / "optimum.json", "optimum_toml": out / "optimum.toml"}
    if optimum.problem.at_stroke:
        paths["pareto_csv"] = out / "pareto.csv"
        save_pareto(optimum, paths["pareto_csv"])
    data = optimum.to_dict()
    data["files"].update({k: str(v) for k, v in paths.items()})
    paths["optimum_json"].write_text(json.dumps(_clean(data), indent=2) + "\n", encoding="utf-8")
    try:
        text = round_numbers(dump_design(replace(optimum.design,
                                                 name=f"{optimum.design.name}-optimum")))
    except ConfigError:
        text = "# this design cannot be written as a design file:\n# " + \
            design_identity(optimum.design)
    paths["optimum_toml"].write_text(text, encoding="utf-8")
    return paths


#: a value of a design file's line: ``key = 1.5`` or ``key = "0.6999999999999938 mm"``
_VALUE = re.compile(r'^(\s*[A-Za-z_][\w.]*\s*=\s*"?)([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)',
                    re.MULTILINE)


def round_numbers(text: str, digits: int = 12) -> str:
    """A design file's text with each value rounded to ``digits`` significant digits, so
    that an optimum reads ``apex_height = "0.7 mm"``, not ``"0.6999999999999938 mm"``
    (the optimiser's last digits are noise; 12 digits read back within 1e-11 relative).

    Parameters
    ----------
    text : str
        The text of a design file (:func:`hcde.io.config.dump_design`).
    digits : int, default 12
        Significant digits kept.

    Returns
    -------
    str
        The text, each number at the start of a value rounded (names and comments kept).
    """
    def rounded(match):
        number = match.group(2)
        if re.fullmatch(r"[-+]?\d+", number):  # an integer (a count): as written
            return match.group(0)
        return match.group(1) + f"{float(number):.{digits}g}"

    return _VALUE.sub(rounded, text)


def _clean(value):
    if isinstance(value, Mapping):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.floating):
        return _clean(float(value))
    return value
