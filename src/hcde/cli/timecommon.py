"""Pieces the time-dependent commands share: the actuator, the limit reports, the outputs."""

from __future__ import annotations

from hcde.cli import common
from hcde.cli.drive import csv_text
from hcde.io.data import output_directory, write_output
from hcde.io.timejson import time_json
from hcde.membrane.model import DEFAULT_STEPS
from hcde.plotting.time import save
from hcde.time import reports
from hcde.time.checks import row_status
from hcde.time.creep import ViscoelasticActuator


def viscoelastic_actuator(args, design=None):
    """(design, ViscoelasticActuator, breakdown field or None) from the parsed options
    (``design``: this design instead of the options' design file)."""

    if design is None:
        design = common.load_design_arg(args)
    va = ViscoelasticActuator(design, steps=DEFAULT_STEPS if args.steps is None else args.steps)
    bf = (None if args.breakdown_field is None
          else common.quantity(args.breakdown_field, "field", "--breakdown-field"))
    return design, va, bf


def limit_reports(va, result, args, command: str) -> dict:
    """``instantaneous`` and ``relaxed`` of a run in the form of ``hcde solve --json``
    (:func:`hcde.time.reports.limit_reports`), with the options' breakdown field."""
    bf = (None if args.breakdown_field is None
          else common.quantity(args.breakdown_field, "field", "--breakdown-field"))
    return reports.limit_reports(va, result, command, breakdown_field=bf)


def finish(args, out: dict, result, stem: str, plot, header: str, limit_text, columns, *,
           design) -> int:
    """Write DIR/STEM.csv and .png with ``--out``; print the JSON, or a text table.

    ``limit_text(state)`` says what a limit state is (e.g. its force); ``columns`` is a
    list of (title, width, values, format) for the table beside time and status; the JSON
    has the normalised twins in the units of ``design`` (:func:`time_json`).
    """
    # a row without a finite value never reads "ok" or blank (hcde.time.checks.row_status)
    out["status"] = row_status(out.get("status"), *[values for _, _, values, _ in columns])
    if args.out is not None:

        folder = output_directory(args.out)
        csv, png = folder / f"{stem}.csv", folder / f"{stem}.png"
        write_output(csv, csv_text(result.columns()))
        save(plot(result).figure, png)
        out["files"] = {"csv": str(csv), "png": str(png)}
    if args.json:
        common.print_json(time_json(out, design))
        return 0
    print(header)
    for name, state in (("glassy (t = 0+)", result.instantaneous),
                        ("relaxed (t -> inf)", result.relaxed)):
        print(f"  {name:20s} {'none' if state is None else limit_text(state)}")
    if "snap_through_time" in out and stem == "creep":
        snap = out["snap_through_time"]
        print(f"  {'snap-through time':20s} "
              + ("none within the times asked" if snap is None else f"{snap:.6g} s"))
    ff = result.first_failure
    print(f"  {'first failure':20s} " + ("none" if ff is None else
                                         f"{ff['kind']} at t = {ff['time']:.6g} s"))
    print(f"  {'time [s]':>14s} " + " ".join(f"{title:>{width}s}" for title, width, _, _ in columns)
          + f" {'status':>10s}")
    status = out["status"]
    for i, t in enumerate(result.time):
        cells = " ".join(format(values[i], f"{width}{fmt}") for _, width, values, fmt in columns)
        print(f"  {t:14.6g} {cells} {status[i]:>10s}")
    if "files" in out:
        print(f"  wrote {out['files']['csv']} and {out['files']['png']}")
    return 0
