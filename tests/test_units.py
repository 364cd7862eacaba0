"""Quantities with units at the boundary (hcde.units): text to the nearest SI float,
one-line errors naming the field, display units that read back exactly, and floats,
strings and pint quantities in the Python API."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcde.design import table1_design
from hcde.errors import ConfigError, UnitError
from hcde.units import (
    SI_UNITS,
    as_si,
    as_si_array,
    format_quantity,
    parse_quantity,
    unit_registry,
)

# --- units -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "kind", "si"),
    [
        ("60.6 um", "length", 6.06e-5),
        ("60.6 µm", "length", 6.06e-5),  # micro sign
        ("60.6 μm", "length", 6.06e-5),  # Greek mu
        ("10 mm", "length", 0.01),
        ("1.78mm", "length", 1.78e-3),
        ("563.53 mm^3", "volume", 5.6353e-7),
        ("563.53 mm**3", "volume", 5.6353e-7),
        ("3 mm^2", "area", 3e-6),
        ("12.5 kPa", "pressure", 12500.0),
        ("3 kV", "voltage", 3000.0),
        ("20 mN", "force", 0.02),
        ("1.73e7 V/m", "field", 1.73e7),
        ("17.3 V/um", "field", 1.73e7),
        ("4", "dimensionless", 4.0),
        ("-2.5", "dimensionless", -2.5),
    ],
)
def test_parse_quantity_gives_the_nearest_si_float(text, kind, si):
    # exact equality: the decimal conversion must not add the ulp a float product would
    assert parse_quantity(text, kind, "x") == si


def test_parse_quantity_accepts_numbers_for_pure_numbers_and_pint_quantities():
    assert parse_quantity(4, "dimensionless", "prestretch") == 4.0
    assert parse_quantity(4.7, "dimensionless", "relative_permittivity") == 4.7
    ureg = unit_registry()
    assert parse_quantity(ureg.Quantity(60.6, "um"), "length", "t") == 6.06e-5
    assert parse_quantity(ureg.Quantity(2.0, "kV"), "voltage", "v") == 2000.0
    with pytest.raises(UnitError, match="expected a length"):
        parse_quantity(ureg.Quantity(2.0, "kV"), "length", "t")


def test_parse_quantity_falls_back_to_pint_expressions():
    assert parse_quantity("10 mm + 2 mm", "length", "r") == pytest.approx(0.012, rel=1e-15)


def test_bare_number_for_a_length_names_the_missing_unit():
    for value in ("60.6", 60.6):
        with pytest.raises(UnitError) as info:
            parse_quantity(value, "length", "thickness", example_unit="um")
        assert str(info.value) == ('thickness: "60.6" has no unit; give a length such as "60.6 um"')


def test_wrong_dimension_names_field_expected_and_given_kind():
    with pytest.raises(UnitError) as info:
        parse_quantity("3 kPa", "length", "thickness")
    assert str(info.value) == "thickness: expected a length, got '3 kPa' (a pressure)"
    with pytest.raises(UnitError, match=r"^prestretch: expected a pure number, got '4 mm'"):
        parse_quantity("4 mm", "dimensionless", "prestretch")
    with pytest.raises(UnitError, match=r"\(an electric field\)"):
        parse_quantity("1 V/m", "voltage", "v")


@pytest.mark.parametrize(
    "value", ["nan mm", "inf mm", "-inf mm", float("nan"), math.inf, "nan", "NaN um"]
)
def test_non_finite_values_are_refused(value):
    kind = "dimensionless" if not isinstance(value, str) or value == "nan" else "length"
    with pytest.raises(UnitError, match=r"^h: must be a finite number") as info:
        parse_quantity(value, kind, "h")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("value", ["", "mm", "ten mm", "3 furlongz", None, True, [1.0], {}])
def test_unreadable_values_name_the_field(value):
    with pytest.raises(UnitError, match=r"^\[top\] ring_radius: ") as info:
        parse_quantity(value, "length", "[top] ring_radius")
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ConfigError) and isinstance(info.value, ValueError)


def test_unknown_kind_is_refused():
    with pytest.raises(UnitError, match="unknown kind"):
        parse_quantity("1 m", "speed", "v")


def test_format_quantity_uses_display_units_and_reads_back_exactly():
    assert format_quantity(1.78e-3, "length") == "1.78 mm"
    assert format_quantity(5.6353e-7, "volume") == "563.53 mm^3"
    assert format_quantity(12500.0, "pressure") == "12.5 kPa"
    assert format_quantity(3000.0, "voltage") == "3 kV"
    assert format_quantity(0.02, "force") == "20 mN"
    assert format_quantity(1.73e7, "field") == "1.73e7 V/m"
    assert format_quantity(6.06e-5, "length", "um") == "60.6 um"
    assert format_quantity(4.0, "dimensionless") == "4"
    mu = table1_design().top.shear_modulus
    for value, kind in [(mu, "pressure"), (1 / 3, "length"), (2.0**-40, "volume"), (-7.1, "force")]:
        text = format_quantity(value, kind)
        assert parse_quantity(text, kind, "x") == value
    # a unit that is not a power of ten of SI still keeps >= 10 significant digits
    inch_text = format_quantity(0.1, "length", "inch")
    assert parse_quantity(inch_text, "length", "x") == pytest.approx(0.1, rel=1e-14)
    with pytest.raises(UnitError):
        format_quantity(1.0, "length", "kPa")
    with pytest.raises(UnitError):
        format_quantity(math.nan, "length")


def test_si_units_are_the_si_units_of_each_kind():
    ureg = unit_registry()
    assert SI_UNITS["length"] == "m" and SI_UNITS["dimensionless"] == "1"
    for kind, unit in SI_UNITS.items():
        if kind != "dimensionless":
            factor = ureg.Quantity(1.0, unit).to_base_units().magnitude
            assert factor == 1.0
            assert parse_quantity(f"2.5 {unit}", kind, "x") == 2.5


@pytest.mark.parametrize(("text", "kind", "fixed"), [
    ("0,5 kV", "voltage", "0.5 kV"),
    ("2,5 mN", "force", "2.5 mN"),
    ("60,6 um", "length", "60.6 um"),
    ("-0,5kV", "voltage", "-0.5kV"),
    ("1,000 V", "voltage", '"1.000 V" with a decimal point, or "1000 V" without grouping'),
])
def test_a_comma_in_a_number_is_an_error_not_a_product(text, kind, fixed):
    with pytest.raises(UnitError) as info:
        parse_quantity(text, kind, "--load")
    message = str(info.value)
    assert message.startswith(f"--load: cannot read {text!r} as a {kind}: a comma is not "
                              "allowed in a number (write "), message
    assert fixed in message


def test_as_si_takes_floats_strings_and_quantities():
    ureg = unit_registry()
    assert as_si(2000.0, "voltage", "voltage") == 2000.0
    assert as_si("2 kV", "voltage", "voltage") == 2000.0
    assert as_si(ureg.Quantity(2, "kV"), "voltage", "voltage") == 2000.0
    assert as_si("0.5 mm", "length", "punch_displacement") == 5e-4
    assert as_si(np.float64(3.0), "force", "force") == 3.0
    assert as_si(np.array(3.0), "force", "force") == 3.0
    with pytest.raises(UnitError, match=r"^voltage: expected a voltage, got '2 mm' \(a length\)$"):
        as_si("2 mm", "voltage", "voltage")
    with pytest.raises(UnitError, match=r"^force: expected a force, got True$"):
        as_si(True, "force", "force")
    with pytest.raises(UnitError, match=r"^voltage: must be a finite number"):
        as_si(math.nan, "voltage", "voltage")
    with pytest.raises(UnitError, match=r"^voltage: expected a voltage \(an SI number"):
        as_si([1.0], "voltage", "voltage")


def test_as_si_array_takes_lists_and_quantity_arrays():
    ureg = unit_registry()
    np.testing.assert_array_equal(as_si_array(["1 kV", 2000.0, ureg.Quantity(3, "kV")],
                                              "voltage", "voltages"), [1e3, 2e3, 3e3])
    np.testing.assert_array_equal(as_si_array(ureg.Quantity([1, 2], "kV"), "voltage", "v"),
                                  [1e3, 2e3])
    with pytest.raises(UnitError, match=r"^voltages\[1\]: expected a voltage, got '2 mm'"):
        as_si_array(["1 kV", "2 mm"], "voltage", "voltages")
    with pytest.raises(UnitError, match=r"^voltages: with normalized=True give a plain number"):
        as_si_array("1 kV", "voltage", "voltages", normalized=True)


# --- the common units read without pint ------------------------------------------------------

COMMON_UNITS = ["m", "mm", "um", "µm", "μm", "nm", "cm", "mm^2", "mm^3", "mm**3", "m^3", "m^-3",
                "Pa", "kPa", "MPa", "GPa", "mPa", "V", "kV", "mV", "N", "mN", "uN", "kN",
                "J", "uJ", "mJ", "s", "ms", "us", "Hz", "kHz", "mHz", "V/m", "kV/mm", "V/um",
                "MV/m", "kg/m^3", "g/cm^3", "Pa*s", "Pa s", "mPa*s", "Pa * s", "V/s", "kV/s",
                "ohm", "Ohm", "kOhm", "MOhm", "Mohm", "W", "mW", "A", "mA", "F", "pF", "C",
                "uC", "N/m", "kg", "g", "mg"]


@pytest.mark.parametrize("unit", COMMON_UNITS)
def test_common_units_read_without_pint_as_pint_reads_them(unit):
    from hcde import units

    fast = units._simple_unit(unit)
    assert fast is not None, unit
    ureg = units.unit_registry()
    parsed = ureg.parse_units(unit)
    pint_factor = ureg.Quantity(1.0, parsed).to_base_units().magnitude
    assert float(fast[0]) == pytest.approx(pint_factor, rel=1e-14)
    assert fast[1] == units._dimension_key(parsed.dimensionality)


@pytest.mark.parametrize("unit", ["min", "h", "inch", "degC", "1/s", "mm2", "m/s/s", "psi",
                                  "cd", "kg*m/s^2*m", "V/m/s", "N m s"])
def test_other_units_are_left_to_pint(unit):
    from hcde import units

    assert units._simple_unit(unit) is None


def test_a_common_quantity_is_parsed_without_building_pints_registry():
    import subprocess
    import sys

    code = ("import sys; from hcde.units import parse_quantity; "
            "v = parse_quantity('2 kV', 'voltage', 'voltage'); "
            "t = parse_quantity('60.6 um', 'length', 'thickness'); "
            "print(v, t, 'pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["2000.0", "6.06e-05", "False"]
