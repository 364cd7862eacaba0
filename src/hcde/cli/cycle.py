"""``hcde cycle``: a quasi-static voltage cycle 0 -> V -> 0, with its jumps at folds."""

from __future__ import annotations

from hcde.analysis import reports
from hcde.analysis.bifurcation import hysteresis_cycle, stable_rest_states
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import output_directory
from hcde.plotting.stability import plot_cycle, save


def register(sub) -> None:
    p = sub.add_parser(
        "cycle", help=COMMANDS["cycle"],
        description="Ramp the voltage up to --to and back to zero quasi-statically: the "
                    "actuator follows its branch until the branch ends at a fold, then jumps "
                    "(same voltage, same fluid) to the stable state the fluid flows to. "
                    "Writes DIR/cycle.png and DIR/cycle.csv.")
    common.add_design_argument(p)
    p.add_argument("--to", required=True, help="largest voltage of the cycle (e.g. '3.2 kV')")
    p.add_argument("--points", type=common.limited("points"), default=50,
                   help="voltage levels each way (default 50)")
    p.add_argument("--start", choices=("up", "down"), default="up",
                   help="rest state of a bistable actuator: higher or lower top apex")
    p.add_argument("--out", default=".", type=common.out_path, metavar="DIR",
                   help="directory for cycle.png and cycle.csv (default: .)")
    common.add_common_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    if args.points < 2:
        raise ConfigError(f"--points must be >= 2, got {args.points}")
    act = common.make_actuator(args)
    to = common.quantity(args.to, "voltage", "--to", normalized=args.normalized)
    stable = stable_rest_states(act)
    if not stable:
        raise ConfigError("the design has no stable rest state")
    start = stable[0] if args.start == "up" else stable[-1]
    cycle = hysteresis_cycle(act, to, points=args.points, start=start,
                             normalized=args.normalized)
    reports.check_states([cycle.start, cycle.end], "cycle")

    folder = output_directory(args.out)
    csv, png = folder / "cycle.csv", folder / "cycle.png"
    cycle.to_csv(csv)
    save(plot_cycle(cycle).figure, png)
    jumps = []
    for j in cycle.jumps:
        f = j.fold.state
        jumps.append({
            "phase": j.phase, "kind": j.fold.kind,
            "voltage": j.fold.si, "voltage_normalized": j.fold.value,
            "top_apex_height_before": f.si("top_apex_height"),
            "top_apex_height_before_normalized": f.normalized("top_apex_height"),
            "top_apex_height_after": None if j.after is None else j.after.si("top_apex_height"),
            "top_apex_height_after_normalized": (None if j.after is None
                                                 else j.after.normalized("top_apex_height")),
        })
    out = {
        "design": act.design.name, "status": cycle.status, "message": cycle.message,
        "returned": cycle.returned, "jumps": jumps, "states": len(cycle.states),
        "start": cycle.start.to_dict(), "end": cycle.end.to_dict(),
        "files": {"csv": str(csv), "png": str(png)},
    }
    if args.json:
        common.print_json(out)
        return 0
    print(f"design: {act.design.name}  cycle to {to:.6g} {'' if args.normalized else 'V'}")
    for j in jumps:
        print(f"  jump ({j['phase']}) at {j['kind'].replace('_', ' ')} {j['voltage']:.6g} V: "
              f"top apex {j['top_apex_height_before'] * 1e3:.4g} mm -> "
              + ("failure" if j["top_apex_height_after"] is None
                 else f"{j['top_apex_height_after'] * 1e3:.4g} mm"))
    if not jumps:
        print("  no jump: the cycle stays on one branch")
    print(f"  {'returns to its starting state' if cycle.returned else 'ends in another state'}"
          f" ({cycle.status}{': ' + cycle.message if cycle.message else ''})")
    print(f"  wrote {csv} and {png}")
    return 0
