"""``hcde fit``: design constants from bench data, with intervals and a report."""

from __future__ import annotations

import math

from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.fitting.static import fit, model_curves
from hcde.fitting.time import parameter_kind, time_curve, time_fit
from hcde.io.config import KEY_KINDS, dump_design
from hcde.io.data import StagedOutputs, TimeSeriesData, read_measurements
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting import fit as fit_figures
from hcde.plotting.fit import plot_fit, plot_time_fit
from hcde.results import CSV_FLOAT_FORMAT
from hcde.units import format_quantity


def register(sub) -> None:
    p = sub.add_parser(
        "fit", help=COMMANDS["fit"],
        description="Least-squares fit of design-file constants to a measured CSV file "
                    "(voltage-stroke: 'voltage [kV], stroke [mm]'; stroke-force: "
                    "'stroke [mm], force [mN]'; voltage-force; or all three columns for a "
                    "joint fit). Writes DIR/fit.json, DIR/fit.png, DIR/fitted_design.toml and "
                    "DIR/residuals.csv, all or none. A voltage-stroke fit of shear_modulus "
                    "with the permittivity given fits the mu that sets sqrt(mu/eps), as in "
                    "the paper. Rows of DATA.csv whose status is not ok, or with empty "
                    "cells (as hcde experiment writes past the maximum voltage), are skipped "
                    "and counted. --json prints status, message, each constant NAME (SI) "
                    "with NAME_ci95, rms_residual (SI for one data set; for joint data the "
                    "RMS of the residuals divided by each data set's sigma, dimensionless), "
                    "rms_by_dataset (SI: m for stroke, N for force), skipped_rows and "
                    "skipped. A time series ('time [s]' with 'stroke [mm]': creep under a "
                    "step voltage held from t = 0, given by --voltage or a constant 'voltage "
                    "[kV]' column; or 'force [mN]': force relaxation under a punch held at "
                    "--punch-displacement) fits the viscous branches instead: the moduli and "
                    "relaxation times of --branches (and the design keys of --fit, e.g. "
                    "shear_modulus, the equilibrium branch), named branch_1.shear_modulus, "
                    "branch_1.relaxation_time, ...; a relaxation time outside the data's time "
                    "window, or an interval spanning more than a factor 10, is reported "
                    "not identifiable.")
    p.usage = ("hcde fit [DESIGN.toml] DATA.csv (--fit NAME,... | --branches ...) --out DIR "
               "[options]")
    p.add_argument("files", nargs="+", metavar="[DESIGN.toml] DATA.csv",
                   help="the known design (the built-in Table 1 actuator if omitted), then the "
                        "measured data with units in the headers")
    # deprecated: the design by option, from before fit took it by position like the others
    p.add_argument("--design", dest="design_option", default=None, metavar="DESIGN.toml",
                   help="deprecated alias of the positional DESIGN.toml")
    p.add_argument("--fit", default=None, metavar="NAME,...",
                   help="design-file keys to fit: shear_modulus, relative_permittivity, "
                        "field_unit, jm, prestretch, apex_height (top./bottom. prefixes "
                        "allowed); required for bench data, optional for a time series")
    p.add_argument("--initial", default=None, metavar="NAME=VALUE,...",
                   help="starting values with units, e.g. 'shear_modulus=14kPa', or for a "
                        "time series 'branch_1.relaxation_time=2s,branch_1.shear_modulus=30kPa' "
                        "(default: the design's)")
    p.add_argument("--out", required=True, type=common.out_path, metavar="DIR",
                   help="directory for the report files")
    p.add_argument("--bootstrap", type=common.limited("bootstrap"), default=0, metavar="N",
                   help="also percentile intervals from N case-resampled refits")
    p.add_argument("--seed", type=common.limited("seed"), default=0, help="seed of the bootstrap (default 0)")
    p.add_argument("--force-at", choices=("stroke", "voltage"), default="stroke",
                   help="joint data: model each force at the row's measured stroke (the punch "
                        "held where the stroke was read; default) or at the model's free "
                        "stroke at the row's voltage (stroke readings with errors of their own)")
    t = p.add_argument_group("time series (creep or force relaxation)")
    t.add_argument("--branches", default=None, metavar="N|SET[:i,j]",
                   help="the viscous branches: N free branches (starting from the design's "
                        "when it has N, else spread over the data's time window), or a "
                        "parameter set (hossain2012, wang2016) or 'design', all free or only "
                        "the branches listed, e.g. 'hossain2012:1,2' (default: the design's "
                        "branches, all free)")
    t.add_argument("--voltage", default=None,
                   help="the step voltage held from t = 0 (e.g. '2.6 kV'; or a constant "
                        "voltage column); for force relaxation the held voltage (default 0)")
    t.add_argument("--punch-displacement", default=None,
                   help="force relaxation: the punch face below the rest apex, pressed at "
                        "t = 0 and held (e.g. '0.8 mm')")
    t.add_argument("--per-decade", type=common.limited("per_decade"), default=10,
                   help="creep: model time steps per decade, fixed by the data so that the "
                        "model is smooth in the parameters (default 10)")
    t.add_argument("--rtol", type=common.limited("rtol"), default=1e-6,
                   help="force relaxation: tolerance of the adaptive time stepper "
                        "(default 1e-6)")
    p.add_argument("--max-nfev", type=common.limited("max_nfev"), default=200,
                   help="model evaluations allowed to the optimiser (default 200)")
    common.add_common_options(p, normalized=False)
    p.set_defaults(func=run)


def parse_names(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in (text or "").split(",") if t.strip())
    if not names:
        raise ConfigError("--fit: give design-file keys such as 'shear_modulus' or "
                          "'field_unit,apex_height'")
    return names


def parse_initial(text: str | None) -> dict:
    out = {}
    if not text:
        return out
    for item in text.split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ConfigError(f"--initial: expected NAME=VALUE, got {item.strip()!r}")
        base = key.rpartition(".")[2]
        if base not in KEY_KINDS:
            raise ConfigError(f"--initial: {key}: unknown design key")
        out[key] = common.quantity(value.strip(), KEY_KINDS[base], f"--initial {key}")
    return out


def _summary_lines(result) -> list[str]:
    lines = [f"fit of {', '.join(result.names)} to {result.data.source} "
             f"({result.data.kind}, {result.n_points} points): {result.status}"]
    for name in result.names:
        kind = KEY_KINDS[name.rpartition(".")[2]]
        lo, hi = result.ci95[name]

        def fmt(x, kind=kind):
            return format_quantity(float(f"{x:.6g}"), kind)

        text = f"  {name:24s} {fmt(result.values[name])}   95% CI [{fmt(lo)}, {fmt(hi)}]"
        if result.ci95_bootstrap is not None:
            blo, bhi = result.ci95_bootstrap[name]
            text += f"   bootstrap [{fmt(blo)}, {fmt(bhi)}]"
        lines.append(text)
    for k, v in result.rms_by_dataset.items():
        unit = {"stroke": ("um", 1e6), "force": ("mN", 1e3), "force_v": ("mN", 1e3)}[k]
        lines.append(f"  rms residual ({k}) {v * unit[1]:.4g} {unit[0]}")
    if result.data.skipped:
        lines.append(f"  {result.data.skipped_message()}")
    return lines


def design_and_data(args) -> None:
    """Set ``args.design`` and ``args.data`` from ``[DESIGN.toml] DATA.csv`` (and the
    deprecated ``--design``, noted on stderr)."""
    *design, args.data = args.files
    if len(design) > 1:
        raise ConfigError(f"fit: expected [DESIGN.toml] DATA.csv, got {' '.join(args.files)}")
    if args.design_option is not None:
        if design:
            raise ConfigError("fit: give the design once, by position (--design is deprecated)")
        common.NOTES.append("hcde: note: fit --design is deprecated; give the design by "
                            "position: hcde fit DESIGN.toml DATA.csv")
        design = [args.design_option]
    args.design = design[0] if design else None


_TIME_OPTIONS = ("branches", "voltage", "punch_displacement")


def run(args) -> int:
    design_and_data(args)
    if args.bootstrap < 0:
        raise ConfigError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    if args.max_nfev < 1:
        raise ConfigError(f"--max-nfev must be >= 1, got {args.max_nfev}")
    data = read_measurements(args.data)
    if isinstance(data, TimeSeriesData):
        return run_time(args, data)
    given = [o for o in _TIME_OPTIONS if getattr(args, o) is not None]
    if given:
        flags = ", ".join("--" + o.replace("_", "-") for o in given)
        raise ConfigError(f"{flags}: for time series ('time [s]' with 'stroke [mm]' or "
                          f"'force [mN]'); {args.data} is bench data ({data.kind})")
    names = parse_names(args.fit)
    initial = parse_initial(args.initial)
    design = common.load_design_arg(args)
    bar = common.progress_bar(args.bootstrap, "bootstrap") if args.bootstrap else None
    try:
        result = fit(data, design, names, initial=initial, bootstrap=args.bootstrap,
                     seed=args.seed, steps=DEFAULT_STEPS if args.steps is None else args.steps,
                     max_nfev=args.max_nfev, force_at=args.force_at, throw=True,
                     progress=(lambda i, n: bar.update(1)) if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    # everything is computed before the first file appears; StagedOutputs writes all or none

    curves = model_curves(result.design, data, datasets=tuple(result.rms_by_dataset),
                          steps=DEFAULT_STEPS if args.steps is None else args.steps)
    return write_report(args, result, plot_fit(result, curves), _summary_lines)


def write_report(args, result, fig, summary_lines) -> int:
    """DIR/fit.json, fit.png, fitted_design.toml and residuals.csv, all or none; then the
    summary (JSON, or ``summary_lines(result)`` as text)."""

    with StagedOutputs(args.out) as stage:
        stage.write_text("fit.json", result.to_json())
        fit_figures.save_figure(fig, stage.path("fit.png"))
        stage.write_text("fitted_design.toml", dump_design(result.design))
        stage.write_text("residuals.csv",
                         result.residuals.to_csv(index=False, float_format=CSV_FLOAT_FORMAT))
    if args.json:
        common.print_json(result.summary())
    else:
        print("\n".join(summary_lines(result)))
        print(f"  wrote {args.out}/fit.json, fit.png, fitted_design.toml, residuals.csv")
    return 0


def parse_time_initial(text: str | None) -> dict:
    """``--initial`` for a time fit: branch parameters (branch_1.relaxation_time=1s) and
    design keys, each with a unit."""
    out = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ConfigError(f"--initial: expected NAME=VALUE, got {item.strip()!r}")
        if key.startswith("branch_"):
            kind = "time" if key.endswith(".relaxation_time") else "pressure"
            if not key.endswith((".relaxation_time", ".shear_modulus")):
                raise ConfigError(f"--initial: {key}: a branch parameter is "
                                  "branch_N.shear_modulus or branch_N.relaxation_time")
            out[key] = common.quantity(value.strip(), kind, f"--initial {key}")
        else:
            out.update(parse_initial(item))
    return out


def _time_summary_lines(result) -> list[str]:
    t0, t1 = result.data.window
    lines = [f"fit of {', '.join(result.names)} to {result.data.source} ({result.kind}, "
             f"{result.n_points} points from {t0:.4g} s to {t1:.4g} s): {result.status}"]
    norm = result.normalized()
    for name in result.names:
        kind = parameter_kind(name)
        lo, hi = result.ci95[name]

        def fmt(x, kind=kind):
            return format_quantity(float(f"{x:.6g}"), kind)

        text = f"  {name:30s} {fmt(result.values[name])}   95% CI [{fmt(lo)}, {fmt(hi)}]"
        if result.ci95_bootstrap is not None:
            blo, bhi = result.ci95_bootstrap[name]
            text += f"   bootstrap [{fmt(blo)}, {fmt(bhi)}]"
        if f"{name}_normalized" in norm:
            text += f"   (G/mu = {norm[name + '_normalized']:.4g})"
        lines.append(text)
    for name, why in result.not_identifiable.items():
        lines.append(f"  not identifiable: {name}: {why}")
    unit = ("um", 1e6) if result.kind == "creep" else ("mN", 1e3)
    lines.append(f"  rms residual {result.rms_residual * unit[1]:.4g} {unit[0]}   "
                 f"({result.nfev} model evaluations, {result.elapsed:.3g} s)")
    if result.data.skipped:
        lines.append(f"  {result.data.skipped_message()}")
    return lines


def run_time(args, data) -> int:
    """``hcde fit`` on a time series: the viscous branches."""

    if args.per_decade < 1:
        raise ConfigError(f"--per-decade must be >= 1, got {args.per_decade}")
    if not (math.isfinite(args.rtol) and 0 < args.rtol < 1):
        raise ConfigError(f"--rtol must be in (0, 1), got {args.rtol!r}")
    names = tuple(t.strip() for t in (args.fit or "").split(",") if t.strip())
    initial = parse_time_initial(args.initial)
    voltage = common.quantity(args.voltage, "voltage", "--voltage")
    punch = common.quantity(args.punch_displacement, "length", "--punch-displacement")
    design = common.load_design_arg(args)
    steps = DEFAULT_STEPS if args.steps is None else args.steps
    bar = common.progress_bar(args.bootstrap, "bootstrap") if args.bootstrap else None
    try:
        result = time_fit(data, design, branches=args.branches, parameters=names,
                          voltage=voltage, punch_displacement=punch, initial=initial,
                          bootstrap=args.bootstrap, seed=args.seed, steps=steps,
                          per_decade=args.per_decade, rtol=args.rtol, max_nfev=args.max_nfev,
                          throw=True,
                          progress=(lambda i, n: bar.update(1)) if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    curve = time_curve(result, steps=steps, per_decade=args.per_decade, rtol=args.rtol)
    return write_report(args, result, plot_time_fit(result, curve), _time_summary_lines)
