"""Speed and accuracy of a creep curve (issue target in brackets).

    python benchmarks/bench_creep.py            # prints a table, exits 0
    python benchmarks/bench_creep.py --json     # the same as JSON

* a creep curve of 200 output times over six decades (1 ms to 1000 s), the
  Table 1 actuator with the Hossain et al. (2012) VHB 4910 branches at 2.5 kV,
  default rtol 1e-5, BDF2, median of 5 runs after compilation   [< 0.5 s]
  (the glassy state that starts the time course is included; the direct
  relaxed state is not, ``limits=False``)
* its error against a run at rtol 1e-7 (the issue's time-course target 5e-4),
  and the time and error at rtol 1e-4

Timings are wall-clock on the machine that runs them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    from hcde.design import table1_design
    from hcde.materials.viscous_sets import parameter_set
    from hcde.time.creep import ViscoelasticActuator

    ps = parameter_set("hossain2012")
    design = table1_design().with_membranes(branches=ps.branches, shear_modulus=ps.shear_modulus)
    times = np.geomspace(1e-3, 1e3, 200)
    voltage = 2500.0

    def fresh():
        va = ViscoelasticActuator(design)
        va.rest()  # the rest state and the initial history: part of setting up the design
        return va

    fresh().creep(voltage, times, limits=False)  # compile
    runs = []
    for _ in range(5):
        va = fresh()
        t = time.perf_counter()
        c = va.creep(voltage, times, limits=False)
        runs.append(time.perf_counter() - t)
    va = fresh()
    ref = va.creep(voltage, times, rtol=1e-7).apical_displacement
    full = va.creep(voltage, times)
    span = full.relaxed.apical_displacement - full.instantaneous.apical_displacement
    coarse_t = []
    for _ in range(3):
        va = fresh()
        t = time.perf_counter()
        coarse = va.creep(voltage, times, rtol=1e-4, limits=False)
        coarse_t.append(time.perf_counter() - t)
    result = {
        "creep_200_times_s": statistics.median(runs),
        "target_s": 0.5,
        "time_steps": c.run.n_steps,
        "rejected_steps": c.run.n_rejected,
        "equilibria": c.run.n_solves,
        "max_error_relative": float(np.max(np.abs(c.apical_displacement / ref - 1))),
        "max_error_relative_to_span": float(np.max(np.abs(c.apical_displacement - ref)) / span),
        "creep_200_times_rtol_1e-4_s": statistics.median(coarse_t),
        "max_error_rtol_1e-4_relative": float(np.max(np.abs(coarse.apical_displacement / ref
                                                            - 1))),
        "time_steps_rtol_1e-4": coarse.run.n_steps,
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"creep curve, 200 times over six decades: {result['creep_200_times_s']:.3f} s "
          f"(target < 0.5 s; {c.run.n_steps} steps, {c.run.n_rejected} rejected, "
          f"{c.run.n_solves} equilibria)")
    print(f"  error (rtol 1e-5): {result['max_error_relative']:.2e} relative, "
          f"{result['max_error_relative_to_span']:.2e} of the creep span (target 5e-4)")
    print(f"  at rtol 1e-4: {result['creep_200_times_rtol_1e-4_s']:.3f} s, "
          f"{coarse.run.n_steps} steps, error {result['max_error_rtol_1e-4_relative']:.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
