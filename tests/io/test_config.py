"""Design files: defaults, errors, round trips, overrides; viscous branches, densities and
the history."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from hcde.design import EPSILON_0, ActuatorDesign, MembraneDesign, table1_design
from hcde.errors import ConfigError, UnitError
from hcde.io import (
    KEY_KINDS,
    design_to_dict,
    dump_design,
    format_quantity,
    load_design,
    loads_design,
    override,
    parse_quantity,
)
from hcde.materials import Gent, MooneyRivlin, NeoHookean, Ogden
from hcde.materials.branches import ViscousBranch

# partial designs below say where the rest comes from
T1 = 'based_on = "table1"\n'


# --- defaults ----------------------------------------------------------------------------


def test_no_file_gives_table1_and_based_on_table1_lists_what_it_takes(tmp_path):
    table1 = table1_design()
    assert load_design(None) == table1
    design = loads_design(T1)
    assert design == table1 and design.name == "table1"
    assert dict(design.inherited) == {
        "ring_radius": "10 mm", "prestretch": "4.0", "thickness": "60.6 µm",
        "material": "neo-hookean", "shear_modulus": format_quantity(table1.top.shear_modulus,
                                                                    "pressure"),
        "relative_permittivity": "4.7", "apex_height": "1.78 mm",
    }
    # the default mu is Table 1's: sqrt(mu / eps) = 1.73e7 V/m at eps_r = 4.7
    mu = table1.top.shear_modulus
    assert mu == pytest.approx(1.73e7**2 * 4.7 * EPSILON_0, rel=1e-15)
    assert mu == pytest.approx(12454.858, rel=1e-6)


@pytest.mark.parametrize(
    ("text", "missing"),
    [
        ("", "missing [membrane] ring_radius, prestretch, thickness, material, shear_modulus "
             "(or field_unit, c1, c2), relative_permittivity; [fluid] apex_height (or volume);"),
        ("[membrane]\n[fluid]\n", "missing [membrane] ring_radius,"),
        (dump_design(table1_design()).replace('shear_modulus = "12.454858391316688 kPa"\n', ""),
         "missing [membrane] shear_modulus (or field_unit, c1, c2);"),
        (dump_design(table1_design()).replace('[fluid]\napex_height = "1.78 mm"\n', ""),
         "missing [fluid] apex_height (or volume);"),
        (dump_design(table1_design()) + '[bottom]\nmaterial = "gent"\n',
         None),
        (dump_design(table1_design()).replace("[membrane]", "[top]"),
         "missing [bottom] ring_radius, prestretch, thickness, material, shear_modulus"),
    ],
)
def test_a_missing_key_is_an_error_that_names_it(text, missing, tmp_path):
    if missing is None:  # complete: the bottom's material comes from the file
        assert loads_design(text).bottom.material == Gent()
        return
    with pytest.raises(ConfigError) as info:
        loads_design(text)
    message = str(info.value)
    assert message.startswith(missing), message
    assert 'based_on = "table1"' in message and "\n" not in message
    path = tmp_path / "partial.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"partial\.toml\)$"):
        load_design(path)


def test_a_modulus_dropped_by_a_change_of_law_is_missing_not_table1():
    # c1 and c2 of [membrane] do not carry over to a neo-Hookean bottom membrane
    text = ('[membrane]\nring_radius = "10 mm"\nprestretch = 4.0\nthickness = "60 um"\n'
            'material = "mooney-rivlin"\nc1 = "5 kPa"\nc2 = "1 kPa"\nrelative_permittivity = 4.7\n'
            '[bottom]\nmaterial = "neo-hookean"\n[fluid]\napex_height = "1 mm"\n')
    with pytest.raises(ConfigError, match=r"^\[bottom\] shear_modulus: missing \(or field_unit\)"):
        loads_design(text)
    fixed = loads_design(text.replace('material = "neo-hookean"\n',
                                      'material = "neo-hookean"\nshear_modulus = "9 kPa"\n'))
    assert fixed.bottom.shear_modulus == 9e3 and fixed.top.shear_modulus == 12e3


def test_based_on_lists_per_membrane_what_it_takes():
    design = loads_design(T1 + '[membrane]\nshear_modulus = "15 kPa"\n[bottom]\nthickness = '
                          '"50 um"\n[fluid]\nvolume = "500 mm^3"\n')
    inherited = dict(design.inherited)
    assert inherited["top.thickness"] == "60.6 µm"
    assert "thickness" not in inherited and "bottom.thickness" not in inherited
    assert "shear_modulus" not in inherited and "apex_height" not in inherited
    assert design.bottom.thickness == 50e-6 and design.top.thickness == 60.6e-6
    with pytest.raises(ConfigError, match=r"^based_on: unknown named design 'tabel1'; known: "
                                          r"table1"):
        loads_design('based_on = "tabel1"\n')


def test_named_designs_are_an_extensible_registry():
    from hcde.design import NAMED_DESIGNS, register_design

    assert "Table 1" in NAMED_DESIGNS["table1"].source
    stiff = table1_design(shear_modulus=15e3)
    register_design("stiff-test", stiff, "the paper's fit to the force curve")
    try:
        design = loads_design('based_on = "stiff-test"\n[fluid]\napex_height = "1.5 mm"\n')
        assert design.top.shear_modulus == 15e3 and design.apex_height == 1.5e-3
        assert dict(design.inherited)["shear_modulus"] == "15 kPa"
    finally:
        del NAMED_DESIGNS["stiff-test"]


def test_table1_written_out_in_full_is_table1():
    text = """
        name = "table1"
        [membrane]
        ring_radius = "10 mm"
        prestretch = 4.0
        thickness = "60.6 um"
        material = "neo-hookean"
        field_unit = "1.73e7 V/m"
        relative_permittivity = 4.7
        [fluid]
        apex_height = "1.78 mm"
    """
    assert loads_design(text) == table1_design()


def test_unnamed_designs_are_named_after_their_file(tmp_path):
    path = tmp_path / "stiff.toml"
    path.write_text(T1 + '[membrane]\nshear_modulus = "15 kPa"\n')
    design = load_design(path)
    assert design.name == "stiff"
    assert design.top.shear_modulus == 15e3
    assert loads_design(T1 + '[membrane]\nshear_modulus = "15 kPa"\n').name == "design"
    assert loads_design(T1 + 'name = "mine"').name == "mine"


def test_permittivity_alone_keeps_table1_modulus():
    design = loads_design(T1 + "[membrane]\nrelative_permittivity = 3.0\n")
    assert design.top.relative_permittivity == 3.0
    assert design.top.shear_modulus == table1_design().top.shear_modulus


def test_field_unit_sets_mu_at_the_given_permittivity():
    design = loads_design(T1 + '[membrane]\nfield_unit = "2e7 V/m"\nrelative_permittivity = 3.0\n')
    assert design.top.shear_modulus == pytest.approx(4e14 * 3.0 * EPSILON_0, rel=1e-15)
    assert design.top.field_unit == pytest.approx(2e7, rel=1e-15)


def test_volume_instead_of_apex_height():
    design = loads_design(T1 + '[fluid]\nvolume = "563.53 mm^3"\n')
    assert design.volume == 5.6353e-7
    assert design.apex_height is None


# --- materials ---------------------------------------------------------------------------


def test_material_constants_are_read():
    gent = loads_design(T1 + '[membrane]\nmaterial = "gent"\njm = 80\n')
    assert gent.top.material == Gent(jm=80.0)
    ogden = loads_design(
        T1 + '[membrane]\nmaterial = "ogden"\nshares = [0.75, 0.25]\nexponents = [2.0, -2]\n'
    )
    assert ogden.top.material == Ogden(shares=(0.75, 0.25), exponents=(2.0, -2.0))
    fraction = loads_design(T1 + '[membrane]\nmaterial = "mooney-rivlin"\nc2_fraction = 0.2\n')
    assert fraction.top.material == MooneyRivlin(c2_fraction=0.2)
    assert fraction.top.shear_modulus == table1_design().top.shear_modulus


def test_mooney_rivlin_from_c1_and_c2():
    design = loads_design(T1 + '[membrane]\nmaterial = "mooney-rivlin"\nc1 = "5 kPa"\nc2 = "1 kPa"\n')
    assert design.top.shear_modulus == 12e3  # 2 (c1 + c2)
    assert design.top.material.c2_fraction == pytest.approx(2 * 1e3 / 12e3, rel=1e-15)
    # a consistent shear_modulus is accepted, an inconsistent one is not
    same = '[membrane]\nmaterial = "mooney-rivlin"\nc1 = "5 kPa"\nc2 = "1 kPa"\n'
    assert loads_design(T1 + same + 'shear_modulus = "12 kPa"\n') == design
    with pytest.raises(ConfigError, match=r"^\[membrane\] c1: 2 \(c1 \+ c2\) = 12000.0 Pa"):
        loads_design(T1 + same + 'shear_modulus = "13 kPa"\n')
    with pytest.raises(ConfigError, match=r"^\[membrane\] c1: give both c1 and c2"):
        loads_design(T1 + '[membrane]\nmaterial = "mooney-rivlin"\nc1 = "5 kPa"\n')
    with pytest.raises(ConfigError, match=r"^\[membrane\] c2_fraction: give either"):
        loads_design(T1 + same + "c2_fraction = 0.1\n")


# --- errors ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "error", "start"),
    [
        ("[membrane]\nthickness = 60.6\n", UnitError, "[membrane] thickness: "),
        ('[top]\nthickness = "60.6"\n', UnitError, "[top] thickness: "),
        ('[membrane]\nthickness = "3 kPa"\n', UnitError, "[membrane] thickness: expected a length"),
        ('[membrane]\nthickness = "nan um"\n', UnitError, "[membrane] thickness: must be a finite"),
        ('[top]\nthickness = "-60.6 um"\n', ConfigError, "[top] thickness: must be"),
        ("[bottom]\nprestretch = 0.5\n", ConfigError, "[bottom] prestretch: must be"),
        ('[membrane]\nprestretch = "4 mm"\n', UnitError, "[membrane] prestretch: expected a pure"),
        ('[membrane]\nthikness = "60 um"\n', ConfigError, "[membrane] thikness: unknown key"),
        ('[fluid]\nheight = "1 mm"\n', ConfigError, "[fluid] height: unknown key"),
        ("[membrnae]\n", ConfigError, "membrnae: unknown top-level key"),
        ('[membrane]\nmaterial = "rubber"\n', ConfigError, "[membrane] material: must be one of"),
        ("[membrane]\nmaterial = 3\n", ConfigError, "[membrane] material: must be a string"),
        (
            '[fluid]\napex_height = "1 mm"\nvolume = "500 mm^3"\n',
            ConfigError,
            "[fluid] volume: give exactly one of apex_height or volume",
        ),
        (
            '[membrane]\nshear_modulus = "12 kPa"\nfield_unit = "1.7e7 V/m"\n',
            ConfigError,
            "[membrane] field_unit: give either shear_modulus or field_unit",
        ),
        ("[membrane]\njm = 10\n", ConfigError, "[membrane] jm: not a constant of material"),
        ('[top]\nmaterial = "gent"\njm = -1\n', ConfigError, "[top] jm: must be"),
        (
            '[membrane]\nmaterial = "ogden"\nshares = [0.5, 0.6]\nexponents = [2, -2]\n',
            ConfigError,
            "[membrane] shares: ",
        ),
        (
            '[membrane]\nmaterial = "ogden"\nshares = [1.0]\nexponents = [0]\n',
            ConfigError,
            "[membrane] exponents: ",
        ),
        (
            '[membrane]\nmaterial = "ogden"\nshares = 1.0\n',
            ConfigError,
            "[membrane] shares: must be an array",
        ),
        (
            '[membrane]\nmaterial = "mooney-rivlin"\nc2_fraction = 2\n',
            ConfigError,
            "[membrane] c2_fraction: ",
        ),
        ('[top]\nring_radius = "0.05 mm"\n', ConfigError, "[membrane] thickness: "),  # from table1
        ('[fluid]\napex_height = "80 mm"\n', ConfigError, "[fluid] apex_height: must be"),
        ('[fluid]\nvolume = "-3 mm^3"\n', ConfigError, "[fluid] volume: must be"),
        (
            '[membrane]\nfield_unit = "-1e7 V/m"\n',
            ConfigError,
            "[membrane] field_unit: must be in [0.0001 MV/m, 100000 MV/m]",
        ),
        ("membrane = 3\n", ConfigError, "[membrane]: must be a table"),
        ("name = 3\n", ConfigError, "name: must be a string"),
        ("[membrane\n", ConfigError, "design text: invalid TOML"),
    ],
)
def test_every_bad_input_is_a_one_line_error_naming_table_and_key(text, error, start):
    with pytest.raises(error) as info:
        loads_design(T1 + text)
    message = str(info.value)
    assert message.startswith(start), message
    assert "\n" not in message
    # the key is never repeated (no double wrapping of messages)
    if start.startswith("[") and "]: " not in start:
        key = start.split(" ")[1].rstrip(":")
        assert message.count(f"{key}:") == 1, message


def test_unknown_key_lists_the_allowed_ones():
    with pytest.raises(ConfigError) as info:
        loads_design(T1 + '[membrane]\nthikness = "60 um"\n')
    assert "thickness" in str(info.value) and "shear_modulus" in str(info.value)


def test_errors_from_a_given_value_quote_what_was_written():
    with pytest.raises(ConfigError, match=r"\(given as '-60.6 um'\)"):
        loads_design(T1 + '[top]\nthickness = "-60.6 um"\n')


def test_file_errors_name_the_path(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(ConfigError, match=r"missing\.toml: cannot read design file"):
        load_design(missing)
    broken = tmp_path / "broken.toml"
    broken.write_text('[membrane]\nthickness = "60 um\n')
    with pytest.raises(ConfigError, match=r"broken\.toml: invalid TOML: ") as info:
        load_design(broken)
    assert "\n" not in str(info.value)
    bad = tmp_path / "bad.toml"
    bad.write_text(T1 + "[top]\nthickness = 60.6\n")
    with pytest.raises(UnitError, match=r"^\[top\] thickness: .*\(in .*bad\.toml\)$"):
        load_design(bad)


# --- [top] / [bottom] --------------------------------------------------------------------


def test_top_and_bottom_tables_override_the_shared_membrane():
    design = loads_design(
        T1
        + """
        [membrane]
        material = "gent"
        jm = 80
        shear_modulus = "15 kPa"
        [top]
        prestretch = 3
        [bottom]
        material = "neo-hookean"
        field_unit = "1.5e7 V/m"
        thickness = "50 um"
        """
    )
    assert not design.identical
    assert design.top == MembraneDesign(
        prestretch=3.0, material=Gent(jm=80.0), shear_modulus=15e3, thickness=60.6e-6
    )
    # the bottom changes law (jm does not carry over) and modulus source (field_unit wins)
    assert design.bottom.material == NeoHookean()
    assert design.bottom.thickness == 5e-5
    assert design.bottom.prestretch == 4.0
    assert design.bottom.shear_modulus == pytest.approx(1.5e7**2 * 4.7 * EPSILON_0, rel=1e-15)


def test_top_table_alone_leaves_bottom_at_table1():
    design = loads_design(T1 + '[top]\nshear_modulus = "20 kPa"\n')
    assert design.top.shear_modulus == 20e3
    assert design.bottom == table1_design().bottom


# --- round trips -------------------------------------------------------------------------


def _designs():
    table1 = table1_design()
    yield table1
    yield table1_design(shear_modulus=15e3)
    yield replace(table1, apex_height=None, volume=5.6353e-7, name='odd "name" \\ é\x7f')
    gent = MembraneDesign(
        ring_radius=0.0123456789,
        prestretch=3.3,
        thickness=1 / 30000,
        material=Gent(jm=97.5),
        shear_modulus=14321.987654321,
        relative_permittivity=4.123456789,
    )
    yield ActuatorDesign(top=gent, bottom=MembraneDesign(), apex_height=2.1e-3, name="gent")
    mr = replace(gent, material=MooneyRivlin(c2_fraction=0.15))
    ogden = replace(gent, material=Ogden(shares=(0.7, 0.3), exponents=(2.5, -1.5)))
    yield ActuatorDesign(top=mr, bottom=ogden, apex_height=None, volume=1 / 3 * 1e-6)
    yield ActuatorDesign(top=ogden, bottom=ogden, apex_height=1e-3)


@pytest.mark.parametrize("design", list(_designs()))
def test_dump_then_load_gives_an_equal_design(design, tmp_path):
    text = dump_design(design)
    assert loads_design(text) == design
    path = tmp_path / "design.toml"
    path.write_text(text, encoding="utf-8")
    assert load_design(path) == design


def test_dump_writes_membrane_table_for_identical_membranes():
    text = dump_design(table1_design())
    assert "[membrane]" in text and "[top]" not in text
    assert 'thickness = "60.6 µm"' in text
    assert 'ring_radius = "10 mm"' in text
    assert 'apex_height = "1.78 mm"' in text
    assert 'material = "neo-hookean"' in text


def test_design_to_dict_has_units_and_material_constants():
    top = MembraneDesign(material=Gent(jm=90.0))
    data = design_to_dict(
        ActuatorDesign(
            top=top, bottom=MembraneDesign(), volume=5.6353e-7, apex_height=None, name="x"
        )
    )
    assert set(data) == {"name", "top", "bottom", "fluid"}
    assert data["top"]["jm"] == 90.0
    assert data["top"]["shear_modulus"] == "12.5 kPa"
    assert data["top"]["material"] == "gent"
    assert "jm" not in data["bottom"]
    assert data["fluid"] == {"volume": "563.53 mm^3"}


# --- override ----------------------------------------------------------------------------


def test_override_both_membranes():
    design = override(table1_design(), "shear_modulus", 15e3)
    assert design.top.shear_modulus == 15e3 and design.bottom.shear_modulus == 15e3
    assert design.identical
    assert override(table1_design(), "prestretch", 3.5).top.prestretch == 3.5
    fu = override(table1_design(), "field_unit", 2e7)
    assert fu.bottom.field_unit == pytest.approx(2e7, rel=1e-15)


def test_override_one_membrane():
    design = override(table1_design(), "bottom.prestretch", 5.0)
    assert design.bottom.prestretch == 5.0
    assert design.top.prestretch == 4.0
    assert not design.identical
    assert override(design, "top.thickness", 5e-5).top.thickness == 5e-5


def test_override_fluid_keys_clear_each_other():
    by_volume = override(table1_design(), "volume", 5e-7)
    assert by_volume.volume == 5e-7 and by_volume.apex_height is None
    back = override(by_volume, "apex_height", 2e-3)
    assert back.apex_height == 2e-3 and back.volume is None


def test_override_material_constants():
    gent = loads_design(T1 + '[membrane]\nmaterial = "gent"\n')
    assert override(gent, "jm", 50.0).top.material == Gent(jm=50.0)
    mr = loads_design(T1 + '[membrane]\nmaterial = "mooney-rivlin"\nc1 = "5 kPa"\nc2 = "1 kPa"\n')
    assert override(mr, "c2_fraction", 0.4).top.material.c2_fraction == 0.4
    changed = override(mr, "c2", 2e3)
    assert changed.top.shear_modulus == pytest.approx(14e3, rel=1e-14)
    assert changed.top.material.c2_fraction == pytest.approx(4e3 / 14e3, rel=1e-14)


@pytest.mark.parametrize(
    ("key", "value", "start"),
    [
        ("sheer_modulus", 1.0, "sheer_modulus: unknown design key; allowed: ring_radius"),
        ("middle.prestretch", 3.0, "middle.prestretch: unknown design key"),
        ("top.volume", 1e-7, "top.volume: volume is a fluid key"),
        ("jm", 50.0, "jm: applies to material gent only"),
        ("bottom.thickness", -1.0, "bottom.thickness: must be"),
        ("apex_height", 1.0, "apex_height: must be"),
        ("prestretch", math.nan, "prestretch: must be a finite number"),
        ("prestretch", "4", "prestretch: expected a number in SI units"),
    ],
)
def test_override_errors_name_the_key(key, value, start):
    with pytest.raises(ConfigError) as info:
        override(table1_design(), key, value)
    assert str(info.value).startswith(start), str(info.value)


def test_key_kinds_cover_the_numeric_design_keys():
    assert KEY_KINDS["thickness"] == "length"
    assert KEY_KINDS["volume"] == "volume"
    assert KEY_KINDS["shear_modulus"] == "pressure"
    assert KEY_KINDS["field_unit"] == "field"
    assert KEY_KINDS["prestretch"] == "dimensionless"
    # every key can be parsed from text and then overridden
    gent = loads_design(T1 + '[membrane]\nmaterial = "gent"\n')
    samples = {
        "length": "2 mm",
        "pressure": "14 kPa",
        "field": "1.6e7 V/m",
        "volume": "600 mm^3",
        "dimensionless": "0.5",
    }
    yeoh = loads_design(T1 + '[membrane]\nmaterial = "yeoh"\nk2 = -0.1\nk3 = 0.04\n')
    assert (yeoh.top.material.k2, yeoh.top.material.k3) == (-0.1, 0.04)
    assert loads_design(dump_design(yeoh)) == yeoh  # a Yeoh design writes and reads back
    for key, kind in KEY_KINDS.items():
        if key in ("c1", "c2", "c2_fraction"):
            continue
        if key in ("k2", "k3"):  # the Yeoh law's constants
            assert getattr(override(yeoh, key, 0.05).top.material, key) == 0.05
            with pytest.raises(ConfigError, match=f"{key}: applies to material yeoh only"):
                override(gent, key, 0.05)
            continue
        value = parse_quantity(samples[kind], kind, key)
        if key == "prestretch":
            value = 3.0
        if key == "thickness":
            value = 5e-5
        if key == "jm":
            value = 40.0
        if key == "relative_permittivity":
            value = 3.0
        result = override(gent, key, value)
        assert isinstance(result, ActuatorDesign)


#: two viscous branches of the design files below
BRANCHES = (ViscousBranch(20e3, 0.1), ViscousBranch(10e3, 1.0))


# --- viscous branches, densities and the history --------------------------------------------


def test_dumped_design_with_branches_densities_and_history_reloads_equal():
    from hcde.io.config import dump_design, loads_design

    d = table1_design().with_membranes(branches=BRANCHES, density=1100.0)
    d = replace(d, fluid_density=0.0, prestretched=3 * 86400.0, filled=3600.0,
                top=replace(d.top, branches=(ViscousBranch(1e3, 120.0),), density=960.0))
    text = dump_design(d)
    assert "[[top.branches]]" in text and "[history]" in text
    e = loads_design(text)
    assert e == d
    assert e.bottom.branches == BRANCHES and e.top.branches == (ViscousBranch(1e3, 120.0),)
    assert (e.fluid_density, e.prestretched, e.filled, e.bottom.density) == (
        0.0, 3 * 86400.0, 3600.0, 1100.0)
    same = table1_design().with_membranes(branches=BRANCHES)
    assert loads_design(dump_design(same)) == same and "[[membrane.branches]]" in dump_design(same)


def test_design_file_branches_densities_history_and_parameter_sets():
    from hcde.io.config import loads_design
    from hcde.materials.viscous_sets import parameter_set

    d = loads_design("""
based_on = "table1"
[membrane]
density = "1.1 g/cm^3"
[[membrane.branches]]
shear_modulus = "56.4 kPa"
relaxation_time = "0.82 s"
[[membrane.branches]]
shear_modulus = "31.5 kPa"
relaxation_time = "10.7 s"
[[top.branches]]
shear_modulus = "1 kPa"
relaxation_time = "2 min"
[fluid]
apex_height = "1.78 mm"
density = "0 kg/m^3"
[history]
prestretched = "3 days"
filled = "1 h"
""")
    assert d.bottom.branches == (ViscousBranch(56.4e3, 0.82), ViscousBranch(31.5e3, 10.7))
    assert d.top.branches == (ViscousBranch(1e3, 120.0),)
    assert d.top.density == pytest.approx(1100.0) and d.fluid_density == 0.0
    assert (d.prestretched, d.filled) == (3 * 86400.0, 3600.0)
    plain = loads_design('based_on = "table1"\n[fluid]\napex_height = "1.78 mm"\n')
    assert plain.top.branches == () and plain.top.density == 960.0
    assert plain.fluid_density == 1000.0 and plain.prestretched is None and plain.filled is None
    assert plain == table1_design()
    wang = parameter_set("wang2016")
    d = loads_design("""
[membrane]
ring_radius = "10 mm"
prestretch = 4.0
thickness = "60.6 um"
material = "wang2016"
relative_permittivity = 4.8
[fluid]
apex_height = "1.78 mm"
""")
    assert d.top.shear_modulus == 15.36e3 and d.top.branches == wang.branches
    assert d.top.material.name == "gent"
    assert d.top.material.jm == pytest.approx(3 * (5.99**2 - 1))


@pytest.mark.parametrize("text, match", [
    ('[[membrane.branches]]\nshear_modulus = "1 kPa"\n', "relaxation_time: missing"),
    ('[[membrane.branches]]\nshear_modulus = "1 kPa"\nrelaxation_time = "1 m"\n', "time"),
    ('[[membrane.branches]]\nshear_modulus = "1 kPa"\nrelaxation_time = "0 s"\n', "> 0"),
    ('[history]\nfilled = "1 kPa"\n', r"\[history\] filled"),
    ('[history]\nfilled = "-1 s"\n', r"\[history\] filled"),
])
def test_design_file_errors_name_the_key(text, match):
    from hcde.errors import ConfigError
    from hcde.io.config import loads_design

    with pytest.raises(ConfigError, match=match):
        loads_design('based_on = "table1"\n[fluid]\napex_height = "1.78 mm"\n' + text)
