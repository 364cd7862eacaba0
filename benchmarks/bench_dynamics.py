"""Wall time of a dynamic step of 0.1 s (``hcde drive ... --dynamic``), as the user types it.

    python benchmarks/bench_dynamics.py            # prints a table, exits 0
    python benchmarks/bench_dynamics.py --json

Cases, each a step held 0.1 s:

* Table 1 with water to 0.5 of its maximum voltage (1.5 kV): lightly damped, ~1e3 steps;
* Table 1 with 100 Pa s to 1.5 kV: Q ~ 1;
* the MRS 2011 device (vhb4910-hossain2012 branches, silicone grease) to 2 kV: the branches'
  history stepped with the motion.

Each command runs in a fresh process (imports, the kernels' disk cache, the fluid's
impedance and its realisation, the quasi-static course for the overshoot, the time
stepping): the first run and the median of the repeats, with the time steps taken. No test
asserts these times: they depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEVICE = """based_on = "table1"
[membrane]
material = "vhb4910-hossain2012"
[fluid]
fluid = "silicone-grease"
"""


def run(args: list[str], repeats: int) -> dict:
    times, out = [], None
    for _ in range(1 + repeats):
        t = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "hcde", *args, "--json"], check=True,
                              capture_output=True, text=True, env=os.environ.copy())
        times.append(time.perf_counter() - t)
        out = json.loads(done.stdout)
    return {"first [s]": times[0],
            "repeat [s]": statistics.median(times[1:]) if repeats else times[0],
            "time steps": out["time_steps"], "rejected": out["rejected_steps"],
            "overshoot": out["overshoot"], "balance_error": out["energy"]["balance_error"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        device = Path(tmp) / "device.toml"
        device.write_text(DEVICE)
        step = ["--waveform", "step", "--duration", "0.1 s", "--dynamic"]
        for name, cmd in (
                ("table1, water", ["drive", *step, "--to", "1.5 kV", "--fluid", "water"]),
                ("table1, 100 Pa s", ["drive", *step, "--to", "1.5 kV", "--fluid-viscosity",
                                      "100 Pa s"]),
                ("device, grease + branches", ["drive", str(device), *step, "--to", "2 kV"])):
            row = run(cmd, args.repeats)
            typed = "hcde " + " ".join(f'"{a}"' if " " in a else a for a in cmd)
            row.update(case=name, command=typed.replace(str(device), "device.toml"))
            rows.append(row)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        print(f"{r['case']}:  {r['command']}")
        print(f"  first {r['first [s]']:.3g} s, repeat {r['repeat [s]']:.3g} s; {r['time steps']} "
              f"steps ({r['rejected']} rejected), overshoot {r['overshoot']}, energy balance "
              f"{r['balance_error']:.2g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
