"""``hcde frequency-response``: the small-signal stroke per volt about a biased state."""

from __future__ import annotations

import math

import numpy as np

from hcde import limits
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import output_directory
from hcde.plotting.frequency import plot_bode
from hcde.plotting.paths import save
from hcde.time import frequency_response, parameter_set, ritz_branches
from hcde.time.fluid import DEFAULT_MESH
from hcde.units import unit_registry


def register(sub) -> None:
    p = sub.add_parser(
        "frequency-response", help=COMMANDS["frequency_response"],
        description="Linearise the actuator about the free state at --bias and give the "
                    "stroke per volt, magnitude and phase, with the membranes' and the fluid's "
                    "inertia (a Rayleigh-Ritz model on the quasi-static mode).",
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
    p.add_argument("--membrane-density", default=None,
                   help="membranes' density (kg/m^3 if no unit; default: the design's, else 960)")
    p.add_argument("--fluid-density", default=None,
                   help="fluid's density (kg/m^3 if no unit; default: the design's, else 1000)")
    p.add_argument("--fluid-viscosity", default=None,
                   help="fluid's viscosity (Pa s if no unit; default: the design's, else 1e-3)")
    p.add_argument("--viscoelastic", default=None, metavar="SET",
                   help="viscous branches of a published set on both membranes (e.g. "
                        "hossain2012), their glassy stiffness estimated on the fixed mode")
    p.add_argument("--mesh", type=int, nargs=2, default=None, metavar=("COLUMNS", "LAYERS"),
                   help="lens mesh of the fluid (default 32 8)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--out", default=None, type=common.out_path, metavar="DIR",
                   help="directory for frequency_response.png and frequency_response.csv")
    p.add_argument("--steps", type=common.limited("steps"), default=None,
                   help="RK4 steps per membrane (default 120; error ~ steps^-4)")
    p.set_defaults(func=run)


def _si(text, unit: str, name: str) -> float | None:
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
        raise ConfigError(f"{name}: must be finite and >= 0, got {text!r}")
    return v


def frequencies_from_args(args):
    grid = args.f_from is not None or args.f_to is not None
    if (args.frequencies is None) == (not grid):
        raise ConfigError("give either --frequencies F1 F2 ... or --from F --to F [--points N]")
    if args.frequencies is not None:
        return np.array([_si(f, "Hz", "--frequencies") for f in args.frequencies])
    if args.f_from is None or args.f_to is None:
        raise ConfigError("a frequency grid needs both --from and --to")
    lo, hi = _si(args.f_from, "Hz", "--from"), _si(args.f_to, "Hz", "--to")
    if not 0.0 < lo < hi:
        raise ConfigError(f"--from and --to: need 0 < from < to, got {lo:g} Hz and {hi:g} Hz")
    if args.points < 2:
        raise ConfigError(f"--points: a log grid needs at least 2 points, got {args.points}")
    return np.logspace(math.log10(lo), math.log10(hi), args.points)


def run(args) -> int:
    freqs = frequencies_from_args(args)
    bias = common.quantity(args.bias, "voltage", "--bias")
    branches = None
    if args.viscoelastic is not None:

        branches = ritz_branches(parameter_set(args.viscoelastic).branches)
    mesh = DEFAULT_MESH
    if args.mesh is not None:
        mesh = (limits.check("mesh_columns", args.mesh[0], "--mesh COLUMNS"),
                limits.check("mesh_layers", args.mesh[1], "--mesh LAYERS"))
    act = common.make_actuator(args)
    resp = frequency_response(
        act, bias, freqs, membrane_density=_si(args.membrane_density, "kg/m^3", "--membrane-density"),
        fluid_density=_si(args.fluid_density, "kg/m^3", "--fluid-density"),
        fluid_viscosity=_si(args.fluid_viscosity, "Pa*s", "--fluid-viscosity"),
        branches=branches, mesh=mesh)
    out = {"design": act.design.name, **resp.to_dict()}
    if args.viscoelastic is not None:
        out["viscoelastic"] = args.viscoelastic
    if args.out is not None:
        out["files"] = _write(resp, args.out)
    if args.json:
        common.print_json(out)
        return 0
    print(f"design: {act.design.name}  bias {resp.bias:.6g} V")
    for key, unit in (("static_gain", "m/V"), ("static_gain_fd", "m/V"), ("glassy_gain", "m/V"),
                      ("resonance_frequency", "Hz"), ("natural_frequency", "Hz"),
                      ("bandwidth_3db", "Hz"),
                      ("quality_factor", ""), ("effective_mass", "kg"), ("fluid_mass", "kg"),
                      ("membrane_mass", "kg"), ("stiffness", "N/m"), ("drive", "N/V")):
        v = out[key]
        text = "null" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.6g}"
        print(f"  {key:22s} {text} {unit}")
    for m in out["messages"]:
        print(f"  note: {m}")
    if "files" in out:
        print(f"  wrote {out['files']['csv']} and {out['files']['png']}")
    return 0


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
