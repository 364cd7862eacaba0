"""Speed of the core model (issue targets in brackets).

    python benchmarks/bench_core.py            # prints a table, exits 0
    python benchmarks/bench_core.py --json     # the same as JSON

* one equilibrium state after compilation, median        [< 1 ms]
* a 200-point voltage sweep through the maximum           [< 0.3 s]
* ``hcde reproduce`` whole, in a new process (compiled code cached)  [< 3 s]

Timings are wall-clock on the machine that runs them; the kernels are
compiled (or loaded from numba's cache) before any timing starts.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time

from report import print_results  # benchmarks/report.py, beside this script


def _median_ms(fn, repeat):
    times = []
    for i in range(repeat):
        t = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--skip-reproduce", action="store_true")
    args = parser.parse_args()

    from hcde import Actuator, table1_design
    from hcde.analysis.paths import voltage_path

    design = table1_design()
    warm = Actuator(design)
    vmax = warm.max_voltage().state.voltage  # compiles and caches everything used below
    warm.solve(punch_displacement=0.5e-3)
    voltage_path(warm, points=10)

    rng_voltages = [vmax * (0.05 + 0.9 * ((i * 0.618034) % 1.0)) for i in range(200)]
    results = {
        "voltage state, median [ms]": _median_ms(
            lambda i: warm.solve(voltage=rng_voltages[i]), 200),
        "punch state by displacement, median [ms]": _median_ms(
            lambda i: warm.solve(punch_displacement=0.2e-3 + 1e-6 * i), 50),
        "rest state of a new design, median [ms]": _median_ms(
            lambda i: Actuator(design.with_membranes(prestretch=4.0 + 1e-3 * i)).rest(), 50),
    }

    def sweep(_):
        act = Actuator(design.with_membranes(prestretch=4.0 + 1e-4 * time.perf_counter() % 1e-3))
        path = voltage_path(act, points=200)
        assert len(path.folds) == 1 and path.folds[0].kind == "max_voltage"

    results["200-point voltage sweep through the maximum, new design, median [s]"] = (
        _median_ms(sweep, 5) / 1e3)
    results["  of which the branch trace and fold location [s]"] = _median_ms(
        lambda i: Actuator(design.with_membranes(prestretch=4.01 + 1e-3 * i)).voltage_branch(),
        5) / 1e3

    if not args.skip_reproduce:
        with tempfile.TemporaryDirectory() as out:
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "hcde", "reproduce", "--out", out],
                           check=True, capture_output=True)
            results["hcde reproduce, new process [s]"] = time.perf_counter() - t

    print_results(results, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
