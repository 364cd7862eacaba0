"""``hcde sweep`` per state on a design whose law has a stretch limit (Gent), and the first
failure of its sweep with a breakdown field that depends on the stretch.

    python benchmarks/bench_sweep_gent.py              # prints a table, exits 0
    python benchmarks/bench_sweep_gent.py --json --points 1000

The Table 1 actuator with Gent membranes (Jm = 120), warm, in this process:

* the command's ``main`` (``hcde sweep gent.toml voltage --to 3kV --points N --out
  FILE.csv``), per state (T(N) - T(2)) / (N - 2);
* ``voltage_path`` alone, per state the same way (the solve, the floor);
* ``path_failure`` of that path, per state T / N: with no option (Gent's locking), with a
  breakdown field e0 (l1 l2)^1.5 (a power above 1, which is not least where the areal
  stretch is largest) and with a breakdown field given as a function.

Each is repeated ``--repeat`` times and the least CPU time (``time.process_time``) kept, a
shared machine disturbing it less than the wall clock. No test asserts a time.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import tempfile
import time
from pathlib import Path

from report import print_results  # benchmarks/report.py, beside this script

DESIGN = """
based_on = "table1"
[membrane]
material = "gent"
jm = 120
"""
TO = "3kV"


def least(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        c = time.process_time()
        fn()
        best = min(best, time.process_time() - c)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from hcde import Actuator  # lazy: imported where it is timed
    from hcde.analysis.failure import BreakdownField, path_failure  # lazy: as above
    from hcde.analysis.paths import voltage_path  # lazy: as above
    from hcde.cli import main as hcde_main  # lazy: as above
    from hcde.io.config import loads_design  # lazy: as above

    n = args.points
    design = loads_design(DESIGN)
    volts = 3000.0
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        toml = Path(tmp) / "gent.toml"
        toml.write_text(DESIGN)
        out = Path(tmp) / "sweep.csv"

        def command(points):
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):  # the based_on note
                assert hcde_main(["sweep", str(toml), "voltage", "--to", TO, "--points",
                                  str(points), "--out", str(out)]) == 0

        command(n)  # compile or load what it needs
        t_n, t_2 = least(lambda: command(n), args.repeat), least(lambda: command(2), args.repeat)
        results["sweep command per state [ms]"] = 1e3 * (t_n - t_2) / (n - 2)

    p_n = least(lambda: voltage_path(Actuator(design), points=n, to=volts), args.repeat)
    p_2 = least(lambda: voltage_path(Actuator(design), points=2, to=volts), args.repeat)
    results["voltage_path per state [ms]"] = 1e3 * (p_n - p_2) / (n - 2)
    results["command / voltage_path"] = (t_n - t_2) / (p_n - p_2)

    act = Actuator(design)
    path = voltage_path(act, points=n, to=volts)
    settings = {
        "locking only": {},
        "breakdown (l1 l2)^1.5": {"breakdown_field": BreakdownField(4e6, 1.5)},
        "breakdown function": {"breakdown_field": lambda a: 1.2e8 * (a / 16.0) ** 0.3},
    }
    for name, kw in settings.items():
        path_failure(act, path, **kw)
        t = least(lambda kw=kw: path_failure(act, path, **kw), args.repeat)
        results[f"path_failure, {name}, per state [ms]"] = 1e3 * t / n
    print_results(results, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
