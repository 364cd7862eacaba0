"""The explorer against its clients: an idle or slow connection holds its own thread and no
other request, the work of one request and the caches are bounded, a value with a control
character is refused, and a bounded load (200 requests, 8 at a time, while an idle
connection is held open) is answered in full with the memory bounded. Loopback only; every
server here stops by itself.

No verdict depends on a duration: a request that must not wait behind an idle connection
is given a client timeout far below the server's socket timeout, so that it fails only if
it did wait; a connection that must be closed is read until the server closes it.
"""

from __future__ import annotations

import json
import socket
import threading
import urllib.error
import urllib.parse
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import pytest

from hcde import table1_design
from hcde.explore import Explorer
from hcde.explore import server as explore_server
from hcde.io.config import loads_design

VISCO = """\
name = "vhb"
[membrane]
ring_radius = "10 mm"
prestretch = 4.0
thickness = "60.6 um"
material = "vhb4910-hossain2012"
[fluid]
apex_height = "1.78 mm"
"""

#: the server's socket timeout where a test holds a connection idle: far above the client
#: timeout of the requests that must not wait for it
LONG = 600.0


def get(srv, path: str, query: dict | None = None, *, timeout: float = 60.0):
    url = srv.url.rstrip("/") + path + ("?" + urllib.parse.urlencode(query) if query else "")
    try:
        with urllib.request.urlopen(url, timeout=timeout) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


def raw_get(srv, target: str) -> tuple[int, bytes]:
    """A request line sent as it is (no quoting by the client)."""
    host, port = srv.server_address[:2]
    with socket.create_connection((host, port), timeout=60) as s:
        s.sendall(f"GET {target} HTTP/1.0\r\nHost: x\r\n\r\n".encode("latin-1"))
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


@contextmanager
def idle_connection(srv, first_bytes: bytes = b""):
    """A connection held open that sends ``first_bytes`` (a half request) and then nothing."""
    s = socket.create_connection(srv.server_address[:2], timeout=60)
    if first_bytes:
        s.sendall(first_bytes)
    try:
        yield s
    finally:
        s.close()


def still_open(s: socket.socket) -> bool:
    """Whether the server has not closed the connection (nothing to read, no end of file)."""
    s.setblocking(False)
    try:
        return s.recv(1, socket.MSG_PEEK) != b""
    except BlockingIOError:
        return True
    finally:
        s.setblocking(True)


def read_until_closed(s: socket.socket, timeout: float = 120.0) -> bytes:
    s.settimeout(timeout)
    data = b""
    while chunk := s.recv(65536):
        data += chunk
    return data


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


# --- one idle or slow client stops no one -------------------------------------------------------


def test_an_idle_connection_does_not_hold_another_request(serve):
    # one idle half-open connection made every other request wait (a normal request timed
    # out at 15 s): here the idle one would hold it for LONG = 600 s, the request waits 60 s
    with serve(socket_timeout=LONG, request_timeout=LONG) as srv:
        with idle_connection(srv, b"GET /api/solve?volt") as idle:
            status, body = get(srv, "/api/solve", {"voltage": "2.5 kV"}, timeout=60)
            assert status == 200 and json.loads(body)["voltage"] == 2500.0
            assert still_open(idle)  # it was answered while the idle one was held


def test_an_idle_connection_is_closed_at_the_socket_timeout(serve):
    with serve(socket_timeout=0.5, request_timeout=LONG) as srv:
        with idle_connection(srv, b"GET /api/solve?volt") as idle:
            assert read_until_closed(idle) == b""  # closed by the server, nothing sent


def test_a_client_that_sends_a_byte_at_a_time_is_closed_at_the_request_deadline(serve):
    # each byte comes within the socket timeout; the deadline on the whole head closes it
    with serve(socket_timeout=LONG, request_timeout=0.5) as srv:
        with idle_connection(srv, b"G") as slow:
            stop = threading.Event()

            def drip():
                for c in b"ET /api/solve?voltage=1%20kV HTTP/1.0\r\n":
                    if stop.wait(0.05):
                        return
                    try:
                        slow.sendall(bytes([c]))
                    except OSError:
                        return

            dripping = threading.Thread(target=drip, daemon=True)
            dripping.start()
            try:
                assert b"200 OK" not in read_until_closed(slow)
            finally:
                stop.set()
                dripping.join(timeout=10)


def test_connections_beyond_the_slots_are_told_busy_at_once(serve):
    with serve(socket_timeout=LONG, request_timeout=LONG, max_connections=2) as srv:
        with idle_connection(srv, b"GET /"), idle_connection(srv, b"GET /"):
            status, body = get(srv, "/api/solve", {"voltage": "1 kV"}, timeout=60)
            assert status == 503 and "busy: 2 connections are open" in json.loads(body)["error"]
        # the slots free again when the idle ones close
        for _ in range(50):
            status, _ = get(srv, "/api/solve", {"voltage": "1 kV"}, timeout=60)
            if status == 200:
                break
            threading.Event().wait(0.1)
        assert status == 200


# --- the work of one request, the values it takes ----------------------------------------------


def test_creep_points_beyond_the_cap_are_refused_before_any_work(serve, tmp_path, monkeypatch):
    # GET /api/creep?points=100000000 got the server killed by the OOM killer at 11.9 GB
    def refuse(*args, **kwargs):
        raise AssertionError("computed although the input is out of range")

    monkeypatch.setattr(explore_server, "creep_report", refuse)
    with serve(Explorer(loads_design(VISCO))) as srv:
        for points, message in (("100000000", "points: must be an integer in [1, 1000], got "
                                              "100000000"),
                                ("0", "points: must be an integer in [1, 1000], got 0"),
                                ("2.5", "points: must be an integer in [1, 1000], got '2.5'")):
            status, body = get(srv, "/api/creep", {"voltage": "2 kV", "points": points})
            assert (status, json.loads(body)["error"]) == (400, message)
        status, body = get(srv, "/api/creep", {"voltage": "2 kV", "duration": "1e12 s"})
        assert status == 400
        assert json.loads(body)["error"] == ("duration: must be a time in [1e-09 s, 1e+09 s], "
                                             "got 1000000000000.0 s")
        status, body = get(srv, "/api/creep", {"voltage": "2 kV", "rtol": "1e-12"})
        assert status == 400
        assert json.loads(body)["error"] == "rtol: must be a number in [1e-06, 0.5], got 1e-12"


@pytest.mark.parametrize("target", [
    "/api/solve?voltage=2%00",            # a NUL byte was read as a number
    "/api/solve?voltage=2%20kV%0A",
    "/api/solve?voltage=1%20kV&prestretch=4%1B",
    "/api/solve?volt%00age=1%20kV",
])
def test_a_value_with_a_control_character_is_refused(serve, target):
    with serve() as srv:
        status, body = raw_get(srv, target)
    assert status == 400 and "control characters are not allowed" in json.loads(body)["error"]


def test_malformed_queries_are_json_errors(serve):
    with serve() as srv:
        status, body = raw_get(srv, "/api/solve?voltage=%FF%FE")
        assert status == 400 and json.loads(body)["error"] == "query: not UTF-8 text"
        many = "&".join(f"k{i}=1" for i in range(100))
        status, body = raw_get(srv, "/api/solve?" + many)
        assert status == 400 and "more than 64 keys" in json.loads(body)["error"]
        status, body = raw_get(srv, "/api/solve?voltage=-1%20kV")
        assert status == 400 and json.loads(body)["error"] == ("voltage: must be a voltage >= "
                                                               "0 kV, got -1 kV (-1000 V)")
        # path traversal stays refused
        for target in ("/../../etc/passwd", "/static/../server.py", "/%2e%2e/%2e%2e/etc/passwd"):
            status, body = raw_get(srv, target)
            assert status == 404 and "not found" in json.loads(body)["error"]


def test_the_caches_are_bounded_in_entries_and_bytes():
    explorer = Explorer(loads_design(VISCO), cache_size=3, creep_bytes=20_000)
    sizes = []
    for i in range(6):
        explorer.branch({"prestretch": f"{3.6 + 0.1 * i:.1f}"})
        sizes.append(len(explorer.creep_json({"voltage": f"{1 + 0.1 * i:.1f} kV",
                                              "points": "12"})))
    assert len(explorer.actuators) == 3 and len(explorer.viscoelastic) == 3
    assert sum(sizes) > 20_000  # the bound bites: all six answers would not fit
    assert 0 < explorer.creep_answers.nbytes <= 20_000
    assert 1 <= len(explorer.creep_answers) < 6


def test_one_computation_per_key_and_others_in_parallel():
    from hcde.explore.server import BoundedCache

    cache, started, release, calls = BoundedCache(4), threading.Event(), threading.Event(), []

    def slow():
        calls.append("slow")
        started.set()
        release.wait(60)
        return "a"

    with ThreadPoolExecutor(3) as pool:
        first = pool.submit(cache.get, "a", slow)
        started.wait(60)
        again = pool.submit(cache.get, "a", slow)   # waits for the first one's answer
        other = pool.submit(cache.get, "b", lambda: "b")
        assert other.result(timeout=60) == "b"       # not behind the slow key
        release.set()
        assert first.result(timeout=60) == again.result(timeout=60) == "a"
    assert calls == ["slow"]


# --- a bounded load while an idle connection is held ------------------------------------------


@pytest.mark.slow
def test_200_requests_8_at_a_time_all_answer_with_an_idle_connection_open(serve):
    """Many requests, several at a time, while an idle connection is held open: all answer,
    and memory stays bounded (the caches by their sizes, the process within a generous
    bound). 200 requests over 40 designs; the second half must not grow the process by more
    than 150 MB (a leak of the 0.7 MB a request once seen would add 70 MB a hundred
    requests, and the actuators kept are 8)."""
    if not Path("/proc/self/statm").exists():
        pytest.skip("needs /proc to read the memory of the process")
    designs = [f"{3.2 + 0.025 * k:.3f}" for k in range(40)]
    routes = ("/api/solve", "/api/profiles", "/api/branch", "/api/info")

    def request(i):
        query = {"prestretch": designs[i % len(designs)], "voltage": f"{1 + 0.01 * (i % 50):.2f} kV"}
        path = routes[i % len(routes)]
        if path in ("/api/branch", "/api/info"):
            query.pop("voltage")
        return get(srv, path, query, timeout=120)[0]

    explorer = Explorer(table1_design())
    with serve(explorer, socket_timeout=LONG, request_timeout=LONG) as srv:
        with idle_connection(srv, b"GET /api/solve?volt") as idle:
            with ThreadPoolExecutor(8) as pool:
                first = list(pool.map(request, range(100)))
                middle = rss_bytes()
                second = list(pool.map(request, range(100, 200)))
            after = rss_bytes()
            assert still_open(idle)
    statuses = first + second
    assert len(statuses) == 200 and set(statuses) == {200}
    assert len(explorer.actuators) <= 8
    assert after - middle < 150 * 2**20, f"grew by {(after - middle) / 2**20:.0f} MB"
