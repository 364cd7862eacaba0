"""Speed and accuracy of the stability layer (issue targets in brackets).

    python benchmarks/bench_stability.py          # prints a table, exits 1 if a target is missed
    python benchmarks/bench_stability.py --json   # the same as JSON

* a bifurcation diagram of 200 fluid volumes                    [< 2 s]
* a 50 x 50 failure map (voltage x fluid volume), 2 processes   [< 30 s]
* every equilibrium at one voltage, and the ``hcde solve`` report [typically < 50 ms]
* the pitchfork against one membrane's pressure maximum and the
  maximum voltage against the core's                             [1e-6 relative]

Wall-clock on the machine that runs it; the compiled kernels are loaded
(a warm-up solve) before any timing starts.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()

    from dataclasses import replace

    import numpy as np

    from hcde import Actuator, table1_design
    from hcde.analysis.bifurcation import bifurcation_diagram, pressure_maximum, symmetric_pitchfork
    from hcde.analysis.equilibria import Load, equilibria
    from hcde.analysis.failure_map import failure_map
    from hcde.analysis.families import verify_max_voltage
    from hcde.analysis.reports import solve_report

    act = Actuator()
    act.solve(voltage=2000.0)  # warm-up: kernels loaded, voltage branch cached
    rows = []

    t = time.perf_counter()
    diagram = bifurcation_diagram(act, points=200)
    t_diagram = time.perf_counter() - t
    rows.append(("bifurcation diagram, 200 volumes [s]", t_diagram, 2.0))

    t = time.perf_counter()
    fmap = failure_map(act, points=50, breakdown_field=7e7, workers=args.workers)
    t_map = time.perf_counter() - t
    rows.append((f"failure map 50 x 50, {args.workers} processes [s]", t_map, 30.0))

    times_eq, times_rep = [], []
    for v in np.linspace(1200.0, 2900.0, 9):
        e2 = act.e2_of(float(v))
        t = time.perf_counter()
        equilibria(act, Load(e2))
        times_eq.append(time.perf_counter() - t)
        state = act.solve(voltage=float(v))
        t = time.perf_counter()
        solve_report(act, state)
        times_rep.append(time.perf_counter() - t)
    rows.append(("all equilibria at a new voltage, median [ms]",
                 1e3 * statistics.median(times_eq), 50.0))
    rows.append(("solve report (cached characteristics), median [ms]",
                 1e3 * statistics.median(times_rep), 50.0))

    pf = symmetric_pitchfork(act)
    pm = pressure_maximum(act.pair.top)
    pitchfork_err = abs(pf.value / 2 - pm.volume) / pm.volume
    rows.append(("pitchfork vs pressure maximum, relative", pitchfork_err, 1e-6))
    mv = verify_max_voltage(act)
    rows.append(("maximum voltage vs the core, relative", mv["voltage_rel_diff"], 1e-6))

    d = table1_design()
    over = Actuator(replace(d, apex_height=None, volume=300.0 * d.top.volume_unit))
    t = time.perf_counter()
    eq = equilibria(over)
    rows.append(("equilibria of the bistable actuator [ms]",
                 1e3 * (time.perf_counter() - t), 200.0))

    ok = all(value <= target for _, value, target in rows)
    if args.json:
        json.dump({"rows": [{"name": n, "value": v, "target": tg, "ok": v <= tg}
                            for n, v, tg in rows],
                   "critical_volume_normalized": diagram.critical.value,
                   "map_modes": sorted({fmap.first(i)[0] for i in range(fmap.volumes.size)}),
                   "bistable_states": len(eq), "ok": ok}, sys.stdout, indent=2)
        print()
    else:
        width = max(len(n) for n, _, _ in rows)
        for name, value, target in rows:
            flag = "ok" if value <= target else "MISSED"
            print(f"{name:<{width}}  {value:12.4g}   (target {target:g})  {flag}")
        print(f"critical volume {diagram.critical.value:.8g} A^3, "
              f"{len(eq)} equilibria at 300 A^3")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
