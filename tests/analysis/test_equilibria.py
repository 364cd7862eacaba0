"""All equilibria at a load and their stability."""


import numpy as np
import pytest

from hcde.actuator import PairProblem
from hcde.analysis.bifurcation import voltage_family
from hcde.analysis.equilibria import (
    Load,
    crossings,
    equilibria,
    fixed_volume_determinant,
    load_of,
    make_state,
)
from hcde.errors import ConfigError


def _volumes(s):
    return s.normalized("top_volume"), s.normalized("bottom_volume")


# --- the rest state and the over-filled actuator ---------------------------------------------


def test_table1_rest_is_the_single_symmetric_stable_equilibrium(act):
    eq = equilibria(act)
    assert len(eq) == 1 and eq.symmetric == (True,)
    s = eq.states[0]
    rest = act.rest()
    assert s.stable is True
    assert s.stability == pytest.approx(0.01754, abs=5e-5)
    assert s.stability == pytest.approx(rest.stability, rel=1e-7)  # central-difference noise
    vt, vb = _volumes(s)
    assert vt == pytest.approx(vb, rel=1e-10)
    assert vt + vb == pytest.approx(act.total_volume, rel=1e-12)
    assert s.normalized("top_apex_height") == pytest.approx(0.712, rel=1e-9)


def test_overfilled_actuator_has_a_mirror_pair_and_an_unstable_symmetric_state(bistable):
    eq = equilibria(bistable)
    assert len(eq) == 3
    up, sym, down = eq.states
    assert eq.symmetric == (False, True, False)
    assert [s.stable for s in eq] == [True, False, True]
    assert sym.stability < 0
    # the asymmetric pair mirror each other
    assert _volumes(up)[0] == pytest.approx(_volumes(down)[1], rel=1e-8)
    assert _volumes(up)[1] == pytest.approx(_volumes(down)[0], rel=1e-8)
    assert up.pressure_n == pytest.approx(down.pressure_n, rel=1e-9)
    assert up.normalized("top_apex_height") == pytest.approx(
        down.normalized("bottom_apex_height"), rel=1e-8)
    assert up.stability == pytest.approx(down.stability, rel=1e-6)
    total = bistable.design.volume / bistable.design.top.volume_unit  # the fluid filled in
    for s in eq:
        assert s.residual < 1e-9
        assert sum(_volumes(s)) == pytest.approx(total, rel=1e-12)
    # the core solves the same symmetric state from its symmetric guess
    assert bistable.rest().stable is False
    assert bistable.rest().stability == pytest.approx(sym.stability, rel=1e-6)


def test_interpolated_crossings_are_close_to_the_polished_states(bistable):
    eq = equilibria(bistable)
    top, bot = eq.characteristics
    cs = crossings(top, bot, bistable.total_volume)
    assert len(cs) == 3
    for c, s in zip(cs, eq.states):
        assert c.top_volume == pytest.approx(s.normalized("top_volume"), rel=2e-5)
        assert c.pressure == pytest.approx(s.pressure_n, rel=1e-5)
        assert c.stable == s.stable


# --- loads ---------------------------------------------------------------------------------


def test_voltage_equilibria_contain_the_state_on_the_branch_from_rest(act):
    e2 = act.e2_of(2600.0)
    eq = equilibria(act, Load(e2))
    ref = act.solve_voltage(e2)
    stable = eq.stable
    assert len(stable) == 1
    assert stable[0].normalized("top_volume") == pytest.approx(ref.normalized("top_volume"),
                                                               rel=1e-9)
    assert stable[0].e2 == e2


@pytest.mark.parametrize("kind", ["height", "force"])
def test_punch_equilibria_match_the_core(act, kind):
    if kind == "height":
        ref = act.solve_punch(0.0, height=0.5)
        load = Load(0.0, height=0.5)
    else:
        ref = act.solve_punch(0.0, force=1.0)
        load = Load(0.0, force=1.0)
    eq = equilibria(act, load)
    assert len(eq) == 1
    s = eq.states[0]
    assert s.control == load.control
    assert s.normalized("force") == pytest.approx(ref.normalized("force"), rel=1e-8)
    assert s.normalized("top_volume") == pytest.approx(ref.normalized("top_volume"), rel=1e-9)
    assert s.stability == pytest.approx(ref.stability, rel=1e-6)
    assert s.stable is True
    back = load_of(s)
    assert back.control == load.control
    assert getattr(back, kind) == pytest.approx(getattr(load, kind), rel=1e-9)


def _top_alone(act, x0, eq, target, V):
    """The top membrane alone at volume V with the punch load ``eq`` = target."""
    tg = {"volume_t": V, ("force" if eq == "force" else "height_t"): target}
    prob = PairProblem(act.pair, ("st", "p", "B"), ("clamp_t", eq, "volume_t"), targets=tg)
    res = prob.solve(np.array(x0, float), tol=1e-13)
    assert res.converged
    return res.x


@pytest.mark.parametrize("control", ["force", "displacement"])
def test_stability_sum_of_a_punched_state_is_the_slope_of_the_characteristics(act, control):
    """S = dp_top/dV_top at the fixed punch load + dp_bot/dV_bot at the fixed field,
    each from finite differences of a membrane solved alone at neighbouring volumes."""
    e2 = act.e2_of(1500.0)
    s = act.solve_punch(e2, force=2.0) if control == "force" else act.solve_punch(e2, height=0.4)
    S = act.stability_sum(s.top_stretch, s.pressure_n, s.reference_contact_radius_n,
                          s.bottom_stretch, s.e2, control=control)
    V = s.normalized("top_volume")
    x0 = [s.top_stretch, s.pressure_n, s.reference_contact_radius_n]
    eq, target = (("force", 2.0) if control == "force"
                  else ("height_t", s.normalized("top_apex_height")))
    dv = 1e-3 * V
    p_plus = _top_alone(act, x0, eq, target, V + dv)[1]
    p_minus = _top_alone(act, x0, eq, target, V - dv)[1]
    k_top = (p_plus - p_minus) / (2 * dv)
    bot = act.pair.bottom
    vb = s.normalized("bottom_volume")

    def p_bot(v):
        fs = bot.free_state(volume=v, e2=s.e2, guess=(s.bottom_stretch, s.pressure_n), tol=1e-13)
        return fs.pressure

    k_bot = (p_bot(vb + dv) - p_bot(vb - dv)) / (2 * dv)
    assert S == pytest.approx(k_top + k_bot, rel=1e-5)
    # force control is softer than displacement control for the same state
    if control == "force":
        S_d = act.stability_sum(s.top_stretch, s.pressure_n, s.reference_contact_radius_n,
                                s.bottom_stretch, s.e2, control="displacement")
        assert S < S_d


def test_past_the_fold_a_positive_sum_is_not_stability(act):
    """Past the maximum voltage the bottom's own characteristic turns in volume: S jumps
    through infinity to positive values, the fixed-volume determinant turns negative and
    the state is (correctly) unstable."""
    fam = voltage_family(act, act.rest(), until="end")
    names = fam.names
    x = fam.curve.x
    e2 = x[:, 3]
    i_fold = int(np.argmax(e2))
    checked = 0
    for i in range(i_fold + 1, len(x)):
        st, p, sb, e = x[i]
        S = act.stability_sum(st, p, 0.0, sb, e)
        det = fixed_volume_determinant(act.pair.bottom, sb, p, e)
        if S > 0 and det < 0:
            prob = PairProblem(act.pair, ("st", "p", "sb"), ("clamp_t", "clamp_b", "volume"),
                               fixed={"e2": e}, targets={"volume": act.total_volume})
            state = make_state(act, prob, np.array([st, p, sb]), "voltage")
            assert state.stable is False and "volume" in state.message
            checked += 1
            break
    assert checked == 1, names
    # before the fold the determinant is positive all along
    for i in range(i_fold):
        st, p, sb, e = x[i]
        assert fixed_volume_determinant(act.pair.bottom, sb, p, e) > 0


def test_loads_are_validated():
    with pytest.raises(ConfigError):
        Load(-0.1)
    with pytest.raises(ConfigError):
        Load(0.0, height=0.3, force=1.0)
    with pytest.raises(ConfigError):
        Load(0.0, height=-0.1)
    assert Load(0.01, force=2.0).control == "force"
    assert Load(0.01, height=0.2).control == "displacement"
    assert Load(0.01).control == "voltage"


def test_load_from_si_units(act):
    d = act.design
    L = Load.from_si(act, voltage=2000.0, punch_displacement=0.2e-3)
    assert L.e2 == pytest.approx((2000.0 / d.bottom.voltage_unit) ** 2)
    assert L.height == pytest.approx(0.712 - 0.2e-3 / d.top.length_unit)
    F = Load.from_si(act, force=0.01)
    assert F.force == pytest.approx(0.01 / d.top.force_unit)
