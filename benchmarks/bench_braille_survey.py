"""A Braille survey with infeasible corners, per design, against one plain scipy state.

    python benchmarks/bench_braille_survey.py            # prints a table, exits 0
    python benchmarks/bench_braille_survey.py --json

The survey is a designer's: a standard Braille dot (top membrane on a 0.72 mm ring, the
dot's base) coupled to a larger active membrane (dissimilar rings and thicknesses), over
the top and bottom thicknesses, the active ring and the fluid (rest apex height), with the
metrics at the dot height (0.48 mm): the voltage that reaches it on the stable branch,
the peak true field there and the holding force (the punch held there, voltage off). Its
corners are infeasible: a bottom membrane too thin for its top holds no rest state (its
pressure maximum lies below what the top needs), and between those and the dots that
travel their height lies a band of dots that snap through before it. Each design is one
point of ``run_survey`` in this process (no workers: the cost of the designs alone), its
membrane caches cleared before each repeat, so that
every repeat pays for the pressure maxima of its membranes as a new survey does.

The reference is one state of the plain scipy way (``bench_plain_scipy.plain_state``:
``solve_ivp`` DOP853 shots of both membranes and ``fsolve`` on the pair, the Table 1
actuator along a voltage ramp), timed in the same run, interleaved with the surveys, the
least disturbed repeat of each kept (the code is CPU-bound; the machine is shared). The
issue's target: a design of the survey costs at most a fifth of that state (ratio >= 5).
Two boxes are timed: ``corners`` (the issue's: infeasible corners, a sixth of the box,
and the band of snapping dots beside them, about a third) and ``snap`` (the same with less
fluid, so that most dots snap through before their height). A dot that reaches its height
costs a march in the displacement and one from first contact (tens of evaluations of the
pair); a fluid the bottom cannot hold costs the top's state only; a dot that snaps
through costs the march and a trace of its branch on to the maximum voltage, which locates
the largest stroke it reaches (some hundred and fifty evaluations).
"""

from __future__ import annotations

import argparse
import collections
import math
import statistics
import sys
import time

import bench_plain_scipy as plain
from report import print_results  # benchmarks/report.py, beside this script

DESIGN = """
[design]
name = "braille dot"
[design.membrane]
prestretch = 3.5
thickness = "8 um"
material = "vhb4910-wang2012"
[design.top]
ring_radius = "0.72 mm"
[design.bottom]
ring_radius = "2.2 mm"
thickness = "80 um"
[design.fluid]
apex_height = "0.65 mm"
"""
BOXES = {
    "corners": """
top.thickness = { values = ["6 um", "10 um", "14 um"] }
bottom.ring_radius = { values = ["2.1 mm", "2.3 mm"] }
bottom.thickness = { values = ["20 um", "40 um", "60 um", "80 um", "110 um", "140 um"] }
apex_height = { values = ["0.62 mm", "0.66 mm", "0.70 mm"] }
""",
    "snap": """
top.thickness = { values = ["6 um", "10 um", "14 um"] }
bottom.ring_radius = { values = ["2.1 mm", "2.3 mm"] }
bottom.thickness = { values = ["20 um", "40 um", "60 um", "80 um", "110 um", "140 um"] }
apex_height = { values = ["0.52 mm", "0.56 mm", "0.60 mm"] }
""",
}
METRICS = """
[metrics]
voltage_at_stroke = { stroke = "0.48 mm" }
field_at_stroke = { kind = "peak_true_field", stroke = "0.48 mm" }
holding_force = { kind = "blocking_force", stroke = "0.48 mm" }
"""


def make_survey(box: str):
    from hcde.surveys import loads_survey

    return loads_survey(f"name = \"braille-{box}\"\n{DESIGN}\n[parameters]\n{BOXES[box]}\n"
                        f"{METRICS}")


def plain_state_ms(states: int = 6) -> float:
    """The median plain scipy state along the Table 1 ramp to 0.9 V_max [ms], each state
    the least disturbed of three solves from the same start."""
    import numpy as np

    from hcde import Actuator

    ref = Actuator()
    rest = ref.rest()
    unit = ref.design.bottom.voltage_unit
    total = rest.top_out[4] + rest.bottom_out[4]
    v_to = 0.9 * ref.max_voltage().state.voltage
    plain.plain_shot(rest.top_stretch, rest.pressure_n, 0.0)
    x = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    times = []
    for v in np.linspace(0.0, v_to, states + 1)[1:]:
        best = math.inf
        for _ in range(3):
            t = time.perf_counter()
            x_new, _ = plain.plain_state((v / unit) ** 2, x, total)
            best = min(best, time.perf_counter() - t)
        x = x_new
        times.append(best)
    return 1e3 * statistics.median(times)


def survey_ms(survey) -> tuple[float, dict, dict]:
    """(wall time per design [ms], counts by outcome, mean time per design by outcome [ms])
    of one cold run of the survey in this process."""
    from hcde.membrane.characteristics import clear_rising_inflations
    from hcde.surveys.metrics import evaluate_point, outcome

    clear_rising_inflations()  # a new survey: no membrane's pressure maximum known
    counts, spent = collections.Counter(), collections.defaultdict(float)
    start = time.perf_counter()
    for values in survey.points():
        t = time.perf_counter()
        _, status = evaluate_point(survey, values)
        kind = outcome(status)
        if kind == "infeasible":
            kind = "infeasible (rest)" if status.startswith("infeasible: rest:") else \
                "infeasible (stroke)"
        counts[kind] += 1
        spent[kind] += time.perf_counter() - t
    wall = time.perf_counter() - start
    return (1e3 * wall / survey.n_points, dict(counts),
            {k: 1e3 * spent[k] / counts[k] for k in counts})


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from hcde.surveys.run import run_survey

    # the compiled kernels loaded, and the run_survey path checked once, before timing
    warm = make_survey("corners")
    run_survey(warm.with_metrics(warm.metrics), workers=1, progress=False, max_points=4)
    surveys = {box: make_survey(box) for box in BOXES}
    plain_runs, runs = [], {box: [] for box in BOXES}
    for _ in range(args.repeat):  # interleaved: a disturbance of the machine hits both
        plain_runs.append(plain_state_ms())
        for box, survey in surveys.items():
            runs[box].append(survey_ms(survey))
    plain_ms = min(plain_runs)
    results = {"plain scipy, one state [ms] (median of the ramp, least disturbed run)": plain_ms}
    for box, rs in runs.items():
        per, counts, by_kind = min(rs, key=lambda r: r[0])
        results[f"{box}: designs"] = surveys[box].n_points
        for kind in ("ok", "infeasible (rest)", "infeasible (stroke)", "failed"):
            results[f"{box}: {kind}"] = counts.get(kind, 0)
        results[f"{box}: per design [ms]"] = per
        for kind, ms in sorted(by_kind.items()):
            results[f"{box}: per design, {kind} [ms]"] = ms
        results[f"{box}: ratio plain state / design"] = plain_ms / per
    print_results(results, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
