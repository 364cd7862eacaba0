"""Ends past the fold located where their named condition holds (issue 19, item 1).

A voltage branch ends at a named condition (s1 falls to its margin, s2 or the margin of
ds1/dl1 to zero, ...), located on the arclength; the end converges with the grid and its
name does not change with it. The designs are those of the issue and seeded random ones
(all four laws, dissimilar membranes) whose branch ended at "a boundary of the equations"
when the kernel's extremes were taken at its nodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcde import Actuator
from hcde.actuator.branches import trace_voltage_branch
from hcde.actuator.ends import TENSION_MARGIN
from hcde.io.config import loads_design
from hcde.materials.kernels import builtin_derivs
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane
from hcde.membrane.outputs import OUT
from hcde.solvers.arclength import Evaluation, Monitor, trace

SYMMETRIC = """
name = "{name}"
[membrane]
shear_modulus = "50 kPa"
relative_permittivity = 4.7
ring_radius = "5 mm"
thickness = "100 um"
prestretch = {prestretch}
material = "{law}"
{constants}
[fluid]
apex_height = "{apex} mm"
"""


def symmetric(law, prestretch, apex_a, constants=""):
    """A symmetric pair whose rest apex height is ``apex_a`` undeformed radii A."""
    return loads_design(SYMMETRIC.format(name=law, law=law, prestretch=prestretch,
                                         constants=constants,
                                         apex=apex_a * 5.0 / prestretch))


NEO_HOOKEAN = symmetric("neo-hookean", 1.685, 0.42)
GENT = symmetric("gent", 3.697, 0.160, "jm = 25.01")

LAWS = ("neo-hookean", "gent", "mooney-rivlin", "ogden")


def random_design(seed):
    """A seeded random pair of the law LAWS[seed % 4], its membranes dissimilar."""
    rng = np.random.default_rng(seed)
    law = LAWS[seed % 4]
    constants = {"gent": lambda: f"jm = {rng.uniform(12, 120):.4g}",
                 "mooney-rivlin": lambda: f"c2_fraction = {rng.uniform(0.02, 0.3):.4g}",
                 "ogden": lambda: "shares = [0.8, 0.2]\nexponents = [2.0, -2.0]",
                 "neo-hookean": lambda: ""}[law]
    text = f'name = "r{seed}"\n[membrane]\nrelative_permittivity = 4.7\n'
    rings = []
    for side in ("top", "bottom"):
        pre, ring = rng.uniform(1.5, 4.5), rng.uniform(2, 9)
        thick, mu = rng.uniform(40, 150), rng.uniform(20, 80)
        rings.append((pre, ring))
        text += (f'[{side}]\nring_radius = "{ring:.5g} mm"\nprestretch = {pre:.5g}\n'
                 f'thickness = "{thick:.5g} um"\nshear_modulus = "{mu:.4g} kPa"\n'
                 f'material = "{law}"\n{constants()}\n')
    h = rng.uniform(0.1, 1.2) * rings[0][1] / rings[0][0]
    return loads_design(text + f'[fluid]\napex_height = "{h:.5g} mm"\n')


#: seeds whose voltage branch ended at a boundary of the equations (nodes' extremes)
BOUNDARY_SEEDS = (9, 22, 28, 55, 69, 112)


def end_of(design, steps):
    branch = trace_voltage_branch(Actuator(design, steps=steps))
    end = branch.nodes[-1]
    return branch, math.sqrt(max(end.x[3], 0.0)), branch.h0 - float(end.aux[1])


def assert_converged(design, tol=1e-5):
    coarse, e1, d1 = end_of(design, 120)
    fine, e2, d2 = end_of(design, 960)
    for branch in (coarse, fine):
        assert "boundary of the equations" not in branch.end_message, branch.end_message
    assert coarse.end_status == fine.end_status
    assert abs(e1 - e2) <= tol * abs(e2)
    assert abs(d1 - d2) <= tol * max(abs(d2), 1e-3)
    return coarse, fine


def apex_tension(material, stretch, e2):
    """s1 = s2 at an equi-biaxial apex."""
    w1 = builtin_derivs(stretch, stretch, material.parameters())[0]
    return w1 - e2 * stretch**3


def test_the_neo_hookean_pair_ends_where_its_apex_tension_meets_the_margin():
    """Its bottom apex loses tension: the end is where s1 there falls to the margin, and the
    state re-integrated at the located parameters says so."""
    act = Actuator(NEO_HOOKEAN)
    branch = trace_voltage_branch(act)
    assert branch.end_status == "loss_of_tension"
    assert "boundary of the equations" not in branch.end_message
    st, p, sb, e2 = branch.nodes[-1].x
    s1 = apex_tension(act.pair.bottom.material, sb, e2)
    assert s1 == pytest.approx(TENSION_MARGIN, abs=1e-8)
    # re-integrated at the located parameters on a finer grid: an equilibrium of the pair
    # (the clamps), with the tension still positive along the membrane
    fine = Membrane(act.pair.bottom.material, act.pair.bottom.prestretch, 960)
    shot = fine.shot(K.APEX, sb, act.pair.kp * p, e2)
    assert shot.ok
    assert shot.out[OUT.r_end] == pytest.approx(act.pair.bottom.prestretch, rel=1e-6)
    assert shot.out[OUT.min_s1] >= TENSION_MARGIN - 1e-6


def test_the_gent_pair_ends_where_its_hoop_stress_vanishes_at_the_clamp():
    """The voltage rises to the end; the located end state, re-integrated on a finer grid,
    has s2 = 0 at the bottom clamp to the grid's error."""
    act = Actuator(GENT)
    branch = trace_voltage_branch(act)
    assert branch.end_status == "loss_of_tension"
    assert branch.fold.kind == "branch_end"
    st, p, sb, e2 = branch.nodes[-1].x
    fine = Membrane(act.pair.bottom.material, act.pair.bottom.prestretch, 960)
    shot = fine.shot(K.APEX, sb, act.pair.kp * p, e2)
    assert shot.ok
    # (stiff: ds2/dl2 ~ 3e3 mu there, so the grid's 4e-9 in the stretches is 1e-5 in s2)
    assert abs(shot.out[OUT.min_s2]) < 1e-4
    # and the coarse grid's own shot reports it at zero (the located condition)
    coarse = act.pair.bottom.shot(K.APEX, sb, act.pair.kp * p, e2)
    assert abs(coarse.out[OUT.min_s2]) < 1e-9


@pytest.mark.slow
def test_the_issue_designs_converge_with_the_grid():
    assert_converged(NEO_HOOKEAN)
    coarse, fine = assert_converged(GENT, tol=1e-6)
    assert coarse.fold.value == pytest.approx(fine.fold.value, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("seed", BOUNDARY_SEEDS)
def test_random_designs_end_located_and_converged(seed):
    coarse, _ = assert_converged(random_design(seed))
    assert coarse.end_status in ("loss_of_tension", "material_instability", "stretch_limit",
                                 "membranes_touch", "zero_voltage")


#: Gent pairs whose end is where the least s2, inside the bottom membrane, reaches 0: the
#: parabola through three nodes put it 2e-5 to 3e-5 off between 120 and 960 steps (133)
INSIDE_SEEDS = (45, 109, 133)


@pytest.mark.slow
@pytest.mark.parametrize("seed", INSIDE_SEEDS)
def test_ends_where_the_least_hoop_stress_lies_inside_converge(seed):
    coarse, fine = assert_converged(random_design(seed))
    assert coarse.end_status == "loss_of_tension"
    assert coarse.fold.value == pytest.approx(fine.fold.value, rel=1e-6)  # the max voltage


def test_two_ends_that_meet_are_both_named():
    """The engine names every terminal monitor that crosses with the first, in the monitors'
    order (so that the name does not depend on which the grid puts first)."""
    def fun(x, central=False):  # the line x1 = 2 x0
        return Evaluation(0, np.array([x[1] - 2.0 * x[0]]), np.array([[-2.0, 1.0]]),
                          np.zeros(0), np.zeros((0, 2)))

    monitors = [Monitor("b", lambda n: 1.0 - n.x[0], message="b"),
                Monitor("a", lambda n: 2.0 - n.x[1] + 1e-9, message="a")]
    tr = trace(fun, np.zeros(2), np.array([1.0, 2.0]), scales=np.ones(2), monitors=monitors,
               max_step=0.3)
    assert tr.end.names == ("b", "a")
    assert tr.end.node.x[0] == pytest.approx(1.0, abs=1e-8)


def test_steps_that_shrink_in_the_equations_noise_end_at_their_precision():
    """A line whose equation carries round-off of 1e-9 (its low bits) past x0 = 1: Newton
    stalls there above the corrector's tolerance and the steps shrink without end. That is
    the limit of the equations' precision, not a singular point; before it, the same
    equation without noise is traced as it is."""
    def noise(x):
        bits = np.asarray(x, float).view(np.int64)
        return 1e-9 * float(np.sum((bits & 0xFF) / 255.0 - 0.5)) if x[0] > 1.0 else 0.0

    def fun(x, central=False):
        return Evaluation(0, np.array([x[1] - 2.0 * x[0] + noise(x)]), np.array([[-2.0, 1.0]]),
                          np.zeros(0), np.zeros((0, 2)))

    tr = trace(fun, np.zeros(2), np.array([1.0, 2.0]), scales=np.ones(2), max_step=0.3)
    assert tr.end.name == "precision_limit"
    assert "round-off" in tr.end.message
    assert 1.0 < tr.end.node.x[0] < 1.5
    assert all(abs(n.x[1] - 2.0 * n.x[0]) < 1e-10 for n in tr.nodes if n.x[0] <= 1.0)


def test_a_balloon_that_runs_away_ends_at_the_precision_of_its_equations():
    """random_design(38) (Mooney-Rivlin): past its maximum voltage the bottom membrane blows
    up to an apex stretch of ~100 at a nearly fixed voltage, where its stresses are small
    differences of far larger terms (the law's and the field's, both growing as l1 l2^2)
    and the equations' round-off is above the corrector's tolerance. The branch ended at a
    "singular point" before."""
    branch = trace_voltage_branch(Actuator(random_design(38)))
    assert branch.end_status == "precision_limit"
    assert "round-off" in branch.end_message
    assert branch.nodes[-1].x[2] > 50.0  # the bottom's apex stretch
