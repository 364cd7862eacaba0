"""``hcde solve``: one equilibrium state under a voltage and/or a punch load, or at a stroke."""

from __future__ import annotations

from hcde.actuator.loads import LOAD_KINDS, STROKE_RING_RADII, stroke_limit
from hcde.analysis import reports
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.vtk import write_vtk
from hcde.units import format_quantity

#: the punch loads, their kinds (:data:`hcde.actuator.loads.LOAD_KINDS`) and their help
_PUNCH = tuple((key, LOAD_KINDS[key], text) for key, text in (
    ("contact_radius", "deformed radius b of the punch contact (e.g. '3 mm')"),
    ("reference_contact_radius", "the contact radius B in the reference state"),
    ("punch_displacement", "punch face below the rest apex height (e.g. '0.5 mm')"),
    ("force", "force on the punch (e.g. '20 mN')"),
))


#: the quantities of the text output and their kinds (shown in mm, kV, mN, MV/m)
TEXT_KINDS = {"voltage": "voltage", "pressure": "pressure", "apical_displacement": "length",
              "force": "force", "contact_radius": "length", "max_true_field": "field",
              "top_apex_height": "length", "bottom_apex_height": "length"}
#: the normalised unit of each kind, with --normalized
NORMALIZED_UNITS = {"voltage": "H sqrt(mu/eps)", "pressure": "mu H / A", "length": "A",
                    "force": "mu A H", "field": "sqrt(mu/eps)"}


def register(sub) -> None:
    p = sub.add_parser("solve", help=COMMANDS["solve"],
                       description="Solve one equilibrium of the actuator and print it: under a "
                                   "voltage and/or a punch load, or at a stroke (--stroke: the "
                                   "state of the voltage branch from rest whose apical "
                                   "displacement it is, the voltage found).")
    common.add_design_argument(p)
    p.add_argument("--voltage", default=None, help="voltage on the bottom membrane (e.g. '3 kV')")
    group = p.add_mutually_exclusive_group()
    for key, _, text in _PUNCH:
        group.add_argument("--" + key.replace("_", "-"), dest=key, default=None, help=text)
    group.add_argument("--stroke", default=None,
                       help="apical displacement of the free actuator (e.g. '0.48 mm'): the "
                            "voltage that reaches it on the branch from rest is solved for "
                            "(exit 2 if the branch ends first, naming the largest stroke)")
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field for the failure margins (e.g. '2e8 V/m')")
    p.add_argument("--vtk", metavar="FILE", default=None,
                   help="also write both membranes as VTK surfaces of revolution (.vtu or "
                        ".vtk; needs meshio: pip install 'hcde[vtk]')")
    common.add_common_options(p)
    p.set_defaults(func=run)


#: the unit of each kind in the messages (the text output's), and the word for a value of it
_WORDS = {"length": ("a length", "mm"), "force": ("a force", "mN")}


def _signed(value: float, text: str, kind: str, name: str, *, normalized: bool,
            above: bool = False) -> float:
    """``value`` if it is >= 0 (> 0 with ``above``), else the option's one-line error,
    naming the option and its range and quoting the value as given (with its unit)."""
    if value > 0 or (value == 0 and not above):
        return value
    word, unit = _WORDS[kind]
    unit = "(normalised)" if normalized else unit
    raise ConfigError(f"{name}: must be {word} {'>' if above else '>='} 0 {unit}, got {text!r}")


def loads_from_args(args) -> dict:
    """Keyword arguments of :meth:`Actuator.solve` from the parsed options (a punch load
    >= 0 and a stroke > 0, each refused naming its option)."""
    n = args.normalized
    loads = {}
    if args.voltage is not None:
        loads["voltage"] = common.quantity(args.voltage, "voltage", "--voltage", normalized=n)
    for key, kind, _ in _PUNCH:
        text = getattr(args, key)
        if text is not None:
            name = "--" + key.replace("_", "-")
            loads[key] = _signed(common.quantity(text, kind, name, normalized=n), text, kind,
                                 name, normalized=n)
    if getattr(args, "stroke", None) is not None:
        if args.voltage is not None:
            raise ConfigError("--stroke: the voltage is what a stroke solves for; give either "
                              "--voltage or --stroke")
        loads["stroke"] = _signed(common.quantity(args.stroke, "length", "--stroke", normalized=n),
                                  args.stroke, "length", "--stroke", normalized=n, above=True)
    return loads


def check_stroke(design, stroke: float, text: str, *, normalized: bool) -> None:
    """Refuse a stroke beyond :func:`hcde.actuator.loads.stroke_limit` of the design at
    once, naming --stroke (before the voltage branch is traced toward it)."""
    high = stroke_limit(design)
    unit_length = design.top.length_unit
    if stroke * (unit_length if normalized else 1.0) > high:
        shown = f"{high / unit_length:.4g} (normalised)" if normalized else \
            format_quantity(float(f"{high:.4g}"), "length")
        raise ConfigError(f"--stroke: must be a length in (0, {shown}] ({STROKE_RING_RADII:g} "
                          f"top ring radii), got {text!r}")


def state_report(act, state, args) -> dict:
    """The report of ``hcde solve --json`` for one state, with the breakdown field of the
    parsed options (:func:`hcde.analysis.reports.state_report`)."""
    breakdown = None
    if getattr(args, "breakdown_field", None) is not None:
        breakdown = common.quantity(args.breakdown_field, "field", "--breakdown-field")
    return reports.state_report(act, state, breakdown_field=breakdown)


def run(args) -> int:
    loads = loads_from_args(args)
    if args.breakdown_field is not None:  # refused before any solving
        common.quantity(args.breakdown_field, "field", "--breakdown-field")
    if not loads:
        raise ConfigError("solve: give --voltage and/or one punch load (--punch-displacement, "
                          "--force, --contact-radius, --reference-contact-radius), or --stroke")
    act = common.make_actuator(args)
    if "stroke" in loads:
        check_stroke(act.design, loads["stroke"], args.stroke, normalized=args.normalized)
    state = act.solve(normalized=args.normalized, **loads)
    reports.check_states([state], "solve")
    report = state_report(act, state, args)
    if args.vtk is not None:
        write_vtk(state, args.vtk)
        report["vtk"] = args.vtk
    if args.json:
        common.print_json(report)
        return reports.exit_status(state, report)
    suffix = "_normalized" if args.normalized else ""

    def value(key, kind):
        if args.normalized:
            return f"{report[key + suffix]:.6g} {NORMALIZED_UNITS[kind]}"
        return common.shown(report[key], kind)

    print(f"design: {act.design.name}")
    for key, kind in TEXT_KINDS.items():
        print(f"  {key:22s} {value(key, kind)}")
    print(f"  {'stable':22s} {report['stable']}  (stability sum {report['stability']:.4g})")
    if "max_voltage" in report:
        print(f"  {'max_voltage':22s} {value('max_voltage', 'voltage')}  "
              f"({report['max_voltage_kind']}: {report['max_voltage_reason']})")
    print(f"  {'overhang':22s} {report['overhang']}")
    print(f"  {'residual':22s} {report['residual']:.2e}")
    steps = "/".join(map(str, report["grid_steps"]))
    print(f"  {'grid error':22s} {report['grid_error']:.2g}  (estimate, {steps} steps, "
          f"tolerance {report['grid_tolerance']:g})")
    verdict = state.verdict
    print(f"  {'status':22s} {verdict}" + (f": {report['message']}" if report["message"] else ""))
    failure = report.get("first_failure")
    if failure and failure.get("failed"):
        print(f"  {'first failure':22s} {failure.get('kind')} on the {failure.get('membrane')} "
              f"membrane: {failure.get('value'):.6g} {failure.get('unit')} against the limit "
              f"{failure.get('limit'):.6g} {failure.get('unit')}")
    if args.vtk is not None:
        print(f"  {'vtk':22s} {args.vtk}")
    return reports.exit_status(state, report)
