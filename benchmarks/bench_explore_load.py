"""The explorer under load, on the loopback interface (targets in brackets).

    python benchmarks/bench_explore_load.py                 # a table; exits 1 if a target is missed
    python benchmarks/bench_explore_load.py --requests 1000 --json

* the latency of ``/api/solve`` while an idle half-open connection is held open  [< 5 s]
* N requests (default 200) over 40 designs, 8 at a time, with the idle connection still
  open: how many answered 200 [all], their median and largest latency, and the resident
  memory of the server's process before, after the first half and at the end; the growth
  over the second half                                                          [< 150 MB]

tests/explore/test_robustness.py checks the same load for its answers and its memory
(generous bounds); the times are measured here, not asserted there.
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import sys
import threading
import time
import urllib.parse
import urllib.request
from concurrent.futures import ThreadPoolExecutor


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--requests", type=int, default=200)
    p.add_argument("--concurrency", type=int, default=8)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)

    from hcde import table1_design
    from hcde.explore import Explorer, ExplorerServer

    srv = ExplorerServer(Explorer(table1_design()), 0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    base = srv.url.rstrip("/")

    def get(path, query):
        t = time.perf_counter()
        url = base + path + "?" + urllib.parse.urlencode(query)
        try:
            with urllib.request.urlopen(url, timeout=120) as response:
                response.read()
                status = response.status
        except urllib.error.HTTPError as exc:
            status = exc.code
        return status, time.perf_counter() - t

    designs = [f"{3.2 + 0.025 * k:.3f}" for k in range(40)]
    routes = ("/api/solve", "/api/profiles", "/api/branch", "/api/info")

    def request(i):
        query = {"prestretch": designs[i % len(designs)], "voltage": f"{1 + 0.01 * (i % 50):.2f} kV"}
        path = routes[i % len(routes)]
        if path in ("/api/branch", "/api/info"):
            query.pop("voltage")
        return get(path, query)

    get("/api/solve", {"voltage": "1 kV"})  # compiled and traced before any timing
    before = rss_mb()
    idle = socket.create_connection(srv.server_address[:2])
    idle.sendall(b"GET /api/solve?volt")
    status, idle_latency = get("/api/solve", {"voltage": "2.5 kV"})
    half = args.requests // 2
    with ThreadPoolExecutor(args.concurrency) as pool:
        first = list(pool.map(request, range(half)))
        middle = rss_mb()
        second = list(pool.map(request, range(half, args.requests)))
    after = rss_mb()
    idle.close()
    srv.shutdown()
    srv.server_close()
    answers = first + second
    times = [t for _, t in answers]
    out = {
        "latency_with_idle_connection_s": round(idle_latency, 3),
        "requests": args.requests, "concurrency": args.concurrency,
        "answered_200": sum(s == 200 for s, _ in answers),
        "median_latency_s": round(statistics.median(times), 3),
        "max_latency_s": round(max(times), 3),
        "rss_before_mb": round(before), "rss_middle_mb": round(middle),
        "rss_after_mb": round(after), "growth_second_half_mb": round(after - middle, 1),
    }
    ok = (status == 200 and idle_latency < 5.0 and out["answered_200"] == args.requests
          and after - middle < 150)
    if args.json:
        print(json.dumps({**out, "ok": ok}, indent=2))
    else:
        for key, value in out.items():
            print(f"{key:34s} {value}")
        print("all targets met" if ok else "a target was missed")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
