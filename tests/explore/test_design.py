"""The explorer edits a real design: both membranes by their own keys, material sets with
or without their viscous branches, ranges and maxima that follow every change, the glassy
state between the relaxed and the glassy maxima, and ``/api/design`` as a design file that
``hcde solve`` reads back to the page's state (to the byte)."""

from __future__ import annotations

import json
import urllib.error
import urllib.parse
import urllib.request

import pytest

from hcde import table1_design
from hcde.cli import main
from hcde.explore import Explorer
from hcde.io.config import load_design, loads_design, with_material_set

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

#: what the page sends for a design: every membrane value of both sides, the sets, the switch
PAGE = {"top.material": "vhb4910-wang2016", "viscoelastic": "off",
        "top.ring_radius": "9.5 mm", "top.thickness": "55 um", "top.prestretch": "3.6",
        "bottom.ring_radius": "11 mm", "bottom.thickness": "70 um", "bottom.prestretch": "4.2",
        "apex_height": "1.6 mm"}


@pytest.fixture(scope="module")
def server(serve):
    with serve(Explorer(table1_design())) as srv:
        yield srv


@pytest.fixture(scope="module")
def visco_server(serve):
    with serve(Explorer(loads_design(VISCO))) as srv:
        yield srv


def get(srv, path: str, query: dict | None = None):
    url = srv.url.rstrip("/") + path + ("?" + urllib.parse.urlencode(query) if query else "")
    try:
        with urllib.request.urlopen(url, timeout=120) as response:
            return response.status, response.read(), dict(response.headers)
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read(), dict(exc.headers)


def hcde_json(capsys, *args) -> tuple[bytes, int]:
    capsys.readouterr()
    code = main([*args, "--json"])
    return capsys.readouterr().out.encode(), code


@pytest.mark.parametrize("query, loads", [
    (PAGE, {"voltage": "2 kV"}),
    (PAGE, {"voltage": "1.5 kV", "punch_displacement": "0.3 mm"}),
    ({"prestretch": "3", "viscoelastic": "off"}, {"voltage": "2.2 kV"}),
    ({"top.material": "vhb4910-wang2016", "bottom.material": "vhb4910-hossain2012",
      "top.prestretch": "3.6", "viscoelastic": "on"}, {"voltage": "2.5 kV"}),
])
def test_api_design_reads_back_to_the_same_state(server, tmp_path, capsys, query, loads):
    status, text, headers = get(server, "/api/design", query)
    assert status == 200, text
    assert headers["Content-Type"].startswith("application/toml")
    assert headers["Content-Disposition"].startswith('attachment; filename="table1.toml"')
    path = tmp_path / "saved.toml"
    path.write_bytes(text)
    status, page, headers = get(server, "/api/solve", {**query, **loads})
    assert status == 200, page
    args = [a for key, value in loads.items() for a in ("--" + key.replace("_", "-"), value)]
    expected, code = hcde_json(capsys, "solve", str(path), *args)
    assert page == expected  # byte for byte: the saved file is the page's design
    assert headers["X-HCDE-Exit-Status"] == str(code)
    # and the design keys did change the state
    _, table1, _ = get(server, "/api/solve", loads)
    assert json.loads(table1)["apical_displacement"] != json.loads(page)["apical_displacement"]


def test_api_design_of_a_viscoelastic_design_keeps_its_branches(visco_server, tmp_path):
    status, text, _ = get(visco_server, "/api/design", {"prestretch": "3.8"})
    assert status == 200
    path = tmp_path / "vhb.toml"
    path.write_bytes(text)
    saved = load_design(path)
    assert len(saved.top.branches) == len(loads_design(VISCO).top.branches) > 0
    assert saved.top.prestretch == 3.8 and saved.identical
    # off: the same geometry without the branches
    status, text, _ = get(visco_server, "/api/design", {"prestretch": "3.8", "viscoelastic": "off"})
    path.write_bytes(text)
    assert load_design(path).top.branches == () and b"branches" not in text


def test_per_membrane_keys_are_those_of_a_design_file(server, tmp_path, capsys):
    path = tmp_path / "dissimilar.toml"
    path.write_text('based_on = "table1"\nname = "table1"\n[top]\nthickness = "50 um"\n'
                    '[bottom]\nring_radius = "12 mm"\nprestretch = 3.5\n')
    expected, _ = hcde_json(capsys, "solve", str(path), "--voltage", "2 kV")
    status, body, _ = get(server, "/api/solve", {"top.thickness": "50 um",
                                                 "bottom.ring_radius": "12 mm",
                                                 "bottom.prestretch": "3.5", "voltage": "2 kV"})
    assert status == 200 and body == expected


def test_a_material_set_replaces_the_law_modulus_and_permittivity():
    base = table1_design()
    both = with_material_set(base, "material", "vhb4910-wang2016")
    assert both.top == both.bottom and both.top.material.name == "gent"
    assert both.top.shear_modulus == pytest.approx(15.36e3) and both.top.ring_radius == 0.01
    assert len(both.top.branches) > 0  # a viscoelastic set brings its branches
    assert with_material_set(base, "material", "vhb4910-wang2016", branches=False).top.branches == ()
    # (the Sylgard set of main's version was dropped on the everyday branch: its constants
    # had no source that could be read; the silicone set is Elastosil's)
    top = with_material_set(base, "top.material", "elastosil2030-hoffstadt2018")
    assert top.top.shear_modulus == pytest.approx(361.4e3) and top.bottom == base.bottom
    assert top.top.material.name == "yeoh"
    with pytest.raises(ValueError, match="unknown material set 'rubber'"):
        with_material_set(base, "material", "rubber")
    with pytest.raises(ValueError, match="not a material key"):
        with_material_set(base, "top.thickness", "vhb4905")


def test_the_ranges_and_the_maximum_follow_the_design(server):
    # after moving the prestretch from 4 to 3 the page showed the old maximum (3.1954 kV)
    # and kept the voltage slider's range, so that it asked for states above the maximum
    _, four, _ = get(server, "/api/info", {"prestretch": "4"})
    _, three, _ = get(server, "/api/info", {"prestretch": "3"})
    four, three = json.loads(four), json.loads(three)
    assert three["max_voltage"] < four["max_voltage"]
    assert three["ranges"]["voltage"][1] == pytest.approx(three["max_voltage"] * (1 - 1e-4))
    status, body, _ = get(server, "/api/solve", {"prestretch": "3",
                                                 "voltage": f"{three['ranges']['voltage'][1]} V"})
    assert status == 200 and json.loads(body)["max_voltage"] == three["max_voltage"]
    # the prestretch a Gent law allows, the apex height a smaller ring allows (a Gent set
    # with Jm = 30: the Sylgard set that had it was dropped on the everyday branch)
    gent_30 = {"material": "vhb4910-wang2016", "jm": "30"}
    _, gent, _ = get(server, "/api/info", {**gent_30, "prestretch": "2", "ring_radius": "5 mm"})
    gent = json.loads(gent)
    top = gent["ranges"]["top"]["prestretch"][1]
    offered = {m["name"]: m["max_prestretch"] for m in gent["materials"]}
    # Jm = 30: the chains lock near 4.06; 30 % of the margin is left to the inflation
    assert top == pytest.approx(3.46, abs=0.01)
    assert all(1.5 < v <= 6.0 for v in offered.values()) and "sylgard186-akbari2013" not in offered
    assert gent["ranges"]["apex_height"][1] == pytest.approx(0.6 * 5e-3)
    status, body, _ = get(server, "/api/info", {**gent_30, "prestretch": f"{top:.6f}"})
    assert status == 200 and json.loads(body)["max_voltage"] > 0


def test_between_the_maxima_the_glassy_state_is_shown(visco_server):
    _, info, _ = get(visco_server, "/api/info")
    info = json.loads(info)
    relaxed, glassy = info["max_voltage"], info["glassy_max_voltage"]
    assert glassy > relaxed > 0 and info["ranges"]["voltage"][1] > relaxed
    between = {"voltage": f"{0.5 * (relaxed + glassy):.6g} V"}
    status, body, _ = get(visco_server, "/api/solve", between)
    assert status == 422 and "above the maximum voltage" in json.loads(body)["error"]
    status, body, _ = get(visco_server, "/api/profiles", {**between, "limit": "glassy"})
    prof = json.loads(body)
    assert status == 200 and prof["limit"] == "glassy" and prof["verdict"] == "ok"
    assert prof["top"]["z"][0] > 0 > prof["bottom"]["z"][0] and prof["apical_displacement"] > 0
    # below the relaxed maximum the glassy state is stiffer than the equilibrium
    below = {"voltage": f"{0.8 * relaxed:.6g} V"}
    _, now, _ = get(visco_server, "/api/profiles", {**below, "limit": "glassy"})
    _, later, _ = get(visco_server, "/api/profiles", below)
    assert 0 < json.loads(now)["apical_displacement"] < json.loads(later)["apical_displacement"]
    status, body, _ = get(visco_server, "/api/profiles", {**below, "limit": "glassy",
                                                          "viscoelastic": "off"})
    assert status == 400 and "no viscous branches" in json.loads(body)["error"]


def test_the_viscoelastic_switch_and_the_sets(server):
    status, body, _ = get(server, "/api/branch", {"material": "vhb4910-hossain2012",
                                                  "viscoelastic": "on"})
    on = json.loads(body)
    assert status == 200 and on["viscoelastic"] and on["glassy_max_voltage"] > on["max_voltage"]
    _, body, _ = get(server, "/api/branch", {"material": "vhb4910-hossain2012",
                                             "viscoelastic": "off"})
    off = json.loads(body)
    assert not off["viscoelastic"] and off["max_voltage"] == on["max_voltage"]
    status, body, _ = get(server, "/api/creep", {"material": "vhb4910-hossain2012",
                                                 "viscoelastic": "on", "voltage": "2 kV",
                                                 "points": "6"})
    assert status == 200 and json.loads(body)["relaxed"]["apical_displacement"] > 0
    status, body, _ = get(server, "/api/info", {"viscoelastic": "maybe"})
    assert status == 400 and "viscoelastic: give on or off" in json.loads(body)["error"]
