"""``hcde drive``: a viscoelastic actuator driven by a voltage that is a function of time."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hcde import limits
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import output_directory, write_output
from hcde.io.waveform import read_waveform
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting.time import plot_drive, plot_hysteresis, save
from hcde.time.checks import row_status
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import drive
from hcde.time.loads import Ramp, Sine
from hcde.units import unit_registry


def register(sub) -> None:
    p = sub.add_parser(
        "drive", help=COMMANDS["drive"],
        description="Drive an actuator whose membranes carry viscous branches by a voltage "
                    "that is a function of time, from the rest state at t = 0. --waveform "
                    "ramp (--rate, --to [--from]) reports the voltage at which it snaps; "
                    "--waveform sine (--amplitude, --frequency [--offset] [--cycles] "
                    "[--phase]) traces hysteresis loops and the energy dissipated per cycle; "
                    "--waveform FILE.csv reads a piecewise-linear table with the columns "
                    "'time [s]' and 'voltage [V]' (any units; equal times make a jump). The "
                    "failure margins are checked at every time step: each output time carries "
                    "a status. With --out DIR writes DIR/drive.csv and DIR/drive.png, and for "
                    "a cyclic drive DIR/hysteresis.csv and DIR/hysteresis.png.")
    common.add_design_argument(p)
    p.add_argument("--waveform", required=True, metavar="sine|ramp|FILE.csv",
                   help="the voltage against time")
    g = p.add_argument_group("ramp")
    g.add_argument("--rate", default=None, help="ramp rate (e.g. '100 V/s', '2 kV/s')")
    g.add_argument("--to", default=None, help="the voltage where the ramp ends (default 1.2 x "
                                              "the glassy maximum voltage)")
    g.add_argument("--from", dest="start", default="0 V", help="the ramp's voltage at t = 0+")
    g = p.add_argument_group("sine")
    g.add_argument("--amplitude", default=None, help="amplitude (e.g. '1 kV')")
    g.add_argument("--offset", "--bias", dest="offset", default=None,
                   help="the bias voltage, >= --amplitude (default: the amplitude; voltages "
                        "are >= 0 in hcde)")
    g.add_argument("--frequency", default=None, help="frequency (e.g. '1 Hz')")
    g.add_argument("--cycles", type=common.limited("cycles"), default=1.0,
                   help="number of periods (default 1)")
    g.add_argument("--phase", type=float, default=0.0,
                   help="phase [deg] (default 0; -90 with --offset = --amplitude starts at 0 V)")
    g = p.add_argument_group("table")
    g.add_argument("--repeat", type=common.limited("repeat"), default=1,
                   help="repeat the table this many times (a cycle each; it must end at its "
                        "first voltage)")
    p.add_argument("--points", type=common.limited("time_points"), default=None,
                   help="output times, evenly over the drive (default 200, or 100 per cycle)")
    p.add_argument("--steps-per-cycle", type=common.limited("steps_per_cycle"), default=200,
                   help="the largest time step of a cyclic drive is the period over this "
                        "(default 200: the loop area and the summed dissipation of a cycle "
                        "agree to ~1e-3; the disagreement falls as the step squared)")
    p.add_argument("--rtol", type=common.limited("rtol"), default=1e-5, help="local tolerance of the stepper")
    p.add_argument("--method", choices=("bdf2", "be"), default="bdf2",
                   help="bdf2 (second order, default) or be (backward Euler)")
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field for the failure margins (e.g. '100 MV/m')")
    p.add_argument("--stretch-limit", type=float, default=None,
                   help="largest allowed principal stretch for the rupture margin")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for drive.csv/png (and hysteresis.csv/png)")
    common.add_common_options(p, normalized=False)
    p.set_defaults(func=run)


def physical(text: str, unit: str, name: str) -> float:
    """A quantity of any unit compatible with ``unit`` (e.g. 'V/s', 'Hz'), in that unit."""

    try:
        q = unit_registry().Quantity(str(text))
        value = float(q.to(unit).magnitude)
    except Exception as exc:  # noqa: BLE001 - pint raises many kinds
        raise ConfigError(f"{name}: cannot read {text!r} as a quantity in {unit} ({exc})") from None
    if not math.isfinite(value):
        raise ConfigError(f"{name}: must be finite, got {text!r}")
    return value


def waveform_of(args, va):
    """The waveform of the command line."""

    kind = args.waveform.strip()
    if kind.lower() == "ramp":
        if args.rate is None:
            raise ConfigError("--waveform ramp needs --rate (e.g. '100 V/s')")
        rate = physical(args.rate, "V/s", "--rate")
        start = common.quantity(args.start, "voltage", "--from")
        to = (common.quantity(args.to, "voltage", "--to") if args.to is not None
              else 1.2 * va.glassy_max_voltage().state.voltage)
        return Ramp(rate, to, start)
    if kind.lower() == "sine":
        if args.amplitude is None or args.frequency is None:
            raise ConfigError("--waveform sine needs --amplitude and --frequency")
        f = physical(args.frequency, "Hz", "--frequency")
        amplitude = common.quantity(args.amplitude, "voltage", "--amplitude")
        offset = (amplitude if args.offset is None
                  else common.quantity(args.offset, "voltage", "--offset"))
        if offset < amplitude:
            raise ConfigError(f"--offset: must be >= --amplitude ({args.amplitude}), got "
                              f"{args.offset!r}: the sine would go below 0 V (voltages are >= 0 "
                              "in hcde: the dielectric depends on the square of the voltage)")
        return Sine(amplitude, f, offset, args.cycles, math.radians(args.phase))
    path = Path(kind)
    if path.suffix.lower() != ".csv" and not path.exists():
        raise ConfigError(f"--waveform: expected sine, ramp or a .csv table, got {kind!r}")

    return read_waveform(path, repeat=args.repeat)


def csv_text(columns: dict) -> str:
    lines = [",".join(columns)]
    for row in zip(*columns.values()):
        cells = []
        for v in row:
            if isinstance(v, str):
                cells.append(v)
            else:
                cells.append("" if not math.isfinite(v) else f"{v:.10g}")
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def run(args) -> int:
    design = common.load_design_arg(args)
    va = ViscoelasticActuator(design, steps=DEFAULT_STEPS if args.steps is None else args.steps)
    if va.n_branches == 0:
        raise ConfigError("drive: the design has no viscous branches ([[membrane.branches]] "
                          "or a VHB parameter set as material)")
    wf = waveform_of(args, va)
    cycles = wf.cycles
    points = args.points
    if points is None:  # 100 per cycle, within the table's range of output times
        points = min(int(math.ceil(100 * len(cycles))) if cycles else 200,
                     int(limits.RANGES["time_points"].high))
    if cycles:
        limits.check("time_steps", math.ceil(len(cycles) * args.steps_per_cycle),
                     f"--cycles x --steps-per-cycle ({len(cycles)} x {args.steps_per_cycle} "
                     "time steps)")
    bf = (None if args.breakdown_field is None
          else common.quantity(args.breakdown_field, "field", "--breakdown-field"))
    max_step = (cycles[0][1] - cycles[0][0]) / args.steps_per_cycle if cycles else None
    result = drive(va, wf, points=points, rtol=args.rtol, method=args.method,
                   max_step=max_step, breakdown_field=bf, stretch_limit=args.stretch_limit)
    vr, vg = va.relaxed_max_voltage(), va.glassy_max_voltage()
    out = {
        "design": design.name,
        "waveform": wf.describe(),
        "time": result.time,
        "voltage": result.voltage,
        "apical_displacement": result.apical_displacement,
        "pressure": result.pressure,
        "max_true_field": result.max_true_field,
        "status": row_status(result.status, result.apical_displacement),
        "first_failure": result.first_failure,
        "snap_through_time": result.snap_through_time,
        "snap_through_voltage": result.snap_through_voltage,
        "snap_bracket": None if result.snap_bracket is None else list(result.snap_bracket),
        "end_cause": result.end_cause,
        "relaxed_max_voltage": None if vr is None else vr.state.voltage,
        "glassy_max_voltage": None if vg is None else vg.state.voltage,
        "cycles": [c.to_dict() for c in result.cycles],
        "dissipation_per_cycle": [c.dissipation for c in result.cycles],
        "method": args.method,
        "rtol": args.rtol,
        "time_steps": result.run.n_steps,
        "rejected_steps": result.run.n_rejected,
        "run_status": result.run.status,
        "message": result.run.message,
    }
    if args.out is not None:

        folder = output_directory(args.out)
        files = {"csv": folder / "drive.csv", "png": folder / "drive.png"}
        write_output(files["csv"], csv_text(result.columns()))
        save(plot_drive(result).figure, files["png"])
        if cycles:
            files["hysteresis_csv"] = folder / "hysteresis.csv"
            files["hysteresis_png"] = folder / "hysteresis.png"
            write_output(files["hysteresis_csv"], csv_text(result.loop_columns()))
            save(plot_hysteresis(result).figure, files["hysteresis_png"])
        out["files"] = {k: str(v) for k, v in files.items()}
    if args.json:
        common.print_json(out)
        return 0
    _print(out, result, design)
    return 0


def _print(out, result, design) -> None:
    w = out["waveform"]
    print(f"design: {design.name}  waveform: " + ", ".join(f"{k} {v}" for k, v in w.items()
                                                           if k != "waveform") + f" ({w['waveform']})")
    if out["relaxed_max_voltage"] is not None and out["glassy_max_voltage"] is not None:
        print(f"  maximum voltage: relaxed {out['relaxed_max_voltage']:.6g} V, glassy "
              f"{out['glassy_max_voltage']:.6g} V")
    if result.snap_through_time is not None:
        what = ("snaps through" if result.end_cause == "snap_through"
                else f"ends ({result.end_cause})")
        print(f"  {what} at t* = {result.snap_through_time:.6g} s, "
              f"V = {result.snap_through_voltage:.6g} V")
    else:
        print("  no snap-through")
    ff = result.first_failure
    print("  first failure: " + ("none" if ff is None else f"{ff['kind']} at t = {ff['time']:.6g} s "
                                 f"({ff['membrane']} membrane)"))
    for c in result.cycles:
        print(f"  cycle {c.start:.4g}-{c.end:.4g} s: dissipated {c.dissipation:.6g} J (branches), "
              f"loop area {c.electrical_work:.6g} J, stored change {c.stored_change:.3g} J")
    print(f"  {'time [s]':>12s} {'voltage [V]':>12s} {'displacement [mm]':>18s} {'status':>10s}")
    idx = np.unique(np.linspace(0, len(result.time) - 1, min(len(result.time), 25)).astype(int))
    status = out["status"]
    for i in idx:
        d = result.apical_displacement[i]
        print(f"  {result.time[i]:12.6g} {result.voltage[i]:12.6g} "
              f"{d * 1e3 if math.isfinite(d) else float('nan'):18.8g} {status[i]:>10s}")
    if "files" in out:
        print("  wrote " + ", ".join(out["files"].values()))


__all__ = ["physical", "register", "run", "waveform_of"]
