"""``hcde cell DESIGN --spec braille``: a Braille cell of the design's dot against a specification.

Reports a 2 x 3 cell with the design as every dot (:mod:`hcde.analysis.cell`): whether the
footprints fit the pitch (each dot's top ring and its active ring, and any bulge outside
its ring), the voltage and peak true field per dot at full travel, the holding force
against the specification's least force with the margin, and what would close the gap
(the modulus, thickness and voltage needed, from the model's scaling, checked by solving).
The specification is ``--spec`` (``braille``, ``braille/standard``) or the design file's
``[spec]`` table (``braille = "standard"``); ``hcde cell --list`` shows the named ones with
their sources. Exit status 0 when the cell meets the specification, 3 when it does not.
"""

from __future__ import annotations

import argparse

from hcde.analysis.cell import cell_lines, cell_report
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.specs import SPECS, named_spec


def register(sub) -> None:
    p = sub.add_parser("cell", help=COMMANDS["cell"],
                       description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    common.add_design_argument(p)
    p.add_argument("--spec", default=None, metavar="KIND[/NAME]",
                   help="the specification, e.g. braille (= braille/standard); default: the "
                        "design file's [spec] table")
    p.add_argument("--breakdown-field", default=None, metavar="E",
                   help="breakdown field, e.g. '1e8 V/m': the field per dot is checked against "
                        "it, and the gap also closed with the field at that limit")
    p.add_argument("--list", action="store_true",
                   help="list the named specifications with their sources and exit")
    common.add_common_options(p, normalized=False)
    p.set_defaults(func=run)


def _spec_of(args, design):
    if args.spec is not None:
        return named_spec(args.spec)
    if design.spec:
        kind, name = design.spec[0]
        return named_spec(kind, name)
    raise ConfigError("--spec: give the specification (e.g. --spec braille), or name it in the "
                      "design file: [spec] braille = \"standard\"")


def run(args) -> int:
    if args.list:
        return _list(args)
    design = common.load_design_arg(args)
    spec = _spec_of(args, design)
    breakdown = (None if args.breakdown_field is None else
                 common.quantity(args.breakdown_field, "field", "--breakdown-field"))
    act = common.make_actuator(args)
    report = cell_report(act, spec, breakdown_field=breakdown)
    if args.json:
        common.print_json(report)
    else:
        print("\n".join(cell_lines(report)))
    return 0 if report["meets"] else 3


def _list(args) -> int:
    specs = [spec.describe() for spec in SPECS.values()]
    if args.json:
        common.print_json(specs)
        return 0
    for s in specs:
        print(f"{s['kind']}/{s['name']}: dot {s['dot_height'] * 1e3:g} mm high, base "
              f"{s['base_diameter'] * 1e3:g} mm, pitch {s['dot_pitch'] * 1e3:g} mm, cells "
              f"{s['cell_pitch'] * 1e3:g} mm, lines {s['line_pitch'] * 1e3:g} mm, "
              f"{s['columns']} x {s['rows']} dots, least holding force "
              f"{s['min_holding_force'] * 1e3:g} mN")
        by_source: dict = {}
        for key, src in s["sources"].items():
            by_source.setdefault((src["citation"], src["check"], src["note"]), []).append(key)
        for (citation, check, note), keys in by_source.items():
            print(f"  {', '.join(keys)} [{check}]: {citation}" + (f" ({note})" if note else ""))
    return 0
