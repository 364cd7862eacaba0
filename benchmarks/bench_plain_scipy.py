"""One equilibrium state of a voltage sweep: hcde against the plain scipy way, side by side.

    python benchmarks/bench_plain_scipy.py            # prints a table, exits 0
    python benchmarks/bench_plain_scipy.py --json

Timings on a shared machine: the sweeps are repeated and the least disturbed
repeat is reported (the code is CPU-bound); each of the plain way's states (~40 ms)
is solved three times from the same start and its least disturbed time kept, and the
table gives the median over the ramp's states.

The plain way, as one would write it with scipy alone: each membrane shot is
``solve_ivp(method="DOP853", rtol=1e-10, atol=1e-12)`` of the five membrane
equations from a small apex radius (leading terms of the apex series), and the
pair's three equations (both clamps, the fluid volume) are solved by
``scipy.optimize.fsolve`` from the previous state of the ramp. The Table 1
actuator (neo-Hookean, prestretch 4, h0/A = 0.712) is swept over the same
voltages by both; the table gives the time per state and the ratio, and how far
the plain way's strokes are from hcde's.

hcde is timed as a user calls it, ``voltage_path(act, points=N, to=V)`` on a new
actuator (rest, the trace of the branch and the N states, divided by N), and
per state on a warm actuator (branch cached), for the default membranes and for
membranes with exact Jacobians and the sixth-order scheme
(``Membrane(steps=RK6_STEPS, scheme="rk6", jacobian="exact")``). Last, the
kernel's limit: Newton straight on the shots with exact Jacobians and a quadratic
predictor (:func:`lean_sweep`), without the stability verdict and State
objects of a full solve.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import replace

import numpy as np
from report import print_results  # benchmarks/report.py, beside this script
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

LAM = 4.0
R0 = 1e-4  # start radius of the plain shots (series error ~R0^3, far below rtol)


def plain_rhs(R, y, p, e2):
    r, _, th, l1, _ = y
    l2 = r / R
    d = 1.0 / (l1 * l1 * l2 * l2)
    w1, w2 = l1 - d / l1, l2 - d / l2
    w11, w12 = 1.0 + 3.0 * d / (l1 * l1), 2.0 * d / (l1 * l2)
    s1 = w1 - e2 * l1 * l2 * l2
    s2 = w2 - e2 * l1 * l1 * l2
    s11 = w11 - e2 * l2 * l2
    s12 = w12 - 2.0 * e2 * l1 * l2
    c, sn = math.cos(th), math.sin(th)
    return [l1 * c, -l1 * sn, l1 * l2 * p / s1 - s2 * sn / (s1 * R),
            (s2 * c - s1 - s12 * (l1 * c - l2)) / (R * s11), math.pi * r * r * l1 * sn]


def plain_shot(l0, p, e2):
    """(r, z, theta, l1, V) at R = 1 by DOP853 from the apex series' leading terms."""
    s0 = (l0 - l0**-5) - e2 * l0**3
    k = l0 * l0 * p / (2.0 * s0)
    y0 = [l0 * R0, -l0 * k * R0**2 / 2, k * R0, l0, math.pi * l0**3 * k * R0**4 / 4]
    sol = solve_ivp(plain_rhs, (R0, 1.0), y0, method="DOP853", rtol=1e-10, atol=1e-12,
                    args=(p, e2))
    return sol.y[:, -1]


def plain_state(e2, guess, total_volume):
    """(top apex stretch, pressure, bottom apex stretch) of the pair at e2, by fsolve."""
    def residual(x):
        top = plain_shot(x[0], x[1], 0.0)
        bot = plain_shot(x[2], x[1], e2)
        return [top[0] - LAM, bot[0] - LAM, top[4] + bot[4] - total_volume]

    x, info, ier, msg = fsolve(residual, guess, xtol=1e-12, full_output=True)
    if ier != 1:
        raise RuntimeError(f"fsolve: {msg}")
    top = plain_shot(x[0], x[1], 0.0)
    return x, -top[1]


def lean_sweep(membrane, e2s, x0, total_volume, tol=1e-10):
    """States along the ramp by Newton on the three pair equations, straight on the shots.

    Exact Jacobians, a quadratic predictor in e2 from the three previous states, chord
    steps (the Jacobian is kept while each step shrinks the residual tenfold, and
    computed anew, with the shots, where it does not); no stability verdict, no
    State objects: the distance from a full solve to the kernel's limit. Returns
    the states (top stretch, p, bottom stretch), and the shots with and without
    Jacobian taken.
    """
    from hcde.membrane import kernel as K

    def evaluate(x, e2, want):
        top = membrane.shot(K.APEX, x[0], x[1], 0.0, 0.0, want, exact=True)
        bot = membrane.shot(K.APEX, x[2], x[1], e2, 0.0, want, exact=True)
        F = np.array([top.out[0] - LAM, bot.out[0] - LAM,
                      top.out[4] + bot.out[4] - total_volume])
        if not want:
            return F, None
        J = np.array([[top.jac[0, 0], top.jac[0, 1], 0.0],
                      [0.0, bot.jac[0, 1], bot.jac[0, 0]],
                      [top.jac[4, 0], top.jac[4, 1] + bot.jac[4, 1], bot.jac[4, 0]]])
        return F, J

    xs, e2_done = [np.array(x0, float)], [0.0]
    J = None
    counts = {"with Jacobian": 0, "residual only": 0}
    for e2 in e2s:
        # predictor: the polynomial in e2 through the last three states (fewer at the start)
        q = min(3, len(xs))
        x = np.zeros(3)
        for i in range(1, q + 1):
            w = 1.0
            for j in range(1, q + 1):
                if j != i:
                    w *= (e2 - e2_done[-j]) / (e2_done[-i] - e2_done[-j])
            x += w * xs[-i]
        F, _ = evaluate(x, e2, ())
        counts["residual only"] += 2
        norm = np.max(np.abs(F))
        for _ in range(20):
            if norm < tol:
                break
            if J is None:
                F, J = evaluate(x, e2, (0, 1))
                counts["with Jacobian"] += 2
            x_new = x - np.linalg.solve(J, F)
            F_new, _ = evaluate(x_new, e2, ())
            counts["residual only"] += 2
            new_norm = np.max(np.abs(F_new))
            if new_norm > 0.1 * norm:
                J = None  # the chord is stale: a fresh Jacobian at the next step
            if new_norm < norm:
                x, F, norm = x_new, F_new, new_norm
        else:
            raise RuntimeError("lean Newton did not converge")
        xs.append(x)
        e2_done.append(e2)
    return xs[1:], counts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--plain-states", type=int, default=20)
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    from hcde import Actuator
    from hcde.actuator.pair import Pair
    from hcde.analysis.paths import voltage_path
    from hcde.membrane.model import RK6_STEPS

    def actuator(kind):
        act = Actuator()
        if kind == "rk6 + exact":
            m = replace(act.pair.top, steps=RK6_STEPS, scheme="rk6", jacobian="exact")
            act.pair = Pair(m, m, act.pair.kp, act.pair.kv)
        elif kind == "rk4 + exact":
            m = replace(act.pair.top, jacobian="exact")
            act.pair = Pair(m, m, act.pair.kp, act.pair.kv)
        return act

    ref = Actuator()
    rest = ref.rest()
    vmax = ref.max_voltage().state.voltage
    v_to = 0.9 * vmax
    unit = ref.design.bottom.voltage_unit
    total = rest.top_out[4] + rest.bottom_out[4]

    # --- the plain way along the ramp (warm-up shot first: scipy's own first-call costs)
    plain_shot(rest.top_stretch, rest.pressure_n, 0.0)
    volts = np.linspace(0.0, v_to, args.plain_states + 1)[1:]
    x = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    plain_times, plain_strokes = [], []
    h0 = rest.normalized("top_apex_height")
    for v in volts:
        # each state three times from the same start, the least disturbed kept (as for hcde)
        best = math.inf
        for _ in range(3):
            t = time.perf_counter()
            x_new, h = plain_state((v / unit) ** 2, x, total)
            best = min(best, time.perf_counter() - t)
        x = x_new
        plain_times.append(best)
        plain_strokes.append(h0 - h)
    hcde_strokes = [ref.solve(voltage=float(v)).normalized("apical_displacement") for v in volts]
    stroke_gap = max(abs(a / b - 1) for a, b in zip(plain_strokes, hcde_strokes))

    # plain: the median state of the ramp (each state is one long fsolve, ~40 ms)
    results = {"plain scipy, one state [ms] (median)": 1e3 * statistics.median(plain_times)}
    plain_ms = results["plain scipy, one state [ms] (median)"]
    results["plain vs hcde apical displacement, max relative difference"] = stroke_gap

    for kind in ("default", "rk4 + exact", "rk6 + exact"):
        for _ in range(2):  # compile whatever this configuration needs
            voltage_path(actuator(kind), points=20, to=v_to)
        sweeps = []
        for i in range(args.repeat):
            act = actuator(kind)
            t = time.perf_counter()
            path = voltage_path(act, points=args.points, to=v_to * (1 - 1e-4 * i))
            sweeps.append((time.perf_counter() - t) / args.points)
            assert len(path.states) == args.points
        warm = actuator(kind)
        warm.voltage_branch()
        es = [((0.05 + 0.9 * ((i * 0.618034) % 1.0)) * v_to / unit) ** 2 for i in range(200)]
        per = []
        for e2 in es:
            t = time.perf_counter()
            warm.solve_voltage(e2)
            per.append(time.perf_counter() - t)
        sweep_ms = 1e3 * min(sweeps)
        warm_ms = 1e3 * statistics.median(per)
        last = voltage_path(actuator(kind), points=5, to=v_to).states[-1]
        gap = abs(last.normalized("apical_displacement")
                  / ref.solve(voltage=v_to).normalized("apical_displacement") - 1)
        results[f"hcde {kind}: {args.points}-point sweep, per state [ms]"] = sweep_ms
        results[f"hcde {kind}: ratio plain / sweep state"] = plain_ms / sweep_ms
        results[f"hcde {kind}: one state, warm branch [ms]"] = warm_ms
        results[f"hcde {kind}: ratio plain / warm state"] = plain_ms / warm_ms
        results[f"hcde {kind}: stroke at 0.9 Vmax vs default, relative"] = gap
    # the kernel's limit: Newton straight on the shots, no stability or State building
    from hcde.membrane.model import Membrane
    for name, m in (("rk4 120 exact", Membrane(steps=120, jacobian="exact")),
                    (f"rk6 {RK6_STEPS} exact", Membrane(steps=RK6_STEPS, scheme="rk6", jacobian="exact"))):
        e2s = (np.linspace(0.0, v_to, args.points + 1)[1:] / unit) ** 2
        x0 = [rest.top_stretch, rest.pressure_n, rest.bottom_stretch]
        lean_sweep(m, e2s[:5], x0, total)
        times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            xs, counts = lean_sweep(m, e2s, x0, total)
            times.append((time.perf_counter() - t) / args.points)
        lean_ms = 1e3 * min(times)
        results[f"lean Newton on the shots, {name}: per state [ms]"] = lean_ms
        results[f"lean Newton on the shots, {name}: ratio plain / state"] = plain_ms / lean_ms
        for k, v in counts.items():
            results[f"lean Newton on the shots, {name}: shots {k} per state"] = v / args.points
        results[f"lean Newton on the shots, {name}: top stretch vs hcde default, relative"] = abs(
            xs[-1][0] / ref.solve(voltage=v_to).top_stretch - 1)
    print_results(results, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
