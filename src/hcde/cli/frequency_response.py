"""``hcde frequency-response``: the small-signal stroke per volt about a biased state."""

from __future__ import annotations

import math

import numpy as np

from hcde import limits
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import output_directory
from hcde.materials.fluids import fluid as named_fluid
from hcde.plotting.frequency import plot_bode
from hcde.plotting.paths import save
from hcde.time import frequency_response, parameter_set
from hcde.time.oscillator import branches_message
from hcde.time.stokes import DEFAULT_MESH
from hcde.units import unit_registry


def register(sub) -> None:
    p = sub.add_parser(
        "frequency-response", help=COMMANDS["frequency_response"],
        description="Linearise the actuator about the free state at --bias, its viscous "
                    "branches relaxed there, and give the stroke per volt, magnitude and "
                    "phase: the history membranes linearised with each branch's complex "
                    "stiffness (the design's own branches, from its material set or "
                    "[[membrane.branches]]), the membranes' and the fluid's inertia and the "
                    "fluid's damping from its unsteady Stokes flow in the deformed lens (a "
                    "Rayleigh-Ritz degree of freedom: the fluid volume moved), and the "
                    "source's resistance.",
        usage="hcde frequency-response [DESIGN.toml] --bias V (--frequencies F1 F2 ... | "
              "--from F --to F --points N) [--json] [--out DIR]")
    common.add_design_argument(p)
    p.add_argument("--bias", required=True, help="bias voltage on the bottom membrane ('3 kV')")
    p.add_argument("--frequencies", nargs="+", default=None, metavar="F",
                   help="frequencies (Hz if no unit: '10', '1 kHz')")
    p.add_argument("--from", dest="f_from", default=None, help="lowest frequency of a log grid")
    p.add_argument("--to", dest="f_to", default=None, help="highest frequency of a log grid")
    p.add_argument("--points", type=common.limited("frequencies"), default=200,
                   help="points of the log grid (default 200)")
    add_inertia_options(p)
    p.add_argument("--viscoelastic", default=None, metavar="SET",
                   help="the viscous branches of a published set (e.g. hossain2012) on both "
                        "membranes in place of the design's own (the output says what it "
                        "replaced)")
    p.add_argument("--source-resistance", default="0 ohm",
                   help="the voltage source's series resistance (e.g. '1 MOhm'; default 0)")
    p.add_argument("--mesh", type=int, nargs=2, default=None, metavar=("COLUMNS", "LAYERS"),
                   help="lens mesh of the fluid before its wall grading (default 64 8)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for frequency_response.png and frequency_response.csv")
    p.add_argument("--steps", type=common.limited("steps"), default=None,
                   help="RK4 steps per membrane (default 120; error ~ steps^-4)")
    p.set_defaults(func=run)


def add_inertia_options(p) -> None:
    """The options of the membranes' and the fluid's inertia and the fluid's viscosity, read
    by :func:`fluid_options` and ``--membrane-density``'s :func:`si_value` (also ``drive
    --dynamic``'s)."""
    p.add_argument("--membrane-density", default=None,
                   help="membranes' density (kg/m^3 if no unit; default: the design's, else 960)")
    p.add_argument("--fluid", default=None, metavar="NAME",
                   help="a named fluid for the density and viscosity (silicone-grease, water, "
                        "silicone-oil-100cst, ...; hcde materials lists them)")
    p.add_argument("--fluid-density", default=None,
                   help="fluid's density (kg/m^3 if no unit; default: the design's, else 1000)")
    p.add_argument("--fluid-viscosity", default=None,
                   help="fluid's viscosity (Pa s if no unit, e.g. '100 Pa s'; default: the "
                        "design's, else 1e-3)")


def si_value(text, unit: str, name: str) -> float | None:
    """A value in ``unit`` from a plain number or text with a unit of the same dimension."""
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        # lazy: pint costs ~0.2 s at import, and only text with units needs it
        from pint.errors import PintError

        ureg = unit_registry()
        try:
            q = ureg.Quantity(str(text))
            v = float(q.to(unit).magnitude)
        except (PintError, ValueError, TypeError, AttributeError):
            raise ConfigError(f"{name}: expected a number in {unit} or a quantity with a unit "
                              f"of the same kind, got {text!r}") from None
    if not math.isfinite(v) or v < 0.0:
        raise ConfigError(f"{name}: must be finite and >= 0 {unit}, got {text!r}")
    return v


def frequencies_from_args(args):
    grid = args.f_from is not None or args.f_to is not None
    if (args.frequencies is None) == (not grid):
        raise ConfigError("give either --frequencies F1 F2 ... or --from F --to F [--points N]")
    if args.frequencies is not None:
        return np.array([si_value(f, "Hz", "--frequencies") for f in args.frequencies])
    if args.f_from is None or args.f_to is None:
        raise ConfigError("a frequency grid needs both --from and --to")
    lo, hi = si_value(args.f_from, "Hz", "--from"), si_value(args.f_to, "Hz", "--to")
    if not 0.0 < lo < hi:
        raise ConfigError(f"--from and --to: need 0 < from < to, got {lo:g} Hz and {hi:g} Hz")
    if args.points < 2:
        raise ConfigError(f"--points: a log grid needs at least 2 points, got {args.points}")
    return np.logspace(math.log10(lo), math.log10(hi), args.points)


def fluid_options(args, design) -> dict:
    """fluid_density and fluid_viscosity from --fluid, --fluid-density, --fluid-viscosity
    (None: the design's)."""
    density = si_value(args.fluid_density, "kg/m^3", "--fluid-density")
    viscosity = si_value(args.fluid_viscosity, "Pa*s", "--fluid-viscosity")
    if args.fluid is not None:
        named = named_fluid(args.fluid)
        density = named.density if density is None else density
        viscosity = named.viscosity if viscosity is None else viscosity
    return {"fluid_density": density, "fluid_viscosity": viscosity}


def run(args) -> int:
    freqs = frequencies_from_args(args)
    bias = common.quantity(args.bias, "voltage", "--bias")
    mesh = DEFAULT_MESH
    if args.mesh is not None:
        mesh = (limits.check("mesh_columns", args.mesh[0], "--mesh COLUMNS"),
                limits.check("mesh_layers", args.mesh[1], "--mesh LAYERS"))
    resistance = common.quantity(args.source_resistance, "resistance", "--source-resistance")
    if not resistance >= 0.0:
        raise ConfigError(f"--source-resistance: must be >= 0 ohm, got {args.source_resistance!r}")
    act = common.make_actuator(args)
    branches, replaced = None, None
    if args.viscoelastic is not None:
        branches = parameter_set(args.viscoelastic).branches
        replaced = branches_message(act.design, branches, args.viscoelastic)
    resp = frequency_response(
        act, bias, freqs, membrane_density=si_value(args.membrane_density, "kg/m^3", "--membrane-density"),
        branches=branches, mesh=mesh, source_resistance=resistance,
        **fluid_options(args, act.design))
    if replaced is not None:
        resp.messages.insert(0, replaced)
    out = common.with_normalized_twins({"design": act.design.name, **resp.to_dict()}, act.design,
                                       NORMALIZED_UNITS)
    out["branches"] = branch_report(resp, args.viscoelastic)
    if args.viscoelastic is not None:
        out["viscoelastic"] = args.viscoelastic
    if args.out is not None:
        out["files"] = _write(resp, args.out)
    if args.json:
        common.print_json(out)
        return 0
    print(f"design: {act.design.name}  bias {common.shown(resp.bias, 'voltage')}")
    for key, (unit, factor) in TEXT.items():
        v = out[key]
        text = ("null" if v is None or (isinstance(v, float) and not math.isfinite(v))
                else f"{v * factor:.6g}")
        print(f"  {key:22s} {text} {unit}".rstrip())
    for m in out["messages"]:
        print(f"  note: {m}")
    if "files" in out:
        print(f"  wrote {out['files']['csv']} and {out['files']['png']}")
    return 0


def branch_report(resp, override) -> dict:
    """The branches each membrane carried, and where they came from."""
    s = resp.oscillator.signal
    out = {"source": "design" if override is None else f"--viscoelastic {override}"}
    for side, m in (("top", s.top), ("bottom", s.bottom)):
        mu = m.design.shear_modulus
        out[side] = [{"shear_modulus": float(g * mu), "relaxation_time": float(t)}
                     for g, t in zip(m.g, m.tau)]
    return out


#: the summary's lines of the text output: key -> (unit, factor from SI); mm, kV, mN as in
#: every command's text (the JSON stays SI)
TEXT = {
    "static_gain": ("mm/kV", 1e6), "static_gain_fd": ("mm/kV", 1e6),
    "glassy_gain": ("mm/kV", 1e6), "resonance_frequency": ("Hz", 1.0),
    "natural_frequency": ("Hz", 1.0), "bandwidth_3db": ("Hz", 1.0),
    "quality_factor": ("", 1.0), "effective_mass": ("g", 1e3), "fluid_mass": ("g", 1e3),
    "membrane_mass": ("g", 1e3), "stiffness": ("mN/mm", 1.0),
    "glassy_stiffness": ("mN/mm", 1.0), "damping": ("mN s/mm", 1.0), "drive": ("mN/kV", 1e6),
}

#: the keys of the JSON that have a normalised twin, with their unit as a function of the
#: design (the paper's units: A, H sqrt(mu/eps), mu A H); frequencies, masses and times have
#: none, as the normalisation of the quasi-static equations has no time scale
NORMALIZED_UNITS = {
    "bias": lambda d: d.bottom.voltage_unit,
    "stroke_gain": lambda d: d.top.length_unit / d.bottom.voltage_unit,
    "static_gain": lambda d: d.top.length_unit / d.bottom.voltage_unit,
    "static_gain_fd": lambda d: d.top.length_unit / d.bottom.voltage_unit,
    "glassy_gain": lambda d: d.top.length_unit / d.bottom.voltage_unit,
    "stiffness": lambda d: d.top.force_unit / d.top.length_unit,
    "glassy_stiffness": lambda d: d.top.force_unit / d.top.length_unit,
    "drive": lambda d: d.top.force_unit / d.bottom.voltage_unit,
}


def _write(resp, directory) -> dict:
    folder = output_directory(directory)
    csv, png = folder / "frequency_response.csv", folder / "frequency_response.png"
    with np.errstate(invalid="ignore"):
        table = np.column_stack([resp.frequency, resp.stroke_gain, resp.phase,
                                 resp.gain.real, resp.gain.imag])
    header = "frequency [Hz],stroke_gain [m/V],phase [deg],gain_real [m/V],gain_imag [m/V]"
    try:
        np.savetxt(csv, table, delimiter=",", header=header, comments="", fmt="%.10g")
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(csv)) from None
    ax, _ = plot_bode(resp)
    save(ax.figure, png)
    return {"csv": str(csv), "png": str(png)}
