"""Named material sets: a name in a design file is its law and constants, a key beside it
wins, the viscoelastic sets bring their branches."""

from __future__ import annotations

import math

import pytest

# --- named material sets -----------------------------------------------------------------------


BASE = """\
[membrane]
ring_radius = "10 mm"
prestretch = 4.0
thickness = "60.6 um"
material = "{material}"
{extra}
[fluid]
apex_height = "1.78 mm"
"""


def test_a_named_set_in_a_design_file_is_its_law_and_constants():
    from hcde import Gent, NeoHookean, table1_design
    from hcde.io import loads_design

    paper = loads_design(BASE.format(material="vhb4910-wang2012", extra=""))
    assert paper == table1_design() and paper.name == "table1"  # exactly Table 1
    wang = loads_design(BASE.format(material="vhb4910-wang2016", extra=""))
    assert isinstance(wang.top.material, Gent) and wang.top.material.jm == pytest.approx(104.6403)
    assert wang.top.shear_modulus == 15.36e3 and wang.top.relative_permittivity == 4.8
    # a key given next to the name wins; the rest comes from the set
    mine = loads_design(BASE.format(material="sylgard186-akbari2013", extra='shear_modulus = "0.5 MPa"'))
    assert mine.top.shear_modulus == 0.5e6 and mine.top.material.jm == 30.04
    assert mine.top.relative_permittivity == 2.8
    field = loads_design(BASE.format(material="vhb4910-hossain2012", extra='field_unit = "1.7e7 V/m"'))
    assert field.top.field_unit == pytest.approx(1.7e7) and isinstance(field.top.material, NeoHookean)
    # one membrane of another set
    mixed = loads_design(BASE.format(material="vhb4910-wang2012", extra="")
                         + '[bottom]\nmaterial = "vhb4910-wang2016"\n')
    assert isinstance(mixed.top.material, NeoHookean) and isinstance(mixed.bottom.material, Gent)
    assert mixed.bottom.shear_modulus == 15.36e3 and mixed.top.shear_modulus == paper.top.shear_modulus


def test_an_unknown_material_names_the_sets_too():
    from hcde.errors import ConfigError
    from hcde.io import loads_design

    with pytest.raises(ConfigError, match=r"or a named set \(vhb4910-wang2012, .*\); got 'vhb491'"):
        loads_design(BASE.format(material="vhb491",
                                 extra='shear_modulus = "12 kPa"\nrelative_permittivity = 4.7'))


def test_named_sets_solve():
    from hcde import Actuator
    from hcde.io import loads_design

    volts = {}
    for name in ("vhb4910-wang2012", "vhb4910-wang2012-force"):
        fold = Actuator(loads_design(BASE.format(material=name, extra=""))).max_voltage()
        volts[name] = fold.state.voltage
    # same law and permittivity: the maximum voltage scales with sqrt(mu)
    ratio = volts["vhb4910-wang2012-force"] / volts["vhb4910-wang2012"]
    assert ratio == pytest.approx(math.sqrt(15e3 / (1.73e7**2 * 4.7 * 8.8541878128e-12)), rel=1e-6)


def test_viscoelastic_sets_bring_their_branches_where_design_files_take_them():
    from hcde.materials.sets import expand_material_sets

    tables = {"membrane": {"material": "vhb4910-wang2016", "thickness": "60 um"},
              "fluid": {"apex_height": "1 mm"}}
    # a design reader with [[membrane.branches]]: the parameter set's own name, which brings
    # the equilibrium law, the modulus and the branches; the permittivity is added
    assert expand_material_sets(tables, branches=True)["membrane"] == {
        "material": "wang2016", "thickness": "60 um", "shear_modulus": "15360.0 Pa",
        "relative_permittivity": 4.8}
    # an elastic reader: the equilibrium branch's law and constants
    elastic = expand_material_sets(tables)["membrane"]
    assert elastic["material"] == "gent" and elastic["jm"] == pytest.approx(104.6403)
    assert elastic["shear_modulus"] == "15360.0 Pa" and elastic["relative_permittivity"] == 4.8
    assert expand_material_sets(tables)["fluid"] == {"apex_height": "1 mm"}
