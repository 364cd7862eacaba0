"""The named ends of a branch of the pair, as smooth functions of its nodes.

A branch ends only where something physical happens (:data:`VOLTAGE_ENDS`): a membrane
loses tension, the active membrane reaches its electromechanical instability or a
stretch limit, the membranes touch, the voltage returns to zero. Each is a function that
is positive inside the branch and crosses zero at its end, evaluated from the kernel's
extremes along both membranes (and the membranes' start points, where the extreme sits at
the apex itself); the continuation engine locates its zero on the arclength
(:class:`~hcde.solvers.arclength.Monitor`), and the quick ramps check each of their states
against the same functions (:func:`inside_branch_ends`).
"""

from __future__ import annotations

import math

from hcde.materials import Material
from hcde.materials.kernels import builtin_derivs
from hcde.membrane.characteristics import STRETCH_MARGIN
from hcde.membrane.history import start_branch_terms
from hcde.membrane.outputs import OUT
from hcde.solvers.arclength import Monitor
from hcde.units import shown

#: ds1/dl1 [mu] at which the voltage branch ends at the material's electromechanical
#: instability: closer to it the membrane equations are singular (the l1' line divides by it)
MATERIAL_MARGIN = 1e-2


#: s1 [mu] at which the branch ends at the loss of tension: closer to it the membrane
#: equations are singular (the theta' line divides by s1; at the apex its curvature
#: l0^2 p / (2 s1) grows without bound), and no grid resolves the apex as s1 -> 0 there.
#: The hoop stress s2 divides nothing: its end is s2 = 0 itself.
TENSION_MARGIN = 1e-2


#: names of the ends of a voltage branch and what each means (one table)
VOLTAGE_ENDS = {
    "loss_of_tension": (f"a membrane loses tension (s1 falls to {TENSION_MARGIN:g} mu, or s2 "
                        "to 0): it wrinkles, and membrane theory no longer holds beyond"),
    "material_instability": (f"ds1/dl1 falls to {MATERIAL_MARGIN:g} mu: the active membrane "
                             "reaches its electromechanical instability"),
    "stretch_limit": "a membrane reaches the stretch limit of its material",
    "zero_voltage": "the branch returns to zero voltage at another equilibrium",
    "membranes_touch": "the top membrane dips down onto the bottom one",
    "not_finite": "the integration gives non-finite values",
    "bad_start": "the start values leave their range",
    "no_equilibrium": "no equilibrium continues the branch",
    "singular_point": "the branch closes in on a singular point of the equations",
    "precision_limit": ("the equations cannot be solved to the tolerance: their round-off "
                        "has outgrown it (a membrane blown to stretches of ~100)"),
}


def _scalar_law(material):
    """(l1, l2) -> (W1, W2, W11, W12) of floats, straight to the law's compiled function
    (the array interface costs ~10 us a call; every node of a trace and every state of a
    quick ramp asks for two)."""
    try:
        fn = _SCALAR_LAWS.get(material)
    except TypeError:  # a law that cannot be a key: its array interface, uncached
        return lambda l1, l2: tuple(float(v) for v in material.derivatives(l1, l2))
    if fn is None:
        compiled, mp = material.kernel_derivs, material.parameters()
        if compiled is None:
            def fn(l1, l2, _mp=mp):
                return builtin_derivs(float(l1), float(l2), _mp)
        else:
            def fn(l1, l2, _fn=compiled, _mp=mp):  # a compiled law returns a tuple of floats
                return _fn(float(l1), float(l2), _mp)[:4]
        _SCALAR_LAWS[material] = fn
    return fn


_SCALAR_LAWS: dict = {}


def _start_values(points):
    """(least s1 or s2, least ds1/dl1) at the membranes' start points (apex, contact disc),
    given as (membrane, stretch, e2) each.

    The kernel's extremes are taken at its grid nodes, the first of which lies a
    little off the apex; where the extreme sits at the apex itself (the active
    membrane's field is largest there) its value at the apex makes the monitor
    independent of the grid. A membrane with a frozen viscous history counts its
    branches' stress and stiffness there too (:func:`start_branch_terms`), as its kernel
    does: without them a glassy membrane, several times stiffer than its equilibrium
    branch, would end at the equilibrium branch's electromechanical limit.
    """
    s_min, k_min = math.inf, math.inf
    for membrane, stretch, e2 in points:
        w1, _, w11, _ = _scalar_law(membrane.material)(stretch, stretch)
        bs, bk = start_branch_terms(membrane, stretch)
        s_min = min(s_min, w1 - e2 * stretch**3 + bs)  # s1 = s2 at an equi-biaxial start
        k_min = min(k_min, w11 - e2 * stretch**2 + bk)
    return s_min, k_min


def end_monitors(act, where, starts=None) -> list[Monitor]:
    """The terminal monitors every branch of the pair shares: its named physical ends.

    ``where(node)`` places a node in the user's terms for the messages. The
    nodes' extra is (top_out, bottom_out), the raw kernel outputs; their aux
    the pair's outputs (:data:`hcde.actuator.pair.AUX`). ``starts(node)``, when
    given, lists (membrane, stretch, e2) of the membranes' equi-biaxial start
    points, whose values join the kernel's extremes.
    """
    top_mat, bot_mat = act.pair.top.material, act.pair.bottom.material

    def at_start(node):
        return _start_values(starts(node)) if starts is not None else (math.inf, math.inf)

    def tension(node):
        return _tension_end(*node.extra, at_start(node)[0])

    def material(node):
        return _material_end(*node.extra, at_start(node)[1])

    def stretch(node):
        return _stretch_end(top_mat, bot_mat, *node.extra)

    def touch(node):
        return _touch_end(node.aux[1], node.aux[3])

    def message(name):
        return lambda node: f"{VOLTAGE_ENDS[name]}, {where(node)}"

    return [
        Monitor("loss_of_tension", tension, message=message("loss_of_tension")),
        Monitor("material_instability", material, message=message("material_instability")),
        Monitor("stretch_limit", stretch, message=message("stretch_limit")),
        Monitor("membranes_touch", touch, message=message("membranes_touch")),
    ]


# the values of the named ends (> 0 inside the branch), shared by the monitors of a trace
# and the quick ramps' check of each state
def _tension_end(t, b, start_s) -> float:
    """Least of s1 - :data:`TENSION_MARGIN` and s2 over either membrane and its start
    point (where s1 = s2) [mu]: < 0 past the loss of tension."""
    s2 = min(t[OUT.min_s2], b[OUT.min_s2], start_s)
    return float(min(min(t[OUT.min_s1], b[OUT.min_s1], start_s) - TENSION_MARGIN, s2))


def _material_end(t, b, start_k) -> float:
    """Least ds1/dl1 of either membrane, less :data:`MATERIAL_MARGIN` [mu]."""
    return float(min(t[OUT.min_ds1_dl1], b[OUT.min_ds1_dl1], start_k)) - MATERIAL_MARGIN


def _stretch_end(top_mat, bot_mat, t, b) -> float:
    """Least stretch margin of either membrane, less :data:`STRETCH_MARGIN` [-]."""
    return min(_margin(top_mat, t[OUT.max_l1], t[OUT.max_l2]),
               _margin(bot_mat, b[OUT.max_l1], b[OUT.max_l2])) - STRETCH_MARGIN


def _margin(material, l1, l2) -> float:
    """``material.stretch_margin`` at one point: inf, without a call, for a law without a
    stretch limit (its array interface costs microseconds a state)."""
    if type(material).stretch_margin is Material.stretch_margin:
        return math.inf
    return float(material.stretch_margin(l1, l2))


def _touch_end(top_apex_height, bottom_depth) -> float:
    """Depth of the top membrane's centre below its ring against the bottom's bulge / A."""
    return float(bottom_depth + min(top_apex_height, 0.0))


def voltage_starts(act):
    """The start points of the free pair in x = (st, p, sb, e2): both apexes."""
    top, bottom = act.pair.top, act.pair.bottom
    return lambda n: _voltage_start_points(top, bottom, n.x)


def _voltage_start_points(top, bottom, x):
    """(membrane, stretch, e2) of both apexes of a free state x = (st, p, sb, e2)."""
    return ((top, float(x[0]), 0.0), (bottom, float(x[2]), max(float(x[3]), 0.0)))


def crossed_branch_end(act, x, top_out, bottom_out) -> str | None:
    """The named end of the voltage branch (:data:`VOLTAGE_ENDS`) that a free state
    x = (st, p, sb, e2) lies beyond, or None when it lies inside every one of them
    (:func:`end_monitors`: tension, the material margin, the stretch margin, the membranes
    apart), as the traced branch would see it there. A state within 1e-9 of an end counts
    as at it (only the traced branch, which located the end, can tell its end state from a
    neighbour)."""
    top_mat, bot_mat = act.pair.top.material, act.pair.bottom.material
    start_s, start_k = _start_values(_voltage_start_points(act.pair.top, act.pair.bottom, x))
    if not _tension_end(top_out, bottom_out, start_s) > 1e-9:
        return "loss_of_tension"
    if not _material_end(top_out, bottom_out, start_k) > 1e-9:
        return "material_instability"
    if not _stretch_end(top_mat, bot_mat, top_out, bottom_out) > 1e-9:
        return "stretch_limit"
    if not _touch_end(-float(top_out[OUT.z_end]),
                      -act.pair.ar * float(bottom_out[OUT.z_end])) > 1e-9:
        return "membranes_touch"
    return None


def inside_branch_ends(act, x, top_out, bottom_out) -> bool:
    """Whether a free state x = (st, p, sb, e2) lies inside every named end of the voltage
    branch (:func:`crossed_branch_end`).

    The quick ramps accept only such states: past an end the equations may still be solved
    (the margins end the branch before the kernel fails), but the branch from rest does
    not go there.
    """
    return crossed_branch_end(act, x, top_out, bottom_out) is None


def voltage_monitors(act, h0: float) -> list[Monitor]:
    """Monitors of a voltage branch in (st, p, sb, e2): the fold of the voltage and its ends."""
    vunit, lunit = act.design.bottom.voltage_unit, act.design.top.length_unit

    def where(node):
        e, d = math.sqrt(max(node.x[3], 0.0)), h0 - float(node.aux[1])
        return (f"at voltage {shown(e * vunit, 'voltage')} ({e:.6g} normalised), apical "
                f"displacement {shown(d * lunit, 'length')} ({d:.6g} A)")

    return [
        Monitor("max_voltage", lambda n: float(n.dx[3]), terminal=False,
                message=lambda n: f"maximum voltage {where(n)}", sharp=True),
        *end_monitors(act, where, voltage_starts(act)),
        Monitor("zero_voltage", lambda n: float(n.x[3]) if n.sigma > 0 else 1.0,
                message=lambda n: f"{VOLTAGE_ENDS['zero_voltage']}, {where(n)}"),
    ]


__all__ = [
    "MATERIAL_MARGIN",
    "TENSION_MARGIN",
    "VOLTAGE_ENDS",
    "crossed_branch_end",
    "end_monitors",
    "inside_branch_ends",
    "voltage_monitors",
    "voltage_starts",
]
