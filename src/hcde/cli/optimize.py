"""``hcde optimize SURVEY.toml --out DIR``: the best design under constraints.

Runs (or resumes) the survey of SURVEY.toml with an extra ``objective``
metric into DIR, then improves its best feasible points with scipy.optimize over the
survey's continuous parameters, inside the survey's ranges (--method: bounded
Nelder-Mead on a penalty, differential evolution, or, at a stroke, SLSQP, the default
there, or trust-constr on the constraints themselves). The problem comes from the
``[optimize]`` table of the survey file; the options below override it:

  --objective free_stroke|blocking_force|work   at the operating voltage (work = stroke x
                                                force / 2; force with the punch at the
                                                free-stroke position, voltage off)
  --objective holding_force --stroke "0.48 mm"  the force of the punch held at the stroke,
                                                voltage off, where the design reaches the
                                                stroke; the limits below apply at the
                                                voltage that reaches it
  --voltage "2.5 kV"        operating voltage (default: --max-voltage; none with --stroke)
  --max-voltage "4 kV"      voltage limit of the supply
  --breakdown-field "3e8 V/m"  the peak true field must stay below it
  --fold-margin 0.05        the snap-through voltage must exceed (1 + margin) x voltage
  --allow-unstable          do not require stable free and blocked states
  --allow-overhang          allow a membrane to reach outside its ring (default: refused)
  --pareto N                at a stroke, refine the front of holding force against the
                            voltage needed at N supply levels (default 0: the designs met)

Writes DIR/optimum.toml (the best design, a design file), DIR/optimum.json
(the problem, the best and the starting survey point, the runs; at a stroke also the
voltage at the stroke, the peak field, every constraint's value and which are active),
at a stroke DIR/pareto.csv and DIR/pareto.png (the front of holding force against the
voltage needed), and the survey files (DIR/survey.nc, DIR/survey.csv,
DIR/checkpoint.jsonl). Use an --out other than that of ``hcde survey``: the extra metric
makes it another survey.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hcde.cli import COMMANDS, common
from hcde.cli.common import TEXT_UNITS, print_json, shown
from hcde.cli.survey import add_engine_options, engine_kwargs, load_survey_arg
from hcde.errors import ConfigError
from hcde.io.config import KEY_KINDS
from hcde.plotting.surveys import plot_pareto
from hcde.surveys.metrics import OBJECTIVES
from hcde.surveys.optimize import optimize, problem_from_survey
from hcde.surveys.problem import METHODS
from hcde.surveys.run import terminate_on_sigterm
from hcde.units import format_quantity


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "optimize", help=COMMANDS["optimize"],
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_engine_options(parser)
    parser.add_argument("--objective", choices=tuple(OBJECTIVES), default=None,
                        help="what to maximise (default: [optimize], or holding_force with a "
                             "stroke, else free_stroke)")
    parser.add_argument("--stroke", default=None, metavar="D",
                        help='the free stroke the design must reach, e.g. "0.48 mm"')
    parser.add_argument("--voltage", default=None, metavar="V",
                        help='operating voltage with a unit, e.g. "2.5 kV"')
    parser.add_argument("--max-voltage", default=None, metavar="V",
                        help='voltage limit of the supply, e.g. "4 kV"')
    parser.add_argument("--breakdown-field", default=None, metavar="E",
                        help='breakdown field, e.g. "3e8 V/m"')
    parser.add_argument("--fold-margin", type=common.limited("fold_margin"), default=None,
                        metavar="X",
                        help="required margin of the snap-through voltage (default 0.05)")
    parser.add_argument("--allow-unstable", action="store_true",
                        help="do not require stable states")
    parser.add_argument("--allow-overhang", action="store_true",
                        help="allow a membrane to reach outside its ring")
    parser.add_argument("--pareto", type=common.limited("pareto"), default=None, metavar="N",
                        help="at a stroke: supply levels of a refined Pareto front (default 0)")
    parser.add_argument("--parameters", default=None, metavar="A,B",
                        help="comma-separated parameters to vary (default: all continuous)")
    parser.add_argument("--starts", type=common.limited("starts"), default=None,
                        help="best survey points to start from (default 3)")
    parser.add_argument("--maxiter", type=common.limited("maxiter"), default=None,
                        help="evaluations per start (default 200)")
    parser.add_argument("--method", choices=METHODS, default=None,
                        help="optimiser (default: slsqp with a stroke, else nelder-mead)")
    parser.set_defaults(func=run)


#: the options given as quantities: option -> its kind
_QUANTITIES = {"stroke": "length", "voltage": "voltage", "max_voltage": "voltage",
               "breakdown_field": "field"}


def quantities_of(args) -> dict:
    """The options with units as SI floats (None where not given), each refused naming
    its option (``--max-voltage: ...``) rather than the file's ``[optimize]`` key."""
    out = {}
    for key, kind in _QUANTITIES.items():
        text = getattr(args, key)
        name = "--" + key.replace("_", "-")
        value = None if text is None else common.quantity(text, kind, name)
        if value is not None and not value > 0:
            raise ConfigError(f"{name}: must be > 0, got {text!r}")
        out[key] = value
    return out


def run(args) -> int:
    given = quantities_of(args)  # before the survey file is read or any work
    survey = load_survey_arg(args)
    problem = problem_from_survey(
        survey, objective=args.objective, voltage=given["voltage"],
        max_voltage=given["max_voltage"], breakdown_field=given["breakdown_field"],
        fold_margin=args.fold_margin,
        stable=False if args.allow_unstable else None, parameters=args.parameters,
        starts=args.starts, maxiter=args.maxiter, method=args.method, stroke=given["stroke"],
        overhang=True if args.allow_overhang else None, pareto=args.pareto,
    )
    kwargs = engine_kwargs(args)
    with terminate_on_sigterm():  # SIGTERM: workers stopped, the checkpoint kept
        optimum = optimize(survey, problem, args.out, **kwargs)
    if problem.at_stroke:
        optimum.files["pareto_png"] = save_pareto_figure(optimum, args.out)
    data = optimum.to_dict()
    if args.json:
        print_json(data)
        return 0
    kind = {"free_stroke": "length", "blocking_force": "force",
            "holding_force": "force"}.get(problem.objective)

    def show(value):
        value = float(f"{value:.6g}")
        return format_quantity(value, kind) if kind else f"{value:g} J"

    where = (f"at the stroke {shown(problem.stroke, 'length')}" if problem.at_stroke
             else f"at {shown(problem.voltage, 'voltage')}")
    sb = optimum.survey_best
    against = ("no feasible survey point" if sb is None else
               f"survey best {show(sb.objective)}, {100 * optimum.improvement:+.1f} %")
    print(f"optimum of {problem.objective} {where}: {show(optimum.best.objective)} "
          f"({against}), {optimum.evaluations} evaluations")
    for name, value in optimum.best.values.items():
        kind = KEY_KINDS.get(name.rsplit(".", 1)[-1], "dimensionless")
        text = shown(value, kind) if kind in TEXT_UNITS else f"{value:.6g}"
        print(f"  {name} = {text}")
    if problem.at_stroke:
        best = data["best"]
        print(f"  voltage at the stroke {shown(best['voltage_at_stroke'], 'voltage')}, peak "
              f"true field {shown(best['peak_true_field'], 'field', 4)}; active constraints: "
              f"{', '.join(best['active_constraints']) or 'none'}")
    for key, path in data["files"].items():
        print(f"  {key}: {path}")
    return 0


#: the units a parameter's value is printed in: kind -> (the least value of each unit, unit,
#: its size in SI), the first that fits
_PRINTED = {"length": ((1e-4, "mm", 1e-3), (0.0, "um", 1e-6)),
            "area": ((0.0, "mm^2", 1e-6),), "volume": ((0.0, "mm^3", 1e-9),),
            "pressure": ((1e3, "kPa", 1e3), (0.0, "Pa", 1.0)),
            "voltage": ((0.0, "kV", 1e3),), "force": ((0.0, "mN", 1e-3),),
            "field": ((0.0, "MV/m", 1e6),), "density": ((0.0, "kg/m^3", 1.0),),
            "time": ((0.0, "s", 1.0),)}


def shown_value(value, kind: str) -> str:
    """A parameter's value for the text result: 4 significant digits in a unit of its
    size (``11.44 um``, ``0.7 mm``, ``25.3 kPa``); a pure number plain, a name as is."""
    if isinstance(value, str) or kind not in _PRINTED and kind != "dimensionless":
        return str(value)
    if kind == "dimensionless":
        return f"{value:.4g}"
    for least, unit, size in _PRINTED[kind]:
        if abs(value) >= least:
            return f"{value / size:.4g} {unit}"
    return f"{value:.4g}"  # pragma: no cover - every table ends at 0


def save_pareto_figure(optimum, out) -> Path:
    """Draw the optimum's Pareto front to ``OUT/pareto.png``; its path."""
    rows = optimum.front_table()
    ax = plot_pareto([r["voltage_at_stroke"] for r in rows], [r["holding_force"] for r in rows],
                     best=(optimum.best.voltage, optimum.best.objective),
                     supply=optimum.problem.max_voltage)
    ax.set_title(f"holding force against voltage at the stroke "
                 f"{optimum.problem.stroke * 1e3:g} mm", fontsize="small")
    path = Path(out) / "pareto.png"
    ax.figure.savefig(path, dpi=110)
    return path
