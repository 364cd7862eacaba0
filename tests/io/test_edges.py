"""The input edges of design and data files: decimal commas, values outside a physical
range, empty cells."""

from __future__ import annotations

import pytest

from hcde import table1_design
from hcde.errors import ConfigError, DataError, UnitError
from hcde.io.config import loads_design, override
from hcde.io.data import output_directory, parse_data, write_output

T1 = 'based_on = "table1"\n'


# --- decimal commas and malformed numbers ---------------------------------------------------


def test_a_decimal_comma_in_a_design_file_names_the_key():
    with pytest.raises(UnitError, match=r"^\[membrane\] thickness: cannot read '60,6 um' as a "
                                        r"length: a comma is not allowed"):
        loads_design(T1 + '[membrane]\nthickness = "60,6 um"\n')


def test_a_decimal_comma_in_a_data_cell_says_so():
    with pytest.raises(DataError, match=r"line 2, column 2 \(stroke \[mm\]\): cannot read '0,5' "
                                        r"as a number; write a decimal point"):
        parse_data('voltage [kV], stroke [mm]\n1, "0,5"\n')


# --- absurd and non-finite values ------------------------------------------------------------


@pytest.mark.parametrize(("entry", "start"), [
    ('[membrane]\nshear_modulus = "1e300 Pa"\n',
     "[membrane] shear_modulus: must be in [1 Pa, 1e+09 Pa]"),
    ('[bottom]\nthickness = "-60.6 um"\n',
     "[bottom] thickness: must be in [1e-06 mm, 100 mm], a physically meaningful range; "
     "got -0.0606 mm (-6.06e-05 m) (given as '-60.6 um')"),
    ('[top]\nring_radius = "20 m"\n',
     "[top] ring_radius: must be in [0.001 mm, 10000 mm], a physically meaningful range; "
     "got 20000 mm (20 m)"),
    ("[membrane]\nrelative_permittivity = 0.5\n",
     "[membrane] relative_permittivity: must be in [1, 100000]"),
    ('[membrane]\nfield_unit = "1e30 V/m"\n',
     "[membrane] field_unit: must be in [0.0001 MV/m, 100000 MV/m]"),
    ('[fluid]\nvolume = "1e9 m^3"\n',
     "[fluid] volume: must be in [1e-15 mm^3, 1e+12 mm^3], a physically meaningful range; "
     "got 1e+18 mm^3 (1e+09 m^3)"),
    ('[membrane]\nshear_modulus = "inf Pa"\n', "[membrane] shear_modulus: must be a finite"),
])
def test_design_values_outside_a_physical_range_are_refused(entry, start):
    with pytest.raises(ConfigError) as info:
        loads_design(T1 + entry)
    assert str(info.value).startswith(start), str(info.value)


def test_override_checks_the_same_ranges():
    with pytest.raises(ConfigError, match=r"^bottom.shear_modulus: must be in \[1 Pa, 1e\+09 Pa\]"
                                          r".*got 1e\+300 Pa$"):
        override(table1_design(), "bottom.shear_modulus", 1e300)


def test_rows_with_empty_measured_cells_are_skipped_and_counted():
    data = parse_data("voltage [kV], stroke [mm], force [mN]\n1, 0.05, 2\n2, , \n3, 0.7, \n"
                      "4, 0.9, 8\n")
    assert list(data.lines) == [2, 5]
    assert data.skipped == ((3, "empty stroke, force"), (4, "empty force"))
    assert data.skipped_message() == ("skipped 2 rows: 1 row with an empty stroke, force cell "
                                      "(line 3); 1 row with an empty force cell (line 4)")
    with pytest.raises(DataError, match=r"no data rows to read \(skipped 1 row: 1 row with "
                                        r"status failed \(line 2\)\)"):
        parse_data("voltage [kV], stroke [mm], status\n1, 0.05, failed\n")


def test_an_empty_output_name_is_refused_by_the_writers(tmp_path, monkeypatch):
    # Path("") is the current directory: an empty --out wrote there or nothing, silently
    monkeypatch.chdir(tmp_path)
    for empty in ("", "  "):
        with pytest.raises(DataError, match=r"^--out: must be a file or directory name, got "):
            output_directory(empty)
        with pytest.raises(DataError, match=r"^--out: must be a file or directory name, got "):
            write_output(empty, "x\n")
    assert list(tmp_path.iterdir()) == []
