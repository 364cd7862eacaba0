"""``hcde optimize SURVEY.toml --out DIR``: the best design under constraints.

Runs (or resumes) the survey of SURVEY.toml with an extra ``objective``
metric into DIR, then improves its best feasible points with scipy.optimize
(bounded Nelder-Mead, or differential evolution) over the survey's continuous
parameters, inside the survey's ranges. The problem comes from the
``[optimize]`` table of the survey file; the options below override it:

  --objective free_stroke|blocking_force|work   at the operating voltage (work = stroke x
                                                force / 2; force with the punch at the
                                                free-stroke position, voltage off)
  --voltage "2.5 kV"        operating voltage (default: --max-voltage)
  --max-voltage "4 kV"      voltage limit of the supply
  --breakdown-field "3e8 V/m"  the peak true field must stay below it
  --fold-margin 0.05        the snap-through voltage must exceed (1 + margin) x voltage
  --allow-unstable          do not require stable free and blocked states

Writes DIR/optimum.toml (the best design, a design file), DIR/optimum.json
(the problem, the best and the starting survey point, the runs) and the
survey files (DIR/survey.nc, DIR/survey.csv, DIR/checkpoint.jsonl). Use an
--out other than that of ``hcde survey``: the extra metric makes it another
survey.
"""

from __future__ import annotations

import argparse

from hcde.cli import COMMANDS
from hcde.cli.common import TEXT_UNITS, print_json, shown
from hcde.cli.survey import add_engine_options, engine_kwargs, load_survey_arg
from hcde.io.config import KEY_KINDS
from hcde.surveys.optimize import optimize, problem_from_survey
from hcde.surveys.run import terminate_on_sigterm
from hcde.units import format_quantity


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "optimize", help=COMMANDS["optimize"],
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_engine_options(parser)
    parser.add_argument("--objective", choices=("free_stroke", "blocking_force", "work"),
                        default=None, help="what to maximise (default: [optimize] or free_stroke)")
    parser.add_argument("--voltage", default=None, metavar="V",
                        help='operating voltage with a unit, e.g. "2.5 kV"')
    parser.add_argument("--max-voltage", default=None, metavar="V",
                        help='voltage limit of the supply, e.g. "4 kV"')
    parser.add_argument("--breakdown-field", default=None, metavar="E",
                        help='breakdown field, e.g. "3e8 V/m"')
    parser.add_argument("--fold-margin", type=float, default=None, metavar="X",
                        help="required margin of the snap-through voltage (default 0.05)")
    parser.add_argument("--allow-unstable", action="store_true",
                        help="do not require stable states")
    parser.add_argument("--parameters", default=None, metavar="A,B",
                        help="comma-separated parameters to vary (default: all continuous)")
    parser.add_argument("--starts", type=int, default=None,
                        help="best survey points to start from (default 3)")
    parser.add_argument("--maxiter", type=int, default=None,
                        help="evaluations per start (default 200)")
    parser.add_argument("--method", choices=("nelder-mead", "differential-evolution"),
                        default=None, help="optimiser (default nelder-mead)")
    parser.set_defaults(func=run)


def run(args) -> int:
    survey = load_survey_arg(args)
    problem = problem_from_survey(
        survey, objective=args.objective, voltage=args.voltage, max_voltage=args.max_voltage,
        breakdown_field=args.breakdown_field, fold_margin=args.fold_margin,
        stable=False if args.allow_unstable else None, parameters=args.parameters,
        starts=args.starts, maxiter=args.maxiter, method=args.method,
    )
    kwargs = engine_kwargs(args)
    with terminate_on_sigterm():  # SIGTERM: workers stopped, the checkpoint kept
        optimum = optimize(survey, problem, args.out, **kwargs)
    data = optimum.to_dict()
    if args.json:
        print_json(data)
        return 0
    kind = {"free_stroke": "length", "blocking_force": "force"}.get(problem.objective)

    def show(value):
        value = float(f"{value:.6g}")
        return format_quantity(value, kind) if kind else f"{value:g} J"

    print(f"optimum of {problem.objective} at {shown(problem.voltage, 'voltage')}: "
          f"{show(optimum.best.objective)} (survey best {show(optimum.survey_best.objective)}, "
          f"{100 * optimum.improvement:+.1f} %), {optimum.evaluations} evaluations")
    for name, value in optimum.best.values.items():
        kind = KEY_KINDS.get(name.rsplit(".", 1)[-1], "dimensionless")
        text = shown(value, kind) if kind in TEXT_UNITS else f"{value:.6g}"
        print(f"  {name} = {text}")
    for key, path in data["files"].items():
        print(f"  {key}: {path}")
    return 0
