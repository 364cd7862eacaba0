"""Wall time of a 200-frequency response, as the user types it and through the API.

    python benchmarks/bench_frequency.py            # prints a table, exits 0
    python benchmarks/bench_frequency.py --json

Cases (1 Hz to 1 kHz, 200 log-spaced frequencies):

* Table 1 with water at 2 kV (the fluid's graded mesh: thin Stokes layers);
* the MRS 2011 device: Table 1 with the vhb4910-hossain2012 branches and silicone grease
  (creeping flow: a uniform mesh), at 2 kV.

``command``: ``hcde frequency-response ...`` in a fresh process (imports, the kernels'
disk cache, the model and the sweep), the first run and the median of the repeats.
``api``: :func:`hcde.time.frequency_response` in this process, the first call (the
process's first model: kernels compiled or loaded) and the median of the repeats.
No test asserts these times: they depend on the machine and its load.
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

import numpy as np

from hcde.actuator import Actuator
from hcde.io.config import load_design
from hcde.time import frequency_response

DEVICE = """based_on = "table1"
[membrane]
material = "vhb4910-hossain2012"
[fluid]
fluid = "silicone-grease"
"""


def command_times(args: list[str], repeats: int) -> tuple[float, float, str]:
    """(first, median of the repeats) wall times [s] of ``hcde ARGS`` and the line typed."""
    times = []
    for _ in range(1 + repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "hcde", *args], check=True, capture_output=True,
                       env=os.environ.copy())
        times.append(time.perf_counter() - t)
    typed = "hcde " + " ".join(f'"{a}"' if " " in a else a for a in args)
    return times[0], statistics.median(times[1:]) if repeats else times[0], typed


def api_times(act, bias, freqs, repeats: int, **kw) -> tuple[float, float]:
    times = []
    for _ in range(1 + repeats):
        t = time.perf_counter()
        frequency_response(act, bias, freqs, finite_differences=False, **kw)
        times.append(time.perf_counter() - t)
    return times[0], statistics.median(times[1:]) if repeats else times[0]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    freqs = np.logspace(0, 3, 200)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        device = Path(tmp) / "device.toml"
        device.write_text(DEVICE)
        sweep = ["--bias", "2 kV", "--from", "1 Hz", "--to", "1 kHz", "--points", "200", "--json"]
        for name, cmd, act, kw in (
                ("table1, water", ["frequency-response", *sweep, "--fluid", "water"], Actuator(),
                 {"fluid_density": 998.2, "fluid_viscosity": 1.002e-3}),
                ("device, grease + branches", ["frequency-response", str(device), *sweep],
                 Actuator(load_design(device)), {})):
            first, med, typed = command_times(cmd, args.repeats)
            afirst, amed = api_times(act, 2000.0, freqs, args.repeats, **kw)
            rows.append({"case": name, "command": typed.replace(str(device), "device.toml"),
                         "command first [s]": first, "command repeat [s]": med,
                         "api first [s]": afirst, "api repeat [s]": amed})
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        print(f"{r['case']}:  {r['command']}")
        print(f"  command: first {r['command first [s]']:.3g} s, repeat {r['command repeat [s]']:.3g} s;"
              f"  api: first {r['api first [s]']:.3g} s, repeat {r['api repeat [s]']:.3g} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
