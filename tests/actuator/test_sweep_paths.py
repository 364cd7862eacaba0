"""The quick paths to states (the ramp from rest, the branch's Hermite guesses, the tangent
predictor) give the states of the traced branch, with the same verdicts."""

import math

import numpy as np
import pytest

from hcde import Actuator, ActuatorDesign, Gent, MembraneDesign, NeoHookean, table1_design
from hcde.analysis.paths import voltage_path


def _same(a, b, tol=1e-9):
    for key in ("top_stretch", "pressure_n", "bottom_stretch"):
        assert abs(getattr(a, key) - getattr(b, key)) <= tol * max(1.0, abs(getattr(b, key))), key
    assert a.stable == b.stable and a.verdict == b.verdict


def _mixed(seed):
    rng = np.random.default_rng(seed)

    def membrane(ring):
        lam = rng.uniform(2.5, 5.0)
        material = NeoHookean() if rng.random() < 0.5 else Gent(jm=rng.uniform(60.0, 200.0))
        return MembraneDesign(ring_radius=ring, prestretch=lam, thickness=rng.uniform(30, 100) * 1e-6,
                              material=material, shear_modulus=rng.uniform(10e3, 60e3))

    top = membrane(rng.uniform(2e-3, 10e-3))
    bottom = membrane(top.ring_radius * rng.uniform(0.9, 1.1))
    A = top.ring_radius / top.prestretch
    return ActuatorDesign(top=top, bottom=bottom, apex_height=rng.uniform(0.3, 0.9) * A)


#: seeds of designs that exist (1 and 8 are refused: the bottom cannot hold the top's pressure);
#: 7 and 11 end their branch before any fold (a "branch_end" limit: 11 at a loss of tension)
DESIGNS = [("table1", table1_design())] + [(f"mixed{s}", _mixed(s)) for s in (2, 3, 7, 11)]


@pytest.mark.parametrize("name, design", DESIGNS, ids=[n for n, _ in DESIGNS])
def test_a_sweep_from_rest_gives_the_states_of_the_traced_branch(name, design):
    """voltage_path below the maximum ramps from rest without a trace; each of its states is
    the state solve gives on an actuator whose branch is traced (guessed from its nodes)."""
    traced = Actuator(design)
    fold = traced.max_voltage()  # a snap-through, or the end of a branch rising to its end
    assert fold is not None and fold.kind in ("max_voltage", "branch_end")
    v_to = 0.97 * fold.state.voltage
    fresh = Actuator(design)
    path = voltage_path(fresh, points=25, to=v_to)
    if fold.kind == "max_voltage":  # no trace was needed
        assert fresh._voltage_branch is None and fresh._stable_branch is None
    # (a branch that steepens towards its end, at a loss of tension, may defeat the ramp's
    # predictor in its last steps: the traced branch then gives those states)
    volts = np.linspace(0.0, v_to, 25)
    for state, v in zip(path.states, volts):
        assert abs(state.voltage - v) <= 1e-9 * max(1.0, v)
        _same(state, traced.solve(voltage=v))
        assert state.verdict == "ok"


@pytest.mark.parametrize("name, design", DESIGNS, ids=[n for n, _ in DESIGNS])
def test_the_one_step_ramp_gives_the_state_of_the_traced_branch(name, design):
    """A fresh actuator's solve (the ramp on the branch's tangent) and a traced actuator's
    solve agree to Newton's tolerance, at voltages up to just below the maximum."""
    traced = Actuator(design)
    fold = traced.max_voltage()
    assert fold is not None
    for fraction in (0.2, 0.6, 0.9, 0.99):
        v = fraction * fold.state.voltage
        _same(Actuator(design).solve(voltage=v), traced.solve(voltage=v))


def test_a_sweep_past_the_maximum_follows_the_branch_through_it():
    """The ramp cannot pass the maximum voltage: the sweep to 1.1 Vmax goes the branch's way,
    through the fold, with its status, whatever the ramp reached first."""
    design = table1_design()
    vmax = Actuator(design).max_voltage().state.voltage
    path = voltage_path(Actuator(design), points=40, to=1.1 * vmax)
    assert path.status == "beyond_max_voltage"
    assert [f.kind for f in path.folds] == ["max_voltage"]
    assert any(s.stable is False for s in path.states)
    assert max(s.voltage for s in path.states) <= vmax * (1 + 1e-9)


def test_branch_guesses_by_the_nodes_tangents_beat_an_interpolation_in_the_field():
    """The cubic Hermite guess in the arclength (with the nodes' tangents) lands closer to
    the state than the monotone interpolation in e2 alone it replaced (measured on Table 1:
    median 4e-6 against 5e-5, worst 5e-5 against 4e-4), so that Newton needs fewer steps."""
    act = Actuator()
    branch = act.voltage_branch()
    e2_max = branch.fold.state.e2
    inverse = branch._as_arrays()[3]  # the interpolation in e2 (the fallback)
    hermite, in_e2 = [], []
    for fraction in np.linspace(0.05, 0.95, 19):
        e2 = fraction * e2_max
        guess = branch.guess_for_e2(e2)
        assert guess[3] == pytest.approx(e2, rel=1e-12)
        state = act.solve_voltage(e2)
        x = np.array([state.top_stretch, state.pressure_n, state.bottom_stretch])
        hermite.append(float(np.max(np.abs(guess[:3] - x))))
        in_e2.append(float(np.max(np.abs(inverse(e2)[:3] - x))))
    assert max(hermite) < max(in_e2) / 4
    assert np.median(hermite) < np.median(in_e2) / 5
    assert math.isfinite(max(hermite))
