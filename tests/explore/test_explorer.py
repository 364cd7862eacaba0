"""The explorer: its API agrees with ``hcde solve --json`` to the last digit, it listens on
loopback only, and its page works in a real headless browser (Debian's chromium)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

from hcde import Actuator
from hcde.cli import main
from hcde.explore import HOST, Explorer
from hcde.io.config import load_design, loads_design

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def server(serve):
    with serve() as srv:
        yield srv


def get(srv, path: str, query: dict | None = None) -> tuple[int, bytes, dict]:
    url = srv.url.rstrip("/") + path
    if query:
        url += "?" + urllib.parse.urlencode(query)
    try:
        # a guard against a hang, not a speed check: a first creep request compiles the
        # history kernels, which takes minutes on a loaded machine with a cold cache
        with urllib.request.urlopen(url, timeout=900) as response:
            return response.status, response.read(), dict(response.headers)
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read(), dict(exc.headers)


def cli_solve(args: list[str], command: str = "solve") -> tuple[bytes, int]:
    """``hcde solve ... --json`` in a process of its own, as a user runs it."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"), env.get("PYTHONPATH")]))
    done = subprocess.run([sys.executable, "-m", "hcde", command, *args, "--json"],
                          capture_output=True, env=env, timeout=300, check=False)
    return done.stdout, done.returncode


DESIGN = """\
name = "table1"
[membrane]
ring_radius = "10 mm"
prestretch = {prestretch}
thickness = "{thickness}"
material = "neo-hookean"
field_unit = "1.73e7 V/m"
relative_permittivity = 4.7
[fluid]
apex_height = "{apex_height}"
"""


#: a viscoelastic design: the Table 1 geometry in VHB 4910 with Hossain et al.'s branches
VISCO = DESIGN.replace('material = "neo-hookean"\nfield_unit = "1.73e7 V/m"\n',
                       'material = "vhb4910-hossain2012"\n')
assert VISCO != DESIGN


@pytest.fixture(scope="module")
def visco_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("visco") / "vhb.toml"
    path.write_text(VISCO.format(prestretch="4.0", thickness="60.6 um", apex_height="1.78 mm"))
    return path


@pytest.fixture(scope="module")
def visco_server(serve, visco_file):
    with serve(Explorer(load_design(visco_file), design_path=str(visco_file))) as srv:
        yield srv


def test_listens_on_loopback_only(server):
    assert HOST == "127.0.0.1"
    assert server.server_address[0] == "127.0.0.1"
    assert server.url.startswith("http://127.0.0.1:")


@pytest.mark.cli
@pytest.mark.parametrize("query, cli_args", [
    ({"voltage": "2.5 kV"}, ["--voltage", "2.5 kV"]),
    ({"voltage": "1 kV", "force": "5 mN"}, ["--voltage", "1 kV", "--force", "5 mN"]),
])
def test_api_solve_is_the_json_of_hcde_solve(server, query, cli_args):
    status, body, headers = get(server, "/api/solve", query)
    assert status == 200
    expected, code = cli_solve(cli_args)
    assert body == expected  # byte for byte: every digit
    assert headers["X-HCDE-Exit-Status"] == str(code)
    report = json.loads(body)
    assert report["design"] == "table1" and report["verdict"] in ("ok", "unstable")


@pytest.mark.cli
def test_api_solve_with_design_keys_is_hcde_solve_of_that_design_file(server, tmp_path):
    values = {"prestretch": "4.3", "thickness": "55 um", "apex_height": "1.6 mm"}
    path = tmp_path / "changed.toml"
    path.write_text(DESIGN.format(**values))
    status, body, _ = get(server, "/api/solve",
                          {**values, "voltage": "1 kV", "punch_displacement": "0.3 mm"})
    assert status == 200, body
    expected, _ = cli_solve([str(path), "--voltage", "1 kV", "--punch-displacement", "0.3 mm"])
    assert body == expected
    report = json.loads(body)
    # the design keys did change the state: not the Table 1 answer at the same loads
    _, table1, _ = get(server, "/api/solve", {"voltage": "1 kV", "punch_displacement": "0.3 mm"})
    assert json.loads(table1)["force"] != report["force"]
    assert report["force"] > 0  # the punch is held in contact


def test_api_errors_are_one_line_json(server):
    status, body, _ = get(server, "/api/solve", {"voltage": "2,5 kV"})
    assert status == 400 and "comma" in json.loads(body)["error"]
    status, body, _ = get(server, "/api/solve", {"voltage": "9 kV"})
    assert status == 422 and "above the maximum voltage" in json.loads(body)["error"]
    status, body, _ = get(server, "/api/solve", {"voltage": "1 kV", "colour": "red"})
    assert status == 400 and "colour" in json.loads(body)["error"]
    status, body, _ = get(server, "/api/solve", {})
    assert status == 400 and "voltage" in json.loads(body)["error"]
    status, body, _ = get(server, "/api/nothing")
    assert status == 404


def test_branch_and_profiles_describe_the_state(server):
    status, body, _ = get(server, "/api/branch", {"prestretch": "4"})
    branch = json.loads(body)
    assert status == 200
    assert branch["max_voltage"] == pytest.approx(3046.76, abs=0.5)  # the README's 3.047 kV
    assert branch["voltage"][0] == 0.0 and max(branch["voltage"]) <= branch["max_voltage"] * (1 + 1e-9)
    assert all(b >= a for a, b in zip(branch["stroke"], branch["stroke"][1:]))  # stroke grows
    status, body, _ = get(server, "/api/profiles", {"voltage": "2.5 kV"})
    prof = json.loads(body)
    assert status == 200 and prof["verdict"] == "ok"
    kinds = {m["kind"] for m in prof["margins"]}
    assert {"loss_of_tension", "material_instability", "snap_through"} <= kinds
    # the shapes end on the rings, the top above and the bottom below their plane
    assert prof["top"]["r"][-1] == pytest.approx(0.01, rel=1e-6)
    assert prof["bottom"]["r"][-1] == pytest.approx(0.01, rel=1e-6)
    assert prof["top"]["z"][0] > 0 > prof["bottom"]["z"][0]
    assert prof["top"]["z"][0] == pytest.approx(1.78e-3 - prof["apical_displacement"], rel=1e-6)


def test_answers_one_voltage_after_another(server):
    # how fast it answers is measured by benchmarks/bench_explore.py, not asserted here
    get(server, "/api/solve", {"voltage": "1.5 kV"})
    for volts in ("1.6 kV", "1.7 kV", "1.8 kV"):
        status, _, _ = get(server, "/api/solve", {"voltage": volts})
        assert status == 200
        get(server, "/api/profiles", {"voltage": volts})


# --- the creep of the current step ------------------------------------------------------------

@pytest.mark.cli
@pytest.mark.parametrize("query, cli_args", [
    # holds: creeps from the glassy towards the relaxed stroke
    ({"voltage": "2 kV"}, ["--voltage", "2 kV", "--duration", "1 h", "--points", "24",
                           "--rtol", "1e-3"]),
    # between the relaxed and the glassy maximum voltage: a delayed snap-through
    ({"voltage": "3.3 kV", "duration": "2000 s", "points": "12", "rtol": "1e-3"},
     ["--voltage", "3.3 kV", "--duration", "2000 s", "--points", "12", "--rtol", "1e-3"]),
])
def test_api_creep_is_the_json_of_hcde_creep(visco_server, visco_file, query, cli_args):
    status, body, _ = get(visco_server, "/api/creep", query)
    assert status == 200, body
    expected, code = cli_solve([str(visco_file), *cli_args], "creep")
    assert code == 0
    assert body == expected  # byte for byte: every digit
    creep = json.loads(body)
    assert creep["instantaneous"]["apical_displacement"] > 0
    if query["voltage"] == "2 kV":
        assert creep["snap_through_time"] is None
        d = creep["apical_displacement"]
        assert creep["instantaneous"]["apical_displacement"] <= d[0] < d[-1]
        assert d[-1] <= creep["relaxed"]["apical_displacement"] * (1 + 1e-3)
    else:
        assert creep["relaxed"] is None and 0 < creep["snap_through_time"] < 2000


@pytest.mark.cli
def test_api_creep_with_design_keys_is_hcde_creep_of_that_design_file(visco_server, tmp_path):
    values = {"prestretch": "4.3", "thickness": "55 um", "apex_height": "1.6 mm"}
    path = tmp_path / "changed.toml"
    path.write_text(VISCO.format(**values))
    status, body, _ = get(visco_server, "/api/creep", {**values, "voltage": "1.5 kV"})
    assert status == 200, body
    expected, _ = cli_solve([str(path), "--voltage", "1.5 kV", "--duration", "1 h", "--points",
                             "24", "--rtol", "1e-3"], "creep")
    assert body == expected


def test_api_creep_errors_are_one_line_json(server, visco_server):
    status, body, _ = get(server, "/api/creep", {"voltage": "2 kV"})  # Table 1: elastic
    assert status == 400 and "no viscous branches" in json.loads(body)["error"]
    status, body, _ = get(visco_server, "/api/creep", {"voltage": "2 kV", "punch_displacement": "1 mm"})
    assert status == 400 and "punch_displacement" in json.loads(body)["error"]
    status, body, _ = get(visco_server, "/api/creep", {"voltage": "2 kV", "points": "many"})
    assert status == 400 and "points" in json.loads(body)["error"]
    status, body, _ = get(visco_server, "/api/creep", {"prestretch": "4"})
    assert status == 400 and "voltage" in json.loads(body)["error"]


@pytest.mark.slow
def test_creep_of_the_same_step_again_is_the_cached_answer(visco_server, monkeypatch):
    # how fast it answers is measured by benchmarks/bench_explore.py, not asserted here
    from hcde.explore import server as explore_server

    original, computed = explore_server.creep_report, []

    def counted(*args, **kwargs):
        computed.append(args)
        return original(*args, **kwargs)

    monkeypatch.setattr(explore_server, "creep_report", counted)
    get(visco_server, "/api/creep", {"voltage": "1 kV"})
    bodies = {}
    for volts in ("1.2 kV", "2.2 kV", "2.9 kV", "3.4 kV"):  # the last one snaps through
        status, bodies[volts], _ = get(visco_server, "/api/creep", {"voltage": volts})
        assert status == 200
    before = len(computed)
    assert before > 0  # the count sees the steps computed
    status, again, _ = get(visco_server, "/api/creep", {"voltage": "2.2 kV"})  # the same step
    assert status == 200 and again == bodies["2.2 kV"]
    assert len(computed) == before  # answered from the cache, not computed again


def test_branch_of_a_viscoelastic_design_has_its_glassy_maximum(visco_server):
    status, body, _ = get(visco_server, "/api/branch", {})
    branch = json.loads(body)
    assert status == 200 and branch["viscoelastic"] is True
    assert branch["glassy_max_voltage"] > branch["max_voltage"] > 0


def test_explore_command_refuses_a_bad_port(capsys):
    assert main(["explore", "--no-browser", "--port", "70000"]) == 2
    assert "port" in capsys.readouterr().err


def test_explore_command_takes_a_design_file(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(DESIGN.format(prestretch="4.0", thickness="60.6 um", apex_height="1.78 mm"))
    explorer = Explorer(load_design(path), design_path=str(path))
    info = explorer.design_info()
    assert info["membranes"]["top"]["prestretch"] == info["membranes"]["bottom"]["prestretch"] == 4.0
    assert info["apex_height"] == pytest.approx(1.78e-3) and info["identical"]
    assert info["max_voltage"] == pytest.approx(3046.76, abs=0.5)
    assert info["ranges"]["voltage"] == [0.0, pytest.approx(info["max_voltage"] * (1 - 1e-4))]


# --- the page in a real browser ---------------------------------------------------------------

def _chromium() -> tuple[str, str] | None:
    browser = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


@pytest.fixture()
def browser():
    found = _chromium()
    if found is None:
        pytest.skip("Debian's chromium and chromium-driver are not installed "
                    "(.ci/run installs them: apt-get install -y chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver",
                                    reason="selenium is not installed (pip install '.[test]')")
    from selenium.webdriver.chrome.service import Service

    os.environ.setdefault("SE_AVOID_STATS", "true")  # selenium's own statistics: no network
    options = webdriver.ChromeOptions()
    options.binary_location = found[0]
    profile = tempfile.mkdtemp(prefix="hcde-chromium-")
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--window-size=1280,900"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=found[1]), options=options)
    driver.set_page_load_timeout(60)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _wait(predicate, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("the page did not update in time")


@pytest.mark.browser
def test_page_in_a_headless_browser(server, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    browser.get(server.url)
    updates = lambda: int(browser.find_element(By.TAG_NAME, "body").get_attribute("data-updates") or 0)  # noqa: E731
    _wait(lambda: updates() >= 1)
    stroke = browser.find_element(By.ID, "stroke")
    before = stroke.text
    assert before.endswith(" mm") and float(before.split()[0]) > 0
    assert browser.find_element(By.ID, "verdict").text == "ok"
    assert "kV" in browser.find_element(By.ID, "max-voltage").text
    assert browser.find_elements(By.CSS_SELECTOR, "#curve #marker")
    assert browser.find_elements(By.CSS_SELECTOR, "#shapes polyline")
    assert len(browser.find_elements(By.CSS_SELECTOR, "#margins tr")) >= 3

    # move the voltage slider with the keyboard, as a user would
    slider = browser.find_element(By.ID, "voltage")
    seen = updates()
    slider.click()
    slider.send_keys(*([Keys.ARROW_LEFT] * 40))
    _wait(lambda: updates() > seen and stroke.text != before)
    after = stroke.text
    assert float(after.split()[0]) < float(before.split()[0])  # a lower voltage, a smaller stroke

    # the displayed stroke is the API's answer at the slider's voltage
    volts = browser.execute_script("return document.getElementById('voltage').value")
    _wait(lambda: _settled(browser, updates))
    status, body, _ = get(server, "/api/solve", {"voltage": f"{float(volts):.8g} kV",
                                                  "prestretch": "4", "thickness": "60.6 um",
                                                  "apex_height": "1.78 mm"})
    assert status == 200
    shown = float(browser.find_element(By.ID, "stroke").text.split()[0])
    assert shown == pytest.approx(json.loads(body)["apical_displacement"] * 1e3, abs=1e-4)

    # the prestretch of both (linked) membranes: the maximum voltage and the voltage
    # slider's range follow (they kept the old ones, and the page went blank with 422s)
    max_before = browser.find_element(By.ID, "max-voltage").text
    range_before = float(browser.execute_script("return document.getElementById('voltage').max"))
    seen = updates()
    prestretch = browser.find_element(By.ID, "top-prestretch")
    browser.execute_script("arguments[0].focus()", prestretch)
    prestretch.send_keys(*([Keys.ARROW_LEFT] * 100))  # 4 -> 3 in steps of 0.01
    _wait(lambda: updates() > seen and browser.find_element(By.ID, "max-voltage").text != max_before)
    _wait(lambda: _settled(browser, updates))
    shown = browser.execute_script(
        "return [document.getElementById('top-prestretch').value, "
        "document.getElementById('bottom-prestretch').value, "
        "document.getElementById('voltage').max, document.getElementById('voltage').value]")
    assert float(shown[0]) == float(shown[1]) == pytest.approx(3.0)
    status, body, _ = get(server, "/api/info", {"prestretch": "3"})
    vmax = json.loads(body)["max_voltage"]
    assert browser.find_element(By.ID, "max-voltage").text == f"{vmax / 1e3:.4f} kV"
    assert float(shown[2]) * 1e3 <= vmax < range_before * 1e3
    assert float(shown[3]) <= float(shown[2])  # the voltage came down with its range
    assert browser.find_element(By.ID, "error").text == ""
    assert browser.find_element(By.ID, "verdict").text in ("ok", "unstable")

    # the download is the design of the sliders: hcde solve reads it to the state shown
    href = browser.find_element(By.ID, "download").get_attribute("href")
    assert "/api/design?" in href and "top.prestretch=3" in href
    with urllib.request.urlopen(href, timeout=60) as response:
        saved = loads_design(response.read().decode())
    volts = float(browser.execute_script("return document.getElementById('voltage').value"))
    state = Actuator(saved).solve(voltage=volts * 1e3)
    stroke = float(browser.find_element(By.ID, "stroke").text.split()[0])
    assert stroke == pytest.approx(state.apical_displacement * 1e3, abs=1e-4)

    errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    # an elastic design does not creep: the panel says so and asks for nothing
    assert "no viscous branches" in browser.find_element(By.ID, "creep-hint").text


@pytest.mark.browser
def test_creep_panel_in_a_headless_browser(visco_server, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    browser.get(visco_server.url)
    body = lambda: browser.find_element(By.TAG_NAME, "body")  # noqa: E731
    creeps = lambda: int(body().get_attribute("data-creep-updates") or 0)  # noqa: E731
    updates = lambda: int(body().get_attribute("data-updates") or 0)  # noqa: E731
    _wait(lambda: creeps() >= 1)
    last = browser.find_element(By.ID, "creep-last")
    before = last.text
    assert before.endswith(" mm") and float(before.split()[0]) > 0
    assert browser.find_element(By.ID, "creep-glassy").text.endswith(" mm")
    assert browser.find_element(By.ID, "creep-relaxed").text.endswith(" mm")
    assert browser.find_elements(By.CSS_SELECTOR, "#creep #creep-line")
    # the glassy stroke is below the creep's last one
    assert float(browser.find_element(By.ID, "creep-glassy").text.split()[0]) < float(before.split()[0])

    # a lower voltage: the panel shows the creep of the new step
    slider = browser.find_element(By.ID, "voltage")
    seen = creeps()
    slider.click()
    slider.send_keys(*([Keys.ARROW_LEFT] * 40))
    _wait(lambda: creeps() > seen and last.text != before)
    assert float(last.text.split()[0]) < float(before.split()[0])
    _wait(lambda: _settled(browser, creeps))
    volts = float(browser.execute_script("return document.getElementById('voltage').value"))
    status, answer, _ = get(visco_server, "/api/creep", {"voltage": f"{volts:.8g} kV",
                                                         "prestretch": "4", "thickness": "60.6 um",
                                                         "apex_height": "1.78 mm"})
    assert status == 200
    creep = json.loads(answer)
    assert float(last.text.split()[0]) == pytest.approx(creep["apical_displacement"][-1] * 1e3,
                                                        abs=1e-4)

    # above the relaxed maximum voltage: a delayed snap-through, marked on the plot
    seen = creeps()
    slider.send_keys(Keys.END, *([Keys.ARROW_LEFT] * 20))  # ~0.2 kV below the glassy maximum
    _wait(lambda: creeps() > seen and browser.find_element(By.ID, "creep-snap").text.startswith("after"))
    assert browser.find_elements(By.CSS_SELECTOR, "#creep #creep-snap-line")
    assert "relaxed maximum" in browser.find_element(By.ID, "note").text
    assert browser.find_element(By.ID, "error").text == ""
    # between the maxima the shape panel shows the glassy state (it said "no relaxed state")
    _wait(lambda: browser.find_elements(By.CSS_SELECTOR, "#shapes #glassy-label"))
    assert len(browser.find_elements(By.CSS_SELECTOR, "#shapes polyline")) == 2
    assert browser.find_element(By.ID, "state-title").text == "State (glassy, t = 0+)"
    assert browser.find_element(By.ID, "stroke").text.endswith(" mm")

    # the viscous branches off: no creep panel, the voltage back under the relaxed maximum
    seen = updates()
    browser.find_element(By.ID, "viscoelastic").click()
    _wait(lambda: updates() > seen and browser.find_element(By.ID, "state-title").text == "State")
    assert not browser.find_element(By.ID, "creep").is_displayed()
    assert browser.find_element(By.ID, "error").text == ""

    errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []


def _settled(browser, updates) -> bool:
    n = updates()
    time.sleep(0.3)
    return updates() == n


def test_dissimilar_membranes_keep_the_bottom_as_designed(tmp_path):
    from hcde.io import loads_design

    design = loads_design(DESIGN.format(prestretch="3.0", thickness="20 um", apex_height="0.8 mm")
                          .replace('ring_radius = "10 mm"', "")
                          + '[top]\nring_radius = "0.72 mm"\n[bottom]\nring_radius = "1.6 mm"\n'
                            'thickness = "70 um"\n')
    explorer = Explorer(design)
    info = explorer.design_info()
    assert not info["identical"]
    assert info["membranes"]["top"]["ring_radius"] == pytest.approx(0.72e-3)
    assert info["membranes"]["bottom"]["ring_radius"] == pytest.approx(1.6e-3)
    assert info["membranes"]["bottom"]["thickness"] == pytest.approx(70e-6)
    # the rest apex height's range follows the top ring, widened to hold the design's 0.8 mm
    # (above 0.6 ring radii: the page shows the file's value, not the range's end)
    assert info["ranges"]["apex_height"] == [pytest.approx(0.05 * 0.72e-3), pytest.approx(0.8e-3)]
    changed = explorer.design_for({"top.thickness": "25 um", "voltage": "1 kV"})
    assert changed.top.thickness == pytest.approx(25e-6) and changed.bottom.thickness == 70e-6
    text, status = explorer.solve_json({"top.thickness": "25 um", "voltage": "1 kV"})
    report = json.loads(text)
    assert status == 0 and report["verdict"] == "ok" and report["apical_displacement"] > 0


@pytest.mark.cli
def test_explore_command_serves_until_interrupted():
    import signal

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"), env.get("PYTHONPATH")]))
    proc = subprocess.Popen([sys.executable, "-m", "hcde", "explore", "--no-browser", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()  # "hcde explore: serving table1 at http://127.0.0.1:PORT/ ..."
        url = line.split(" at ")[1].split()[0]
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url + "api/solve?voltage=2.5%20kV", timeout=60) as response:
            report = json.loads(response.read())
        assert report["design"] == "table1" and report["voltage"] == 2500.0
        with urllib.request.urlopen(url, timeout=60) as response:
            assert b"<title>hcde explore</title>" in response.read()
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:  # pragma: no cover
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
    assert "stopped" in proc.stderr.read()
    proc.stdout.close()
    proc.stderr.close()
