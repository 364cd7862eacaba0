"""The shortcuts of the compiled paths give what the general paths give: the compiled
free-membrane Newton, the quick ramps' check of the named ends, the branch's slope from the
compiled Newton's field column, and a verdict taken from exact Jacobians at the state."""

from types import SimpleNamespace

import numpy as np
import pytest

from hcde import Actuator, ActuatorDesign, Gent, MembraneDesign, MooneyRivlin, NeoHookean
from hcde.actuator import verdict
from hcde.actuator.ends import end_monitors, inside_branch_ends, voltage_starts
from hcde.actuator.problems import free_problem
from hcde.actuator.ramps import field_slope
from hcde.actuator.verdict import stability_of
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane
from hcde.membrane.outputs import OUT


def _python_free_state(membrane, **target):
    """free_state by the damped Python Newton only."""
    saved = Membrane._quick_free_newton
    Membrane._quick_free_newton = lambda self, *args: None
    try:
        return membrane.free_state(**target)
    finally:
        Membrane._quick_free_newton = saved


@pytest.mark.parametrize("law", [NeoHookean(), Gent(jm=40.0), MooneyRivlin(c2_fraction=0.2)],
                         ids=["neo", "gent40", "mooney"])
@pytest.mark.parametrize("target", [{"apex_height": 0.05}, {"apex_height": 0.9},
                                    {"volume": 0.4}, {"apex_height": 0.6, "e2": 0.03}],
                         ids=["h0.05", "h0.9", "v0.4", "h0.6-field"])
def test_the_compiled_free_newton_gives_the_damped_newtons_state(law, target):
    membrane = Membrane(law, 4.0, 120)
    quick = membrane.free_state(**target)
    ref = _python_free_state(membrane, **target)
    for name in ("apex_stretch", "pressure", "volume", "apex_height"):
        assert getattr(quick, name) == pytest.approx(getattr(ref, name), rel=1e-10, abs=1e-12)
    assert quick.residual < 1e-11
    # the state meets its targets, by its own shot
    shot = membrane.shot(K.APEX, quick.apex_stretch, quick.pressure, target.get("e2", 0.0))
    assert abs(shot.out[K.R_END] - 4.0) < 1e-11
    key = "volume" if "volume" in target else "apex_height"
    assert getattr(shot, key) == pytest.approx(target[key], abs=1e-11)


def test_the_compiled_free_newton_steps_aside_from_a_far_start():
    membrane = Membrane(NeoHookean(), 4.0, 120)
    # a start far off (a wrong sign of the pressure): no quick monotone convergence
    assert membrane._quick_free_newton(K.Z_END, -1.0, 0.9, 0.0, (4.0, -5.0), 1e-11) is None
    state = membrane.free_state(apex_height=0.9, guess=(4.0, -5.0))  # the damped path's answer
    assert state.apex_height == pytest.approx(0.9, abs=1e-11)


def _mixed_design():
    top = MembraneDesign(ring_radius=5e-3, prestretch=4.0, thickness=60e-6,
                         material=Gent(jm=90.0), shear_modulus=20e3)
    bottom = MembraneDesign(ring_radius=5.5e-3, prestretch=3.5, thickness=45e-6,
                            material=NeoHookean(), shear_modulus=30e3)
    return ActuatorDesign(top=top, bottom=bottom, apex_height=0.6e-3)


@pytest.mark.parametrize("make", [lambda: Actuator(), lambda: Actuator(_mixed_design())],
                         ids=["table1", "mixed"])
def test_the_quick_end_check_is_the_traced_branchs_monitors(make):
    act = make()
    monitors = end_monitors(act, str, voltage_starts(act))
    branch = act.voltage_branch()
    checked = 0
    for node in branch.nodes:
        top_out, bottom_out = node.extra
        # the node as the traced branch's monitors read it
        view = SimpleNamespace(
            x=np.asarray(node.x, float), extra=(top_out, bottom_out),
            aux=np.array([top_out[OUT.volume], -top_out[OUT.z_end], np.nan,
                          -act.pair.ar * bottom_out[OUT.z_end], 0.0]))
        expected = all(m.value(view) > 1e-9 for m in monitors)
        assert inside_branch_ends(act, node.x, top_out, bottom_out) == expected
        checked += 1
    assert checked > 10


@pytest.mark.parametrize("make", [lambda: Actuator(), lambda: Actuator(_mixed_design())],
                         ids=["table1", "mixed"])
def test_the_slope_from_the_compiled_field_column_is_the_shots(make):
    act = make()
    e2 = 0.5 * act.max_voltage().state.e2
    state = act.solve_voltage(e2)
    x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch])
    problem = free_problem(act.pair, act.total_volume, e2)
    assert problem._quick_solve(x + 1e-6, 1e-11) is not None
    x_j, jev = problem.last_jacobian  # the last Jacobian's point, within a step of x
    assert np.max(np.abs(x_j - x)) < 1e-5
    from_column = problem.field_sensitivity(x, jev.bottom_jac[2])
    # the same derivative from its own shot at that point: the same kernel, one column
    from_shot = problem.field_sensitivity(x_j)
    assert np.allclose(from_column, from_shot, rtol=1e-12, atol=1e-12)
    slope = field_slope(problem, x)
    assert np.allclose(slope, np.linalg.solve(jev.J, -from_shot), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("make", [lambda: Actuator(), lambda: Actuator(_mixed_design())],
                         ids=["table1", "mixed"])
def test_a_verdict_from_exact_jacobians_at_the_state_is_the_recomputed_one(make, monkeypatch):
    act = make()
    vmax = act.max_voltage().state.e2
    for fraction in (0.0, 0.4, 0.9, 0.999):
        e2 = fraction * vmax
        state = act.solve_voltage(e2) if e2 > 0 else act.rest()
        x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch])
        problem = free_problem(act.pair, act.total_volume, e2)
        problem.evaluate(x)  # the last Jacobian, exact, at x itself
        called = []
        saved = verdict.stability
        monkeypatch.setattr(verdict, "stability",
                            lambda *a, called=called, saved=saved, **k: called.append(1) or saved(*a, **k))
        quick = stability_of(act.pair, problem, x, x[0], x[1], 0.0, x[2], e2, "voltage")
        assert called == []  # no recomputation
        monkeypatch.setattr(verdict, "stability", saved)
        full = act.stability(x[0], x[1], 0.0, x[2], e2, control="voltage")
        assert quick[1] == full[1] and quick[2] == full[2]
        assert quick[0] == pytest.approx(full[0], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("make", [lambda: Actuator(), lambda: Actuator(_mixed_design())],
                         ids=["table1", "mixed"])
def test_a_far_start_solved_on_the_coarse_grid_first_gives_the_same_state(make):
    act = make()
    rest = act.rest()
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    slope = field_slope(act.rest_problem, x_rest)
    for fraction in (0.3, 0.6, 0.85):
        e2 = fraction * act.max_voltage().state.e2
        guess = x_rest + e2 * slope  # the ramp's one step from rest
        plain = free_problem(act.pair, act.total_volume, e2)._quick_solve(guess, 1e-11)
        coarse = free_problem(act.pair, act.total_volume, e2)._quick_solve(guess, 1e-11,
                                                                            far=True)
        assert plain is not None and coarse is not None
        assert np.max(np.abs(coarse.x - plain.x)) < 1e-10
        # the coarse grid's answer is within ~1e-7 of the default grid's: one or two
        # iterations there, against three or more from the tangent's prediction
        assert coarse.iterations <= 2 < plain.iterations
        assert coarse.residual < 1e-11


@pytest.mark.parametrize("law", [NeoHookean(), Gent(jm=40.0)], ids=["neo", "gent40"])
def test_a_cap_guess_solved_on_the_coarse_grid_first_gives_the_same_free_state(law):
    membrane = Membrane(law, 4.0, 120)
    for h in (0.2, 0.9):
        guess = membrane.cap_guess(apex_height=h)
        plain = membrane._quick_free_newton(K.Z_END, -1.0, h, 0.0, guess, 1e-11)
        coarse = membrane._quick_free_newton(K.Z_END, -1.0, h, 0.0, guess, 1e-11, True)
        assert plain is not None and coarse is not None
        assert np.max(np.abs(coarse[0].x - plain[0].x)) < 1e-10
        assert coarse[0].iterations <= 2 <= plain[0].iterations
        assert abs(coarse[1].apex_height - h) < 1e-11


def test_the_compiled_free_newton_gives_up_where_the_damped_one_would():
    # a step of the inflation near the material's instability: the damped Newton calls
    # |F| > 1e-6 after 6 iterations slow and the inflation stops before; so does the
    # compiled one (it used to converge in 8 and carry the inflation a little farther)
    from hcde.errors import MaterialInstability

    with pytest.raises(MaterialInstability, match="electromechanical instability"):
        Membrane(NeoHookean(), 2.5).free_state(volume=78.125, e2=0.1)


def _large_volume_design(bottom_ring=13e-3):
    # a dome four reference radii high on the top ring: 3.6e4 A^3 of fluid, where the round-off
    # of the volume integral (~2e-10) exceeded the solvers' absolute tolerances
    law = MooneyRivlin(c2_fraction=0.2)
    top = MembraneDesign(ring_radius=10e-3, prestretch=4.0, thickness=60e-6, material=law,
                         shear_modulus=12.5e3)
    bottom = MembraneDesign(ring_radius=bottom_ring, prestretch=2.0, thickness=90e-6,
                            material=law, shear_modulus=25e3)
    return ActuatorDesign(top=top, bottom=bottom, apex_height=10e-3)


@pytest.mark.slow
def test_a_large_fluid_volume_is_met_relative_to_it():
    act = Actuator(_large_volume_design())
    assert act.total_volume > 1e4
    ramped = Actuator(_large_volume_design()).solve(voltage=2200.0)  # from rest, no trace
    assert ramped.verdict == "ok"
    # the traced branch goes past that stable state (it ended at 152 V, by round-off)
    fold = act.max_voltage()
    assert fold is not None and fold.state.voltage > 2200.0
    traced = act.solve(voltage=2200.0)
    assert traced.verdict == "ok"
    assert traced.apical_displacement == pytest.approx(ramped.apical_displacement, rel=1e-9)
    # and a design one ulp away traces the same branch
    other = Actuator(_large_volume_design(0.013000000000000001))
    assert other.solve(voltage=2200.0).apical_displacement == pytest.approx(
        traced.apical_displacement, rel=1e-9)


def test_the_field_slope_of_a_large_volume_is_the_branchs():
    # the slope from the scaled rows matches the secant of two solved states
    act = Actuator(_large_volume_design())
    rest = act.rest()
    x_rest = np.array([rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    slope = field_slope(act.rest_problem, x_rest)
    e2 = act.e2_of(300.0)
    state = act.solve_voltage(e2)
    x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch])
    assert np.allclose((x - x_rest) / e2, slope, rtol=2e-2, atol=1e-9)
