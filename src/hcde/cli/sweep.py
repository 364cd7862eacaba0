"""``hcde sweep``: a path of states in voltage (through the maximum) or under the punch."""

from __future__ import annotations

import math

from hcde.analysis import reports
from hcde.analysis.paths import punch_path, voltage_path
from hcde.analysis.reports import sweep_report
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import write_output
from hcde.results import CSV_FLOAT_FORMAT


def register(sub) -> None:
    p = sub.add_parser(
        "sweep", help=COMMANDS["sweep"],
        description="Sweep the voltage from 0 (through the maximum voltage by continuation) "
                    "or press the punch, and write every state to CSV.",
        usage="hcde sweep [DESIGN.toml] {voltage,punch} --to X [--points N] --out FILE.csv",
    )
    p.add_argument("what", nargs="+", metavar="[DESIGN.toml] {voltage,punch}",
                   help="optional design file, then the kind of sweep")
    p.add_argument("--to", default=None,
                   help="end of the sweep: a voltage ('3 kV'); for punch a displacement "
                        "('0.5 mm') or a force ('20 mN'). Voltage sweeps without --to, or "
                        "above the maximum voltage, continue through the fold to the end of "
                        "the branch")
    p.add_argument("--points", type=common.limited("points"), default=50,
                   help="number of states (default 50)")
    p.add_argument("--out", default=None, type=common.out_path,
                   help="CSV file to write (default: print a summary)")
    p.add_argument("--voltage", default=None, help="punch sweeps: voltage kept on (default 0)")
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field for the failure report (e.g. '2e8 V/m')")
    p.add_argument("--quantity", choices=("displacement", "force"), default=None,
                   help="punch sweeps with --normalized: what --to is (default displacement)")
    common.add_common_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    *design, kind = args.what
    if len(design) > 1:
        raise ConfigError(f"sweep: expected [DESIGN.toml] {{voltage,punch}}, got {args.what}")
    if kind not in ("voltage", "punch"):
        raise ConfigError(f"sweep: the kind must be 'voltage' or 'punch', got {kind!r}")
    args.design = design[0] if design else None
    act = common.make_actuator(args)
    n = args.normalized
    bar = common.progress_bar(args.points, f"{kind} sweep")

    def progress(i, total):
        bar.n = i
        bar.refresh()

    try:
        if kind == "voltage":
            if args.voltage is not None:
                raise ConfigError("--voltage is for punch sweeps; a voltage sweep ends at --to")
            to = common.quantity(args.to, "voltage", "--to", normalized=n)
            path = voltage_path(act, points=args.points, to=to, normalized=n, progress=progress)
        else:
            if args.to is None:
                raise ConfigError("punch sweep: give --to (a displacement or a force)")
            if n:
                what = args.quantity or "displacement"
            else:
                what = "displacement" if common.kind_of(
                    args.to, ("length", "force"), "--to") == "length" else "force"
            kind_unit = "length" if what == "displacement" else "force"
            to = common.quantity(args.to, kind_unit, "--to", normalized=n)
            v = common.quantity(args.voltage, "voltage", "--voltage", normalized=n) or 0.0
            key = "to_displacement" if what == "displacement" else "to_force"
            path = punch_path(act, voltage=v, points=args.points, normalized=n,
                              progress=progress, **{key: to})
    finally:
        bar.close()
    reports.check_states(path.states, f"{kind} sweep")
    if args.out is not None:
        _write_csv(path, args.out)
    breakdown = None
    if args.breakdown_field is not None:
        breakdown = common.quantity(args.breakdown_field, "field", "--breakdown-field")
    summary = _summary(act, path, kind, args.out, breakdown)
    if args.json:
        common.print_json(summary)
    else:
        print(f"{kind} sweep: {len(path)} states, status {path.status}")
        for f in path.folds:
            print(f"  fold ({f.kind}): voltage {f.state.voltage:.6g} V "
                  f"({f.state.normalized('voltage'):.6g}), displacement "
                  f"{f.state.apical_displacement:.6g} m")
        if path.message:
            print(f"  {path.message}")
        failure = summary.get("first_failure")
        if failure:
            print(f"  first failure: {_failure_text(failure)}")
        if args.out:
            print(f"  wrote {args.out}")
    return 0


def _failure_text(failure: dict) -> str:
    """``snap_through at voltage 3046.76 V, displacement 0.000837 m``: the finite parts
    only (the report's dict holds NaN for what does not apply)."""
    text = str(failure.get("kind", "failure"))
    load = failure.get("load") or {}
    at = [f"{key.replace('_', ' ')} {load[key]:.6g} {unit}"
          for key, unit in (("voltage", "V"), ("apical_displacement", "m"), ("force", "N"))
          if isinstance(load.get(key), float) and math.isfinite(load[key])]
    if at:
        text += " at " + ", ".join(at)
    if failure.get("membrane"):
        text += f" ({failure['membrane']} membrane)"
    if failure.get("message"):
        text += f": {failure['message']}"
    return text


def _write_csv(path, target: str) -> None:
    """The path's CSV at ``target``: all of it, or a one-line error (never half a file)."""

    write_output(target, path.to_frame().to_csv(index=False, float_format=CSV_FLOAT_FORMAT))


def _summary(act, path, kind, out, breakdown=None) -> dict:
    summary = {
        "kind": kind,
        "points": len(path),
        "parameter": path.parameter,
        "status": path.status,
        "message": path.message,
        "out": out,
        "folds": [{"kind": f.kind, **f.state.to_dict()} for f in path.folds],
        "stable": [s.stable for s in path.states],
    }
    fold = act.max_voltage()
    if fold is not None:
        summary["max_voltage"] = fold.state.voltage
        summary["max_voltage_normalized"] = fold.state.normalized("voltage")

    summary.update(sweep_report(act, path, breakdown_field=breakdown))
    return summary
