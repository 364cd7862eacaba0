"""The state at a stroke (``Actuator.solve(stroke=...)``): its voltage against an independent
solver (scipy's DOP853 shots of both membranes and fsolve), its verdict past the maximum
voltage, the march and the traced branch alike, and a stroke beyond the branch refused with
the largest stroke it reaches."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from hcde import Actuator
from hcde.errors import ConfigError, StrokeNotReached
from hcde.io.config import loads_design

#: dissimilar pairs: rings, prestretches, thicknesses, moduli and laws differ
BRAILLE = """
name = "dot"
[membrane]
material = "neo-hookean"
shear_modulus = "12.5 kPa"
relative_permittivity = 4.7
[top]
ring_radius = "0.72 mm"
prestretch = 3.0
thickness = "20 um"
[bottom]
ring_radius = "1.6 mm"
prestretch = 2.5
thickness = "100 um"
[fluid]
apex_height = "0.6 mm"
"""
GENT = """
name = "gent top"
[membrane]
relative_permittivity = 4.7
[top]
ring_radius = "10 mm"
prestretch = 4.0
thickness = "40 um"
material = "gent"
jm = 60
shear_modulus = "20 kPa"
[bottom]
ring_radius = "8 mm"
prestretch = 3.5
thickness = "80 um"
material = "neo-hookean"
shear_modulus = "12.5 kPa"
relative_permittivity = 3.2
[fluid]
apex_height = "1.5 mm"
"""

R0 = 1e-4  # start radius of the reference's shots (apex series error ~ R0^3)


def _law(membrane):
    """(W1, W2, W11, W12)(l1, l2) of the design's law, written out here (neo-Hookean, Gent)."""
    name = membrane.material.name
    jm = getattr(membrane.material, "jm", None)

    def derivs(l1, l2):
        i = l1 * l1 + l2 * l2 + 1.0 / (l1 * l1 * l2 * l2) - 3.0
        i1 = 2 * l1 - 2 / (l1**3 * l2**2)
        i2 = 2 * l2 - 2 / (l2**3 * l1**2)
        i11 = 2 + 6 / (l1**4 * l2**2)
        i12 = 4 / (l1**3 * l2**3)
        if name == "gent":
            f1, f2 = 0.5 * jm / (jm - i), 0.5 * jm / (jm - i) ** 2
        else:
            f1, f2 = 0.5, 0.0
        return f1 * i1, f1 * i2, f2 * i1 * i1 + f1 * i11, f2 * i1 * i2 + f1 * i12

    return derivs


def _shot(law, l0, p, e2):
    """(r, z, theta, l1, V) at R = 1 of one membrane in its own units (physics notes)."""

    def rhs(R, y):
        r, _, th, l1, _ = y
        l2 = r / R
        w1, w2, w11, w12 = law(l1, l2)
        s1, s2 = w1 - e2 * l1 * l2 * l2, w2 - e2 * l1 * l1 * l2
        s11, s12 = w11 - e2 * l2 * l2, w12 - 2 * e2 * l1 * l2
        c, s = math.cos(th), math.sin(th)
        return [l1 * c, -l1 * s, l1 * l2 * p / s1 - s2 * s / (s1 * R),
                (s2 * c - s1 - s12 * (l1 * c - l2)) / (R * s11), math.pi * r * r * l1 * s]

    s0 = law(l0, l0)[0] - e2 * l0**3
    k = l0 * l0 * p / (2 * s0)
    y0 = [l0 * R0, -l0 * k * R0**2 / 2, k * R0, l0, math.pi * l0**3 * k * R0**4 / 4]
    sol = solve_ivp(rhs, (R0, 1.0), y0, method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.y[:, -1]


class Reference:
    """The pair in SI coupling, each membrane shot in its own units by DOP853."""

    def __init__(self, design):
        self.t, self.b = design.top, design.bottom
        self.lt, self.lb = _law(self.t), _law(self.b)
        self.kp = self.t.pressure_unit / self.b.pressure_unit  # p_bottom per p_top (own units)

    def pair(self, st, p, sb, e2):
        top = _shot(self.lt, st, p, 0.0)
        bot = _shot(self.lb, sb, self.kp * p, e2)
        volume = top[4] * self.t.volume_unit + bot[4] * self.b.volume_unit  # [m^3]
        return top, bot, volume

    def rest(self, h0, guess):
        def res(x):
            top, bot, _ = self.pair(*x, 0.0)
            return [top[0] - self.t.prestretch, bot[0] - self.b.prestretch,
                    -top[1] * self.t.length_unit / h0 - 1.0]
        x = fsolve(res, guess, xtol=1e-13)
        assert max(map(abs, res(x))) < 1e-10
        return x, self.pair(*x, 0.0)[2]

    def at_stroke(self, h0, d, volume, guess):
        def res(x):
            top, bot, v = self.pair(*x)
            return [top[0] - self.t.prestretch, bot[0] - self.b.prestretch,
                    -top[1] * self.t.length_unit / (h0 - d) - 1.0, v / volume - 1.0]
        x = fsolve(res, guess, xtol=1e-13)
        assert max(map(abs, res(x))) < 1e-10
        return x

    def voltage(self, e2):
        return math.sqrt(e2) * self.b.voltage_unit


def reference_voltages(design, strokes, rest_guess):
    """The reference's voltages at the strokes [m], by its own march in the stroke from its
    own rest (started from ``rest_guess`` (st, p, sb), perturbed)."""
    ref = Reference(design)
    h0 = design.apex_height
    x_rest, volume = ref.rest(h0, np.asarray(rest_guess) * 1.005)
    x = np.append(x_rest, 0.0)
    out, done = [], 0.0
    for d in strokes:
        for q in np.linspace(done, d, 4)[1:]:
            x = ref.at_stroke(h0, q, volume, x)
        done = d
        out.append(ref.voltage(x[3]))
    return out


@pytest.mark.parametrize("text, strokes", [(BRAILLE, (0.1e-3, 0.25e-3)),
                                           (GENT, (0.2e-3, 0.5e-3))])
def test_voltage_at_a_stroke_agrees_with_an_independent_solver(text, strokes):
    design = loads_design(text)
    assert not design.identical
    act = Actuator(design)
    rest = act.rest()
    states = [act.solve(stroke=d) for d in strokes]
    ours = [s.voltage for s in states]
    theirs = reference_voltages(design, strokes,
                                [rest.top_stretch, rest.pressure_n, rest.bottom_stretch])
    for d, s, mine, other in zip(strokes, states, ours, theirs):
        assert s.apical_displacement == pytest.approx(d, rel=1e-9)
        assert mine == pytest.approx(other, rel=1e-5), (d, mine, other)
        assert s.verdict == "ok" and s.control == "voltage"
        # the voltage gives the same state back on the branch from rest
        back = act.solve(voltage=mine)
        assert back.apical_displacement == pytest.approx(d, rel=1e-7)


def test_the_march_and_the_traced_branch_give_the_same_state():
    design = loads_design(BRAILLE)
    quick = Actuator(design)
    q = quick.solve(stroke="0.2 mm")
    assert quick.known_voltage_branch() is None  # the march answered, nothing was traced
    traced = Actuator(design)
    traced.voltage_branch()
    t = traced.solve(stroke="0.2 mm")
    assert q.voltage == pytest.approx(t.voltage, rel=1e-9)
    assert q.top_stretch == pytest.approx(t.top_stretch, rel=1e-9)
    assert q.verdict == t.verdict == "ok"


def test_past_the_maximum_voltage_a_stroke_state_is_unstable_under_voltage_control(act):
    fold = act.max_voltage()
    d_fold = fold.state.apical_displacement
    largest, _, _ = act.voltage_branch().largest_displacement()
    d = 0.5 * (d_fold + largest * act.design.top.length_unit)
    state = act.solve(stroke=d)
    assert state.verdict == "unstable" and state.stable is False
    assert state.voltage < fold.state.voltage
    before = act.solve(stroke=0.9 * d_fold)
    assert before.verdict == "ok" and before.voltage < fold.state.voltage


def test_a_stroke_beyond_the_branch_names_the_largest_stroke_it_reaches(act):
    largest, _, inside = act.voltage_branch().largest_displacement()
    with pytest.raises(StrokeNotReached) as err:
        act.solve(stroke="1.5 mm")
    assert err.value.largest_stroke == pytest.approx(largest * act.design.top.length_unit)
    assert 0.837e-3 < err.value.largest_stroke < 0.85e-3  # just past the snap-through
    assert err.value.reason == ("max_displacement" if inside else act.voltage_branch().end_status)
    assert str(err.value).startswith("stroke 1.5 mm (0.6 A) is beyond the voltage branch from rest: "
                                     "it reaches at most 0.84")


@pytest.mark.parametrize("loads, words", [
    ({"stroke": "-0.1 mm"}, "stroke must be > 0"),
    ({"stroke": "0.2 mm", "voltage": "1 kV"}, "either voltage or stroke"),
    ({"stroke": "0.2 mm", "force": "1 mN"}, "give no punch load"),
    ({"stroke": "2 kV"}, "length"),
])
def test_bad_stroke_loads_are_one_line_errors(act, loads, words):
    with pytest.raises(ConfigError, match=words):
        act.solve(**loads)


def test_on_the_stable_branch_a_stroke_past_the_maximum_voltage_is_not_reached():
    from hcde.actuator.strokes import DisplacementMarch, stable_stroke_state

    design = loads_design(BRAILLE)
    traced = Actuator(design)
    fold = traced.max_voltage()
    unit = design.top.length_unit
    d_fold = fold.state.normalized("apical_displacement")
    # below it, the state of the stable branch is the stroke state, by the march or the trace
    quick = Actuator(design)
    below = stable_stroke_state(quick, 0.7 * d_fold)
    assert quick.known_voltage_branch() is None and below.verdict == "ok"
    assert below.voltage == pytest.approx(traced.solve(stroke=0.7 * d_fold * unit).voltage,
                                          rel=1e-9)
    # past it: not reached under voltage control, the largest stroke the one at the maximum
    for act in (Actuator(design), traced):
        with pytest.raises(StrokeNotReached) as err:
            stable_stroke_state(act, 1.001 * d_fold)
        assert err.value.reason == "max_voltage"
        assert err.value.largest_stroke == pytest.approx(fold.state.apical_displacement,
                                                         rel=1e-8)
        assert "snaps through under voltage control" in str(err.value)
    # while the whole branch holds it, unstable
    assert traced.solve(stroke=1.001 * d_fold * unit).verdict == "unstable"
    # here the displacement turns back just past the maximum: the march stops short of it
    # and the traced stable branch decides
    assert DisplacementMarch(Actuator(design)).extend(1.001 * d_fold,
                                                      stop_at_turn=True) == "stalled"


def test_where_the_march_passes_the_maximum_voltage_it_locates_it_as_the_trace_does():
    from hcde.actuator.strokes import DisplacementMarch, stable_stroke_state
    from hcde.io.config import override

    # a tall rest: the displacement turns back well past the maximum voltage
    design = override(override(Actuator().design, "prestretch", 3.0), "apex_height", 4e-3)
    fold = Actuator(design).max_voltage()
    d_fold = fold.state.normalized("apical_displacement")
    run = DisplacementMarch(Actuator(design))
    assert run.extend(1.001 * d_fold, stop_at_turn=True) == "turned"
    q, e2 = run.maximum()
    assert q == pytest.approx(d_fold, rel=1e-8)
    assert math.sqrt(e2) == pytest.approx(fold.value, rel=1e-10)
    act = Actuator(design)
    with pytest.raises(StrokeNotReached) as err:
        stable_stroke_state(act, 1.001 * d_fold)
    assert act.known_voltage_branch() is None  # the march alone answered
    assert err.value.largest_stroke == pytest.approx(fold.state.apical_displacement, rel=1e-8)
