"""``hcde envelope``: which failure mode comes first, over fluid volume and voltage."""

from __future__ import annotations

import math

import numpy as np

from hcde.analysis.equilibria import design_total_volume
from hcde.analysis.failure import KINDS, BreakdownField, failure_column, failure_map
from hcde.cli import COMMANDS, common
from hcde.errors import ConfigError
from hcde.io.data import output_directory
from hcde.plotting.stability import plot_failure_map, save
from hcde.results import CSV_FLOAT_FORMAT


def register(sub) -> None:
    p = sub.add_parser(
        "envelope", help=COMMANDS["envelope"],
        description="For each fluid volume, follow the voltage branch from the stable rest "
                    "state and find where each failure margin (electrical breakdown, loss of "
                    "tension, rupture by a stretch limit, the material's locking, "
                    "electromechanical instability of the material, snap-through at the "
                    "maximum voltage) first reaches zero. Writes DIR/envelope.png, "
                    "DIR/envelope.csv (one row per cell) and DIR/envelope_onsets.csv.")
    common.add_design_argument(p)
    p.add_argument("--breakdown-field", default=None,
                   help="breakdown field of the active membrane (e.g. '2e8 V/m'); with "
                        "--breakdown-exponent, E_B = value * (l1 l2)^exponent")
    p.add_argument("--breakdown-exponent", type=float, default=0.0,
                   help="power of the areal stretch in the breakdown field (default 0)")
    p.add_argument("--stretch-limit", type=float, default=None,
                   help="largest allowed principal stretch (rupture)")
    p.add_argument("--points", type=common.limited("points"), default=50,
                   help="cells along each axis (default 50)")
    p.add_argument("--volumes", nargs=2, default=None, metavar=("LO", "HI"),
                   help="range of the total fluid volume (e.g. '200 mm^3' '2000 mm^3'); "
                        "default 20 %% to 200 %% of the design's")
    p.add_argument("--voltage-max", default=None,
                   help="top of the voltage axis (default 1.25 x the largest maximum voltage)")
    p.add_argument("--start", choices=("up", "down"), default="up",
                   help="rest state of a bistable column: higher or lower top apex (default up)")
    p.add_argument("--workers", type=common.limited("workers"), default=2, help="processes (default 2)")
    p.add_argument("--x-axis", choices=("volume", "height"), default="volume",
                   help="abscissa of the figure: total fluid volume or rest apex height")
    p.add_argument("--out", default=".", type=common.out_path, metavar="DIR",
                   help="directory for the map files (default: .)")
    common.add_common_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    if args.points < 2:
        raise ConfigError(f"--points must be >= 2, got {args.points}")
    if args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    act = common.make_actuator(args)
    d = act.design
    n = args.normalized
    bf = None
    if args.breakdown_field is not None:
        e0 = common.quantity(args.breakdown_field, "field", "--breakdown-field", normalized=n)
        if n:
            e0 *= d.bottom.field_unit
        if not e0 > 0:
            raise ConfigError("--breakdown-field must be positive")
        bf = BreakdownField(e0=e0, exponent=args.breakdown_exponent)
    volumes = None
    if args.volumes is not None:
        lo, hi = (common.quantity(t, "volume", "--volumes", normalized=n) for t in args.volumes)
        if not n:
            lo, hi = lo / d.top.volume_unit, hi / d.top.volume_unit
        if not 0 < lo < hi:
            raise ConfigError("--volumes: give 0 < LO < HI")
        volumes = np.linspace(lo, hi, args.points)
    voltages = None
    if args.voltage_max is not None:
        vmax = common.quantity(args.voltage_max, "voltage", "--voltage-max", normalized=n)
        if not n:
            vmax /= d.bottom.voltage_unit
        if not vmax > 0:
            raise ConfigError("--voltage-max must be positive")
        voltages = np.linspace(0.0, vmax, args.points)
    bar = common.progress_bar(args.points, "envelope")
    try:
        fmap = failure_map(act, volumes=volumes, voltages=voltages, points=args.points,
                           breakdown_field=bf, stretch_limit=args.stretch_limit,
                           start=args.start, workers=args.workers,
                           progress=lambda i, total: bar.update(1))
    finally:
        bar.close()

    folder = output_directory(args.out)
    csv, onsets, png = (folder / "envelope.csv", folder / "envelope_onsets.csv",
                        folder / "envelope.png")
    fmap.to_csv(csv)
    fmap.onsets_frame().to_csv(onsets, index=False, float_format=CSV_FLOAT_FORMAT)
    save(plot_failure_map(fmap, x=args.x_axis).figure, png)
    firsts = [fmap.first(i) for i in range(fmap.volumes.size)]
    modes: dict = {}
    for m, _ in firsts:
        modes[m] = modes.get(m, 0) + 1
    own = _own_column(act, fmap, bf, args.stretch_limit, args.start)
    out = {
        "design": d.name,
        "points": args.points,
        "breakdown_field": None if bf is None else bf.e0,
        "breakdown_exponent": args.breakdown_exponent,
        "stretch_limit": args.stretch_limit,
        "volume_range": [float(fmap.volumes[0]) * d.top.volume_unit,
                         float(fmap.volumes[-1]) * d.top.volume_unit],
        "volume_range_normalized": [float(fmap.volumes[0]), float(fmap.volumes[-1])],
        "voltage_range": [float(fmap.voltages[0]) * d.bottom.voltage_unit,
                          float(fmap.voltages[-1]) * d.bottom.voltage_unit],
        "voltage_range_normalized": [float(fmap.voltages[0]), float(fmap.voltages[-1])],
        "first_modes": modes,
        "design_first_failure": own,
        "files": {"csv": str(csv), "onsets": str(onsets), "png": str(png)},
    }
    if args.json:
        common.print_json(out)
        return 0
    print(f"design: {d.name}")
    print(f"  first failure over {fmap.volumes.size} fluid volumes: "
          + ", ".join(f"{k} x{v}" for k, v in sorted(modes.items())))
    if own is not None and own["voltage"] is not None:
        print(f"  at the design's volume: {own['mode']} at {own['voltage']:.6g} V")
    elif own is not None:
        print(f"  at the design's volume: {own['mode']}")
    print(f"  wrote {csv}, {onsets} and {png}")
    return 0


def _own_column(act, fmap, bf, stretch_limit, start):
    """The first failure at the design's own fluid volume (one more voltage path)."""

    e2_stop = float(fmap.voltages[-1]) ** 2 * (1 + 1e-9)
    onsets, _ = failure_column(act, design_total_volume(act), e2_stop, bf, stretch_limit, start)
    if np.all(np.isnan(onsets)):
        return {"mode": "no_equilibrium", "voltage": None, "voltage_normalized": None}
    row = np.where(np.isfinite(onsets), onsets, np.inf)
    k = int(np.argmin(row))
    vu = act.design.bottom.voltage_unit
    if not math.isfinite(row[k]):
        return {"mode": "none", "voltage": None, "voltage_normalized": None}
    return {"mode": KINDS[k], "voltage": float(row[k]) * vu,
            "voltage_normalized": float(row[k])}
