"""Cost of one shot and of one Newton step, with finite-difference and exact Jacobians.

    python benchmarks/bench_kernel.py            # prints a table, exits 0
    python benchmarks/bench_kernel.py --json

* one shot (120 graded RK4 steps), no Jacobian
* one shot with its 5 x k Jacobian: forward differences (k + 1 shots), central
  differences (2k + 1 shots), exact (the tangent-linear of the RK4 map)
* the same with the sixth-order scheme at RK6_STEPS steps (1e-8 in every converged quantity)
* one Newton step of the voltage-controlled pair (3 unknowns: top and bottom
  apex stretch, pressure): both shots with Jacobians, the 3 x 3 solve, as the
  pair problem assembles it; and the residuals along plain Newton from a point
  1e-4 off the solution (quadratic convergence with exact Jacobians)

Least disturbed (and median) of many repeats, interleaved between the variants so that the noise of a
shared machine falls on all of them alike. Kernels are compiled before timing.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace

import numpy as np


def _interleaved_medians(fns: dict, rounds: int, inner: int) -> dict:
    """Time per call [us] of each function, timed in alternating rounds: the least
    disturbed round (the machine is shared; the code is CPU-bound) and the median."""
    times = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            t = time.perf_counter()
            for _ in range(inner):
                fn()
            times[k].append((time.perf_counter() - t) / inner)
    return {k: f"{1e6 * min(v):8.2f} (median {1e6 * statistics.median(v):.2f})"
            for k, v in times.items()}


def _residuals(prob, x0):
    """max |F| along plain Newton from x0: quadratic with exact Jacobians."""
    x = np.array(x0, float)
    norms = []
    for _ in range(4):
        ev = prob.evaluate(x)
        norms.append(float(np.max(np.abs(ev.F))))
        x = x + np.linalg.solve(ev.J, -ev.F)
    return " ".join(f"{v:.1e}" for v in norms)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--rounds", type=int, default=30)
    args = parser.parse_args()

    from hcde import Actuator
    from hcde.actuator.pair import Pair
    from hcde.membrane import kernel as K
    from hcde.membrane.model import RK6_STEPS

    act = Actuator()
    rest = act.rest()
    # the actuator's membranes take exact Jacobians by default: the differences are asked for
    fd_m = replace(act.pair.top, jacobian="differences")
    ex_m = replace(fd_m, jacobian="exact")
    r6_m = replace(fd_m, jacobian="exact", scheme="rk6", steps=RK6_STEPS)
    s, p, e2 = rest.top_stretch, rest.pressure_n, 0.05
    lc, pp, B = 4.2, 0.4, 0.3

    shots = {
        "apex shot, no Jacobian": lambda: fd_m.shot(K.APEX, s, p, e2),
        "apex shot + 2 columns, forward differences": lambda: fd_m.shot(K.APEX, s, p, e2, 0.0, (0, 1)),
        "apex shot + 2 columns, central differences": lambda: fd_m.shot(
            K.APEX, s, p, e2, 0.0, (0, 1), central=True),
        "apex shot + 2 columns, exact": lambda: ex_m.shot(K.APEX, s, p, e2, 0.0, (0, 1)),
        "apex shot + 3 columns, exact": lambda: ex_m.shot(K.APEX, s, p, e2, 0.0, (0, 1, 2)),
        "punch shot, no Jacobian": lambda: fd_m.shot(K.PUNCH, lc, pp, 0.0, B),
        "punch shot + 3 columns, forward differences": lambda: fd_m.shot(
            K.PUNCH, lc, pp, 0.0, B, (0, 1, 3)),
        "punch shot + 3 columns, exact": lambda: ex_m.shot(K.PUNCH, lc, pp, 0.0, B, (0, 1, 3)),
        f"rk6 ({RK6_STEPS} steps) apex shot, no Jacobian": lambda: r6_m.shot(K.APEX, s, p, e2),
        f"rk6 ({RK6_STEPS} steps) apex shot + 2 columns, exact": lambda: r6_m.shot(
            K.APEX, s, p, e2, 0.0, (0, 1)),
        f"rk6 ({RK6_STEPS} steps) punch shot + 3 columns, exact": lambda: r6_m.shot(
            K.PUNCH, lc, pp, 0.0, B, (0, 1, 3)),
    }
    for fn in shots.values():
        fn()
    results = {f"{k} [us]": v for k, v in _interleaved_medians(shots, args.rounds, 200).items()}

    # one Newton step of the voltage problem at a state half way to the maximum voltage
    state = act.solve(voltage=3000.0)
    x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch]) * (1 + 1e-4)
    problems = {}
    for name, m in (("forward differences", fd_m), ("exact", ex_m),
                    (f"rk6 {RK6_STEPS} steps, exact", r6_m)):
        prob = act.voltage_problem(state.e2)
        prob.pair = Pair(m, m, act.pair.kp, act.pair.kv)
        problems[name] = prob

    def step(prob):
        ev = prob.evaluate(x)
        return np.linalg.solve(ev.J, -ev.F)

    steps = {f"Newton step of the voltage-controlled pair, {k}":
             (lambda prob=prob: step(prob)) for k, prob in problems.items()}
    for fn in steps.values():
        fn()
    results.update({f"{k} [us]": v for k, v in
                    _interleaved_medians(steps, args.rounds, 100).items()})
    # the two Jacobians agree to the differences' error
    J = {k: prob.evaluate(x).J for k, prob in problems.items()}
    results["max |J_forward - J_exact| / max |J_exact|"] = float(
        np.max(np.abs(J["forward differences"] - J["exact"])) / np.max(np.abs(J["exact"])))
    results["Newton steps of the pair, exact J: residuals from 1e-4 off"] = _residuals(
        problems["exact"], x)
    results["Newton steps of the pair, forward differences: residuals"] = _residuals(
        problems["forward differences"], x)

    if args.json:
        print(json.dumps(results, indent=2))
    else:
        width = max(map(len, results))
        for key, value in results.items():
            print(f"{key:<{width}}  {value:10.4g}" if isinstance(value, float)
                  else f"{key:<{width}}  {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
