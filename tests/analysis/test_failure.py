"""Failure margins, the first failure of a sweep, and the failure map."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from hcde.actuator import Actuator
from hcde.analysis.bifurcation import voltage_family
from hcde.analysis.failure import (
    CODES,
    KINDS,
    BreakdownField,
    _profile_margins,
    _profiles_of,
    margins,
    path_failure,
    state_failure,
    voltage_onsets,
)
from hcde.analysis.failure_map import failure_map
from hcde.analysis.families import max_voltage
from hcde.analysis.paths import voltage_path
from hcde.design import table1_design
from hcde.errors import ConfigError, FoldPassed, StretchLimit
from hcde.materials import Gent


@pytest.fixture(scope="module")
def slack():
    """A Gent actuator whose active membrane wrinkles (s2 < 0) before any snap-through."""
    d = table1_design().with_membranes(prestretch=2.0, material=Gent(20.0))
    a = Actuator(replace(d, apex_height=0.3 * d.top.length_unit))
    a.rest()
    return a


def _gent10(volume):
    d = table1_design().with_membranes(prestretch=2.0, material=Gent(10.0))
    return Actuator(replace(d, apex_height=None, volume=volume * d.top.volume_unit))


# --- margins of one state -------------------------------------------------------------------


def test_margins_of_the_rest_state_are_normalised_by_the_flat_membrane(act):
    rest = act.rest()
    m = margins(act, rest)
    top, bottom = act.raw_profiles(rest)
    lam = 4.0
    w1 = lam - lam**-5  # neo-Hookean nominal stress of the flat prestretched membrane
    w11 = 1 + 3 * lam**-6
    s_min = min(np.minimum(top.s1, top.s2).min(), np.minimum(bottom.s1, bottom.s2).min())
    assert m.loss_of_tension.margin == pytest.approx(s_min / w1, rel=1e-12)
    k_min = min(top.ds1_dl1.min(), bottom.ds1_dl1.min())
    assert m.material_instability.margin == pytest.approx(k_min / w11, rel=1e-12)
    assert m.loss_of_tension.value == pytest.approx(s_min * act.design.top.shear_modulus)
    assert all(x.margin > 0 for x in m.items())
    assert m.snap_through.margin > 0 and m.breakdown is None and m.rupture is None
    assert m.locking is None  # neo-Hookean: no stretch limit


def test_the_snap_through_margin_is_the_distance_to_the_maximum_voltage(act):
    """1 - V / V_max along the branch from rest, <= 0 past the fold; the stability sum beside it."""
    fold = act.max_voltage()
    v_max = fold.state.voltage
    for volts in (0.0, 1000.0, 2220.0, 2840.0, 3035.0):
        state = act.solve(voltage=volts)
        m = margins(act, state)
        assert m.snap_through.margin == pytest.approx(1 - volts / v_max, rel=1e-12, abs=1e-15)
        assert (m.snap_through.value, m.snap_through.limit, m.snap_through.unit) == \
            (pytest.approx(volts, abs=1e-9), v_max, "V")
        # the stability sum: a verdict, not a distance (still ~1 at 7 % below the fold)
        assert m.stability_sum.kind == "stability_sum" and m.stability_sum.unit == "Pa/m^3"
        assert m.stability_sum.margin > 0 and m.stability_sum not in m.items()
    assert margins(act, act.solve(voltage=2840.0)).stability_sum.margin > 0.99
    # past the fold the states are unstable under voltage control: the margin is <= 0
    path = voltage_path(act, points=40)
    past = [s for s in path if s.stable is False]
    assert past
    for state in past:
        m = margins(act, state).snap_through
        assert m.failed and m.margin == pytest.approx(-(1 - state.voltage / v_max), abs=1e-12)
    assert "stability_sum" in margins(act, act.rest()).to_dict()


def test_the_snap_through_margin_under_a_held_force_or_displacement(act):
    """Under a punch the distance runs to the punch branch's fold of the load held."""
    volts = 3000.0
    branch = act.punch_branch(act.e2_of(volts))
    top = act.design.top
    f_max = branch.force[branch.folds["max_force"]] * top.force_unit
    h0 = act.rest().normalized("top_apex_height")
    d_max = (h0 - branch.height[branch.folds["max_displacement"]]) * top.length_unit
    held = act.solve(voltage=volts, force=0.9 * f_max)
    m = margins(act, held).snap_through
    assert held.control == "force" and (m.value, m.limit, m.unit) == (
        pytest.approx(0.9 * f_max, rel=1e-12), pytest.approx(f_max, rel=1e-12), "N")
    assert m.margin == pytest.approx(0.1, rel=1e-9)
    pressed = act.solve(voltage=volts, punch_displacement=0.99 * d_max)
    m = margins(act, pressed).snap_through
    assert pressed.control == "displacement" and m.unit == "m"
    assert m.margin == pytest.approx(0.01, rel=1e-7)
    # no fold to snap through: a punch at zero voltage (Table 1), a held contact radius
    assert margins(act, act.solve(force=0.01)).snap_through is None
    assert margins(act, act.solve(contact_radius=2e-3)).snap_through is None


def test_the_fold_of_the_snap_through_margin_can_be_given_or_left_out(act):
    state = act.solve(voltage=2500.0)
    assert margins(act, state, fold=None).snap_through is None
    assert margins(act, state, fold=None).stability_sum is not None
    fold = act.max_voltage()
    given = margins(act, state, fold=fold).snap_through
    assert given == margins(act, state).snap_through
    with pytest.raises(ConfigError, match="fold must be 'auto', None or a Fold"):
        margins(act, state, fold="yes")


def test_breakdown_margin_at_the_apex_of_the_active_membrane(act):
    s = act.solve(voltage=3000.0)
    e_max = s.max_true_field
    m = margins(act, s, breakdown_field=1.25 * e_max)
    # (the kernel's maximum is over its grid, which starts at R = 1/n^2, the profile's at the
    # apex itself: they differ by ~1e-8)
    assert m.breakdown.margin == pytest.approx(1 - 1 / 1.25, rel=1e-7)
    assert m.breakdown.membrane == "bottom" and m.breakdown.R == 0.0  # the paper's Sec. 6
    assert margins(act, s, breakdown_field=0.99 * e_max).breakdown.failed
    # a stretch-dependent breakdown field: the margin uses the local areal stretch
    bf = BreakdownField(e0=2e7, exponent=0.6)
    mb = margins(act, s, breakdown_field=bf)
    _, bottom = act.raw_profiles(s)
    areal = bottom.l1 * bottom.l2
    expect = np.min(1 - bottom.true_field * act.design.bottom.field_unit / (2e7 * areal**0.6))
    assert mb.breakdown.margin == pytest.approx(expect, rel=1e-12)
    # the same law as a callable
    mc = margins(act, s, breakdown_field=lambda a: 2e7 * a**0.6)
    assert mc.breakdown.margin == pytest.approx(mb.breakdown.margin, rel=1e-14)


def test_breakdown_field_is_validated():
    with pytest.raises(ConfigError):
        BreakdownField(e0=-1.0)
    with pytest.raises(ConfigError):
        BreakdownField(e0=1e8, exponent=math.inf)
    assert BreakdownField.of(None) is None
    assert BreakdownField.of(2e8)(np.array([1.0, 4.0])).tolist() == [2e8, 2e8]


def test_gent_locking_and_a_stretch_limit_fire_at_high_inflation():
    act = _gent10(22.0)
    rest = act.rest()
    m = margins(act, rest, stretch_limit=3.0)
    # close to locking, at the apex where the first invariant is largest
    assert 0 < m.locking.margin < 0.05
    assert m.locking.R == 0.0
    top, _ = act.raw_profiles(rest)
    i1 = top.l1[0] ** 2 + top.l2[0] ** 2 + (top.l1[0] * top.l2[0]) ** -2
    assert m.locking.margin == pytest.approx(1 - (i1 - 3) / 10.0, rel=1e-9)
    # a stretch limit just below the largest stretch fails, just above it holds
    lmax = m.rupture.value
    assert margins(act, rest, stretch_limit=0.999 * lmax).rupture.failed
    assert not margins(act, rest, stretch_limit=1.001 * lmax).rupture.failed
    ff = state_failure(act, rest, stretch_limit=0.999 * lmax)
    assert ff["kind"] == "rupture" and ff["value"] == pytest.approx(lmax)
    # a little more fluid and the material locks: no equilibrium any more
    with pytest.raises(StretchLimit):
        _gent10(23.0).rest()
    # a smaller fluid volume is farther from locking
    assert margins(_gent10(10.0), _gent10(10.0).rest()).locking.margin > 0.3


def test_loss_of_tension_fires_on_the_voltage_branch(slack):
    on = voltage_onsets(slack, slack.rest())
    e_lt = on["loss_of_tension"]
    assert math.isfinite(e_lt) and e_lt <= on["branch_end"] * (1 + 1e-9)
    assert on["snap_through"] == math.inf  # no fold before the membrane goes slack

    limit = slack.max_voltage()
    x_end = [limit.state.top_stretch, limit.state.pressure_n, limit.state.bottom_stretch]

    def margin(e):  # states solved on their own, past the branch's end too
        return margins(slack, slack.solve_voltage_raw(e * e, x_end)).loss_of_tension.margin

    exact = brentq(margin, 0.9 * e_lt, 1.0005 * limit.state.normalized("voltage"), xtol=1e-12)
    assert e_lt == pytest.approx(exact, rel=2e-3)  # interpolated between family nodes
    # the branch from rest ends there, located on the arclength, not where a step fell
    assert limit.kind == "branch_end" and limit.reason == "loss_of_tension"
    assert limit.state.normalized("voltage") == pytest.approx(exact, rel=1e-7)
    with pytest.raises(FoldPassed, match="loses tension"):
        slack.solve(voltage=1.003 * exact, normalized=True)
    # just past the end (solved without the branch's limit): hoop compression on the bottom
    past = slack.solve_voltage_raw((1.0005 * exact) ** 2, [limit.state.top_stretch,
                                                          limit.state.pressure_n,
                                                          limit.state.bottom_stretch])
    assert past.status == "loss_of_tension"
    m = margins(slack, past).loss_of_tension
    assert m.failed and m.membrane == "bottom"
    assert 0.2 < m.R < 0.9 and m.value < 0  # hoop compression between apex and clamp
    _, bottom = slack.raw_profiles(past)
    i = int(np.argmin(np.minimum(bottom.s1, bottom.s2)))
    assert bottom.s2[i] < 0 < bottom.s1[i]  # wrinkling: s1 stays positive, s2 does not
    assert state_failure(slack, past)["kind"] == "loss_of_tension"


def test_tension_and_tangent_modulus_collapse_at_the_end_of_table1s_branch(act):
    """Past the fold the voltage branch of Table 1 ends at the apex of the active membrane,
    where s = W1 - e^2 l^3 and ds1/dl1 = W11 - e^2 l^2 vanish together (neo-Hookean, l >> 1)."""
    fam = voltage_family(act, act.rest(), until="end")
    assert fam.status in ("material_instability", "loss_of_tension")
    x = fam.curve.x[-1]
    top, bottom = _profiles_of(act, x[0], x[1], 0.0, x[2], x[3])
    raw = _profile_margins(act, top, bottom, breakdown=None, stretch_limit=None)
    # the family ends where ds1/dl1 falls to MATERIAL_MARGIN mu (located on the arclength);
    # relative to their rest values both margins are then about 1e-2
    from hcde.actuator.ends import MATERIAL_MARGIN

    # (the kernel's extremes start at its first node R0 = 1/n^2; the profile adds the apex)
    assert min(bottom.ds1_dl1) == pytest.approx(MATERIAL_MARGIN, rel=0.02)
    for kind in ("material_instability", "loss_of_tension"):
        margin, membrane, i = raw[kind][:3]
        assert 0 < margin < 2 * MATERIAL_MARGIN and membrane == "bottom" and bottom.R[i] == 0.0
    rest = margins(act, act.rest())
    assert rest.material_instability.margin > 0.9 and rest.loss_of_tension.margin > 0.9
    # ... but the snap-through at the maximum voltage comes first
    on = voltage_onsets(act, act.rest())
    assert on["snap_through"] == pytest.approx(act.max_voltage().state.normalized("voltage"),
                                               rel=1e-9)
    assert on["material_instability"] == math.inf


# --- sweeps -----------------------------------------------------------------------------------


def test_breakdown_along_a_voltage_sweep(act):
    vmax = act.max_voltage().state.voltage
    eb = 6.0e7

    def field(v):
        return act.solve(voltage=v).max_true_field - eb

    exact = brentq(field, 1000.0, 0.999 * vmax, xtol=1e-6)
    path = voltage_path(act, points=60, to=0.99 * vmax)
    f = path_failure(act, path, breakdown_field=eb)
    assert f.kind == "breakdown" and f.margin.membrane == "bottom" and f.margin.R == 0.0
    assert f.load["voltage"] == pytest.approx(exact, rel=2e-3)
    on = voltage_onsets(act, act.rest(), breakdown_field=eb)
    assert on["breakdown"] * act.design.bottom.voltage_unit == pytest.approx(exact, rel=1e-3)


def test_a_sweep_through_the_fold_fails_by_snap_through(act):
    path = voltage_path(act, points=30)  # continued past the maximum voltage
    f = path_failure(act, path)
    assert f.kind == "snap_through"
    assert f.load["voltage"] == pytest.approx(act.max_voltage().state.voltage, rel=1e-9)
    # with a low breakdown field, breakdown comes first
    assert path_failure(act, path, breakdown_field=5e7).kind == "breakdown"


# --- the failure map ---------------------------------------------------------------------------


def test_failure_map_columns_are_voltage_paths(act):
    vols = np.linspace(0.5, 1.5, 5) * act.total_volume
    fmap = failure_map(act, volumes=vols, points=8, breakdown_field=7e7)
    assert fmap.codes.shape == (5, 8)
    # once failed, a cell stays failed as the voltage rises
    assert np.all(np.diff((fmap.codes > 0).astype(int), axis=1) >= 0)
    snap = fmap.onsets[:, KINDS.index("snap_through")]
    d = act.design
    for i in (0, 4):
        # the same fold from an actuator designed with that volume, its own rest state
        ref = Actuator(replace(d, apex_height=None, volume=vols[i] * d.top.volume_unit))
        fold = max_voltage(ref)
        assert abs(fold.stability) < 1e-9
        assert snap[i] == pytest.approx(fold.value, rel=1e-9)
        # and it is the largest voltage of the branch, traced with small steps
        fam = voltage_family(ref, ref.rest(), until="fold")
        assert fold.state.e2 >= fam.column("e2").max() * (1 - 1e-12)
    # more fluid: a softer actuator snaps at a lower voltage
    assert np.all(np.diff(snap) < 0)
    bd = fmap.onsets[:, KINDS.index("breakdown")]
    for i in range(5):
        first = fmap.first(i)
        assert first[1] == pytest.approx(min(bd[i], snap[i]))
        assert fmap.codes[i, -1] == CODES[first[0]]
    frame = fmap.to_frame()
    assert len(frame) == 40 and set(frame["mode"]) <= {"none", "breakdown", "snap_through"}
    assert {"snap_through [V]", "first_mode"} <= set(fmap.onsets_frame().columns)


def test_failure_map_in_two_processes_equals_the_serial_map(act):
    vols = np.linspace(0.6, 1.4, 4) * act.total_volume
    # a fresh actuator, as each worker has: the onsets are interpolated along traced
    # families, and the cached branches of a used actuator would move them by ~1e-6
    serial = failure_map(Actuator(act.design), volumes=vols, points=4, breakdown_field=7e7)
    parallel = failure_map(act, volumes=vols, points=4, breakdown_field=7e7, workers=2)
    assert np.array_equal(serial.codes, parallel.codes)
    assert np.allclose(serial.onsets, parallel.onsets, rtol=1e-12, equal_nan=True)


def test_failure_map_validates_its_options(act):
    with pytest.raises(ConfigError):
        failure_map(act, points=1)
    with pytest.raises(ConfigError):
        failure_map(act, start="sideways")
    with pytest.raises(ConfigError):
        failure_map(act, volumes=[-1.0, 2.0])
    with pytest.raises(ConfigError):
        margins(act, act.rest(), stretch_limit=0.5)


# --- columns without an equilibrium -------------------------------------------------------------


@pytest.mark.slow
def test_failure_map_marks_columns_beyond_the_inflation_limit(tmp_path, capsys):
    import json

    import pandas as pd

    from hcde.analysis.equilibria import Load, characteristic, equilibria
    from hcde.cli import main
    from hcde.io.config import dump_design

    act = _gent10(20.0)
    # the Gent membrane locks: its free characteristic ends below half of the larger volume
    top = characteristic(act, "top", Load(), v_max=100.0)
    assert top.status != "ok" and top.v_max < 20.0
    assert len(equilibria(act, total_volume=20.0).stable) == 1
    assert len(equilibria(act, total_volume=40.0)) == 0  # beyond the inflation limit
    fmap = failure_map(act, volumes=[20.0, 40.0], points=4)
    assert list(fmap.computed) == [True, False]
    assert np.all(fmap.codes[1] == CODES["no_equilibrium"])
    assert np.all(fmap.codes[0] != CODES["no_equilibrium"])
    assert fmap.first(1)[0] == "no_equilibrium" and math.isnan(fmap.first(1)[1])
    assert fmap.first(0)[0] in KINDS + ("none",)
    assert math.isnan(fmap.start_heights[1]) and np.isfinite(fmap.start_heights[0])
    assert set(fmap.to_frame()["mode"][4:]) == {"no_equilibrium"}
    assert fmap.onsets_frame()["first_mode"][1] == "no_equilibrium"
    # the CLI counts it, and a height axis leaves out the column without a rest height
    design = tmp_path / "gent.toml"
    design.write_text(dump_design(act.design))
    argv = ["envelope", str(design), "--normalized", "--volumes", "20", "40", "--points", "2",
            "--voltage-max", "1.5", "--x-axis", "height", "--workers", "1", "--out",
            str(tmp_path), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["first_modes"]["no_equilibrium"] == 1 and sum(out["first_modes"].values()) == 2
    frame = pd.read_csv(tmp_path / "envelope.csv")
    assert (frame["mode"] == "no_equilibrium").sum() == 2
    assert (tmp_path / "envelope.png").stat().st_size > 5_000


@pytest.mark.slow
def test_failure_map_plot_with_no_rest_height_at_all():
    from hcde.plotting.stability import plot_failure_map

    act = _gent10(20.0)
    fmap = failure_map(act, volumes=[40.0, 50.0], voltages=[0.0, 0.5])
    assert np.all(fmap.codes == CODES["no_equilibrium"])
    ax = plot_failure_map(fmap, x="height", si=False)
    assert ax.collections == [] or all(len(c.get_array()) == 0 for c in ax.collections)
    import matplotlib.pyplot as plt

    plt.close(ax.figure)
