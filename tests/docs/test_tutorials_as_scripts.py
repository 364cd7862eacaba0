"""Every tutorial is also a script: its code cells, copied in order into one file in an
empty folder, run with a plain ``python tutorial.py`` (no notebook magics, no files of the
repository, no paths relative to the docs folder)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hcde

ROOT = Path(__file__).resolve().parents[2]
TUTORIALS = sorted((ROOT / "docs" / "tutorials").glob("*.md"))
#: the code cells of a MyST notebook page
CELL = re.compile(r"^```\{code-cell\}[^\n]*\n(.*?)^```", re.S | re.M)


def script_of(page: Path) -> str:
    """The page's code cells, one after the other, as one Python script."""
    return "\n\n".join(cell.rstrip() for cell in CELL.findall(page.read_text(encoding="utf-8")))


def test_every_tutorial_has_code_and_none_needs_a_notebook_or_the_repository():
    assert {p.stem for p in TUTORIALS} >= {"reproduce", "braille", "fit", "custom_material",
                                           "cluster"}
    for page in TUTORIALS:
        script = script_of(page)
        assert script.count("\n") > 10, page.name
        compile(script, page.name, "exec")  # a magic (%matplotlib) is a SyntaxError here
        assert "raw_profiles" not in script, page.name  # README: profiles(normalized=True)
        assert "../" not in script and "examples/" not in script, page.name
        assert "IPython" not in script, page.name  # a plain install has no IPython


def _pages():
    for page in TUTORIALS:
        marks = [pytest.mark.cluster] if page.stem == "cluster" else []
        yield pytest.param(page, id=page.stem, marks=marks)


@pytest.mark.slow
@pytest.mark.parametrize("page", list(_pages()))
def test_tutorial_runs_as_a_script_in_an_empty_folder(page, tmp_path):
    if page.stem == "cluster":
        pytest.importorskip("dask_jobqueue", reason="the cluster extra is not installed")
    script = tmp_path / f"{page.stem}.py"
    script.write_text(script_of(page), encoding="utf-8")
    env = dict(os.environ)
    # the hcde under test, wherever it is imported from; no display needed
    here = str(Path(hcde.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [here, env.get("PYTHONPATH")]))
    env["MPLBACKEND"] = "Agg"
    done = subprocess.run([sys.executable, script.name], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, f"{page.name}:\n{done.stderr[-3000:]}"
    assert done.stdout.strip(), page.name  # a tutorial prints what it shows
    assert "Traceback" not in done.stderr, done.stderr[-3000:]
