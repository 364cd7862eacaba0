"""``hcde survey SURVEY.toml --out DIR``: run or resume a design survey.

Writes ``DIR/survey.nc`` (xarray/netCDF: one variable per metric, in SI, over
one dimension per parameter, and ``status``), ``DIR/survey.csv`` (flat table)
and ``DIR/checkpoint.jsonl`` (the finished points; the same command on the
same DIR resumes an interrupted survey). Engines: local processes (default,
``--workers N``; 1 runs in this process), a Dask scheduler (``--scheduler
ADDRESS``) or a Dask cluster of N workers started on loopback
(``--local-cluster N``); Dask is the extra ``pip install ".[cluster]"``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hcde.cli import COMMANDS, common
from hcde.cli.common import note_inherited, print_json
from hcde.errors import ConfigError
from hcde.plotting.surveys import save_figures
from hcde.surveys.run import check_worker_count, run_survey, terminate_on_sigterm
from hcde.surveys.spec import load_survey

EPILOG = """\
a survey file (see hcde.surveys.spec and hcde.surveys.metrics for every key):

  design = "design.toml"        # base design, relative to the survey file (default: Table 1)
  [parameters]                  # design-file keys; top./bottom. for one membrane
  prestretch = { from = 3.0, to = 5.0, points = 5 }
  apex_height = { from = "1 mm", to = "2 mm", points = 4 }
  bottom.prestretch = { values = [3.5, 4.0] }
  [sampling]                    # optional: method = "grid" | "latin-hypercube" | "random"
  method = "grid"               # (samplers: samples = N, seed = S)
  [metrics]                     # free_stroke, voltage_at_stroke, max_voltage, blocking_force,
  free_stroke = { voltage = "3 kV" }        # work, rest_pressure, overhang, peak_true_field,
  max_voltage = {}                          # field_margin, min_tension, max_stretch,
  blocking_force = { voltage = "3 kV" }     # min_stiffness; or { stroke = "0.5 mm" }
  voltage_at_stroke = { stroke = "0.48 mm" }          # the voltage that reaches the stroke
  field_at_stroke = { kind = "peak_true_field", stroke = "0.48 mm" }  # a state metric there

A point is ok, infeasible (the design cannot do what a metric asks: no rest state holds its
fluid, the branch does not reach the stroke, a voltage above its maximum; its status says
why) or failed (the computation did not succeed); the summary counts the three apart.
"""


def add_engine_options(parser) -> None:
    """--workers, --scheduler, --local-cluster, --chunk-size, --out (shared with optimize)."""
    parser.add_argument("survey", metavar="SURVEY.toml", help="survey file (TOML with units)")
    parser.add_argument("--out", required=True, type=common.out_path, metavar="DIR",
                        help="directory of the results and the checkpoint (resumed if present)")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run on this Dask scheduler (e.g. tcp://10.0.0.5:8786)")
    engine.add_argument("--local-cluster", metavar="N", type=common.limited("workers"), default=None,
                        help="start a Dask cluster of N single-threaded workers on loopback")
    parser.add_argument("--workers", metavar="N", type=common.limited("workers"), default=None,
                        help="local worker processes (default: the usable cores; 1: in this "
                             "process); ignored with a Dask engine")
    parser.add_argument("--chunk-size", metavar="N", type=common.limited("chunk_size"), default=None,
                        help="points per task and per checkpoint write (default: automatic)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def load_survey_arg(args):
    if not Path(args.survey).exists():
        raise ConfigError(f"survey file {args.survey!r} not found")
    survey = load_survey(args.survey)
    note_inherited(survey.design, f"the base design of {args.survey}")
    return survey


def engine_kwargs(args) -> dict:
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.local_cluster is not None and args.local_cluster < 1:
        raise ConfigError(f"--local-cluster must be >= 1, got {args.local_cluster}")

    for option, count in (("--workers", args.workers), ("--local-cluster", args.local_cluster)):
        if count is not None:
            check_worker_count(count, option)
    if args.chunk_size is not None and args.chunk_size < 1:
        raise ConfigError(f"--chunk-size must be >= 1, got {args.chunk_size}")
    return {"workers": args.workers, "scheduler": args.scheduler,
            "local_cluster": args.local_cluster,
            "progress": False if args.no_progress else None}


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "survey", help=COMMANDS["survey"],
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_engine_options(parser)
    parser.add_argument("--plot", action="store_true",
                        help="also draw a map (or line plot) of every metric to DIR/*.png")
    parser.set_defaults(func=run)


def run(args) -> int:
    survey = load_survey_arg(args)
    kwargs = engine_kwargs(args)
    with terminate_on_sigterm():  # SIGTERM: workers stopped, the checkpoint kept
        result = run_survey(survey, args.out, chunk_size=args.chunk_size, **kwargs)
    summary = result.summary()
    if args.plot and result.dataset is not None:

        figures = save_figures(result.dataset, args.out)
        summary["files"].update({f"plot_{k}": str(v) for k, v in figures.items()})
    if args.json:
        print_json(summary)
        return 0
    rate = summary["designs_per_second"]
    print(f"survey {survey.name}: {summary['points']} points, {summary['ok']} ok, "
          f"{summary['infeasible']} infeasible, {summary['failed']} failed "
          f"({summary['computed']} computed, {summary['resumed']} "
          f"resumed) on {summary['engine']} x {summary['workers']} in {summary['elapsed']:.1f} s"
          + (f" ({rate:.1f} designs/s)" if rate == rate else ""))
    for key, path in summary["files"].items():
        print(f"  {key}: {path}")
    return 0
