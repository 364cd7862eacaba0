"""Results show themselves: a readable repr and a table with units for a notebook."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from hcde.analysis.paths import voltage_path


def _cells(html: str) -> dict[str, list[str]]:
    """{first cell: the other cells} of every row of an HTML table."""
    rows = re.findall(r"<tr>(.*?)</tr>", html)
    out = {}
    for row in rows:
        cells = [re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row)]
        out[cells[0]] = cells[1:]
    return out


def test_a_state_repr_reads_in_units_not_in_internal_fields(act):
    state = act.solve(voltage=2500.0)
    text = repr(state)
    assert text == (f"State('table1', voltage=2500 V, apical_displacement="
                    f"{state.apical_displacement * 1e3:.6g} mm, pressure={state.pressure:.6g} Pa, "
                    "force=0 mN, control='voltage', verdict='ok')")
    for internal in ("top_stretch", "pressure_n", "e2", "top_out", "rest_top_height_n"):
        assert internal not in text


def test_the_html_table_of_a_state_holds_its_values_with_units(act):
    state = act.solve(voltage=2500.0)
    html = state._repr_html_()
    assert html.startswith("<table>") and "under voltage control: ok" in html
    rows = _cells(html)
    assert rows[""] == ["value", "unit", "normalised"]
    assert rows["voltage"][:2] == ["2.5", "kV"]
    value, unit, normalised = rows["apical displacement"]
    assert unit == "mm" and float(value) == pytest.approx(state.apical_displacement * 1e3, rel=1e-4)
    assert float(normalised.split()[0]) == pytest.approx(
        state.normalized("apical_displacement"), rel=1e-4) and normalised.endswith(" A")
    assert float(rows["pressure"][0]) == pytest.approx(state.pressure, rel=1e-4)
    assert rows["pressure"][1] == "Pa"
    assert float(rows["largest true field"][0]) == pytest.approx(state.max_true_field * 1e-6,
                                                                 rel=1e-4)
    assert rows["stable"][0] == "True"


def test_a_path_and_a_fold_show_their_range_and_their_limit(act):
    fold = act.max_voltage()
    path = voltage_path(act, points=12, to=2500.0)
    text = repr(path)
    assert text.startswith("Path('") and f"{len(path)} states" in text and "State(" not in text
    rows = _cells(path._repr_html_())
    first, last = rows["voltage, first to last"][0].split(" to ")
    assert (float(first), float(last), rows["voltage, first to last"][1]) == (0.0, 2.5, "kV")
    assert rows["stable states"][0] == f"{len(path)} of {len(path)}"
    assert repr(fold) == ("Fold('max_voltage', voltage=3.04676 kV, apical_displacement="
                          f"{fold.state.apical_displacement * 1e3:.6g} mm, reason='snap-through')")
    rows = _cells(fold._repr_html_())
    assert float(rows["voltage at the limit"][0]) == pytest.approx(fold.si * 1e-3, rel=1e-4)
    assert rows["voltage at the limit"][2].endswith("H sqrt(mu/eps)")


def test_importing_the_results_costs_no_matplotlib():
    code = ("import sys, hcde.results, hcde.analysis.paths; "
            "print('matplotlib' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip() == "False"
