"""The explorer keeps the loaded design's own values within its sliders' ranges, answers
every method but GET and HEAD with a JSON 405, and says what a bare solve needs."""

from __future__ import annotations

import http.client
import json
from pathlib import Path

import pytest

from hcde.explore import Explorer
from hcde.io.config import load_design

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def dot():
    return Explorer(load_design(str(EXAMPLES / "braille-dot.toml")))


@pytest.fixture(scope="module")
def server(serve, dot):
    with serve(dot) as srv:
        yield srv


def request(srv, method: str, path: str, body: bytes | None = None):
    conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=60)
    try:
        conn.request(method, path, body=body)
        resp = conn.getresponse()
        return resp.status, dict(resp.getheaders()), resp.read()
    finally:
        conn.close()


def test_the_ranges_hold_the_design_files_own_values(dot):
    info = dot.design_info()
    design = dot.design
    assert design.apex_height == pytest.approx(0.7e-3)  # above 0.6 top ring radii (0.432 mm)
    assert info["apex_height"] == design.apex_height
    low, high = info["ranges"]["apex_height"]
    assert low <= design.apex_height <= high
    for side in ("top", "bottom"):
        m = getattr(design, side)
        for key in ("ring_radius", "thickness", "prestretch"):
            low, high = info["ranges"][side][key]
            assert low <= getattr(m, key) <= high, (side, key)
    # the maximum voltage is the file's design's, not that of a lowered apex
    assert info["max_voltage"] == pytest.approx(dot.actuator_for(design).value.max_voltage()
                                                .state.voltage)


@pytest.mark.parametrize("method", ["POST", "PUT", "DELETE", "PATCH", "OPTIONS"])
def test_other_methods_are_a_json_405_with_allow(server, method):
    status, headers, body = request(server, method, "/api/solve?voltage=1%20kV", b"{}")
    assert status == 405
    assert headers["Allow"] == "GET, HEAD"
    assert headers["Content-Type"] == "application/json"
    assert json.loads(body)["error"].startswith(f"{method}: method not allowed")


def test_an_unknown_method_is_a_json_405_too(server):
    status, headers, body = request(server, "BREW", "/")
    assert status == 405
    assert headers["Allow"] == "GET, HEAD"
    assert "error" in json.loads(body)


def test_head_answers_get_s_headers_without_a_body(server):
    status, headers, body = request(server, "HEAD", "/api/info")
    assert status == 200
    assert headers["Content-Type"] == "application/json"
    assert int(headers["Content-Length"]) > 0
    assert body == b""


def test_a_bare_solve_mentions_the_stroke(server):
    status, _, body = request(server, "GET", "/api/solve")
    assert status == 400
    assert "stroke" in json.loads(body)["error"]
