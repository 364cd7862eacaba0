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
    mine = loads_design(BASE.format(material="vhb4910-wang2016", extra='shear_modulus = "14 kPa"'))
    assert mine.top.shear_modulus == 14e3 and mine.top.material.jm == pytest.approx(104.6403)
    assert mine.top.relative_permittivity == 4.8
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


def test_the_short_names_of_the_viscoelastic_sets_work_in_a_design_file():
    """The README's material = "hossain2012": the set vhb4910-hossain2012, its branches too."""
    from hcde.io import loads_design
    from hcde.materials.viscous_sets import PARAMETER_SETS

    for short, full in (("hossain2012", "vhb4910-hossain2012"), ("wang2016", "vhb4910-wang2016")):
        by_short = loads_design(BASE.format(material=short, extra=""))
        by_full = loads_design(BASE.format(material=full, extra=""))
        assert by_short.top == by_full.top and by_short.bottom == by_full.bottom
        assert by_short.top.branches == PARAMETER_SETS[short].branches
    assert loads_design(BASE.format(material="hossain2012", extra="")).top.relative_permittivity == 4.7
    assert loads_design(BASE.format(material="wang2016", extra="")).top.relative_permittivity == 4.8
    # a permittivity beside the short name wins
    mine = loads_design(BASE.format(material="hossain2012", extra="relative_permittivity = 4.5"))
    assert mine.top.relative_permittivity == 4.5 and mine.top.shear_modulus == 13.7e3


@pytest.mark.parametrize("name,why", [("vhb4905", "no published VHB 4905 constants"),
                                      ("sylgard186-akbari2013", "read only in a public code")])
def test_a_dropped_set_is_refused_in_one_line_saying_why(name, why):
    from hcde.errors import ConfigError
    from hcde.io import loads_design
    from hcde.materials.sets import MATERIAL_SETS

    assert name not in MATERIAL_SETS
    with pytest.raises(ConfigError, match=f"material set '{name}' was dropped: .*{why}") as err:
        loads_design(BASE.format(material=name, extra=""))
    assert "\n" not in str(err.value)


# --- Wacker Elastosil Film 2030 (Hoffstadt et al. 2018, in Solano et al.) -----------------------

#: Solano, Zhang, Cattafesta: the 25.4 mm square membrane of 100 um film (their Table 2) in a
#: 6.86 mm recess, and its calculated resonances (their Table 4, rounded to 1 Hz) at the
#: prestretches of their Table 3. The paper gives no air density: the standard atmosphere's
#: 1.225 kg/m^3 (1.2 kg/m^3 would raise both by about 1 Hz)
SIDE, H0, RHO, RHO_AIR = 25.4e-3, 100e-6, 1000.0, 1.225
CALCULATED_RESONANCE = {1.15: 417.0, 1.38: 580.0}


def _lumped_resonance(sigma, lam):
    """Solano et al.'s resonance, Eq. 29: compliance Eq. 16, masses Eqs. 18 and 25 [Hz]."""
    h = H0 / lam**2
    compliance = 0.0351 * SIDE**4 / (sigma * h)
    mass = 1.3785 * RHO * h / SIDE**2 + 1.486 * SIDE * RHO_AIR / (2 * SIDE**2)
    return 1.0 / (2 * math.pi * math.sqrt(compliance * mass))


def test_the_elastosil_set_reproduces_its_papers_resonances():
    """The set's Yeoh law, through hcde's stresses, gives the paper's calculated resonances."""
    from hcde.materials.sets import material_set

    named = material_set("elastosil2030-hoffstadt2018")
    law = named.material()
    c10, c20, c30 = 180.7e3, -16.7e3, 6.6e3  # the paper's Table 1 [Pa]
    for lam, f_paper in CALCULATED_RESONANCE.items():
        w1 = float(law.derivatives(lam, lam)[0])
        sigma = named.shear_modulus * lam * w1  # equal-biaxial true stress [Pa]
        # their Eq. 2: the Yeoh stress, 2 (l^2 - l^-4) sum i C_i0 (I1 - 3)^(i - 1)
        x = 2 * lam**2 + lam**-4 - 3
        assert sigma == pytest.approx(2 * (lam**2 - lam**-4) * (c10 + 2 * c20 * x + 3 * c30 * x * x),
                                      rel=1e-12)
        assert _lumped_resonance(sigma, lam) == pytest.approx(f_paper, abs=0.5)
    # the small-strain modulus of the fit, and the permittivity of Hodgins and Seelecke
    assert named.shear_modulus == 2 * c10
    for lam in (1.0, 1.15, 1.38):
        assert named.permittivity_at(lam) == pytest.approx(2.76 - 0.28 * lam, rel=1e-14)


def test_a_design_file_gets_the_elastosil_permittivity_at_its_prestretch():
    from hcde import Yeoh
    from hcde.io import loads_design

    text = BASE.format(material="elastosil2030-hoffstadt2018", extra="").replace(
        "prestretch = 4.0", "prestretch = 1.3")
    design = loads_design(text)
    assert isinstance(design.top.material, Yeoh)
    assert design.top.material.k2 == pytest.approx(-16.7 / 180.7, rel=1e-14)
    assert design.top.material.k3 == pytest.approx(6.6 / 180.7, rel=1e-14)
    assert design.top.shear_modulus == pytest.approx(361.4e3, rel=1e-14)
    assert design.top.relative_permittivity == pytest.approx(2.76 - 0.28 * 1.3, rel=1e-14)
    # a [top] table with a prestretch of its own gets the permittivity at that prestretch
    own = loads_design(text + "[top]\nprestretch = 1.1\n")
    assert own.top.relative_permittivity == pytest.approx(2.76 - 0.28 * 1.1, rel=1e-14)
    assert own.bottom.relative_permittivity == pytest.approx(2.76 - 0.28 * 1.3, rel=1e-14)
    # a permittivity given in the file wins
    given = loads_design(text.replace("[fluid]", "relative_permittivity = 2.8\n[fluid]"))
    assert given.top.relative_permittivity == 2.8
