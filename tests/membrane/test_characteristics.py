"""One membrane's characteristic, traced by the continuation engine."""

import numpy as np
import pytest

from hcde.analysis.equilibria import (
    trace_curve,
)


def test_a_free_membrane_is_traced_through_its_flat_state_into_negative_pressure(act):
    """No end at the flat membrane: the engine follows the characteristic from a bulge up,
    through flat (p = 0, V = 0), to a bulge down (p < 0, V < 0)."""
    from hcde.analysis.equilibria import membrane_scales
    from hcde.membrane.characteristics import free_function

    mem = act.pair.top
    fs = mem.free_state(apex_height=0.3)
    curve = trace_curve(free_function(mem, 0.0), np.array([fs.apex_stretch, fs.pressure]),
                        np.array([0.0, -1.0]), scales=membrane_scales(mem, fs.volume),
                        max_step=0.05, stop=lambda x, aux: aux[0] < -fs.volume)
    assert curve.status == "ok"
    V, p = curve.aux[:, 0], curve.x[:, 1]
    assert V[0] > 0 > V[-1] and p[0] > 0 > p[-1]
    assert np.all(np.sign(V) == np.sign(p))  # in tension, curvature and pressure agree
    down = mem.free_state(apex_height=-0.3)
    assert down.pressure == pytest.approx(-fs.pressure, rel=1e-8)  # the mirror image
