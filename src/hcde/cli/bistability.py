"""``hcde bistability``: the critical fluid volume and the bifurcation diagram."""

from __future__ import annotations

import math

from hcde.analysis.bifurcation import (
    bifurcation_diagram,
    rest_apex_height,
    switching_force,
    switching_voltage,
)
from hcde.analysis.equilibria import Load, design_total_volume, equilibria
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError, HCDEError
from hcde.io.data import output_directory
from hcde.plotting.stability import plot_bifurcation, save


def register(sub) -> None:
    p = sub.add_parser(
        "bistability", help=COMMANDS["bistability"],
        description="Locate the fluid volume beyond which the actuator has two stable states "
                    "(the pitchfork of the symmetric state for identical membranes, the fold "
                    "of the equilibria for dissimilar ones), and draw every zero-load "
                    "equilibrium against the fluid volume. Writes DIR/bistability.png and "
                    "DIR/bistability.csv. For a design that is itself bistable, also the "
                    "voltage and the punch force that switch it between its stable states.")
    common.add_design_argument(p)
    p.add_argument("--out", default=".", type=common.out_path, metavar="DIR",
                   help="directory for bistability.png and bistability.csv (default: .)")
    p.add_argument("--points", type=common.limited("points"), default=200,
                   help="fluid volumes of the diagram (default 200)")
    p.add_argument("--no-switching", action="store_true",
                   help="skip the switching voltage and force of a bistable design")
    common.add_common_options(p, normalized=False)
    p.set_defaults(func=run)


def report(act, *, points: int = 200, switching: bool = True) -> tuple[dict, object]:
    """The JSON report and the diagram."""

    diagram = bifurcation_diagram(act, points=points)
    d = act.design
    out: dict = {"design": d.name}
    crit = diagram.critical
    if crit is None:
        out.update(critical_volume=None, critical_volume_normalized=None,
                   critical_apex_height=None, critical_apex_height_normalized=None,
                   critical_kind=None, critical_message=diagram.critical_message)
    else:
        s = crit.state
        out.update(critical_kind=crit.kind, critical_volume=crit.si,
                   critical_volume_normalized=crit.value)
        # the rest apex height of the design whose rest state holds the critical volume
        try:
            h = rest_apex_height(act, crit.value, guess=s.normalized("top_apex_height"))
            out.update(critical_apex_height=h * d.top.length_unit,
                       critical_apex_height_normalized=h)
        except HCDEError as exc:
            out.update(critical_apex_height=None, critical_apex_height_normalized=None,
                       critical_apex_height_message=str(exc))
        out.update(
            critical_fold_top_apex_height=s.si("top_apex_height"),
            critical_fold_top_apex_height_normalized=s.normalized("top_apex_height"),
            critical_fold_bottom_apex_height=s.si("bottom_apex_height"),
            critical_fold_bottom_apex_height_normalized=s.normalized("bottom_apex_height"),
            critical_pressure=s.si("pressure"), critical_pressure_normalized=s.pressure_n,
            critical_stability=crit.stability,
        )
    total = design_total_volume(act)
    out["volume"] = total * d.top.volume_unit
    out["volume_normalized"] = total
    eq = equilibria(act, Load())
    out["rest_states"] = eq.to_dicts()
    stable = eq.stable
    out["bistable"] = len(stable) >= 2
    if switching and len(stable) >= 2:
        for key, fn in (("switching_voltage", switching_voltage),
                        ("switching_force", switching_force)):
            try:
                sw = fn(act, stable[0])
                out[key] = sw.si
                out[key + "_normalized"] = sw.value
                out[key + "_after"] = sw.after.to_dict()
            except HCDEError as exc:
                out[key] = None
                out[key + "_normalized"] = None
                out[key + "_message"] = str(exc)
    return out, diagram


def run(args) -> int:
    if args.points < 3:

        raise ConfigError(f"--points must be >= 3, got {args.points}")
    act = common.make_actuator(args)
    out, diagram = report(act, points=args.points, switching=not args.no_switching)

    folder = output_directory(args.out)
    csv, png = folder / "bistability.csv", folder / "bistability.png"
    diagram.to_csv(csv)
    ax = plot_bifurcation(diagram)
    save(ax.figure, png)
    out["files"] = {"csv": str(csv), "png": str(png)}
    if args.json:
        common.print_json(out)
        return 0
    print(f"design: {out['design']}")
    if out["critical_volume"] is None:
        print(f"  {out.get('critical_message') or 'no critical volume found'}")
    else:
        print(f"  {out['critical_kind']} at total fluid volume {out['critical_volume'] * 1e9:.6g} "
              f"mm^3 ({out['critical_volume_normalized']:.6g} A^3)")
        if out["critical_apex_height"] is not None:
            print(f"  rest apex height there {out['critical_apex_height'] * 1e3:.6g} mm "
                  f"({out['critical_apex_height_normalized']:.6g} A)")
        else:
            print(f"  rest apex height there: {out.get('critical_apex_height_message', '-')}")
    print(f"  design volume {out['volume'] * 1e9:.6g} mm^3: "
          f"{'bistable' if out['bistable'] else 'one stable rest state'}")
    for key, unit, k in (("switching_voltage", "V", 1.0), ("switching_force", "mN", 1e3)):
        v = out.get(key)
        if v is not None and not (isinstance(v, float) and math.isnan(v)):
            print(f"  {key.replace('_', ' ')} {v * k:.6g} {unit}")
    print(f"  wrote {csv} and {png}")
    return 0
