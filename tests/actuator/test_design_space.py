"""Property-based sweep of the design space: every returned state, re-integrated by an
independent integrator (scipy's DOP853 on the membrane equations written out here), holds
its clamps, its fluid volume and F = pi b^2 p, or says it may not (issue 19, item 5).

Every example that stops at an error is counted, and a share of the examples must reach
the checks and the ends of their branches past the fold: a sweep that returns after any
error checks nothing. The examples are derandomised (the "hcde" profile of conftest):
the same on every run and every machine, with no deadline.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from hcde import (
    Actuator,
    ActuatorDesign,
    Gent,
    HCDEError,
    MembraneDesign,
    MooneyRivlin,
    NeoHookean,
    table1_design,
)
from hcde.actuator.ends import VOLTAGE_ENDS
from hcde.analysis.paths import voltage_path

pytestmark = pytest.mark.slow

#: what a returned state may be off by, re-integrated, unless it says it may be more
OFF = 1e-6
#: the start of a free membrane's integration, R0 / A: its series' error is O(R0^2)
APEX_START = 1e-6


def independent_shot(material, s, p, e2=0.0, B=0.0):
    """(r, z, theta, V, s1) at the clamp R = 1 of one membrane (normalised, its own units),
    by scipy's DOP853 at rtol 1e-12: free from its apex at stretch s (B = 0), or from the
    edge of a punch contact of reference radius B at the disc's stretch s.

    The equations of an axisymmetric membrane under a pressure p and a squared nominal
    field e2 (ideal dielectric): r' = l1 cos(theta), z' = -l1 sin(theta),
    theta' = (l1 l2 p - s2 sin(theta) / R) / s1, (R s1)' = s2 cos(theta), with the nominal
    stresses s1 = W1 - e2 l1 l2^2, s2 = W2 - e2 l1^2 l2 and l2 = r / R; V' = pi r^2 z'
    (downward). Only the law's derivatives W1, W2, W11, W12 come from hcde.
    """
    def stresses(l1, l2):
        w1, w2, w11, w12 = (float(v) for v in material.derivatives(l1, l2))
        return (w1 - e2 * l1 * l2 * l2, w2 - e2 * l1 * l1 * l2, w11 - e2 * l2 * l2,
                w12 - 2.0 * e2 * l1 * l2)

    def rhs(R, y):
        r, _, th, l1, _ = y
        l2 = r / R
        s1, s2, s11, s12 = stresses(l1, l2)
        c, sn = math.cos(th), math.sin(th)
        # (R s1)' = s2 cos(theta), with s1' = s11 l1' + s12 l2' and l2' = (l1 cos - l2) / R
        dl1 = (s2 * c - s1 - s12 * (l1 * c - l2)) / (R * s11)
        return [l1 * c, -l1 * sn, (l1 * l2 * p - s2 * sn / R) / s1, dl1,
                math.pi * r * r * l1 * sn]

    if B > 0.0:
        R0, y0 = B, [s * B, 0.0, 0.0, s, 0.0]
    else:
        s0 = stresses(s, s)[0]
        k = s * s * p / (2.0 * s0)  # the apex's curvature per reference length
        R0 = APEX_START
        y0 = [s * R0, -0.5 * s * k * R0**2, k * R0, s, 0.25 * math.pi * s**3 * k * R0**4]
    sol = solve_ivp(rhs, (R0, 1.0), y0, method="DOP853", rtol=1e-12, atol=1e-14)
    assert sol.success, sol.message
    r, z, th, l1, V = sol.y[:, -1]
    return r, z, th, V, stresses(l1, r)[0]


def off_by(act, state) -> float:
    """How far a state is from holding its equations, re-integrated independently: the
    largest of its clamps and apex heights (over the ring radius), its fluid volume (over
    itself), and its punch force against the top membrane's vertical balance (over
    pi lambda^2 |p|, the force the fluid's pressure puts on the ring's area)."""
    d, pair = act.design, act.pair
    lt, lb = d.top.prestretch, d.bottom.prestretch
    p, B = state.pressure_n, state.reference_contact_radius_n
    rt, zt, tht, vt, s1t = independent_shot(d.top.material, state.top_stretch, p, 0.0, B)
    rb, zb, _, vb, _ = independent_shot(d.bottom.material, state.bottom_stretch, pair.kp * p,
                                        state.e2)
    total = act.total_volume
    # the vertical balance of the top membrane: the fluid's pressure on the ring's area
    # against the clamp's pull and the punch: F = pi lambda^2 p - 2 pi s1(1) sin(theta(1))
    balance = math.pi * lt * lt * p - 2.0 * math.pi * s1t * math.sin(tht)
    force = state.normalized("force")
    assert force == pytest.approx(math.pi * (state.top_stretch * B) ** 2 * p, rel=1e-12,
                                  abs=1e-300)
    return max(abs(rt - lt) / lt, abs(rb - lb) / lb,
               abs(-zt - state.normalized("top_apex_height")) / lt,
               abs(vt + pair.kv * vb - total) / total,
               abs(force - balance) / (math.pi * lt * lt * max(abs(p), 1e-12)))


def check(act, state, stats) -> None:
    """A returned state holds to OFF, or is flagged with an estimate that says why."""
    off = off_by(act, state)
    stats["states"] += 1
    stats["refined"] += state.membrane_steps != (act.steps, act.steps)
    stats["flagged"] += state.grid_flagged
    stats["flagged_limits"] = stats.get("flagged_limits", 0) + (
        state.grid_flagged and state.status in ("fold", "end"))
    stats["off_flagged"] = max(stats.get("off_flagged", 0.0), off if state.grid_flagged else 0.0)
    stats["worst"] = max(stats["worst"], off if not state.grid_flagged else 0.0)
    assert state.converged and state.residual < 1e-9
    assert off <= OFF or state.grid_flagged, (off, state.grid_error, state.message)
    if state.grid_flagged:
        assert "inaccurate" in state.message and state.grid_error > state.grid_tolerance


def _clear(exc: HCDEError):
    message = str(exc)
    assert message and "\n" not in message.strip()
    assert len(message) < 600


def _membrane(prestretch, thickness_um, ring_mm, law, mu_kpa):
    material = {"neo-hookean": NeoHookean(), "gent": Gent(80.0),
                "mooney-rivlin": MooneyRivlin(c2_fraction=0.1)}[law]
    return MembraneDesign(ring_radius=ring_mm * 1e-3, prestretch=prestretch,
                          thickness=thickness_um * 1e-6, material=material,
                          shear_modulus=mu_kpa * 1e3)


laws = st.sampled_from(["neo-hookean", "gent", "mooney-rivlin"])
#: dissimilar membranes of any law
mixed_designs = st.tuples(
    st.floats(2.0, 5.0), st.floats(2.0, 5.0),  # prestretches
    st.floats(20.0, 120.0), st.floats(20.0, 120.0),  # thicknesses [um]
    st.floats(1.0, 12.0), st.floats(0.8, 1.25),  # top ring [mm], bottom / top ring
    laws, laws,
    st.floats(0.0, 1.0),  # rest apex height from 0.1 A to 0.9 a, log-uniform
)
#: the issue's bulging Mooney-Rivlin pairs: a stiff top over a soft, thick, barely
#: prestretched bottom that bulges far past its ring at rest
bulging_designs = st.tuples(
    st.floats(3.5, 5.0),  # top prestretch
    st.floats(1.5, 2.2),  # bottom prestretch
    st.floats(100.0, 200.0),  # bottom thickness [um]
    st.floats(4.0, 8.0),  # bottom shear modulus [kPa]
    st.floats(0.5, 1.5),  # rest apex height / A
)


def mixed(params) -> ActuatorDesign:
    lt, lb, ht, hb, ring, ratio, law_t, law_b, u = params
    top = _membrane(lt, ht, ring, law_t, 20.0)
    bottom = _membrane(lb, hb, ring * ratio, law_b, 20.0)
    A = top.ring_radius / lt
    return ActuatorDesign(top=top, bottom=bottom,
                          apex_height=0.1 * A * (9.0 * top.ring_radius / A) ** u)


def bulging(params) -> ActuatorDesign:
    lt, lb, hb, mub, h = params
    base = table1_design()
    top = replace(base.top, prestretch=lt, material=MooneyRivlin())
    bottom = replace(base.bottom, prestretch=lb, material=MooneyRivlin(), thickness=hb * 1e-6,
                     shear_modulus=mub * 1e3)
    return ActuatorDesign(top=top, bottom=bottom, apex_height=h * top.ring_radius / lt)


def exercise(design, stats) -> tuple[bool, bool]:
    """Check every state an actuator returns on its way from rest, through the maximum
    voltage to the end of its branch, and under a punch: (reached a check, reached the
    branch past its fold)."""
    try:
        act = Actuator(design)
        rest = act.rest()
    except HCDEError as exc:  # a design that cannot exist is refused in one line
        _clear(exc)
        return False, False
    check(act, rest, stats)
    past = False
    try:
        # the whole branch: through the maximum voltage (a "fold" state) to its end
        path = voltage_path(act, points=6)
    except HCDEError as exc:
        _clear(exc)
        path = None
    if path is not None:
        for state in path.states:
            check(act, state, stats)
            past |= state.status in ("fold", "end") or state.stable is False
        if path.folds:
            near = act.solve(voltage=0.999 * path.folds[0].state.voltage)  # just below it
            check(act, near, stats)
    try:
        check(act, act.solve(punch_displacement=0.3 * rest.top_apex_height), stats)
    except HCDEError as exc:
        _clear(exc)
    return True, past


def test_random_designs_hold_their_equations_re_integrated_independently():
    stats = {"examples": 0, "reached": 0, "past": 0, "states": 0, "refined": 0, "flagged": 0,
             "worst": 0.0}

    @settings(max_examples=24, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    @given(st.one_of(mixed_designs.map(mixed), bulging_designs.map(bulging)))
    def one(design):
        reached, past = exercise(design, stats)
        stats["examples"] += 1
        stats["reached"] += reached
        stats["past"] += past

    one()
    print(stats)  # the pass's figures, with -s
    # most examples reach the checks, and many the branch past its fold: a sweep that
    # returned after every error would check nothing
    assert stats["examples"] >= 20
    assert stats["reached"] >= 0.6 * stats["examples"]
    assert stats["past"] >= 0.4 * stats["examples"]
    assert stats["worst"] <= OFF


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(mixed_designs)
def test_random_mixed_designs_trace_to_a_named_end(params):
    try:
        act = Actuator(mixed(params))
        act.rest()
    except HCDEError as exc:  # a design that cannot exist is refused in one line
        _clear(exc)
        return
    try:
        branch = act.voltage_branch()
    except HCDEError as exc:
        _clear(exc)
        assert "resource limit" not in str(exc)
        return
    assert branch.end_status in VOLTAGE_ENDS or branch.end_status == "unstable_rest"
    if branch.fold is None:
        return
    fold = branch.fold
    assert fold.kind in ("max_voltage", "branch_end")
    stats = {"states": 0, "refined": 0, "flagged": 0, "worst": 0.0}
    check(act, fold.state, stats)
    # a state below the limit is verified, and stable (no fold lies before it)
    below = act.solve(voltage=0.5 * fold.state.voltage)
    check(act, below, stats)
    assert below.stable is True


def test_the_independent_integrator_agrees_with_a_fine_grid():
    act = Actuator()
    rest = act.rest()
    r, z, _, V, _ = independent_shot(NeoHookean(), rest.top_stretch, rest.pressure_n)
    assert r == pytest.approx(4.0, abs=1e-8)
    assert -z == pytest.approx(rest.normalized("top_apex_height"), abs=1e-8)
    assert V == pytest.approx(act.total_volume / 2, rel=1e-8)
    assert np.isfinite(off_by(act, rest)) and off_by(act, rest) < 1e-8
