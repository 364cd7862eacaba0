"""Designs a reviewer met one step off the paper: rest states found, one verdict, no fold passed."""

from dataclasses import replace

import pytest

from hcde import Actuator, FoldPassed
from hcde.analysis.paths import punch_path
from hcde.io.config import loads_design

R24 = """
name = "r24"
[membrane]
shear_modulus = "35.5 kPa"
relative_permittivity = 4.7
[top]
ring_radius = "8.83577 mm"
prestretch = 2.54778
thickness = "119.828 um"
material = "neo-hookean"
[bottom]
ring_radius = "2.86311 mm"
prestretch = 4.04495
thickness = "90.5885 um"
material = "neo-hookean"
[fluid]
apex_height = "4.33601 mm"
"""

R3 = """
name = "r3"
[membrane]
shear_modulus = "52.32 kPa"
relative_permittivity = 4.7
[top]
ring_radius = "3.61761 mm"
prestretch = 3.10987
thickness = "80.392 um"
material = "mooney-rivlin"
c2_fraction = 0.1743
[bottom]
ring_radius = "7.66159 mm"
prestretch = 4.72646
thickness = "66.9232 um"
material = "mooney-rivlin"
c2_fraction = 0.0703
[fluid]
apex_height = "3.20895 mm"
"""

R27 = """
name = "r27"
[membrane]
shear_modulus = "54.21 kPa"
relative_permittivity = 4.7
[top]
ring_radius = "8.13347 mm"
prestretch = 4.87114
thickness = "39.6403 um"
material = "neo-hookean"
[bottom]
ring_radius = "3.79845 mm"
prestretch = 3.61869
thickness = "45.2913 um"
material = "gent"
jm = 53.0003
[fluid]
apex_height = "5.20268 mm"
"""


def test_a_small_bottom_ring_holds_the_rest_pressure_of_a_large_top():
    """The bottom's guess used to assume it bulges as high as the top: refused at rest."""
    act = Actuator(loads_design(R24))
    rest = act.rest()
    assert rest.verdict == "ok" and rest.residual < 1e-9
    # the top at the design's apex height; the small bottom bulges far less
    assert rest.top_apex_height == pytest.approx(act.design.apex_height, rel=1e-9)
    assert rest.bottom_apex_height < 0.5 * rest.top_apex_height
    assert act.max_voltage().kind == "max_voltage"


@pytest.mark.slow
def test_the_same_actuator_by_volume_rests_where_it_rests_by_apex_height():
    by_height = Actuator(loads_design(R3))
    total = by_height.rest().normalized("top_volume") + by_height.rest().normalized(
        "bottom_volume")
    volume = total * by_height.design.top.volume_unit
    by_volume = Actuator(replace(by_height.design, apex_height=None, volume=volume))
    a, b = by_height.rest(), by_volume.rest()
    assert b.top_apex_height == pytest.approx(a.top_apex_height, rel=1e-8)
    assert b.pressure == pytest.approx(a.pressure, rel=1e-8)


@pytest.mark.slow
def test_no_verdict_flip_where_the_punched_contact_radius_turns():
    """The punched top's characteristic turns in B near 2.7 mm: no fold of the load there."""
    act = Actuator(loads_design(R27))
    verdicts = [act.solve(punch_displacement=d).verdict for d in (2.60e-3, 2.68e-3, 2.73e-3)]
    assert verdicts == ["ok", "ok", "ok"]


def test_a_force_sweep_stops_at_the_maximum_force():
    from hcde import ActuatorDesign, MembraneDesign

    top = MembraneDesign(ring_radius=10e-3, prestretch=3.473537208074922, thickness=60.6e-6,
                         shear_modulus=12.5e3)
    bottom = MembraneDesign(ring_radius=10.820340378287689e-3, prestretch=3.896597281664496,
                            thickness=115.88948494185652e-6, shear_modulus=12.5e3)
    act = Actuator(ActuatorDesign(top=top, bottom=bottom, apex_height=11.9595e-3))
    with pytest.raises(FoldPassed, match="maximum force"):
        punch_path(act, to_force=40.0, points=11, normalized=True)
    path = punch_path(act, to_force=28.9, points=6, normalized=True)
    assert all(s.normalized("apical_displacement") < 2.45 for s in path.states)
