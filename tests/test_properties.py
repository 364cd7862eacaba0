"""Property-based sweep of the design space: every answer is verified or a clear, typed error."""

from dataclasses import replace

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hcde import Actuator, Gent, HCDEError, NeoHookean, table1_design
from hcde.membrane import kernel as K


def _verify(act, state):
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
    assert np.isfinite(state.pressure) and state.stable in (True, False)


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
