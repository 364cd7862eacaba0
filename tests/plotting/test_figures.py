"""``reproduce``: the paper's Sec. 6 panels, written and checked against the physics.

The module fixture runs :func:`hcde.plotting.figures.reproduce` once (it is the example
of the command, run as a test); each test then reads the files it wrote.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest

from hcde import Actuator, table1_design
from hcde.plotting.figures import FORCE_SHEAR_MODULUS, PANELS, VOLTAGE_FRACTIONS, reproduce

V_N = "voltage / (H sqrt(mu/eps))"
D_N = "apical_displacement / A"
RTOL = 1e-9


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    path = tmp_path_factory.mktemp("figures")
    summary = reproduce(path, progress=False)
    return path, summary


@pytest.fixture(scope="module")
def act():
    """An actuator of its own, to check the files against."""
    return Actuator(table1_design())


def csv(out, name):
    return pd.read_csv(out[0] / f"{name}.csv")


def test_every_file_is_written(out):
    path, summary = out
    for name in PANELS:
        png = (path / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000, name
        assert (path / f"{name}.csv").stat().st_size > 0, name
    assert sorted(summary["files"]) == sorted(p.name for p in path.iterdir())
    on_disk = json.loads((path / "summary.json").read_text())
    assert on_disk["max_voltage"] == summary["max_voltage"]
    assert "maximum voltage" in (path / "summary.txt").read_text()


@pytest.mark.parametrize("name", PANELS)
def test_csv_has_si_and_normalised_twins(out, name):
    df = csv(out, name)
    A = table1_design().top.length_unit
    si = [c for c in df.columns if re.search(r" \[[^\]]+\]$", c)]
    norm = [c for c in df.columns if " / " in c]
    assert si and norm, name
    # every length given both ways differs by the unit of length A exactly
    pairs = [(f"{k} [m]", f"{k} / A") for k in ("R", "r", "z", "apical_displacement",
                                                 "contact_radius", "punch_height")]
    checked = 0
    for c_si, c_n in pairs:
        if c_si in df and c_n in df:
            np.testing.assert_allclose(df[c_si], df[c_n] * A, rtol=RTOL, atol=1e-15)
            checked += 1
    assert checked, name


def test_fig5a_voltage_peaks_at_the_fold(out, act):
    df = csv(out, "fig5a")
    v, d = df[V_N].to_numpy(), df[D_N].to_numpy()
    fold = act.max_voltage()
    assert v[0] == 0.0 and d[0] == 0.0
    k = int(np.argmax(v))
    assert np.all(np.diff(v[: k + 1]) > 0)
    assert v[k + 1] < v[k] and v[k + 2] < v[k + 1]  # the path goes on, down, past the maximum
    assert v[k] == pytest.approx(fold.state.normalized("voltage"), rel=RTOL)
    assert d[k] == pytest.approx(fold.state.normalized("apical_displacement"), rel=RTOL)
    assert df["branch"][k] == "fold"
    assert set(df["branch"][:k]) == {"stable"} and df["branch"][k + 1] == "unstable"
    # any later maximum (near the end of the branch) is lower than the fold
    later = np.nonzero((v[k + 1:-1] > v[k:-2]) & (v[k + 1:-1] > v[k + 2:]))[0]
    assert np.all(v[k + 1 + later] < v[k])
    # the SI voltage is the normalised one times H sqrt(mu/eps)
    np.testing.assert_allclose(df["voltage [V]"], v * act.design.bottom.voltage_unit, rtol=RTOL)


def test_fig5b_force_is_pi_b2_p_up_to_the_maximum_stroke(out, act):
    df = csv(out, "fig5b")
    F, b, p = df["force [N]"], df["contact_radius [m]"], df["pressure [Pa]"]
    np.testing.assert_allclose(F, math.pi * b**2 * p, rtol=RTOL, atol=0.0)
    assert np.all(np.diff(F) > 0) and F.iloc[0] == 0.0
    assert np.all(df["shear_modulus [Pa]"] == FORCE_SHEAR_MODULUS)
    force_design = table1_design(shear_modulus=FORCE_SHEAR_MODULUS).top
    np.testing.assert_allclose(F, df["force / (mu A H)"] * force_design.force_unit, rtol=RTOL)
    stroke = act.max_voltage().state.apical_displacement
    assert df["apical_displacement [m]"].iloc[-1] == pytest.approx(stroke, rel=RTOL)


def test_fig5c_pressure_falls_under_voltage_and_rises_under_the_punch(out, act):
    df = csv(out, "fig5c")
    under_voltage = df[df["loading"] == "voltage"]
    pv = under_voltage["pressure / (mu H / A)"].to_numpy()
    pp = df.loc[df["loading"] == "punch", "pressure / (mu H / A)"].to_numpy()
    # as the voltage ramps up to its maximum (the stable part, as in the paper) the pressure falls
    k = int(np.argmax(under_voltage[V_N].to_numpy())) if V_N in under_voltage else len(pv) - 1
    assert np.all(np.diff(pv[: k + 1]) < 0)
    assert np.all(np.diff(pp) > 0)
    rest = act.rest().normalized("pressure")
    assert pv[0] == pytest.approx(rest, rel=RTOL) and pp[0] == pytest.approx(rest, rel=RTOL)


def _by_voltage(df):
    return [(f, g.sort_values("R / A")) for f, g in df.groupby("voltage_fraction")]


def test_fig6_stretches_are_largest_at_the_apex(out):
    for name, key in (("fig6c", "l1 [-]"), ("fig6d", "l2 [-]")):
        groups = _by_voltage(csv(out, name))
        assert [f for f, _ in groups] == list(VOLTAGE_FRACTIONS)
        for f, g in groups:
            lam = g[key].to_numpy()
            assert g["R / A"].iloc[0] == 0.0
            assert lam[0] == lam.max(), (name, f)
            assert lam[0] > lam[-1], (name, f)
    # the latitudinal stretch at the clamp is the prestretch
    for _, g in _by_voltage(csv(out, "fig6d")):
        assert g["l2 [-]"].iloc[-1] == pytest.approx(4.0, rel=1e-9)


def test_fig6b_true_field_at_the_apex_grows_with_the_voltage(out):
    field = csv(out, "fig6b")
    l1, l2 = csv(out, "fig6c"), csv(out, "fig6d")
    apex = field[field["R / A"] == 0.0].sort_values("voltage_fraction")
    e_apex = apex["true_field / sqrt(mu/eps)"].to_numpy()
    assert e_apex[0] == 0.0 and np.all(np.diff(e_apex) > 0)
    # true field = nominal field x l1 x l2, here at the apex
    stretch = (l1[l1["R / A"] == 0.0].sort_values("voltage_fraction")["l1 [-]"].to_numpy()
               * l2[l2["R / A"] == 0.0].sort_values("voltage_fraction")["l2 [-]"].to_numpy())
    np.testing.assert_allclose(e_apex, apex[V_N].to_numpy() * stretch, rtol=RTOL)


def test_fig6a_and_7a_shapes_sit_on_both_sides_of_the_ring(out):
    for name, key in (("fig6a", "voltage_fraction"), ("fig7a", "reference_contact_radius / A")):
        df = csv(out, name)
        for _, g in df.groupby(key):
            top, bot = g[g["membrane"] == "top"], g[g["membrane"] == "bottom"]
            assert (top["z / A"] >= -1e-12).all() and (bot["z / A"] <= 1e-12).all()
            for m in (top, bot):  # both clamped on the ring r = a = lambda_p A
                assert m["r / A"].iloc[-1] == pytest.approx(4.0, rel=1e-9)
                assert m["z / A"].iloc[-1] == pytest.approx(0.0, abs=1e-12)
            if name == "fig7a":  # the top membrane touches the punch face, nothing is above it
                assert top["z / A"].max() == pytest.approx(top["punch_height / A"].iloc[0],
                                                           rel=RTOL)


def test_fig7b_contact_area_grows_from_zero(out):
    df = csv(out, "fig7b")
    ratio = df["contact_area / ring_area"].to_numpy()
    assert ratio[0] == 0.0 and np.all(np.diff(ratio) > 0)
    a = table1_design().top.ring_radius
    np.testing.assert_allclose(ratio, (df["contact_radius [m]"] / a) ** 2, rtol=RTOL)
    np.testing.assert_allclose(df["contact_area [m^2]"], ratio * math.pi * a * a, rtol=RTOL)


def test_summary_json_has_hcdes_one_style(out, json_style_problems):
    path, summary = out
    on_disk = json.loads((path / "summary.json").read_text())
    assert json_style_problems(on_disk) == []
    assert on_disk["design"]["ring_radius"] == 10e-3 and on_disk["design"]["thickness"] == 60.6e-6
    assert on_disk["max_voltage"] / on_disk["max_voltage_normalized"] == pytest.approx(
        table1_design().bottom.voltage_unit, rel=1e-12)


def test_summary_numbers(out, act):
    s = out[1]
    rest = act.rest()
    assert s["rest_pressure"] == pytest.approx(rest.pressure, rel=RTOL)
    assert s["rest_pressure_normalized"] == pytest.approx(rest.normalized("pressure"), rel=RTOL)
    assert s["rest_apex_height_normalized"] == pytest.approx(0.712, rel=1e-9)
    assert s["rest_apex_height"] == pytest.approx(1.78e-3, rel=1e-9)
    # the fluid of h0/A = 0.712 is within 1 % of Table 1's 563.53 mm^3
    assert abs(s["fluid_volume"] / 563.53e-9 - 1.0) < 0.01
    assert abs(s["fold_stability_sum"]) < 1e-6
    stroke = [row["stroke_normalized"] for row in s["free_stroke"]]
    assert stroke[0] == 0.0 and np.all(np.diff(stroke) > 0)


def test_plot_path_draws_the_unstable_part_dashed(act):
    from hcde import plotting
    from hcde.analysis.paths import voltage_path

    path = voltage_path(act, points=10)
    k = next(i for i, s in enumerate(path.states) if s.status == "fold")
    stable = np.arange(len(path.states)) <= k
    ax = plotting.plot_path(path, stable=stable, annotate=False)
    styles = [line.get_linestyle() for line in ax.lines if len(line.get_xdata()) > 1]
    assert styles == ["-", "--"]
    # the solid part ends at the fold, where the dashed part starts
    solid, dashed = (line.get_xdata() for line in ax.lines[:2])
    assert len(solid) == int(stable.sum()) and dashed[0] == solid[-1]
