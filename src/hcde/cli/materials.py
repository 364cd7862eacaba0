"""``hcde materials``: the named material sets, with their sources and conditions."""

from __future__ import annotations

import textwrap

from hcde.cli import COMMANDS, common
from hcde.materials.sets import DROPPED_SETS, MATERIAL_SETS

#: the law constants a set may carry, in the order printed
LAW_CONSTANTS = ("jm", "c2_fraction", "k2", "k3")


def register(sub) -> None:
    p = sub.add_parser(
        "materials", help=COMMANDS["materials"],
        description="List the named material parameter sets that a design file can use as "
                    "material = \"NAME\": the law, shear modulus, permittivity, source, test "
                    "conditions and what was checked; viscoelastic sets also list their "
                    "viscous branches (shear_modulus [Pa], relaxation_time [s]), which enter "
                    "only the time integration. --json prints a list of objects in SI. The "
                    "sets dropped for want of a readable source are listed last, with why.")
    p.add_argument("--json", action="store_true", help="print the sets as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    described = [s.describe() for s in MATERIAL_SETS.values()]
    if args.json:
        common.print_json(described)
        return 0
    wrap = textwrap.TextWrapper(width=96, initial_indent=" " * 4, subsequent_indent=" " * 6)
    for d in described:
        constants = "".join(f", {k} = {d[k]:.4g}" for k in LAW_CONSTANTS if k in d)
        slope = d["relative_permittivity_per_prestretch"]
        permittivity = (f"{d['relative_permittivity']:g}" if not slope else
                        f"{d['relative_permittivity']:g} {'+-'[slope < 0]} {abs(slope):g} x "
                        "(prestretch - 1)")
        print(f"{d['name']}: {d['elastomer']}; {d['law']}{constants}, "
              f"shear_modulus = {d['shear_modulus'] / 1e3:.5g} kPa, "
              f"relative_permittivity = {permittivity}")
        visco = d["viscoelastic"]
        if visco is not None:
            branches = ", ".join(f"({b['shear_modulus'] / 1e3:g} kPa, {b['relaxation_time']:g} s)"
                                 for b in visco["branches"])
            print(wrap.fill(f"viscous branches (G_i, tau_i): {branches}; equilibrium branch "
                            f"published as {visco['equilibrium_law']}"))
        for key in ("source", "conditions", "verification"):
            print(wrap.fill(f"{key}: {d[key]}"))
    for name, reason in DROPPED_SETS.items():
        print(f"{name}: dropped")
        print(wrap.fill(f"why: {reason}"))
    return 0
