"""Time of a user's first and later runs: the commands as typed, in new processes.

    python benchmarks/bench_first_run.py              # prints a table, exits 0
    python benchmarks/bench_first_run.py --json
    python benchmarks/bench_first_run.py --python /path/to/venv/bin/python --cold 2

* ``hcde reproduce --out DIR`` cold: nothing compiled yet (a new, empty numba cache
  directory, NUMBA_CACHE_DIR: the kernels cached next to the source are not seen), with
  the time to its first line on stderr (the "compiling" notice, printed on a terminal:
  stderr is a pseudo-terminal here, as for a user)                       [< 10 s, < 3 s]
* the same command warm (the cache the cold run wrote)                    [~3 s]
* ``hcde solve --voltage "2 kV"`` warm                                    [< 1 s]
* ``import hcde`` in a new process

Wall-clock times on the machine that runs them; warm runs are the best of ``--repeat``.
The interpreter is this one unless ``--python`` names another (a fresh venv with a
non-editable ``pip install .``: the first run of an installed package).
"""

from __future__ import annotations

import argparse
import json
import os
import pty
import select
import subprocess
import sys
import tempfile
import time


def _timed(cmd, env, cwd, timeout):
    """(seconds, seconds to the first byte on stderr or None, stderr text, return code):
    ``cmd`` run with its stderr on a pseudo-terminal, stdout discarded; killed after
    ``timeout`` seconds (return code None)."""
    master, slave = pty.openpty()
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=slave, env=env, cwd=cwd,
                            stdin=subprocess.DEVNULL)
    os.close(slave)
    first, chunks, closed = None, [], False
    while True:
        if time.perf_counter() - t0 > timeout:
            proc.kill()
            proc.wait()
            os.close(master)
            return time.perf_counter() - t0, first, b"".join(chunks).decode(errors="replace"), None
        ready = False
        if not closed:
            ready = bool(select.select([master], [], [], 0.05)[0])
        else:
            time.sleep(0.05)
        if ready:
            try:
                data = os.read(master, 4096)
            except OSError:  # every holder of the terminal has closed it (EIO on Linux)
                data = b""
            if data:
                if first is None:
                    first = time.perf_counter() - t0
                chunks.append(data)
                continue
            closed = True  # a readable terminal with nothing to read: at its end, for good
        if proc.poll() is not None and (closed or not ready):
            break
    elapsed = time.perf_counter() - t0
    os.close(master)
    return elapsed, first, b"".join(chunks).decode(errors="replace"), proc.returncode


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--python", default=sys.executable, help="the interpreter to time")
    parser.add_argument("--cold", type=int, default=1, help="cold runs (each a new cache)")
    parser.add_argument("--repeat", type=int, default=3, help="warm runs (best taken)")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds after which a run is stopped and reported as failed")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    results: dict = {}
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "figures")
        reproduce = [args.python, "-m", "hcde", "reproduce", "--out", out]
        solve = [args.python, "-m", "hcde", "solve", "--voltage", "2 kV"]
        cold, first_line = [], []
        for i in range(args.cold):
            env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(work, f"cache{i}")}
            t, first, err, code = _timed(reproduce, env, work, args.timeout)
            if code != 0:
                print(err or f"{' '.join(reproduce)}: stopped after {args.timeout:g} s",
                      file=sys.stderr)
                return 1
            cold.append(t)
            first_line.append(first)
            results["first line on stderr, cold"] = err.strip().splitlines()[0] if err else ""
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(work, "cache0")}
        warm = [_timed(reproduce, env, work, args.timeout) for _ in range(args.repeat)]
        solved = [_timed(solve, env, work, args.timeout) for _ in range(args.repeat)]
        imports = [_timed([args.python, "-c", "import hcde"], env, work, args.timeout)
                   for _ in range(args.repeat)]
        results.update({
            "hcde reproduce, cold [s]": min(cold),
            "  its first line on stderr after [s]": min(f for f in first_line if f is not None)
            if any(f is not None for f in first_line) else None,
            "hcde reproduce, warm [s]": min(r[0] for r in warm),
            "  warm run printed on stderr": any(r[2].strip() for r in warm),
            'hcde solve --voltage "2 kV", warm [s]': min(r[0] for r in solved),
            "import hcde, new process [s]": min(r[0] for r in imports),
        })
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        width = max(map(len, results))
        for key, value in results.items():
            shown = f"{value:10.2f}" if isinstance(value, float) else f"{value}"
            print(f"{key:<{width}}  {shown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
