"""The packaging habits: the license, the citation, the changelog, one version written in
one place, py.typed, the README's commands."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import hcde
from hcde.cli import main

ROOT = Path(__file__).resolve().parents[1]

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def test_readme_states_the_docs_command():
    readme = (ROOT / "README.md").read_text()
    assert 'python -m pip install ".[docs]" && python -m sphinx -W -b html docs docs/_build/html' in readme


# --- packaging habits --------------------------------------------------------------------------


def test_license_is_bsd_3_clause():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    assert "Copyright (c) 2026, hcde developers" in text
    assert "Neither the name of the copyright holder" in text


def test_citation_file_cites_the_software_and_the_paper():
    yaml = pytest.importorskip("yaml", reason="PyYAML comes with the docs extra")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["license"] == "BSD-3-Clause" and cff["authors"] == [{"name": "hcde developers"}]
    paper = cff["preferred-citation"]
    assert paper["type"] == "article" and paper["year"] == 2012
    assert paper["doi"] == "10.1115/1.4005885"
    assert [a["family-names"] for a in paper["authors"]] == ["Wang", "Cai", "Carpi", "Suo"]
    assert paper["journal"] == "Journal of Applied Mechanics" and paper["volume"] == 79
    assert "version" not in cff  # the version lives in hcde.__version__ only


def test_changelog_keeps_a_changelog():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in text
    assert f"## [{hcde.__version__}] - " in text
    for section in ("### Added", "### Changed", "### Deprecated"):
        assert section in text


def test_version_is_written_in_one_place(capsys):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "hcde.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", hcde.__version__)
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"hcde {hcde.__version__}"


def test_package_is_typed():
    assert (ROOT / "src" / "hcde" / "py.typed").is_file()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data["hcde"] and "explore/static/*" in data["hcde"]
