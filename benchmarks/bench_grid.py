"""The cost of the grid's error control on the paper's Table 1 designs (issue 19, item 4).

    python benchmarks/bench_grid.py            # prints a table, exits 0
    python benchmarks/bench_grid.py --json     # the same as JSON

Every state carries a Richardson estimate of its discretisation error (a re-shot of
each membrane at half the steps) and is refined only where that estimate exceeds the
grid tolerance; on Table 1 nothing is refined, so the figures below measure the
estimate's own cost. Each figure is the least of ``--repeat`` medians (the least
disturbed run), in CPU time of the process; compare the figures of two checkouts on
the same machine, run alternately, or with ``--no-check`` (the same checkout with every
state's estimate replaced by one that costs nothing: the check's own cost).

* a voltage state, median [ms]
* a punch state by displacement, median [ms]
* the rest state of a new design, median [ms]
* a 200-point voltage path through the maximum, new design [s]
* a 100-point punch path, new design [s]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from report import print_results  # benchmarks/report.py, beside this script

from hcde import Actuator, table1_design
from hcde.actuator import grid, states
from hcde.analysis.paths import punch_path, voltage_path

#: the process's CPU time, not the wall clock: on a shared machine the wall clock counts
#: the other processes' time slices too (``--wall`` for the wall clock)
CLOCK = time.process_time


def _median(fn, repeat: int) -> float:
    times = []
    for i in range(repeat):
        t = CLOCK()
        fn(i)
        times.append(CLOCK() - t)
    return statistics.median(times)


def figures(repeat: int) -> dict[str, float]:
    """The least of ``repeat`` medians of each timing (ms for states, s for paths)."""
    design = table1_design()
    warm = Actuator(design)
    vmax = warm.max_voltage().state.voltage  # compiles and caches everything used below
    warm.solve(punch_displacement=0.5e-3)
    voltage_path(warm, points=10)
    punch_path(warm, points=10, to_displacement=1e-3)
    voltages = [vmax * (0.05 + 0.9 * ((i * 0.618034) % 1.0)) for i in range(200)]
    counter = iter(range(10**9))

    def new_design():
        return Actuator(design.with_membranes(prestretch=4.0 + 1e-5 * next(counter)))

    tasks = {
        "voltage state, median [ms]": (lambda i: warm.solve(voltage=voltages[i]), 200, 1e3),
        "punch state by displacement, median [ms]": (
            lambda i: warm.solve(punch_displacement=0.2e-3 + 1e-6 * i), 50, 1e3),
        "rest state of a new design, median [ms]": (lambda i: new_design().rest(), 50, 1e3),
        "200-point voltage path, new design [s]": (
            lambda i: voltage_path(new_design(), points=200), 5, 1.0),
        "100-point punch path, new design [s]": (
            lambda i: punch_path(new_design(), points=100, to_displacement=1e-3), 5, 1.0),
    }
    best = {key: float("inf") for key in tasks}
    for _ in range(repeat):  # interleaved: a disturbance spreads over every figure alike
        for key, (fn, n, scale) in tasks.items():
            best[key] = min(best[key], scale * _median(fn, n))
    return best


def without_check() -> None:
    """Every state's estimate made free (an unflagged check without shots): the figures of
    the same code without the grid's error control."""
    def free(pair, problem, pt, tolerance, *, cover=True):
        return grid.GridCheck(pair.top.steps, pair.bottom.steps, float("nan"), float("nan"),
                              tolerance)

    states.estimate = free


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--wall", action="store_true", help="time by the wall clock")
    parser.add_argument("--no-check", action="store_true",
                        help="without the grid's error control (its estimate made free)")
    args = parser.parse_args()
    if args.no_check:
        without_check()
    if args.wall:
        global CLOCK
        CLOCK = time.perf_counter
    results = figures(args.repeat)
    print_results(results, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
