"""Speed of the explorer's answers over HTTP (targets in brackets).

    python benchmarks/bench_explore.py            # prints a table, exits 1 if a target is missed
    python benchmarks/bench_explore.py --json     # the same as JSON

* ``/api/solve`` and ``/api/profiles`` of a new voltage, Table 1, mean of 3   [< 0.8 s]
* ``/api/creep`` of a new step (1 h, VHB 4910 of Hossain et al. 2012), mean of 4,
  the last one a delayed snap-through                                         [< 1 s]
* ``/api/creep`` of the same step again (the cached answer)                  [< 0.2 s]

These targets were asserted by tests/explore/test_explorer.py until the tests stopped
asserting wall times (they failed on loaded machines); the tests still check that the
answers are right and that the repeated step is the cached one.

Wall-clock on the machine that runs it; the servers are warmed by one request each
before any timing starts.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import threading
import time
import urllib.parse
import urllib.request
from pathlib import Path

VISCO = """\
name = "table1"
[membrane]
ring_radius = "10 mm"
prestretch = 4.0
thickness = "60.6 um"
material = "vhb4910-hossain2012"
relative_permittivity = 4.7
[fluid]
apex_height = "1.78 mm"
"""


def _serve(explorer):
    from hcde.explore import ExplorerServer

    srv = ExplorerServer(explorer, 0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


def _get(srv, path: str, query: dict) -> float:
    """Seconds for one request (its status must be 200)."""
    url = srv.url.rstrip("/") + path + "?" + urllib.parse.urlencode(query)
    t = time.perf_counter()
    with urllib.request.urlopen(url, timeout=120) as response:
        response.read()
        assert response.status == 200, url
    return time.perf_counter() - t


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    from hcde import table1_design
    from hcde.explore import Explorer
    from hcde.io.config import load_design

    rows = []
    elastic = _serve(Explorer(table1_design()))
    _get(elastic, "/api/solve", {"voltage": "1.5 kV"})  # warm
    solve = []
    for volts in ("1.6 kV", "1.7 kV", "1.8 kV"):
        solve.append(_get(elastic, "/api/solve", {"voltage": volts})
                     + _get(elastic, "/api/profiles", {"voltage": volts}))
    rows.append(("solve and profiles of a new voltage, mean [s]", statistics.mean(solve), 0.8))

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "vhb.toml"
        path.write_text(VISCO)
        visco = _serve(Explorer(load_design(path), design_path=str(path)))
        _get(visco, "/api/creep", {"voltage": "1 kV"})  # warm
        creep = [_get(visco, "/api/creep", {"voltage": volts})
                 for volts in ("1.2 kV", "2.2 kV", "2.9 kV", "3.4 kV")]  # 3.4 kV snaps through
        rows.append(("creep of a new step, mean [s]", statistics.mean(creep), 1.0))
        rows.append(("creep of the same step again (cached) [s]",
                     _get(visco, "/api/creep", {"voltage": "2.2 kV"}), 0.2))
        visco.shutdown()
    elastic.shutdown()

    ok = all(value <= target for _, value, target in rows)
    if args.json:
        json.dump({"rows": [{"name": n, "value": v, "target": tg, "ok": v <= tg}
                            for n, v, tg in rows], "ok": ok}, sys.stdout, indent=2)
        print()
    else:
        width = max(len(n) for n, _, _ in rows)
        for name, value, target in rows:
            flag = "ok" if value <= target else "MISSED"
            print(f"{name:<{width}}  {value:10.4g}   (target {target:g})  {flag}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
