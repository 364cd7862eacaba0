"""The report of ``hcde solve``: the maximum voltage, every equilibrium at the load, the
first failure."""

import pytest

from hcde.analysis.equilibria import (
    Load,
    equilibria,
)
from hcde.analysis.reports import solve_report

# --- the report of `hcde solve --json` ----------------------------------------------------------


def test_solve_report(act):
    state = act.solve(voltage=2500.0)
    rep = solve_report(act, state)
    assert rep["max_voltage"] == pytest.approx(act.max_voltage().state.voltage, rel=1e-12)
    assert rep["max_voltage_normalized"] == pytest.approx(
        act.max_voltage().state.normalized("voltage"), rel=1e-12)
    assert len(rep["all_states"]) == 1
    only = rep["all_states"][0]
    assert only["stable"] is True
    assert only["voltage"] == pytest.approx(2500.0, rel=1e-12)
    assert only["top_apex_height"] == pytest.approx(state.top_apex_height, rel=1e-9)
    assert rep["first_failure"] is None
    # a breakdown field below the largest true field fails at the apex of the bottom membrane
    e_max = state.max_true_field
    rep = solve_report(act, state, breakdown_field=0.9 * e_max)
    ff = rep["first_failure"]
    assert ff["kind"] == "breakdown" and ff["membrane"] == "bottom"
    assert ff["R_normalized"] == 0.0
    assert ff["value"] == pytest.approx(e_max, rel=1e-6)


def test_solve_report_of_an_overfilled_punched_state(bistable):
    up = equilibria(bistable).stable[0]
    load = Load(0.0, force=0.2)
    eq = equilibria(bistable, load)
    assert eq.status == "ok"
    assert all(st.control == "force" for st in eq)
    # under a small force both stable states survive, pushed down a little
    stable = eq.stable
    assert len(stable) == 2
    assert stable[0].normalized("top_apex_height") < up.normalized("top_apex_height")
    rep = solve_report(bistable, stable[0])
    assert len(rep["all_states"]) == len(eq)
    assert [d["stable"] for d in rep["all_states"]] == [st.stable for st in eq]
    assert all(d["control"] == "force" for d in rep["all_states"])
