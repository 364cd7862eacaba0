"""Folds, the pitchfork of bistability, switching and the hysteresis cycle."""

import math
from dataclasses import replace

import numpy as np
import pytest

from hcde.actuator import Actuator
from hcde.analysis.bifurcation import (
    bifurcation_diagram,
    critical_point,
    hysteresis_cycle,
    pressure_maximum,
    punch_family,
    stable_rest_states,
    switching_force,
    switching_voltage,
    symmetric_pitchfork,
    voltage_family,
)
from hcde.analysis.equilibria import Load, equilibria
from hcde.analysis.families import verify_max_voltage
from hcde.design import table1_design
from hcde.errors import ConfigError
from hcde.membrane.model import Membrane

# --- the maximum voltage -----------------------------------------------------------------


def test_maximum_voltage_agrees_with_the_core_to_1e6(act):
    r = verify_max_voltage(act)
    assert r["voltage_rel_diff"] < 1e-6
    assert r["displacement_rel_diff"] < 1e-6
    assert abs(r["located_stability"]) < 1e-8  # the fold is a zero of the stability sum
    assert r["located_voltage"] == pytest.approx(act.max_voltage().state.normalized("voltage"),
                                                 rel=1e-9)


def test_voltage_family_changes_stability_at_the_fold(act):
    fam = voltage_family(act, act.rest(), until="fold")
    (fold,) = [f for f in fam.folds if f.kind == "max_voltage"]
    e2 = fam.column("e2")
    # before the fold: field rising, states stable; just past it the field falls
    i = int(np.argmax(e2))
    assert np.all(np.diff(e2[: i + 1]) > 0)
    assert e2[-1] < e2[i]
    assert fold.state.e2 >= e2.max() * (1 - 1e-12)
    for k in (1, i // 2, i - 1):
        x = fam.curve.x[k]
        assert act.stability_sum(x[0], x[1], 0.0, x[2], x[3]) > 0


# --- the pitchfork of the symmetric state ----------------------------------------------------


def _pressure_max_by_fit(membrane):
    """The maximum of p(V) from free-state pressures only (no derivative): a polynomial fit."""
    coarse = np.arange(60.0, 220.0, 10.0)
    guess, ps = None, []
    for v in coarse:
        fs = membrane.free_state(volume=v, guess=guess)
        guess = (fs.apex_stretch, fs.pressure)
        ps.append(fs.pressure)
    v0 = coarse[int(np.argmax(ps))]
    u = np.linspace(-1.0, 1.0, 13)
    w = 6.0
    guess, ps = None, []
    for v in v0 + w * u:
        fs = membrane.free_state(volume=v, guess=guess, tol=1e-13)
        guess = (fs.apex_stretch, fs.pressure)
        ps.append(fs.pressure)
    poly = np.polynomial.Polynomial.fit(u, ps, 6).convert()
    roots = poly.deriv().roots()
    roots = roots[np.abs(roots.imag) < 1e-12].real
    return v0 + w * roots[np.argmin(np.abs(roots))]


def test_pitchfork_sits_at_the_maximum_of_one_membranes_pressure(act):
    pf = symmetric_pitchfork(act)
    pm = pressure_maximum(act.pair.top)
    # the root of the pair's stability sum along the symmetric family ...
    assert abs(pf.stability) < 1e-10
    # ... is twice the volume where a single membrane's dp/dV = 0 ...
    assert pf.value / 2 == pytest.approx(pm.volume, rel=1e-6)
    # ... and where its p(V), from pressures alone, is largest
    assert pf.value / 2 == pytest.approx(_pressure_max_by_fit(Membrane()), rel=1e-6)
    assert pf.state.normalized("top_apex_height") == pytest.approx(pm.apex_height, rel=1e-6)
    assert pf.state.pressure_n == pytest.approx(pm.pressure, rel=1e-9)
    # the classic neo-Hookean balloon: the maximum is near the hemisphere (h = a = 4 A)
    assert pm.apex_height == pytest.approx(4.0, abs=0.01)


def test_the_symmetric_state_loses_stability_at_the_pitchfork(act):
    pf = symmetric_pitchfork(act)
    below = equilibria(act, total_volume=pf.value * 0.98)
    above = equilibria(act, total_volume=pf.value * 1.02)
    assert len(below) == 1 and below.states[0].stable
    assert len(above) == 3
    assert [s.stable for s in above] == [True, False, True]
    assert above.symmetric == (False, True, False)
    # the asymmetric pair is born at the symmetric state: it closes in as the volume falls
    gap = [abs(s.normalized("top_volume") - s.normalized("bottom_volume")) for s in above]
    closer = equilibria(act, total_volume=pf.value * 1.005)
    gap2 = [abs(s.normalized("top_volume") - s.normalized("bottom_volume")) for s in closer]
    assert 0 < gap2[0] < gap[0]
    # square-root growth of the asymmetry away from a pitchfork: 1.02 vs 1.005 -> ratio 2
    assert gap[0] / gap2[0] == pytest.approx(2.0, rel=0.1)


def test_critical_point_of_identical_membranes_is_the_pitchfork(act):
    cp = critical_point(act)
    assert cp.kind == "pitchfork"
    assert cp.value == pytest.approx(symmetric_pitchfork(act).value, rel=1e-12)
    assert cp.parameter == "total_volume"
    assert cp.si == pytest.approx(cp.value * act.design.top.volume_unit)


@pytest.fixture(scope="module")
def dissimilar():
    """The bottom membrane 1.5 % thicker: the pitchfork unfolds."""
    d = table1_design()
    return Actuator(replace(d, bottom=replace(d.bottom, thickness=61.5e-6)))


def test_dissimilar_membranes_become_bistable_at_a_fold(dissimilar):
    cp = critical_point(dissimilar)
    assert cp.kind == "fold"
    assert abs(cp.stability) < 1e-10
    T = cp.value
    before = equilibria(dissimilar, total_volume=T * (1 - 2e-3))
    after = equilibria(dissimilar, total_volume=T * (1 + 2e-3))
    assert len(before) == 1
    assert len(after) == 3 and [s.stable for s in after] == [True, False, True]
    # the pair born at the fold straddles the fold state
    born = sorted(s.normalized("top_volume") for s in after.states[1:])
    v_fold = cp.state.normalized("top_volume")
    assert born[0] < v_fold < born[1]
    # symmetry is broken: no mirror pair, and the fold comes later than the identical pitchfork
    up, _, down = after.states
    assert abs(up.normalized("top_volume") - down.normalized("bottom_volume")) > 1.0
    assert T > symmetric_pitchfork(Actuator()).value


def test_pitchfork_needs_identical_membranes(dissimilar):
    with pytest.raises(ConfigError):
        symmetric_pitchfork(dissimilar)


# --- the bifurcation diagram ------------------------------------------------------------------


def test_bifurcation_diagram(act):
    dg = bifurcation_diagram(act, points=60)
    crit = dg.critical.value
    counts = np.array([len(dg.at(i)) for i in range(dg.volumes.size)])
    assert np.all(counts[dg.volumes < crit * 0.99] == 1)
    assert np.all(counts[dg.volumes > crit * 1.01] == 3)
    # the unpolished diagram agrees with polished equilibria
    i = int(np.argmin(np.abs(dg.volumes - 1.3 * crit)))
    rows = dg.at(i)
    eq = equilibria(act, total_volume=float(dg.volumes[i]))
    for row, s in zip(sorted(rows.tolist(), key=lambda r: -r[4]), eq.states):
        assert row[4] == pytest.approx(s.normalized("top_apex_height"), rel=1e-4)
        assert row[5] == pytest.approx(s.normalized("bottom_apex_height"), rel=1e-4)
        assert bool(row[7]) == s.stable
    frame = dg.to_frame()
    assert {"total_volume [m^3]", "top_apex_height [m]", "stable"} <= set(frame.columns)
    assert len(frame) == counts.sum()


# --- switching ------------------------------------------------------------------------------------


def test_switching_voltage_takes_the_up_state_to_the_down_branch(bistable):
    up, down = stable_rest_states(bistable)
    sw = switching_voltage(bistable)
    assert sw.before.normalized("top_volume") == pytest.approx(up.normalized("top_volume"))
    assert abs(sw.fold.stability) < 1e-9
    e2 = sw.fold.state.e2
    # just below the switching voltage the up branch still exists; just above it is gone
    below = equilibria(bistable, Load(e2 * (1 - 1e-3)))
    above = equilibria(bistable, Load(e2 * (1 + 1e-3)))
    v_fold = sw.fold.state.normalized("top_volume")
    assert any(s.stable and s.normalized("top_volume") > v_fold for s in below)
    assert not any(s.stable and s.normalized("top_volume") > v_fold for s in above)
    # it lands on a stable state with less fluid in the top membrane, at the same voltage
    assert sw.after.stable and sw.after.e2 == pytest.approx(e2, rel=1e-12)
    assert sw.after.normalized("top_volume") < down.normalized("top_volume")
    assert sw.si == pytest.approx(sw.value * bistable.design.bottom.voltage_unit)


def test_switching_force_is_the_maximum_of_the_punch_path(bistable):
    sw = switching_force(bistable)
    fam = punch_family(bistable, sw.before)
    forces = fam.column("force")
    assert sw.value >= forces.max() * (1 - 1e-12)
    assert sw.value == pytest.approx(forces.max(), rel=1e-3)
    assert abs(sw.fold.stability) < 1e-9
    # the force-control stability sum vanishes where dF/d(arclength) does
    i = int(np.argmax(forces))
    assert fam.slope("force")[i - 1] > 0 > fam.slope("force")[i + 1]
    assert sw.after.stable
    assert sw.after.normalized("force") == pytest.approx(sw.value, rel=1e-9)
    assert sw.after.normalized("top_volume") < sw.fold.state.normalized("top_volume")


def test_monostable_punch_path_has_no_force_maximum(act):
    fam = punch_family(act, act.rest())
    assert not [f for f in fam.folds if f.kind == "max_force"]
    assert np.all(np.diff(fam.column("force")) > 0)


# --- the hysteresis cycle ----------------------------------------------------------------------


def test_s_shaped_cycle_returns_to_its_start_and_jumps_at_the_folds(snapping):
    fam = voltage_family(snapping, snapping.rest(), until="end")
    kinds = [f.kind for f in fam.folds]
    assert kinds[:2] == ["max_voltage", "min_voltage"]
    e_max, e_min = fam.folds[0].value, fam.folds[1].value
    assert e_min < e_max
    # the stiff branch after the snap loses tension at a voltage above the maximum: the
    # cycle turns back between the two
    assert fam.status == "loss_of_tension"
    e_end = math.sqrt(fam.curve.x[-1, 3])
    assert e_end > 1.02 * e_max
    cycle = hysteresis_cycle(snapping, 0.5 * (e_max + e_end), normalized=True, points=25)
    assert cycle.status == "ok"
    assert cycle.returned
    up, down = cycle.jumps
    assert up.phase == "up" and down.phase == "down"
    assert up.fold.value == pytest.approx(e_max, rel=1e-9)
    assert down.fold.value == pytest.approx(e_min, rel=1e-9)
    # up: the fluid leaves the top membrane; down: it comes back
    assert up.after.normalized("top_volume") < up.fold.state.normalized("top_volume")
    assert down.after.normalized("top_volume") > down.fold.state.normalized("top_volume")
    assert up.after.stable and down.after.stable
    # between the folds the cycle is two-valued: the loop encloses an area
    ups = [s for s, ph in zip(cycle.states, cycle.phases) if ph == "up"]
    downs = [s for s, ph in zip(cycle.states, cycle.phases) if ph == "down"]
    e_mid = 0.5 * (e_min + e_max)

    def height_at(states, rising):
        es = np.array([s.normalized("voltage") for s in states])
        hs = np.array([s.normalized("top_apex_height") for s in states])
        order = np.argsort(es)
        return np.interp(e_mid, es[order], hs[order])

    assert height_at(ups[: len(ups) // 2 + 5], True) > height_at(downs, False)
    frame = cycle.to_frame()
    assert list(frame["phase"]).count("fold") == 2


def test_bistable_cycle_switches_once_and_stays(bistable):
    up, down = stable_rest_states(bistable)
    sw = switching_voltage(bistable)
    cycle = hysteresis_cycle(bistable, 1.3 * sw.value, normalized=True, points=15)
    assert cycle.status == "ok"
    assert len(cycle.jumps) == 1 and cycle.jumps[0].fold.value == pytest.approx(sw.value,
                                                                                 rel=1e-9)
    assert not cycle.returned
    assert cycle.end.normalized("top_volume") == pytest.approx(down.normalized("top_volume"),
                                                               rel=1e-8)
    # from the down state the same cycle has no jump and returns
    again = hysteresis_cycle(bistable, 1.3 * sw.value, normalized=True, points=15, start=down)
    assert again.returned and not again.jumps


def test_cycle_past_the_maximum_voltage_of_table1_fails(act):
    vmax = act.max_voltage().state.voltage
    cycle = hysteresis_cycle(act, 1.05 * vmax, points=8)
    assert cycle.status == "failed"
    assert "snap-through" in cycle.message
    assert cycle.jumps[0].after is None
    assert cycle.jumps[0].fold.si == pytest.approx(vmax, rel=1e-9)
    # below the maximum voltage nothing jumps and the cycle closes
    ok = hysteresis_cycle(act, 0.9 * vmax, points=8)
    assert ok.returned and not ok.jumps
    assert math.isclose(ok.end.e2, 0.0)


# --- review fixes: the critical point beyond the first scan, no maximum, over-filled designs ----


def _dislam():
    """Table 1 with a less prestretched bottom membrane (3.5): bistable only far beyond the
    pressure maxima of the two membranes."""
    d = table1_design()
    return Actuator(replace(d, bottom=replace(d.bottom, prestretch=3.5)))


def test_critical_point_is_found_beyond_the_first_scanned_range():
    from hcde.analysis.bifurcation import _pressure_max_volumes

    act = _dislam()
    cp = critical_point(act)
    assert cp is not None and cp.kind == "fold" and abs(cp.stability) < 1e-10
    # beyond 2.5 times the sum of the pressure-maximum volumes, the first range scanned
    assert cp.value > 2.5 * sum(_pressure_max_volumes(act))
    assert len(equilibria(act, total_volume=cp.value * (1 - 2e-3))) == 1
    assert len(equilibria(act, total_volume=cp.value * (1 + 2e-3))) == 3


@pytest.mark.slow
def test_critical_apex_height_is_the_rest_height_holding_the_critical_volume(act, dissimilar):
    from hcde.analysis.bifurcation import rest_apex_height

    for a in (act, dissimilar):
        cp = critical_point(a)
        h = rest_apex_height(a, cp.value)
        d = replace(a.design, apex_height=h * a.design.top.length_unit, volume=None)
        assert Actuator(d).total_volume == pytest.approx(cp.value, rel=1e-8)
        if a.pair.identical:  # the symmetric state at the pitchfork is that rest state
            assert h == pytest.approx(cp.state.normalized("top_apex_height"), rel=1e-8)
    # dissimilar: the rest state is not the fold state (its top apex is higher)
    assert h > cp.state.normalized("top_apex_height") * 1.01


def test_families_of_an_overfilled_identical_design_start_from_a_stable_state(bistable):
    from hcde.analysis.equilibria import UNSTABLE_REST_NOTE

    assert bistable.rest().stable is False  # the symmetric rest state
    up = stable_rest_states(bistable)[0]
    fam = voltage_family(bistable, until="fold")
    assert UNSTABLE_REST_NOTE in fam.message
    assert fam.column("st")[0] == pytest.approx(up.top_stretch, rel=1e-12)
    fold = next(f for f in fam.folds if f.kind == "max_voltage")
    assert fold.state.stable is None  # S = 0: marginal
    assert fold.value == pytest.approx(switching_voltage(bistable).value, rel=1e-9)
    # the punch displacement is measured from that stable state's apex
    load = Load.from_si(bistable, punch_displacement=0.0)
    assert load.height == pytest.approx(up.normalized("top_apex_height"), rel=1e-12)


def test_cycle_marks_its_fold_states_marginal(tmp_path, snapping):
    import pandas as pd

    vmax = max_voltage_of(snapping)
    cycle = hysteresis_cycle(snapping, 1.05 * vmax, points=6)
    phases = list(cycle.phases)
    assert "fold" in phases
    for s, ph in zip(cycle.states, phases):
        assert (s.stable is None) == (ph == "fold")
    cycle.to_csv(tmp_path / "c.csv")
    frame = pd.read_csv(tmp_path / "c.csv")
    assert frame.loc[frame["phase"] == "fold", "stable"].isna().all()
    assert frame.loc[frame["phase"] != "fold", "stable"].astype(bool).all()


def max_voltage_of(act):
    from hcde.analysis.families import max_voltage

    return max_voltage(act).si
