"""``hcde snap-map``: the delayed snap-through time t* over the step voltage."""

from __future__ import annotations

import math

import numpy as np

from hcde.cli import COMMANDS, common
from hcde.cli.drive import csv_text
from hcde.errors import ConfigError
from hcde.io.data import output_directory, write_output
from hcde.io.timejson import time_json
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting.time import plot_snap_map, save
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import snap_map
from hcde.units import shown


def register(sub) -> None:
    p = sub.add_parser(
        "snap-map", help=COMMANDS["snap_map"],
        description="For step voltages between the relaxed and the glassy maximum voltages "
                    "(or --from/--to), hold each from t = 0 and locate the time t* at which "
                    "it snaps through (bisection of the time step at the fold of the step "
                    "problem, to rtol/100 of t*). Below the relaxed maximum it never snaps "
                    "(null), above the glassy maximum it snaps at once (0). With --out DIR "
                    "writes DIR/snap_map.csv and DIR/snap_map.png.")
    common.add_design_argument(p)
    p.add_argument("--from", dest="start", default=None,
                   help="lowest voltage (default: the relaxed maximum + 2 %% of the span)")
    p.add_argument("--to", default=None,
                   help="highest voltage (default: the glassy maximum - 2 %% of the span)")
    p.add_argument("--points", type=common.limited("voltages"), default=12, help="voltages (default 12)")
    p.add_argument("--duration", default=None,
                   help="how long each step is held (default 1000 x the longest relaxation "
                        "time)")
    p.add_argument("--rtol", type=common.limited("rtol"), default=1e-5, help="local tolerance of the stepper")
    p.add_argument("--method", choices=("bdf2", "be"), default="bdf2")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for snap_map.csv and snap_map.png")
    common.add_common_options(p, normalized=False)
    common.add_progress_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    design = common.load_design_arg(args)
    va = ViscoelasticActuator(design, steps=args.steps or DEFAULT_STEPS)
    if va.n_branches == 0:
        raise ConfigError("snap-map: the design has no viscous branches")
    vr = va.relaxed_max_voltage().state.voltage
    vg = va.glassy_max_voltage().state.voltage
    lo = (vr + 0.02 * (vg - vr) if args.start is None
          else common.quantity(args.start, "voltage", "--from"))
    hi = (vg - 0.02 * (vg - vr) if args.to is None
          else common.quantity(args.to, "voltage", "--to"))
    if not (0 <= lo and (hi > lo or (args.points == 1 and hi >= lo))):
        raise ConfigError(f"--from and --to: need 0 <= from < to, got {shown(lo, 'voltage')} and "
                          f"{shown(hi, 'voltage')}")
    duration = (None if args.duration is None
                else common.quantity(args.duration, "time", "--duration"))
    if duration is not None and not duration > 0:
        raise ConfigError(f"--duration: must be a time > 0 s, got {args.duration!r}")
    voltages = np.linspace(lo, hi, args.points)
    with common.progress_bar(len(voltages), "snap-map") as bar:
        smap = snap_map(va, voltages, duration=duration, rtol=args.rtol, method=args.method,
                        progress=bar)
    out = {
        "design": design.name,
        "voltage": smap.voltage,
        "snap_through_time": [None if not math.isfinite(t) else t for t in smap.snap_time],
        "snap_bracket": [None if not math.isfinite(a) else [a, b]
                         for a, b in zip(smap.bracket_low, smap.bracket_high)],
        "relaxed_max_voltage": vr,
        "glassy_max_voltage": vg,
        "duration": smap.duration,
        "rtol": args.rtol,
        "method": args.method,
    }
    if args.out is not None:

        folder = output_directory(args.out)
        csv, png = folder / "snap_map.csv", folder / "snap_map.png"
        write_output(csv, csv_text(smap.columns()))
        save(plot_snap_map(smap).figure, png)
        out["files"] = {"csv": str(csv), "png": str(png)}
    if args.json:
        common.print_json(time_json(out, design))
        return 0
    print(f"design: {design.name}  maximum voltage: relaxed {common.shown(vr, 'voltage')}, "
          f"glassy {common.shown(vg, 'voltage')}")
    print(f"  {'voltage [kV]':>12s} {'t* [s]':>14s}")
    for v, t in zip(smap.voltage, smap.snap_time):
        print(f"  {v * 1e-3:12.6g} " + (f"{t:14.6g}" if math.isfinite(t)
                                 else f"{'holds over ' + format(smap.duration, 'g') + ' s':>14s}"))
    if "files" in out:
        print(f"  wrote {out['files']['csv']} and {out['files']['png']}")
    return 0
