"""Panels of the Sec. 6 figures drawn from one small computation: the legends leave the
curves visible, and Fig. 5c gives each curve's pressure at its own shear modulus."""

from __future__ import annotations

import numpy as np
import pytest

from hcde import table1_design
from hcde.plotting import figures

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def data():
    return figures.compute(points=20)


def drawn(panel, data):
    ax = figures.draw(panel, data)
    ax.figure.draw_without_rendering()  # lays out the legend
    return ax


@pytest.mark.parametrize("panel", ["fig5a", "fig5b", "fig5c", *figures.FIELD_PANELS])
def test_no_legend_covers_a_curve(panel, data):
    ax = drawn(panel, data)
    box = ax.get_legend().get_window_extent()
    for line in ax.lines:
        xy = np.column_stack(line.get_data())
        if xy.size == 0:
            continue  # a legend's style entry
        px = ax.transData.transform(xy.astype(float))
        covered = [(x, y) for x, y in px if box.contains(x, y)]
        assert not covered, f"{panel}: the legend covers {len(covered)} points of a curve"


def test_fig5c_reads_the_punch_curve_at_the_force_shear_modulus(data):
    frame = figures.fig5c_frame(data)
    punch = frame[frame["loading"] == "punch"]
    force_unit = table1_design(shear_modulus=figures.FORCE_SHEAR_MODULUS).top.pressure_unit
    np.testing.assert_allclose(punch["pressure [Pa]"],
                               punch["pressure / (mu H / A)"] * force_unit, rtol=1e-12)
    voltage = frame[frame["loading"] == "voltage"]
    np.testing.assert_allclose(voltage["pressure [Pa]"], voltage["pressure / (mu H / A)"]
                               * table1_design().top.pressure_unit, rtol=1e-12)
    # the figure: one SI axis per shear modulus, each saying which
    ax = drawn("fig5c", data)
    labels = [child.get_ylabel() for child in ax.child_axes]
    assert any("15 kPa" in label and "punch" in label for label in labels), labels
    assert any("12.45 kPa" in label and "voltage" in label for label in labels), labels
