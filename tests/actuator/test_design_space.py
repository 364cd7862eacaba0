"""Property-based sweep of the design space: every answer is verified or a clear, typed error."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hcde import Actuator, Gent, HCDEError, NeoHookean, table1_design
from hcde.membrane import kernel as K

pytestmark = pytest.mark.slow


def _verify(act, state, *, verdicts=(True, False)):
    """Check a returned state independently: clamps, fluid volume, common pressure."""
    pair = act.pair
    B = state.reference_contact_radius_n
    top = pair.top.shot(K.PUNCH if B > 0 else K.APEX, state.top_stretch, state.pressure_n,
                        0.0, B)
    bot = pair.bottom.shot(K.APEX, state.bottom_stretch, pair.kp * state.pressure_n, state.e2)
    assert top.ok and bot.ok
    assert abs(top.r_end - pair.top.prestretch) < 1e-9
    assert abs(bot.r_end - pair.bottom.prestretch) < 1e-9
    total = top.volume + pair.kv * bot.volume
    assert abs(total - act.total_volume) < 1e-9 * act.total_volume
    assert state.converged and state.residual < 1e-9
    assert np.isfinite(state.pressure) and state.stable in verdicts


def _clear(exc: HCDEError):
    message = str(exc)
    assert message and "\n" not in message.strip()
    assert len(message) < 600


designs = st.tuples(
    st.floats(1.5, 6.0),  # prestretch
    st.floats(0.0, 1.0),  # rest apex height, log-uniform from 0.05 A to 1.5 a (past the hemisphere)
    st.sampled_from(["neo-hookean", "gent"]),
    st.floats(40.0, 300.0),  # Gent jm
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(designs, st.floats(0.0, 1.0), st.floats(0.0, 0.9))
def test_design_space(design, voltage_fraction, punch_fraction):
    lam, u, law, jm = design
    base = table1_design()
    material = NeoHookean() if law == "neo-hookean" else Gent(jm=jm)
    ring = base.top.ring_radius
    h0_over_A = 0.05 * (1.5 * lam / 0.05) ** u
    d = replace(base.with_membranes(prestretch=lam, material=material),
                apex_height=h0_over_A * ring / lam)
    try:
        act = Actuator(d)
        rest = act.rest()
    except HCDEError as exc:
        _clear(exc)
        return
    _verify(act, rest)
    try:
        fold = act.max_voltage()
    except HCDEError as exc:
        _clear(exc)
        return
    if fold is not None:
        try:
            state = act.solve(voltage=voltage_fraction * fold.state.voltage)
            _verify(act, state)
        except HCDEError as exc:
            _clear(exc)
    try:
        state = act.solve(punch_displacement=punch_fraction * rest.top_apex_height)
        _verify(act, state)
        assert abs(state.apical_displacement - punch_fraction * rest.top_apex_height) < 1e-9 * ring
    except HCDEError as exc:
        _clear(exc)


#: the named ends a voltage branch may have (continuation.VOLTAGE_ENDS), or a refused design
def _membrane(prestretch, thickness_um, ring_mm, law, mu_kpa):
    from hcde import MembraneDesign, MooneyRivlin

    material = {"neo-hookean": NeoHookean(), "gent": Gent(80.0),
                "mooney-rivlin": MooneyRivlin(c2_fraction=0.1)}[law]
    return MembraneDesign(ring_radius=ring_mm * 1e-3, prestretch=prestretch,
                          thickness=thickness_um * 1e-6, material=material,
                          shear_modulus=mu_kpa * 1e3)


laws = st.sampled_from(["neo-hookean", "gent", "mooney-rivlin"])
mixed_designs = st.tuples(
    st.floats(2.0, 5.0), st.floats(2.0, 5.0),  # prestretches
    st.floats(20.0, 120.0), st.floats(20.0, 120.0),  # thicknesses [um]
    st.floats(1.0, 12.0), st.floats(0.8, 1.25),  # top ring [mm], bottom / top ring
    laws, laws,
    st.floats(0.0, 1.0),  # rest apex height from 0.1 A to 0.9 a, log-uniform
)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(mixed_designs)
def test_random_mixed_designs_trace_to_a_named_end(params):
    from hcde import ActuatorDesign
    from hcde.actuator.ends import VOLTAGE_ENDS

    lt, lb, ht, hb, ring, ratio, law_t, law_b, u = params
    top = _membrane(lt, ht, ring, law_t, 20.0)
    bottom = _membrane(lb, hb, ring * ratio, law_b, 20.0)
    A = top.ring_radius / lt
    h0 = 0.1 * A * (9.0 * top.ring_radius / A) ** u
    try:
        act = Actuator(ActuatorDesign(top=top, bottom=bottom, apex_height=h0))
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
    _verify(act, fold.state, verdicts=(True, False, None))  # a fold is marginal: None
    # a state below the limit is verified, and stable (no fold lies before it)
    _verify(act, act.solve(voltage=0.5 * fold.state.voltage), verdicts=(True,))
