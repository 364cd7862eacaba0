"""The documentation builds without a warning (as the README says) and its tutorials'
executed outputs are in the pages."""

from __future__ import annotations

import html as htmllib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.docs

ROOT = Path(__file__).resolve().parents[2]


# --- the documentation -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built as the README says (warnings are errors), into a temporary folder."""
    pytest.importorskip("sphinx", reason="the docs extra is not installed (pip install '.[test]')")
    pytest.importorskip("myst_nb", reason="the docs extra is not installed (pip install '.[test]')")
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"), env.get("PYTHONPATH")]))
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-b", "html", "-q",
                           str(ROOT / "docs"), str(out)],
                          capture_output=True, text=True, env=env, timeout=900, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-6000:]
    sphinx_warnings = [line for line in done.stderr.splitlines()
                       if re.search(r"\b(WARNING|ERROR):", line) and "[IPKernelApp]" not in line]
    assert sphinx_warnings == []
    return out


def page(site, name: str) -> str:
    return (site / name).read_text(encoding="utf-8")


def page_text(html: str) -> str:
    """The page's text as a reader sees it: tags dropped, entities such as &#39; decoded
    (how a highlighter escapes quotes varies between versions)."""
    return htmllib.unescape(re.sub(r"<[^>]+>", "", html))


def test_every_page_is_built(site):
    for name in ("index.html", "physics.html", "conventions.html", "materials.html",
                 "explorer.html", "tutorials/reproduce.html", "tutorials/custom_material.html",
                 "tutorials/fit.html", "tutorials/braille.html", "tutorials/cluster.html",
                 "api/index.html"):
        assert (site / name).is_file(), name


def test_tutorials_show_their_executed_outputs(site):
    reproduce = page(site, "tutorials/reproduce.html")
    assert "maximum voltage 3.047 kV" in reproduce  # the README's snap-through voltage
    assert "blocking force" in reproduce and "mN" in reproduce
    custom = page(site, "tutorials/custom_material.html")
    assert re.search(r"W11: [\d.]+ +finite difference [\d.]+", custom)
    assert re.search(r"Yeoh, c2 = 0.02 +maximum voltage \d\.\d{3} kV", custom)
    fit = page(site, "tutorials/fit.html")
    assert re.search(r"ok: shear_modulus = 12\.\d{3} kPa", fit)  # true 12.455 kPa
    assert re.search(r"ok: shear_modulus = 1[45]\.\d{3} kPa", fit)  # true 15 kPa
    assert "&lt;Figure size" not in fit  # figures shown, not their reprs
    braille = page(site, "tutorials/braille.html")
    assert "0.48 mm" in braille
    for name in ("reproduce", "custom_material", "fit", "braille"):
        html = page(site, f"tutorials/{name}.html")
        assert re.search(r'<img [^>]*src="\.\./_images/[0-9a-f]+\.png"', html), f"{name}: no figure"
        assert "Traceback (most recent call last)" not in html


def test_cluster_tutorial_shows_job_scripts_and_a_resumed_survey(site):
    html = page(site, "tutorials/cluster.html")
    # the job scripts, written without a batch system and without a machine's paths
    assert "#SBATCH -t 02:00:00" in html and "#PBS -l walltime=02:00:00" in html
    assert "tcp://SCHEDULER:PORT" in html and "--lifetime 110m" in html
    # the survey on the local stand-in: interrupted, then resumed by the command line
    text = page_text(html)
    outputs = " | ".join(line for line in text.splitlines()
                         if "designs done" in line or "resumed from" in line)
    assert "4 of 12 designs done, complete: False" in text, outputs
    assert ("12 points: 4 resumed from the checkpoint, 8 computed; 12 ok, 0 failed; "
            "complete: True (engine dask with 2 workers)") in text, outputs
    assert re.search(r'<img [^>]*src="\.\./_images/[0-9a-f]+\.png"', html)
    assert "Traceback (most recent call last)" not in html
    assert "distributed.scheduler" not in html and "UserWarning" not in html  # no log noise


def test_pages_load_mathjax_from_the_site_not_a_cdn(site):
    pytest.importorskip("mathjax", reason="django-static-mathjax (the docs extra) is not installed")
    physics = page(site, "physics.html")
    assert '<script defer="defer" src="_static/mathjax/tex-mml-chtml.js">' in physics
    assert '"math notranslate nohighlight"' in physics  # the page has math to typeset
    static = site / "_static" / "mathjax"
    assert (static / "tex-mml-chtml.js").is_file()
    assert list((static / "output" / "chtml" / "fonts" / "woff-v2").glob("MathJax_Main-Regular.woff"))
    assert (static / "input" / "tex" / "extensions").is_dir()
    for html in site.rglob("*.html"):
        assert "cdn.jsdelivr.net" not in html.read_text(encoding="utf-8"), html.name


def test_api_pages_list_the_public_names(site):
    api = "".join(page(site, p.relative_to(site).as_posix()) for p in (site / "api").glob("*.html"))
    for name in ("hcde.Actuator", "hcde.Actuator.solve", "hcde.Actuator.max_voltage",
                 "hcde.Actuator.profiles", "hcde.State.to_dict", "hcde.ActuatorDesign",
                 "hcde.MembraneDesign", "hcde.CustomMaterial",
                 "hcde.State", "hcde.Path", "hcde.analysis.paths.voltage_path",
                 "hcde.analysis.paths.punch_path", "hcde.errors.HCDEError", "hcde.io.as_si",
                 "hcde.protocols.bench.free_stroke", "hcde.fitting.static.fit", "hcde.surveys.run_survey",
                 "hcde.materials.sets.MaterialSet"):
        assert f'id="{name}"' in api, name
    # short-form docstrings become parameter lists, units included
    units = page(site, "api/io.html")
    assert re.search(r"dimension</strong>.*?a key of", units, re.S)


def test_materials_page_lists_the_sets_with_sources(site):
    html = page(site, "materials.html")
    for name in ("vhb4910-wang2012", "vhb4910-hossain2012", "vhb4910-wang2016",
                 "elastosil2030-hoffstadt2018", "Hoffstadt", "Solano", "Hossain",
                 "Comput. Mater. Sci.", "vhb4905: dropped", "sylgard186-akbari2013: dropped"):
        assert name in html, name


def test_explorer_page_has_the_screenshot(site):
    assert "explorer.png" in page(site, "explorer.html")
    assert (site / "_images" / "explorer.png").is_file()
    png = (ROOT / "docs" / "explorer.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert "explorer-creep.png" in page(site, "explorer.html")  # the creep panel
    assert (site / "_images" / "explorer-creep.png").is_file()
