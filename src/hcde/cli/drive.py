"""``hcde drive``: a viscoelastic actuator driven by a voltage that is a function of time."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hcde import limits
from hcde.cli import COMMANDS, common, progress
from hcde.cli.frequency_response import add_inertia_options, fluid_options, si_value
from hcde.errors import ConfigError
from hcde.io.data import output_directory, write_output
from hcde.io.timejson import time_json
from hcde.io.waveform import read_waveform
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting.time import plot_drive, plot_hysteresis, save
from hcde.time.checks import row_status
from hcde.time.creep import ViscoelasticActuator
from hcde.time.drive import drive
from hcde.time.dynamics import COEFFICIENT_STATES, SETTLING_BAND, dynamic_drive
from hcde.time.loads import Ramp, Sine, Step
from hcde.units import quoted, unit_registry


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
                    "a status. --waveform step (--to, --duration) jumps to a voltage and holds "
                    "it. --dynamic adds the inertia of the membranes and the fluid, the "
                    "fluid's damping (its unsteady Stokes flow in the lens) and the source's "
                    "resistance, and reports the peak stroke, the overshoot, the settling "
                    "time and a dynamic snap-through. With --out DIR writes DIR/drive.csv and "
                    "DIR/drive.png, and for a cyclic quasi-static drive DIR/hysteresis.csv "
                    "and DIR/hysteresis.png.")
    common.add_design_argument(p)
    p.add_argument("--waveform", required=True, metavar="step|sine|ramp|FILE.csv",
                   help="the voltage against time")
    g = p.add_argument_group("step")
    g.add_argument("--duration", default=None,
                   help="how long a step is held (e.g. '0.1 s', '20 ms'); --to is its voltage")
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
    p.add_argument("--rtol", type=common.limited("rtol"), default=None,
                   help="local tolerance of the stepper (default 1e-5; 1e-4 with --dynamic)")
    p.add_argument("--method", choices=("bdf2", "be"), default="bdf2",
                   help="bdf2 (second order, default) or be (backward Euler)")
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field for the failure margins (e.g. '100 MV/m')")
    p.add_argument("--stretch-limit", type=float, default=None,
                   help="largest allowed principal stretch for the rupture margin")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for drive.csv/png (and hysteresis.csv/png)")
    g = p.add_argument_group("dynamic")
    g.add_argument("--dynamic", action="store_true",
                   help="integrate the inertia of the membranes and the fluid, the fluid's "
                        "damping and the viscous branches (a design without branches is "
                        "allowed); --rtol then defaults to 1e-4, on the stroke volume and its "
                        "rate")
    g.add_argument("--source-resistance", default="0 ohm",
                   help="the voltage source's series resistance (e.g. '1 MOhm'; default 0)")
    g.add_argument("--coefficient-states", type=common.limited("coefficient_states"),
                   default=COEFFICIENT_STATES,
                   help="states along the static branch, from rest to twice the static "
                        "stroke of the largest voltage, at which the mass and the fluid's "
                        f"damping are tabulated and followed (default {COEFFICIENT_STATES}; 1: "
                        "those of one reference state throughout, faster)")
    add_inertia_options(g)
    common.add_common_options(p, normalized=False)
    common.add_progress_option(p)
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
    if args.duration is not None and kind.lower() != "step":
        raise ConfigError("--duration: only with --waveform step")
    if kind.lower() == "step":
        if args.to is None or args.duration is None:
            raise ConfigError("--waveform step needs --to (e.g. '2 kV') and --duration "
                              "(e.g. '0.1 s')")
        duration = limits.check("duration", physical(args.duration, "s", "--duration"),
                                "--duration")
        return Step(common.quantity(args.to, "voltage", "--to"), duration)
    if kind.lower() == "ramp":
        if args.rate is None:
            raise ConfigError("--waveform ramp needs --rate (e.g. '100 V/s')")
        rate = physical(args.rate, "V/s", "--rate")
        start = common.quantity(args.start, "voltage", "--from")
        to = (common.quantity(args.to, "voltage", "--to") if args.to is not None
              else 1.2 * va.glassy_max_voltage().state.voltage)
        if rate == 0 or (to - start) / rate <= 0:
            raise ConfigError(f"--rate: a ramp at {args.rate!r} from {quoted(start, 'voltage')} "
                              f"never reaches --to {quoted(to, 'voltage')}: give a rate of "
                              "the sign of to - from")
        return Ramp(rate, to, start)
    if kind.lower() == "sine":
        if args.amplitude is None or args.frequency is None:
            raise ConfigError("--waveform sine needs --amplitude and --frequency")
        f = physical(args.frequency, "Hz", "--frequency")
        if not f > 0:
            raise ConfigError(f"--frequency: must be a frequency > 0 Hz, got {args.frequency!r}")
        amplitude = common.quantity(args.amplitude, "voltage", "--amplitude")
        offset = (amplitude if args.offset is None
                  else common.quantity(args.offset, "voltage", "--offset"))
        if offset < amplitude:
            raise ConfigError(f"--offset: must be >= --amplitude ({args.amplitude}), got "
                              f"{args.offset!r}: the sine would go below 0 kV (voltages are >= 0 "
                              "in hcde: the dielectric depends on the square of the voltage)")
        return Sine(amplitude, f, offset, args.cycles, math.radians(args.phase))
    path = Path(kind)
    if path.suffix.lower() != ".csv" and not path.exists():
        raise ConfigError(f"--waveform: expected step, sine, ramp or a .csv table, got {kind!r}")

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
    if args.rtol is None:
        args.rtol = 1e-4 if args.dynamic else 1e-5
    resistance = common.quantity(args.source_resistance, "resistance", "--source-resistance")
    if not (math.isfinite(resistance) and resistance >= 0.0):
        raise ConfigError(f"--source-resistance: must be >= 0 ohm, got {args.source_resistance!r}")
    dynamic_only = [name for name, value in (
        ("--source-resistance", args.source_resistance if resistance > 0.0 else None),
        ("--membrane-density", args.membrane_density), ("--fluid", args.fluid),
        ("--fluid-density", args.fluid_density), ("--fluid-viscosity", args.fluid_viscosity),
        ("--coefficient-states", args.coefficient_states
         if args.coefficient_states != COEFFICIENT_STATES else None))
        if value is not None]
    if dynamic_only and not args.dynamic:
        raise ConfigError(f"{dynamic_only[0]}: only with --dynamic (the quasi-static drive has "
                          "no inertia, fluid flow or source resistance)")
    design = common.load_design_arg(args)
    va = ViscoelasticActuator(design, steps=DEFAULT_STEPS if args.steps is None else args.steps)
    wf = waveform_of(args, va)
    if args.dynamic:
        return run_dynamic(args, design, va, wf, resistance)
    if va.n_branches == 0:
        raise ConfigError("drive: the design has no viscous branches ([[membrane.branches]] "
                          "or a VHB parameter set as material); --dynamic drives one without")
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
    with progress.time_steps("drive"):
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
    return _finish(args, out, result, design, _print, hysteresis=bool(cycles))


def _finish(args, out: dict, result, design, printer, *, hysteresis: bool = False) -> int:
    """Write DIR/drive.csv and .png (and the hysteresis loop's with ``hysteresis``) with
    ``--out``; print the JSON with its twins, or the text by ``printer``."""
    if args.out is not None:
        folder = output_directory(args.out)
        files = {"csv": folder / "drive.csv", "png": folder / "drive.png"}
        write_output(files["csv"], csv_text(result.columns()))
        save(plot_drive(result).figure, files["png"])
        if hysteresis:
            files["hysteresis_csv"] = folder / "hysteresis.csv"
            files["hysteresis_png"] = folder / "hysteresis.png"
            write_output(files["hysteresis_csv"], csv_text(result.loop_columns()))
            save(plot_hysteresis(result).figure, files["hysteresis_png"])
        out["files"] = {k: str(v) for k, v in files.items()}
    if args.json:
        common.print_json(time_json(out, design))
        return 0
    printer(out, result, design)
    return 0


def run_dynamic(args, design, va, wf, resistance: float) -> int:
    """``drive --dynamic``: the drive with inertia (:func:`hcde.time.dynamics.dynamic_drive`)."""
    points = 200 if args.points is None else args.points
    bf = (None if args.breakdown_field is None
          else common.quantity(args.breakdown_field, "field", "--breakdown-field"))
    with progress.time_steps("drive --dynamic"):
        result = dynamic_drive(
            va, wf, points=points, rtol=args.rtol, source_resistance=resistance,
            membrane_density=si_value(args.membrane_density, "kg/m^3", "--membrane-density"),
            breakdown_field=bf, stretch_limit=args.stretch_limit,
            coefficient_states=args.coefficient_states, **fluid_options(args, design))
        vr, vg = va.relaxed_max_voltage(), va.glassy_max_voltage()
    out = {
        "design": design.name,
        "waveform": wf.describe(),
        "dynamic": True,
        "time": result.time,
        "voltage": result.voltage,
        "membrane_voltage": result.membrane_voltage,
        "apical_displacement": result.apical_displacement,
        "static_displacement": result.static_displacement,
        "pressure": result.pressure,
        "max_true_field": result.max_true_field,
        "status": row_status(result.status, result.apical_displacement),
        "first_failure": result.first_failure,
        "peak_stroke": result.peak_stroke,
        "static_stroke": result.static_stroke,
        "overshoot": result.overshoot,
        "settling_time": result.settling_time,
        "settling_band": SETTLING_BAND,
        "snap_through_time": result.snap_through_time,
        "snap_through_voltage": result.snap_through_voltage,
        "snap_bracket": None,
        "end_cause": result.end_cause,
        "relaxed_max_voltage": None if vr is None else vr.state.voltage,
        "glassy_max_voltage": None if vg is None else vg.state.voltage,
        "cycles": [],
        "dissipation_per_cycle": [],
        "energy": result.energy,
        "model": result.model.reference,
        "source_resistance": resistance,
        "method": "bdf2",
        "rtol": args.rtol,
        "time_steps": result.steps,
        "rejected_steps": result.rejected,
        "run_status": "snapped" if result.snap_through_time is not None else (
            "ended" if result.end_cause is not None else "completed"),
        "message": result.message,
    }
    return _finish(args, out, result, design, _print_dynamic)


def _print_dynamic(out, result, design) -> None:
    print(f"design: {design.name}  waveform: {waveform_text(out['waveform'])}, dynamic")
    ref = out["model"]
    print(f"  natural frequency {ref['natural_frequency']:.6g} Hz at "
          f"{common.shown(ref['voltage'], 'voltage')}, effective mass "
          f"{ref['effective_mass'] * 1e3:.4g} g")
    table = ref.get("coefficient_states")
    if table:
        print(f"  mass and fluid damping followed along the static branch: {len(table)} states, "
              f"{common.shown(table[0]['voltage'], 'voltage')} to "
              f"{common.shown(table[-1]['voltage'], 'voltage')}")

    def mm(v):
        return "none" if v is None else f"{v * 1e3:.6g} mm"

    print(f"  peak stroke {mm(out['peak_stroke'])}, static stroke {mm(out['static_stroke'])}")
    ov, ts = out["overshoot"], out["settling_time"]
    print("  overshoot " + ("none" if ov is None else f"{100 * ov:.4g} %")
          + ", settling time " + ("not settled" if ts is None else f"{ts:.6g} s")
          + f" (within {100 * SETTLING_BAND:g} % of the static stroke)")
    if result.snap_through_time is not None:
        print(f"  snaps through dynamically at t* = {result.snap_through_time:.6g} s, "
              f"V = {common.shown(result.snap_through_voltage, 'voltage')}")
    else:
        print("  no snap-through")
    if result.end_cause is not None:
        print(f"  ended: {result.message}")
    e = out["energy"]
    print(f"  energy: source work {e['source_work']:.6g} J, balance error "
          f"{e['balance_error']:.2g}")
    print(f"  {'time [s]':>12s} {'voltage [kV]':>12s} {'displacement [mm]':>18s} "
          f"{'static [mm]':>12s} {'status':>10s}")
    idx = np.unique(np.linspace(0, len(result.time) - 1, min(len(result.time), 25)).astype(int))
    for i in idx:
        d, s = result.apical_displacement[i], result.static_displacement[i]
        print(f"  {result.time[i]:12.6g} {result.voltage[i] * 1e-3:12.6g} "
              f"{d * 1e3 if math.isfinite(d) else float('nan'):18.8g} "
              f"{s * 1e3 if math.isfinite(s) else float('nan'):12.6g} {out['status'][i]:>10s}")
    if "files" in out:
        print("  wrote " + ", ".join(out["files"].values()))

#: the text of each entry of a waveform's ``describe()`` [SI] in the text output
WAVEFORM_TEXT = {
    "rate": lambda v: f"{v * 1e-3:.6g} kV/s",
    "to": lambda v: common.shown(v, "voltage"),
    "start": lambda v: common.shown(v, "voltage"),
    "amplitude": lambda v: common.shown(v, "voltage"),
    "offset": lambda v: common.shown(v, "voltage"),
    "frequency": lambda v: common.shown(v, "frequency"),
    "cycles": lambda v: f"{v:g}",
    "phase_deg": lambda v: f"{v:g} deg",
    "duration": lambda v: common.shown(v, "time"),
}


def waveform_text(described: dict) -> str:
    """``amplitude 1 kV, offset 1.5 kV, frequency 1 Hz, cycles 2, phase 0 deg (sine)``: a
    waveform's ``describe()`` with units (the phase's key without its ``_deg``)."""
    parts = [f"{key.removesuffix('_deg')} {WAVEFORM_TEXT.get(key, str)(value)}"
             for key, value in described.items() if key != "waveform"]
    return ", ".join(parts) + f" ({described['waveform']})"


def _print(out, result, design) -> None:
    print(f"design: {design.name}  waveform: {waveform_text(out['waveform'])}")
    if out["relaxed_max_voltage"] is not None and out["glassy_max_voltage"] is not None:
        print(f"  maximum voltage: relaxed {common.shown(out['relaxed_max_voltage'], 'voltage')}, "
              f"glassy {common.shown(out['glassy_max_voltage'], 'voltage')}")
    if result.snap_through_time is not None:
        what = ("snaps through" if result.end_cause == "snap_through"
                else f"ends ({result.end_cause})")
        print(f"  {what} at t* = {result.snap_through_time:.6g} s, "
              f"V = {common.shown(result.snap_through_voltage, 'voltage')}")
    else:
        print("  no snap-through")
    ff = result.first_failure
    where = f" ({ff['membrane']} membrane)" if ff is not None and ff.get("membrane") else ""
    print("  first failure: " + ("none" if ff is None else
                                 f"{ff['kind']} at t = {ff['time']:.6g} s{where}"))
    for c in result.cycles:
        print(f"  cycle {c.start:.4g}-{c.end:.4g} s: dissipated "
              f"{common.shown(c.dissipation, 'energy')} (branches), loop area "
              f"{common.shown(c.electrical_work, 'energy')}, stored change "
              f"{common.shown(c.stored_change, 'energy', 3)}")
    print(f"  {'time [s]':>12s} {'voltage [kV]':>12s} {'displacement [mm]':>18s} {'status':>10s}")
    idx = np.unique(np.linspace(0, len(result.time) - 1, min(len(result.time), 25)).astype(int))
    status = out["status"]
    for i in idx:
        d = result.apical_displacement[i]
        print(f"  {result.time[i]:12.6g} {result.voltage[i] * 1e-3:12.6g} "
              f"{d * 1e3 if math.isfinite(d) else float('nan'):18.8g} {status[i]:>10s}")
    if "files" in out:
        print("  wrote " + ", ".join(out["files"].values()))


__all__ = ["WAVEFORM_TEXT", "physical", "register", "run", "run_dynamic", "waveform_of",
           "waveform_text"]
