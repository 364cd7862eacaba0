"""``hcde relax``: force relaxation under a held punch, or stroke creep under a held force."""

from __future__ import annotations

from hcde.cli import COMMANDS, common, progress
from hcde.cli.creep import output_times
from hcde.cli.timecommon import finish, limit_reports, viscoelastic_actuator
from hcde.errors import ConfigError, NoEquilibrium
from hcde.plotting.time import plot_held_force, plot_relaxation
from hcde.time.force import held_force
from hcde.units import quoted, shown


def register(sub) -> None:
    p = sub.add_parser(
        "relax", help=COMMANDS["relax"],
        description="Press the flat punch at t = 0 from the rest state to --punch-displacement "
                    "below the rest apex and hold it (at a held --voltage): the blocking "
                    "force relaxes from the glassy state to the relaxed one. With --force F "
                    "the punch is held at that force instead and the stroke creeps (JSON: "
                    "apical_displacement in place of force). The failure margins are checked "
                    "at every time step (status per output time). With --out DIR writes "
                    "DIR/relax.csv and DIR/relax.png.")
    common.add_design_argument(p)
    load = p.add_mutually_exclusive_group(required=True)
    load.add_argument("--punch-displacement", default=None,
                      help="punch face held below the rest apex height (e.g. '0.5 mm'): the "
                           "force relaxes")
    load.add_argument("--force", default=None,
                      help="punch force held from t = 0 (e.g. '20 mN'): the stroke creeps")
    p.add_argument("--voltage", default="0 V", help="voltage held from t = 0 (default 0 V)")
    when = p.add_mutually_exclusive_group(required=True)
    when.add_argument("--times", nargs="+", default=None, metavar="T",
                      help="output times, increasing, > 0 (e.g. '1 ms' '1 s' '1 h')")
    when.add_argument("--duration", default=None,
                      help="last output time; the outputs are log-spaced over six decades up "
                           "to it")
    p.add_argument("--points", type=common.limited("time_points"), default=50,
                   help="output times with --duration")
    p.add_argument("--rtol", type=common.limited("rtol"), default=1e-5,
                   help="local tolerance of the time stepper (default 1e-5)")
    p.add_argument("--method", choices=("bdf2", "be"), default="bdf2",
                   help="bdf2 (second order, default) or be (backward Euler: no overshoot, "
                        "monotone to the equilibrium solves' tolerance)")
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field for the failure margins of the limit states")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for relax.csv and relax.png")
    common.add_common_options(p, normalized=False)
    common.add_progress_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    times = output_times(args)
    if args.force is not None:
        return run_force(args, times)
    d = common.quantity(args.punch_displacement, "length", "--punch-displacement")
    voltage = common.quantity(args.voltage, "voltage", "--voltage")
    design, va, bf = viscoelastic_actuator(args)
    with progress.time_steps("relax"):
        result = va.relax(d, times, voltage=voltage, rtol=args.rtol, method=args.method,
                          breakdown_field=bf)
    if result.instantaneous is None:
        _no_glassy_state(va, voltage, f"with the punch held {d * 1e3:.6g} mm below the rest apex",
                         no_contact=result.snap_through_time is None)
    limit_states = limit_reports(va, result, args, "relax")
    out = {
        "design": design.name, "voltage": voltage, "punch_displacement": d,
        "punch_height": result.punch_height,
        "time": result.time, "force": result.force, "contact_radius": result.contact_radius,
        "pressure": result.pressure,
        "status": result.status,
        "first_failure": result.first_failure,
        **limit_states,
        "snap_through_time": result.snap_through_time,
        "method": args.method, "rtol": args.rtol,
        "time_steps": None if result.run is None else result.run.n_steps,
        "run_status": "no_contact" if result.run is None else result.run.status,
    }
    return finish(args, out, result, "relax", plot_relaxation,
                  f"design: {design.name}  punch held {d * 1e3:.6g} mm below the rest apex "
                  "from t = 0",
                  lambda st: f"force {st.force * 1e3:.6g} mN",
                  [("force [mN]", 14, [f * 1e3 for f in result.force], ".8g"),
                   ("contact [mm]", 14, [b * 1e3 for b in result.contact_radius], ".8g")],
                  design=design)


def run_force(args, times) -> int:
    """``relax --force F``: the punch held at a force; the stroke creeps."""

    force = common.quantity(args.force, "force", "--force")
    if not force > 0:
        raise ConfigError(f"--force: must be a force > 0 mN, got {args.force!r}")
    voltage = common.quantity(args.voltage, "voltage", "--voltage")
    design, va, bf = viscoelastic_actuator(args)
    with progress.time_steps("relax"):
        result = held_force(va, force, times, voltage=voltage, rtol=args.rtol,
                            method=args.method, breakdown_field=bf)
    if result.instantaneous is None:
        _no_glassy_state(va, voltage, f"with the punch pressed at {force * 1e3:.6g} mN")
    limit_states = limit_reports(va, result, args, "relax")
    out = {
        "design": design.name, "voltage": voltage, "force": force,
        "time": result.time, "apical_displacement": result.apical_displacement,
        "contact_radius": result.contact_radius, "pressure": result.pressure,
        "status": result.status, "first_failure": result.first_failure,
        **limit_states,
        "snap_through_time": result.snap_through_time,
        "method": args.method, "rtol": args.rtol,
        "time_steps": None if result.run is None else result.run.n_steps,
        "run_status": "snapped at once" if result.run is None else result.run.status,
    }
    return finish(args, out, result, "relax", plot_held_force,
                  f"design: {design.name}  punch force {force * 1e3:.6g} mN held from t = 0",
                  lambda st: f"stroke {st.apical_displacement * 1e3:.6g} mm",
                  [("stroke [mm]", 14, [x * 1e3 for x in result.apical_displacement], ".8g"),
                   ("contact [mm]", 14, [b * 1e3 for b in result.contact_radius], ".8g")],
                  design=design)


def _no_glassy_state(va, voltage: float, load: str, *, no_contact: bool = False) -> None:
    """A run with no glassy state at t = 0+ has nothing to relax: a one-line error (every
    row would be NaN), naming the glassy maximum voltage when the voltage is above it."""
    if no_contact:
        raise NoEquilibrium(f"relax: {load} at {shown(voltage, 'voltage')}, the punch does not touch the "
                            "top membrane at t = 0+ (the voltage pulls the apex below the punch "
                            "face): press further or lower --voltage")
    fold = va.glassy_max_voltage()
    above = ("" if fold is None or voltage <= fold.state.voltage
             else f": {shown(voltage, 'voltage')} is above the glassy maximum voltage "
                  f"{quoted(fold.state.voltage, 'voltage')}")
    raise NoEquilibrium(f"relax: no equilibrium at t = 0+ {load} at "
                        f"{shown(voltage, 'voltage')}{above}; "
                        "it snaps through at once")
