"""``hcde experiment``: the bench protocol of the paper's Fig. 2 at a list of voltages."""

from __future__ import annotations

import re
import sys

import numpy as np

from hcde.actuator import Actuator
from hcde.analysis import reports
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import StagedOutputs
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting import fit as fit_figures
from hcde.plotting.fit import plot_experiment
from hcde.protocols.bench import experiment, force_stroke


def register(sub) -> None:
    p = sub.add_parser(
        "experiment", help=COMMANDS["experiment"],
        description="For each voltage: the free stroke (punch touching with negligible "
                    "force), then, with the voltage off and the punch held there, the blocking "
                    "force and contact radius. Voltages above the maximum voltage are reported "
                    "as failed rows. With --out, writes DIR/experiment.csv and "
                    "DIR/experiment.png (and with --loaded DIR/force_stroke.csv, DIR/work.csv); "
                    "otherwise prints the table.")
    common.add_design_argument(p)
    p.add_argument("--voltages", required=True,
                   help="comma-separated voltages ('1kV,2kV,3kV') or START:STOP:COUNT "
                        "('0:3kV:7'; a bare START takes STOP's unit)")
    p.add_argument("--force-design", default=None, metavar="DESIGN.toml",
                   help="a second design for the blocking force (e.g. mu fitted to the force "
                        "curve, as in the paper); default: the same design")
    p.add_argument("--loaded", action="store_true",
                   help="also the force-stroke characteristic with the voltage kept on at each "
                        "voltage, and the work per voltage on/off cycle")
    p.add_argument("--to-displacement", default=None,
                   help="deepest punch position of --loaded, below the rest apex (e.g. "
                        "'1.2 mm'; default 3/4 of the rest apex height)")
    p.add_argument("--points", type=common.limited("points"), default=41,
                   help="states per loaded characteristic (default 41)")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="write the CSV files and figure here")
    common.add_common_options(p)
    p.set_defaults(func=run)


def parse_voltages(text: str, *, normalized: bool = False) -> np.ndarray:
    """'1kV,2kV,3kV' or 'START:STOP:COUNT' -> voltages [V] (plain numbers with normalized)."""
    text = (text or "").strip()
    if not text:
        raise ConfigError("--voltages: give voltages such as '1kV,2kV,3kV' or '0:3kV:7'")
    if ":" in text and "," not in text:
        parts = [t.strip() for t in text.split(":")]
        if len(parts) != 3:
            raise ConfigError(f"--voltages: a range is START:STOP:COUNT, got {text!r}")
        start, stop, count = parts
        try:
            n = int(count)
        except ValueError:
            raise ConfigError(f"--voltages: COUNT must be an integer, got {count!r}") from None
        if n < 1:
            raise ConfigError(f"--voltages: COUNT must be >= 1, got {n}")
        if not normalized:
            try:
                float(start)
                bare = True
            except ValueError:
                bare = False
            if bare:  # "0:3kV:7": the start takes the stop's unit
                unit = stop.lstrip("+-0123456789.eE ")
                start = f"{start} {unit}"
        a = common.quantity(start, "voltage", "--voltages start", normalized=normalized)
        b = common.quantity(stop, "voltage", "--voltages stop", normalized=normalized)
        return np.linspace(a, b, n)
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise ConfigError(f"--voltages: empty item in {text!r}")
    if not normalized:
        _refuse_decimal_comma(text, items)
    return np.array([common.quantity(t, "voltage", "--voltages", normalized=normalized)
                     for t in items])


def _refuse_decimal_comma(text: str, items: list[str]) -> None:
    """'0,5kV,1kV' is a decimal comma, not the voltages 0 and 5 kV: say so in one line."""
    for item, after in zip(items, items[1:]):
        if re.fullmatch(r"[+-]?\d+", item) and after[:1].isdigit():
            raise ConfigError(
                f"--voltages: {text!r}: commas separate the voltages, so {item},{after} is read "
                f'as two of them; write a decimal point ("{item}.{after}") and a unit on each'
            )


def _force_actuator(args):
    if args.force_design is None:
        return None

    design = common.load_design_file(args.force_design, "--force-design: design file")
    return Actuator(design, steps=DEFAULT_STEPS if args.steps is None else args.steps)


def _cell(value) -> str:
    """A table cell: empty where a failed row has no value (as in the CSV), never "nan"."""
    return f"{value:.6g}" if np.isfinite(value) else ""


def _check_ok_rows(records: list[dict], what: str) -> None:
    """A row marked ok must have finite numbers (a failed row's NaN says "no value")."""
    for record in records:
        if record.get("status") == "ok":
            reports.check_finite(record, f"{what} at {record['voltage']:.6g} V")


def run(args) -> int:
    voltages = parse_voltages(args.voltages, normalized=args.normalized)
    if args.points < 5:
        raise ConfigError(f"--points must be >= 5, got {args.points}")
    act = common.make_actuator(args)
    act_force = _force_actuator(args)
    to_d = None
    if args.to_displacement is not None:
        to_d = common.quantity(args.to_displacement, "length", "--to-displacement",
                               normalized=args.normalized)
    result = experiment(act, act_force, voltages=voltages, normalized=args.normalized)
    if result.status == "failed":
        raise ConfigError(f"experiment: every voltage failed: {result.message}")
    _check_ok_rows(result.to_records(), "experiment")
    loaded = None
    if args.loaded:
        loaded = force_stroke(act, voltages, to_displacement=to_d, points=args.points,
                              normalized=args.normalized)
        _check_ok_rows(loaded.work_records(), "experiment --loaded")
    if args.out is not None:

        fig = plot_experiment(result, loaded)
        with StagedOutputs(args.out) as stage:
            result.to_csv(stage.path("experiment.csv"))
            fit_figures.save_figure(fig, stage.path("experiment.png"))
            if loaded is not None:
                loaded.to_csv(stage.path("force_stroke.csv"), stage.path("work.csv"))
    if result.status != "ok":
        print(f"hcde: note: {result.message}", file=sys.stderr)
    if loaded is not None and loaded.status != "ok":
        print(f"hcde: note: loaded characteristics: {loaded.message}", file=sys.stderr)
    if args.json:
        out = {"design": act.design.name,
               "force_design": (act_force or act).design.name,
               "status": result.status, "message": result.message,
               "rows": result.to_records()}
        if loaded is not None:
            out["to_displacement"] = loaded.to_displacement
            out["to_displacement_normalized"] = (loaded.to_displacement
                                                 / act.design.top.length_unit)
            out["work"] = loaded.work_records()
        common.print_json(out)
        return 0
    n = args.normalized
    cols = [("voltage", "V", "H sqrt(mu/eps)"), ("stroke", "m", "A"),
            ("blocking_force", "N", "mu A H"), ("contact_radius", "m", "A")]
    header = [f"{k} / ({u})" if n and " " in u else f"{k} / {u}" if n else f"{k} [{s}]"
              for k, s, u in cols]
    print(",".join(header + ["status"]))
    for _, row in result.frame.iterrows():
        vals = [row[h] for h in header]
        print(",".join(_cell(v) for v in vals) + f",{row['status']}")
    if loaded is not None:
        print()
        wcols = ["voltage [V]", "stroke [m]", "blocking_force [N]", "loaded_force [N]",
                 "work_free [J]", "work [J]"]
        if n:
            wcols = ["voltage / (H sqrt(mu/eps))", "stroke / A", "blocking_force / (mu A H)",
                     "loaded_force / (mu A H)", "work_free / (mu A^2 H)", "work / (mu A^2 H)"]
        print(",".join(wcols + ["status"]))
        for _, row in loaded.work.iterrows():
            print(",".join(_cell(row[c]) for c in wcols) + f",{row['status']}")
    return 0
