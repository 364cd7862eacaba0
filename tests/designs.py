"""Designs shared by the tests of several folders: the viscous branches of the time
tests and the same designs as TOML text."""

from hcde.materials.branches import ViscousBranch

#: two fast branches: a time course relaxes within ~20 s, so the time tests stay short
FAST_BRANCHES = (ViscousBranch(20e3, 0.1), ViscousBranch(10e3, 1.0))
#: the grid of the time tests' viscoelastic actuator
TIME_STEPS = 60

#: Table 1 with one fast viscous branch
ONE_BRANCH = """\
based_on = "table1"
[[membrane.branches]]
shear_modulus = "20 kPa"
relaxation_time = "0.1 s"
[fluid]
apex_height = "1.78 mm"
"""

#: Table 1 with two fast branches: the time course relaxes within ~20 s (:data:`FAST_BRANCHES`
#: as a file)
TWO_BRANCHES = """\
based_on = "table1"
[[membrane.branches]]
shear_modulus = "20 kPa"
relaxation_time = "0.1 s"
[[membrane.branches]]
shear_modulus = "10 kPa"
relaxation_time = "1 s"
[fluid]
apex_height = "1.78 mm"
"""


def braille_dot(bottom_ring: str, bottom_thickness: str, apex_height: str) -> str:
    """A Braille dot's design file: a 0.72 mm top ring on a wider bottom one, VHB 4910 at
    prestretch 3 (a value may be a ``{placeholder}`` for ``str.format``)."""
    return f"""
name = "dot"
[membrane]
prestretch = 3.0
thickness = "20 um"
material = "vhb4910-wang2012"
[top]
ring_radius = "0.72 mm"
[bottom]
ring_radius = "{bottom_ring}"
thickness = "{bottom_thickness}"
[fluid]
apex_height = "{apex_height}"
"""
