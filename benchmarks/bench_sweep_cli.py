"""``hcde sweep`` per state as a user types it, against ``voltage_path`` and the plain scipy way.

    python benchmarks/bench_sweep_cli.py              # prints a table, exits 0
    python benchmarks/bench_sweep_cli.py --json --points 1650

The command is run in a new process each time (``python -m hcde sweep voltage --to 3kV
--points N --out FILE.csv``, the Table 1 actuator, below its maximum voltage): once with
an empty compile cache (the first run: it compiles), then warm, for N points and for
2 points, ``--repeat`` times each, interleaved, and the least disturbed repeat kept. A
state of the command costs (T(N) - T(2)) / (N - 2): what each further state adds to
the command, its start-up (imports, rest state, the report of the last state's load)
left out; the table also gives T(N) / N. Times are wall clock and the child's CPU
time (user + system), which a shared machine disturbs less.

The command's ``main`` is also timed in this process (warm, no process start-up, whose
variation on a shared machine can hide the states' cost at small N).
``voltage_path(Actuator(), points=N, to=3000.0)`` is timed the same way in this
process (a new actuator each time; per state (T(N) - T(2)) / (N - 2)).

The plain way, as a user would write it with scipy alone: each membrane shot is
``solve_ivp(method="DOP853", rtol=1e-10, atol=1e-12)`` of the five membrane equations
from a small apex radius (the leading terms of the apex series), the pair's three
equations (both clamps, the fluid volume) are solved by ``fsolve`` from the previous
state, and the row's extremes (least s1, s2, ds1/dl1, largest stretch and field) are
read off the two solutions' steps. It is timed over ``--plain-states`` consecutive
states in the middle of the same N-point sweep (each from its predecessor, three times,
the least disturbed kept), the median over the states reported; its apex heights are
checked against hcde's.

No test asserts a wall time; this script prints the figures.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_plain_scipy import plain_rhs  # the plain way's right-hand side, beside this script
from report import print_results  # benchmarks/report.py, beside this script
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

LAMBDA = 4.0  # the Table 1 prestretch
START = 1e-4  # the plain shots' start radius / A (the apex series' error ~START^3)
TO_VOLTS = 3000.0


# --- the plain way -------------------------------------------------------------------------------

def plain_fields(l1, l2, e2):
    """Neo-Hookean nominal stresses and ds1/dl1 with the field (normalised by mu)."""
    d = 1.0 / (l1 * l1 * l2 * l2)
    s1 = l1 - d / l1 - e2 * l1 * l2 * l2
    s2 = l2 - d / l2 - e2 * l1 * l1 * l2
    s11 = 1.0 + 3.0 * d / (l1 * l1) - e2 * l2 * l2
    s12 = 2.0 * d / (l1 * l2) - 2.0 * e2 * l1 * l2
    return s1, s2, s11, s12


def plain_shot(l0, p, e2):
    """The solution of one membrane from its apex (stretch l0) to R = 1."""
    s0 = (l0 - l0**-5) - e2 * l0**3
    k = l0 * l0 * p / (2.0 * s0)
    y0 = [l0 * START, -l0 * k * START**2 / 2, k * START, l0, math.pi * l0**3 * k * START**4 / 4]
    return solve_ivp(plain_rhs, (START, 1.0), y0, method="DOP853", rtol=1e-10, atol=1e-12,
                     args=(p, e2))


def plain_state(e2, guess, total_volume):
    """One row of the sweep: the pair at e2 by fsolve from ``guess``, and its extremes."""
    def residual(x):
        top = plain_shot(x[0], x[1], 0.0).y[:, -1]
        bottom = plain_shot(x[2], x[1], e2).y[:, -1]
        return [top[0] - LAMBDA, bottom[0] - LAMBDA, top[4] + bottom[4] - total_volume]

    x, _, ier, msg = fsolve(residual, guess, xtol=1e-12, full_output=True)
    if ier != 1:
        raise RuntimeError(f"fsolve: {msg}")
    row = {"x": x, "min_s1": math.inf, "min_s2": math.inf, "min_ds1_dl1": math.inf,
           "max_stretch": 0.0, "max_true_field": 0.0}
    for sol, field in ((plain_shot(x[0], x[1], 0.0), 0.0), (plain_shot(x[2], x[1], e2), e2)):
        R, (r, z, _, l1, _) = sol.t, sol.y
        l2 = r / R
        s1, s2, s11, _ = plain_fields(l1, l2, field)
        row["min_s1"] = min(row["min_s1"], float(s1.min()))
        row["min_s2"] = min(row["min_s2"], float(s2.min()))
        row["min_ds1_dl1"] = min(row["min_ds1_dl1"], float(s11.min()))
        row["max_stretch"] = max(row["max_stretch"], float(l1.max()), float(l2.max()))
        row["max_true_field"] = max(row["max_true_field"],
                                    math.sqrt(field) * float((l1 * l2).max()))
        if field == 0.0:
            row["top_apex_height"] = -float(z[-1])
    return row


def plain_sweep(points, states):
    """Median time of ``states`` consecutive rows of the plain way in the middle of a
    ``points``-point sweep to 3 kV, and its largest relative stroke difference to hcde."""
    from hcde import Actuator  # lazy: the plain way's own timing starts after hcde's import

    act = Actuator()
    unit = act.design.bottom.voltage_unit
    volts = np.linspace(0.0, TO_VOLTS, points)
    first = points // 2
    start = act.solve(voltage=float(volts[first - 1]))
    rest = act.rest()
    total = float(rest.normalized("top_volume") + rest.normalized("bottom_volume"))
    x = np.array([start.top_stretch, start.pressure_n, start.bottom_stretch])
    plain_shot(x[0], x[1], 0.0)  # scipy's own first call
    times, gaps = [], []
    for v in volts[first:first + states]:
        # each row three times from the same start, the least disturbed kept (as for hcde)
        least = math.inf
        for _ in range(3):
            t = time.process_time()
            row = plain_state((v / unit) ** 2, x, total)
            least = min(least, time.process_time() - t)
        times.append(least)
        x = row["x"]
        ref = act.solve(voltage=float(v))
        gaps.append(abs(row["top_apex_height"] / ref.normalized("top_apex_height") - 1.0))
    return statistics.median(times), max(gaps)


# --- hcde ------------------------------------------------------------------------------------------

def run_command(points, out, env):
    """(wall, child CPU) seconds of one ``hcde sweep`` in a new process."""
    argv = [sys.executable, "-m", "hcde", "sweep", "voltage", "--to", "3kV", "--points",
            str(points), "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(argv, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def time_api(points, repeat):
    """Least (wall, CPU) seconds of ``voltage_path`` on a new actuator, for points and 2."""
    from hcde import Actuator  # lazy: imported where it is timed
    from hcde.analysis.paths import voltage_path  # lazy: as above

    voltage_path(Actuator(), points=points, to=TO_VOLTS)  # compile or load what it needs
    best = {points: [math.inf, math.inf], 2: [math.inf, math.inf]}
    for _ in range(repeat):
        for n in (2, points):
            act = Actuator()
            t, c = time.perf_counter(), time.process_time()
            voltage_path(act, points=n, to=TO_VOLTS)
            wall, cpu = time.perf_counter() - t, time.process_time() - c
            best[n] = [min(best[n][0], wall), min(best[n][1], cpu)]
    return best


def time_main(points, out, repeat):
    """Least (wall, CPU) seconds of the command's ``main`` in this process (warm: no
    start-up of a new process), for points and 2."""
    import contextlib  # lazy: only this measurement needs it
    import io  # lazy: as above

    from hcde.cli import main as hcde_main  # lazy: imported where it is timed

    def argv(n):
        return ["sweep", "voltage", "--to", "3kV", "--points", str(n), "--out", str(out)]

    best = {points: [math.inf, math.inf], 2: [math.inf, math.inf]}
    with contextlib.redirect_stdout(io.StringIO()):
        hcde_main(argv(points))
        for _ in range(repeat):
            for n in (2, points):
                t, c = time.perf_counter(), time.process_time()
                hcde_main(argv(n))
                wall, cpu = time.perf_counter() - t, time.process_time() - c
                best[n] = [min(best[n][0], wall), min(best[n][1], cpu)]
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--points", type=int, default=1650)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--plain-states", type=int, default=10)
    parser.add_argument("--no-first-run", action="store_true",
                        help="skip the run with an empty compile cache (it compiles: minutes)")
    args = parser.parse_args()
    n = args.points
    results: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep.csv"
        env = dict(os.environ)
        if not args.no_first_run:
            cold = dict(env, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
            wall, cpu = run_command(n, out, cold)
            results[f"hcde sweep, first run (empty compile cache), {n} states [s] wall"] = wall
            results[f"hcde sweep, first run (empty compile cache), {n} states [s] CPU"] = cpu
        run_command(2, out, env)  # the cache of the environment warm
        best = {n: [math.inf, math.inf], 2: [math.inf, math.inf]}
        for _ in range(args.repeat):
            for k in (2, n):
                wall, cpu = run_command(k, out, env)
                best[k] = [min(best[k][0], wall), min(best[k][1], cpu)]
        inside = time_main(n, out, args.repeat)
    api = time_api(n, args.repeat)
    plain_s, plain_gap = plain_sweep(n, args.plain_states)
    plain_ms = 1e3 * plain_s
    for j, clock in enumerate(("wall", "CPU")):
        cli = 1e3 * (best[n][j] - best[2][j]) / (n - 2)
        path = 1e3 * (api[n][j] - api[2][j]) / (n - 2)
        results[f"hcde sweep, warm, {n} states [s] {clock}"] = best[n][j]
        results[f"hcde sweep, warm, 2 states [s] {clock}"] = best[2][j]
        results[f"hcde sweep, per state [ms] {clock}"] = cli
        results[f"hcde sweep, T(N)/N [ms] {clock}"] = 1e3 * best[n][j] / n
        inner = 1e3 * (inside[n][j] - inside[2][j]) / (n - 2)
        results[f"hcde sweep's main() in this process, per state [ms] {clock}"] = inner
        results[f"voltage_path, per state [ms] {clock}"] = path
        results[f"voltage_path, T(N)/N [ms] {clock}"] = 1e3 * api[n][j] / n
        results[f"hcde sweep / voltage_path, per state {clock}"] = cli / path
        results[f"hcde sweep's main() / voltage_path, per state {clock}"] = inner / path
        if clock == "CPU":
            results["plain scipy, one row [ms] CPU (median)"] = plain_ms
            results["plain scipy / hcde sweep, per state CPU"] = plain_ms / cli
            results["plain scipy / hcde sweep's main(), per state CPU"] = plain_ms / inner
            results["plain scipy / voltage_path, per state CPU"] = plain_ms / path
    results["plain scipy vs hcde apex height, max relative difference"] = plain_gap
    print_results(results, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
