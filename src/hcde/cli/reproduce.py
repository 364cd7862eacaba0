"""``hcde reproduce``: every figure of the paper's Sec. 6 on the Table 1 actuator."""

from __future__ import annotations

import sys
from dataclasses import replace

from hcde.cli import COMMANDS, common
from hcde.design import table1_design
from hcde.errors import ConfigError
from hcde.io.data import output_directory
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting.figures import DEFAULT_POINTS, reproduce, total_steps


def register(sub) -> None:
    p = sub.add_parser(
        "reproduce", help=COMMANDS["reproduce"],
        description="Reproduce Figs. 5a-c, 6a-f and 7a-b of Wang, Cai, Carpi & Suo (2012) on "
                    "the Table 1 actuator: one PNG and one CSV (SI and normalised columns) "
                    "per panel, with summary.txt and summary.json.")
    common.add_design_argument(p)
    p.add_argument("--force-shear-modulus", default=None,
                   help="shear modulus the blocking-force panel uses (e.g. '15 kPa'); default "
                        "the paper's 15 kPa for Table 1, the design's own otherwise")
    p.add_argument("--out", default="hcde-figures", type=common.out_path, metavar="DIR",
                   help="output directory (created if needed; default: hcde-figures)")
    p.add_argument("--points", type=common.limited("points"), default=None,
                   help="states per path (default 100)")
    common.add_common_options(p, normalized=False)
    p.set_defaults(func=run)


def run(args) -> int:
    points = DEFAULT_POINTS if args.points is None else args.points
    if points < 2:
        raise ConfigError(f"--points must be at least 2, got {points}")
    steps = args.steps or DEFAULT_STEPS

    output_directory(args.out)  # a file in the way, or no permission: say so before the work
    design = force_design = None
    if args.design is not None:
        design = common.load_design_arg(args)
    if args.force_shear_modulus is not None:

        mu = common.quantity(args.force_shear_modulus, "pressure", "--force-shear-modulus")
        base = design if design is not None else table1_design()
        force_design = replace(base, top=replace(base.top, shear_modulus=mu),
                               bottom=replace(base.bottom, shear_modulus=mu))
    bar = common.progress_bar(total_steps(points), "hcde reproduce")
    try:
        summary = reproduce(args.out, progress=bar, points=points, steps=steps, design=design,
                            force_design=force_design)
    finally:
        bar.close()
    if args.json:
        common.print_json(summary)
    else:
        mv, dv = summary["max_voltage"], summary["displacement_at_max_voltage"]
        print(f"wrote {len(summary['files'])} files to {summary['out_dir']}", file=sys.stdout)
        print(f"maximum voltage {mv / 1e3:.4f} kV ({summary['max_voltage_normalized']:.5f} "
              f"normalised) at {dv * 1e3:.4f} mm "
              f"({summary['displacement_at_max_voltage_normalized']:.5f} A); "
              f"total {summary['timings']['total']:.1f} s")
    # every file is closed and the drawing process has ended (figures.reproduce)
    common.allow_quick_exit()
    return 0
