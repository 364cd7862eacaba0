"""The fluid-coupled actuator: rest state, loads, paths, identities and convergence."""

import math
from dataclasses import replace

import numpy as np
import pytest

from hcde import Actuator, ConfigError, FoldPassed, Gent, NoEquilibrium, table1_design
from hcde.analysis.paths import punch_path, voltage_path
from hcde.design import ActuatorDesign, MembraneDesign
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane


@pytest.fixture(scope="module")
def act():
    return Actuator(table1_design())


@pytest.fixture(scope="module")
def fold(act):
    return act.max_voltage()


def test_rest_state_is_the_symmetric_one(act):
    rest = act.rest()
    assert rest.top_apex_height == pytest.approx(1.78e-3, rel=1e-12)
    assert rest.bottom_apex_height == pytest.approx(rest.top_apex_height, rel=1e-12)
    assert rest.bottom_stretch == pytest.approx(rest.top_stretch, rel=1e-12)
    assert rest.voltage == 0 and rest.force == 0
    assert rest.stable and rest.residual < 1e-12
    # the pressure is that of one free membrane at h0 = 0.712 A
    single = Membrane(steps=act.steps).free_state(apex_height=0.712)
    assert rest.pressure_n == pytest.approx(single.pressure, rel=1e-12)
    assert act.total_volume == pytest.approx(2 * single.volume, rel=1e-12)


def test_rest_by_volume_is_rest_by_height(act):
    volume = act.total_volume * act.design.top.volume_unit
    by_volume = Actuator(replace(act.design, apex_height=None, volume=volume)).rest()
    assert by_volume.top_apex_height == pytest.approx(1.78e-3, rel=1e-10)
    assert by_volume.pressure == pytest.approx(act.rest().pressure, rel=1e-10)


def test_table1_volume_is_close_to_the_measured_one(act):
    # Table 1 lists 563.53 mm^3 for the measured actuator; the model's shape gives ~0.3 % more
    v = act.total_volume * act.design.top.volume_unit
    assert v == pytest.approx(563.53e-9, rel=5e-3)


def test_force_equals_pi_b2_p_from_an_independent_balance(act):
    """Vertical balance of the top membrane: F = pi a^2 p - 2 pi s1(1) sin theta(1) (ring)."""
    state = act.solve(punch_displacement=0.6e-3)
    top, _ = act.profiles(state, normalized=True)
    ring = 2 * math.pi * top.s1[-1] * math.sin(top.theta[-1])
    lam = act.design.top.prestretch
    balance = math.pi * lam**2 * state.pressure_n - ring
    assert state.normalized("force") == pytest.approx(balance, rel=1e-8)
    b = state.contact_radius
    assert state.force == pytest.approx(math.pi * b**2 * state.pressure, rel=1e-13)


def _total_volume(state, act):
    return state.normalized("top_volume") + state.normalized("bottom_volume")


def test_fluid_volume_is_conserved_along_every_path(act):
    total = act.total_volume
    vpath = voltage_path(act, points=25)
    ppath = punch_path(act, to_displacement=0.8e-3, points=10)
    both = punch_path(act, voltage=2000.0, to_force=0.02, points=6)
    for path in (vpath, ppath, both):
        for state in path:
            assert _total_volume(state, act) == pytest.approx(total, rel=1e-9)
            assert state.residual < 1e-9


def test_voltage_path_passes_the_maximum_and_marks_stability(act, fold):
    path = voltage_path(act, points=40)
    voltages = path.array("voltage")
    i = int(np.argmax(voltages))
    assert path.states[i].status == "fold"
    assert voltages[i] == pytest.approx(fold.state.voltage, rel=1e-12)
    assert all(s.stable for s in path.states[:i])
    # past the maximum the voltage falls and the states are unstable, until the next fold
    j = i + 1
    while j + 1 < len(voltages) and voltages[j + 1] < voltages[j]:
        assert path.states[j].stable is False
        j += 1
    assert j > i + 1  # the path went well past the fold
    # the branch ends where the active membrane nears its material instability (s1, ds1/dl1 -> 0)
    assert "instability" in path.message or "tension" in path.message
    assert path.states[-1].margins["min_ds1_dl1"] < 0.05


def test_stability_changes_only_at_folds_of_the_voltage(act):
    """Along a voltage-controlled branch the verdict flips exactly where the voltage turns."""
    branch = act.voltage_branch()
    points = branch.points[:-3]  # the last ones sit at the active membrane's material instability
    e2 = np.array([p.x[3] for p in points])
    stable = [act.stability(*p.x[:2], 0.0, *p.x[2:4])[1] for p in points]
    turns = np.nonzero(np.diff(np.sign(np.diff(e2))))[0] + 1  # indices of local extrema
    flips = np.nonzero(np.diff(np.array(stable, dtype=int)))[0] + 1
    # every flip happens between points that bracket a turn of the voltage
    for f in flips:
        assert np.min(np.abs(turns - f)) <= 1


def test_fold_is_where_the_stability_sum_vanishes(act, fold):
    assert abs(fold.state.stability) < 1e-7 * act.rest().stability
    # and it is the maximum of the voltage along the branch, to 1e-6 in position
    branch = act.voltage_branch()
    e2 = np.array([p.x[3] for p in branch.points])
    assert fold.state.e2 >= e2.max()
    d = fold.state.normalized("apical_displacement")
    below = act.solve_voltage(fold.state.e2 * (1 - 1e-6))
    assert below.normalized("apical_displacement") < d


def test_voltage_above_the_maximum_is_an_error_naming_it(act, fold):
    with pytest.raises(FoldPassed, match="maximum voltage 3.04676 kV") as info:
        act.solve(voltage=1.01 * fold.state.voltage)
    assert info.value.limit == pytest.approx(fold.state.voltage)
    # just below the maximum is fine and stable
    state = act.solve(voltage=0.999 * fold.state.voltage)
    assert state.stable


def test_the_four_punch_controls_agree(act):
    by_d = act.solve(punch_displacement=0.5e-3)
    by_f = act.solve(force=by_d.force)
    by_b = act.solve(contact_radius=by_d.contact_radius)
    by_B = act.solve(reference_contact_radius=by_d.si("reference_contact_radius"))
    for s in (by_f, by_b, by_B):
        assert s.apical_displacement == pytest.approx(0.5e-3, rel=1e-8)
        assert s.force == pytest.approx(by_d.force, rel=1e-8)


def test_punch_that_does_not_reach_the_membrane_gives_no_force(act):
    free = act.solve(voltage=2500.0)
    state = act.solve(voltage=2500.0, punch_displacement=0.5 * free.apical_displacement)
    assert state.force == 0.0
    assert state.apical_displacement == pytest.approx(free.apical_displacement)


def test_voltage_and_punch_together(act):
    free = act.solve(voltage=2500.0)
    d = free.apical_displacement + 0.2e-3
    state = act.solve(voltage=2500.0, punch_displacement=d)
    assert state.force > 0 and state.voltage == pytest.approx(2500.0)
    assert state.apical_displacement == pytest.approx(d, rel=1e-9)


@pytest.mark.slow
def test_convergence_of_pressure_stroke_and_force_with_the_steps():
    steps = np.array([30, 60, 120, 240, 480])
    values = []
    for n in steps:
        a = Actuator(table1_design(), steps=int(n))
        values.append([a.rest().pressure, a.solve(voltage=2500.0).apical_displacement,
                       a.solve(punch_displacement=0.5e-3).force])
    values = np.array(values)
    rel = np.abs(np.diff(values, axis=0)) / np.abs(values[-1])
    for j in range(3):
        rate = np.polyfit(np.log(steps[1:]), np.log(rel[:, j]), 1)[0]
        assert rate < -2.8, f"quantity {j}: observed order {-rate:.2f}"
    assert np.all(rel[-1] < 1e-8)


def test_gent_tends_to_neo_hookean_as_jm_grows():
    base = table1_design()
    nh = Actuator(base).solve(voltage=2500.0).apical_displacement
    diffs = []
    jms = [1e3, 1e4, 1e5]
    for jm in jms:
        d = base.with_membranes(material=Gent(jm=jm))
        diffs.append(abs(Actuator(d).solve(voltage=2500.0).apical_displacement - nh))
    rate = np.polyfit(np.log(jms), np.log(diffs), 1)[0]
    assert rate == pytest.approx(-1.0, abs=0.1)
    assert diffs[-1] / nh < 1e-3


def test_dissimilar_permittivity_only_rescales_the_voltage(act):
    """Bottom eps doubled: same states at voltages smaller by sqrt(2); the pair is not identical."""
    base = table1_design()
    d = replace(base, bottom=replace(base.bottom, relative_permittivity=2 * 4.7))
    other = Actuator(d)
    assert not d.identical
    assert other.rest().pressure == pytest.approx(act.rest().pressure, rel=1e-11)
    a = act.solve(voltage=2500.0)
    b = other.solve(voltage=2500.0 / math.sqrt(2))
    assert b.apical_displacement == pytest.approx(a.apical_displacement, rel=1e-9)
    assert other.max_voltage().state.voltage == pytest.approx(
        act.max_voltage().state.voltage / math.sqrt(2), rel=1e-7)


def test_scaling_the_whole_actuator():
    """Ring radius and thickness doubled: lengths x2, force x4, voltage x2, pressure unchanged."""
    base = table1_design()
    big = base.with_membranes(ring_radius=20e-3, thickness=2 * 60.6e-6)
    big = replace(big, apex_height=2 * 1.78e-3)
    a, b = Actuator(base), Actuator(big)
    sa, sb = a.solve(voltage=2000.0), b.solve(voltage=4000.0)
    assert sb.apical_displacement == pytest.approx(2 * sa.apical_displacement, rel=1e-9)
    assert sb.pressure == pytest.approx(sa.pressure, rel=1e-9)
    fa, fb = a.solve(punch_displacement=0.4e-3), b.solve(punch_displacement=0.8e-3)
    assert fb.force == pytest.approx(4 * fa.force, rel=1e-8)


def test_dissimilar_membranes_share_pressure_and_volume():
    base = table1_design()
    bottom = replace(base.bottom, prestretch=3.0, thickness=80e-6, shear_modulus=20e3)
    act = Actuator(replace(base, bottom=bottom))
    rest = act.rest()
    # the bottom membrane, alone at the common physical pressure, has the bulge the pair found
    m = Membrane(steps=act.steps, prestretch=3.0)
    p_bottom = rest.pressure / bottom.pressure_unit
    alone = m.free_state(volume=rest.si("bottom_volume") / bottom.volume_unit)
    assert alone.pressure == pytest.approx(p_bottom, rel=1e-9)
    state = act.solve(voltage=0.5 * act.max_voltage().state.voltage)
    assert _total_volume(state, act) == pytest.approx(act.total_volume, rel=1e-10)


def test_dissimilar_design_made_equal_is_the_symmetric_one():
    base = table1_design()
    same = ActuatorDesign(top=base.top, bottom=MembraneDesign(**{
        k: getattr(base.bottom, k) for k in ("ring_radius", "prestretch", "thickness", "material",
                                            "shear_modulus", "relative_permittivity")}),
        apex_height=1.78e-3)
    a, b = Actuator(base), Actuator(same)
    assert b.solve(voltage=2500.0).apical_displacement == a.solve(voltage=2500.0).apical_displacement


def test_small_deflection_rest_state():
    """h0 -> 0: p = 4 T h0 / a^2 with the prestretch tension T (as for one membrane)."""
    base = table1_design()
    lam = 4.0
    s0 = lam - lam**-5
    errors = []
    heights = [0.02, 0.01, 0.005]
    for h in heights:
        rest = Actuator(replace(base, apex_height=h * 2.5e-3)).rest()
        errors.append(abs(rest.pressure_n / (4 * (s0 / lam) * h / lam**2) - 1))
    assert np.polyfit(np.log(heights), np.log(errors), 1)[0] == pytest.approx(2.0, abs=0.15)


def test_bad_loads_are_config_errors(act):
    with pytest.raises(ConfigError, match="voltage"):
        act.solve(voltage=-1.0)
    with pytest.raises(ConfigError, match="voltage"):
        act.solve(voltage=float("nan"))
    with pytest.raises(ConfigError, match="punch_displacement"):
        act.solve(punch_displacement=5e-3)
    with pytest.raises(ConfigError, match="at most one punch load"):
        act.solve(force=0.01, punch_displacement=1e-4)
    with pytest.raises(ConfigError, match="contact_radius"):
        act.solve(contact_radius=20e-3)


def test_unreachable_force_is_no_equilibrium(act):
    with pytest.raises(NoEquilibrium, match="force"):
        act.solve(force=100.0)


def test_gent_prestretch_beyond_the_lock_is_a_config_error():
    d = table1_design().with_membranes(material=Gent(jm=20.0))
    with pytest.raises(ConfigError, match="prestretch"):
        Actuator(d)


def test_state_dict_has_si_and_normalised_twins(act):
    d = act.solve(voltage=2000.0).to_dict()
    for key in ("voltage", "pressure", "apical_displacement", "top_apex_height",
                "bottom_apex_height", "force", "contact_radius", "max_true_field"):
        assert key in d and key + "_normalized" in d
    assert d["voltage_normalized"] == pytest.approx(2000.0 / act.design.bottom.voltage_unit)
    assert d["pressure_normalized"] == pytest.approx(d["pressure"] / act.design.top.pressure_unit)
    assert d["stable"] is True and d["converged"] is True and d["residual"] < 1e-9
    # the true field is largest at the apex of the active membrane (the paper's Fig. 6b)
    _, bottom = act.profiles(act.solve(voltage=2000.0), normalized=True)
    assert d["max_true_field_normalized"] == pytest.approx(bottom.true_field.max(), rel=1e-9)
    assert np.argmax(bottom.true_field) == 0


def test_kernel_status_names(act):
    assert K.STATUS_MESSAGES[K.LOSS_OF_TENSION].startswith("longitudinal stress")


def test_hoop_compression_is_flagged_not_hidden():
    """A Gent actuator driven to the end of its branch wrinkles: the state says so."""
    d = replace(table1_design().with_membranes(prestretch=2.0, material=Gent(jm=20.0)),
                apex_height=1.5e-3)
    act = Actuator(d)
    fold = act.max_voltage()
    limit = fold.state
    # the branch ends where the hoop stress reaches zero, located on the arclength
    assert fold.kind == "branch_end" and fold.reason == "loss_of_tension"
    assert abs(limit.margins["min_s2"]) < 1e-8
    assert act.solve(voltage=limit.voltage).verdict != "ok"
    # just past it (solved without the branch's limit) the state wrinkles, and says so
    state = act.solve_voltage_raw(limit.e2 * 1.001, [limit.top_stretch, limit.pressure_n,
                                                      limit.bottom_stretch])
    assert state.margins["min_s2"] < 0
    assert state.status == "loss_of_tension" and state.verdict == "loss_of_tension"
    assert "loss of tension" in state.message
    early = act.solve(voltage=0.5 * limit.voltage)
    assert early.status == "ok" and early.margins["min_s2"] > 0


def test_the_python_api_takes_units_strings_and_quantities(act):
    import pint

    from hcde.errors import UnitError

    ureg = pint.UnitRegistry()
    si = act.solve(voltage=2500.0)
    for given in ("2.5 kV", 2.5 * ureg.kV, "2500 V"):
        assert act.solve(voltage=given).apical_displacement == pytest.approx(
            si.apical_displacement, rel=1e-12)
    pressed = act.solve(punch_displacement="0.5 mm")
    assert pressed.force == pytest.approx(act.solve(punch_displacement=0.5e-3).force, rel=1e-12)
    with pytest.raises(UnitError, match="voltage"):
        act.solve(voltage="2.5 mm")


def test_profiles_in_si_with_units_and_normalised_on_request(act):
    state = act.solve(voltage=2500.0)
    top, bottom = act.profiles(state)
    ntop, nbottom = act.profiles(state, normalized=True)
    d = act.design
    assert top.r[-1] == pytest.approx(d.top.ring_radius, rel=1e-9)  # the clamp, in metres
    assert top.z[0] == pytest.approx(state.top_apex_height, rel=1e-12)
    assert bottom.true_field.max() == pytest.approx(state.max_true_field, rel=1e-9)
    assert np.allclose(top.s1, ntop.s1 * d.top.shear_modulus, rtol=1e-14)
    assert np.allclose(bottom.R, nbottom.R * d.bottom.length_unit, rtol=1e-14)
    ds = bottom.to_xarray()
    assert ds["true_field"].attrs["units"] == "V/m" and ds["R"].attrs["units"] == "m"
    assert ds["s2"].attrs["units"] == "Pa" and ds.attrs["membrane"] == "bottom"
    assert nbottom.to_xarray()["s2"].attrs["units"] == "mu"


def test_the_end_of_a_branch_is_converged_in_the_step_count():
    """The issue's Gent design: its branch ends in loss of tension, located on the arclength,
    so that the maximum voltage does not move with the mesh (it moved by 10 % before)."""
    g = replace(table1_design().top, prestretch=3.749531161594412,
                material=Gent(jm=173.95098970283297))
    d = replace(table1_design(), top=g, bottom=g, apex_height=10.2895e-3)
    limits = [Actuator(d, steps=n).max_voltage() for n in (120, 240)]
    assert all(f.kind == "branch_end" and f.reason == "loss_of_tension" for f in limits)
    v120, v240 = (f.state.voltage for f in limits)
    # the least s2 lies inside the bottom membrane (R ~ 0.812): the end is where the least
    # value of the piecewise cubic through the nodes reaches 0, O(h^4) off the field's (the
    # two grids differ by 1.5e-7 in the voltage; a parabola's vertex, O(h^3), by 1.6e-6)
    assert v120 == pytest.approx(v240, rel=3e-7)
    assert abs(limits[0].state.margins["min_s2"]) < 1e-8


def test_force_control_follows_the_branch_from_rest_and_names_its_maximum():
    """The issue's dissimilar design: a narrow force maximum near d = 2.45 A that a coarse
    first-reach search stepped over, landing on a state past it (d = 3.6 A)."""
    from hcde import ActuatorDesign, FoldPassed, MembraneDesign

    top = MembraneDesign(ring_radius=10e-3, prestretch=3.473537208074922, thickness=60.6e-6,
                         shear_modulus=12.5e3)
    bottom = MembraneDesign(ring_radius=10.820340378287689e-3, prestretch=3.896597281664496,
                            thickness=115.88948494185652e-6, shear_modulus=12.5e3)
    act = Actuator(ActuatorDesign(top=top, bottom=bottom, apex_height=11.9595e-3))
    state = act.solve(force=28.9, normalized=True)
    assert 2.35 < state.normalized("apical_displacement") < 2.45  # on the loading branch
    assert state.normalized("force") == pytest.approx(28.9, rel=1e-9)
    branch = act.punch_branch(0.0)
    f_max = branch.force[branch.folds["max_force"]]
    assert 28.9 < f_max < 29.0
    # every force below the maximum is reached before it along the branch
    assert np.all(branch.force[: branch.folds["max_force"]] < f_max)
    with pytest.raises(FoldPassed, match="maximum force") as err:
        act.solve(force=29.0, normalized=True)
    assert err.value.limit == pytest.approx(f_max * act.design.top.force_unit, rel=1e-12)
