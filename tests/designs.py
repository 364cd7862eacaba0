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
