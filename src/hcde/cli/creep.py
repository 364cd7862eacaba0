"""``hcde creep``: the stroke of a viscoelastic actuator under a held step voltage."""

from __future__ import annotations

import numpy as np

from hcde import limits
from hcde.cli import COMMANDS, common, progress
from hcde.cli.timecommon import finish
from hcde.plotting.time import plot_creep
from hcde.time import reports


def register(sub) -> None:
    p = sub.add_parser(
        "creep", help=COMMANDS["creep"],
        description="Apply a step voltage at t = 0 to an actuator whose membranes carry "
                    "viscous branches ([[membrane.branches]] or a VHB parameter set) and hold "
                    "it: the stroke creeps from the glassy state to the relaxed one, or snaps "
                    "through after a time t*. With --out DIR writes DIR/creep.csv and "
                    "DIR/creep.png.")
    common.add_design_argument(p)
    p.add_argument("--voltage", required=True, help="the held voltage (e.g. '3 kV')")
    when = p.add_mutually_exclusive_group(required=True)
    when.add_argument("--times", nargs="+", default=None, metavar="T",
                      help="output times, increasing, > 0 (e.g. '1 ms' '1 s' '1 h')")
    when.add_argument("--duration", default=None,
                      help="last output time; the outputs are log-spaced over six decades up "
                           "to it")
    p.add_argument("--points", type=common.limited("time_points"), default=50,
                   help="output times with --duration (default 50)")
    p.add_argument("--rtol", type=common.limited("rtol"), default=1e-5,
                   help="local tolerance of the time stepper (default 1e-5, which holds the "
                        "time course to ~2e-4; the error goes as rtol^(2/3))")
    p.add_argument("--method", choices=("bdf2", "be"), default="bdf2",
                   help="time integration: bdf2 (second order, default) or be (backward "
                        "Euler: first order, no overshoot: a monotone creep stays monotone to the "
                        "equilibrium solves' tolerance, ~1e-9 of its span)")
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field for the failure margins of the limit states")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for creep.csv and creep.png")
    common.add_common_options(p, normalized=False)
    common.add_progress_option(p)
    p.set_defaults(func=run)


def output_times(args) -> np.ndarray:
    """The output times [s] of --times, or of --duration and --points."""
    if args.times is not None:
        return limits.check_times([common.quantity(x, "time", "--times") for x in args.times],
                                  "--times")
    T = limits.check("duration", common.quantity(args.duration, "time", "--duration"),
                     "--duration")
    return np.geomspace(T * 1e-6, T, args.points) if args.points > 1 else np.array([T])


def creep_report(args, design=None) -> tuple[dict, object]:
    """(the JSON-ready answer of ``hcde creep --json``, the CreepResult) for the parsed
    options (:func:`hcde.time.reports.creep_report`)."""
    times = output_times(args)
    voltage = common.quantity(args.voltage, "voltage", "--voltage")
    design = common.load_design_arg(args) if design is None else design
    bf = (None if args.breakdown_field is None
          else common.quantity(args.breakdown_field, "field", "--breakdown-field"))
    return reports.creep_report(design, voltage, times, rtol=args.rtol, method=args.method,
                                breakdown_field=bf, steps=args.steps)


def run(args) -> int:
    design = common.load_design_arg(args)
    with progress.time_steps("creep"):
        out, result = creep_report(args, design)
    voltage = out["voltage"]
    return finish(args, out, result, "creep", plot_creep,
                  f"design: {out['design']}  step voltage {common.shown(voltage, 'voltage')} held "
                  "from t = 0",
                  lambda st: f"apical displacement {st.apical_displacement * 1e3:.6g} mm",
                  [("displacement [mm]", 18, [d * 1e3 for d in result.apical_displacement],
                    ".8g"),
                   ("pressure [Pa]", 14, result.pressure, ".6g")], design=design)
