"""Waveform tables: units in the header, one-line errors naming line and column."""

from __future__ import annotations

import pytest

from hcde.errors import DataError
from hcde.io.waveform import parse_waveform


def test_waveform_csv_units_and_errors():
    t = parse_waveform("# a triangle\ntime [ms], voltage [kV], note\n0, 0, a\n500, 2.5, b\n"
                       "1000, 0, c\n")
    assert t.times == (0.0, 0.5, 1.0) and t.voltages == (0.0, 2500.0, 0.0)
    with pytest.raises(DataError, match="no unit"):
        parse_waveform("time, voltage [V]\n0, 0\n1, 1\n")
    with pytest.raises(DataError, match=r"line 3, column 2 \(voltage \[V\]\)"):
        parse_waveform("time [s], voltage [V]\n0, 0\n1, x\n")
    with pytest.raises(DataError, match="unit mismatch"):
        parse_waveform("time [V], voltage [V]\n0, 0\n1, 1\n")
    with pytest.raises(DataError, match="must not decrease"):
        parse_waveform("time [s], voltage [V]\n0, 0\n2, 1\n1, 1\n")
