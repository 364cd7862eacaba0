"""Fitting design constants to bench data: recovery, intervals, the paper's values, units
in the API, the report that ``hcde fit`` writes."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from hcde import Actuator, table1_design
from hcde.cli import main
from hcde.design import EPSILON_0
from hcde.errors import ConfigError, FoldPassed, NotConverged, SolverError, UnitError
from hcde.fitting.static import ModelAtData, apply_parameters, design_value, fit
from hcde.io.config import load_design, override
from hcde.io.data import MeasuredData, write_data
from hcde.materials import Gent
from hcde.protocols.bench import blocking_force, experiment, free_stroke

V30 = np.linspace(0.25e3, 2.9e3, 30)  #: [V], below the maximum voltage 3.05 kV of Table 1
STROKE_NOISE = 5e-6  #: [m]
FORCE_NOISE = 0.5e-3  #: [N]
MU_V = table1_design().top.shear_modulus  #: 12.455 kPa: sqrt(mu/eps) = 1.73e7 V/m at 4.7 eps0


@pytest.fixture(scope="module")
def paper():
    """The protocol on Table 1 with the paper's two fitted values (noise-free)."""
    act_v = Actuator(table1_design())
    act_f = Actuator(table1_design(shear_modulus=15e3))
    exp = experiment(act_v, act_f, voltages=V30)
    assert exp.success
    return exp.column("stroke"), exp.column("blocking_force")


def _noisy(values, sigma, seed):
    return values + np.random.default_rng(seed).normal(0.0, sigma, values.size)


# --- the model at the data agrees with the core ----------------------------------------------


@pytest.mark.parametrize(
    "changes",
    [{"field_unit": 1.68e7}, {"apex_height": 1.9e-3, "shear_modulus": 14e3},
     {"prestretch": 3.8}],
)
def test_model_at_data_equals_the_protocol(changes):
    design = apply_parameters(table1_design(), changes)
    act = Actuator(design)
    volts = np.array([2.4e3, 0.5e3, 1.5e3])  # unsorted on purpose
    strokes = free_stroke(act, volts)
    forces = blocking_force(act, strokes)
    model = ModelAtData()
    pred = model.predict(design, MeasuredData(voltage=volts, stroke=strokes, force=forces))
    np.testing.assert_allclose(pred["stroke"][0], strokes, rtol=1e-10, atol=0)
    np.testing.assert_allclose(pred["force"][0], forces, rtol=1e-9, atol=0)
    vf = model.predict(design, MeasuredData(voltage=volts, force=forces))["force_v"][0]
    np.testing.assert_allclose(vf, forces, rtol=1e-9, atol=0)


def test_mu_and_eps_only_rescale_the_normalised_model():
    """Same shape, different mu: one Actuator serves both, and forces scale with mu."""
    model = ModelAtData()
    data = MeasuredData(stroke=np.array([2e-4, 6e-4]), force=np.array([0.0, 0.0]))
    f1 = model.predict(table1_design(shear_modulus=10e3), data)["force"][0]
    f2 = model.predict(table1_design(shear_modulus=20e3), data)["force"][0]
    assert len(model._shapes) == 1
    np.testing.assert_allclose(f2, 2.0 * f1, rtol=1e-14)


def test_points_beyond_the_maximum_voltage_are_flagged_with_a_growing_penalty():
    design = table1_design()
    act = Actuator(design)
    fold = act.max_voltage().state
    volts = np.array([0.5, 0.9, 1.1, 1.3]) * fold.voltage
    pred, flags = ModelAtData().predict(design, MeasuredData(voltage=volts, stroke=np.zeros(4)))[
        "stroke"]
    assert flags == ["", "", "beyond_max_voltage", "beyond_max_voltage"]
    assert pred[1] < fold.apical_displacement < pred[2] < pred[3]
    h0 = design.apex_height
    assert pred[2] == pytest.approx(fold.apical_displacement + 10 * h0 * 0.1, rel=1e-9)


# --- recovery and intervals --------------------------------------------------------------------


@pytest.mark.slow
def test_voltage_stroke_fit_recovers_field_unit_within_its_interval(paper):
    # one fixed noise draw (a 95 % interval misses ~1 draw in 20: see the coverage test)
    data = MeasuredData(voltage=V30, stroke=_noisy(paper[0], STROKE_NOISE, seed=0))
    result = fit(data, table1_design(field_unit=1.6e7), ("field_unit",))
    lo, hi = result.ci95["field_unit"]
    assert lo < 1.73e7 < hi
    assert hi - lo < 0.01 * 1.73e7
    assert result.rms_residual == pytest.approx(STROKE_NOISE, rel=0.3)
    # the permittivity given, shear_modulus is the mu that sets sqrt(mu/eps): the same fit
    by_mu = fit(data, table1_design(field_unit=1.6e7), ("shear_modulus",))
    assert by_mu.design.top.field_unit == pytest.approx(result.values["field_unit"], rel=1e-6)
    lo, hi = by_mu.ci95["shear_modulus"]
    assert lo < MU_V < hi


def test_a_fit_result_shows_its_constants_with_their_intervals_and_units(paper):
    data = MeasuredData(voltage=V30[::3], stroke=_noisy(paper[0][::3], STROKE_NOISE, seed=1))
    result = fit(data, table1_design(), ("shear_modulus",))
    html = result._repr_html_()
    lo, hi = result.ci95["shear_modulus"]
    value = result.values["shear_modulus"]
    assert f"{value / 1e3:.5g} [{lo / 1e3:.4g}, {hi / 1e3:.4g}]" in html and ">kPa<" in html
    rms = result.rms_by_dataset["stroke"]
    assert f">{rms * 1e6:.4g}</td>" in html and ">µm<" in html
    assert html.count("<tr>") == 1 + 3  # the header, the constant, the residual, the counts


@pytest.mark.slow
def test_jacobian_intervals_cover_the_truth_at_about_95_percent(paper):
    """20 noise draws: the 95 % interval misses the truth about once."""
    model = ModelAtData()
    hits = 0
    for seed in range(20):
        data = MeasuredData(voltage=V30, stroke=_noisy(paper[0], STROKE_NOISE, seed))
        r = fit(data, table1_design(), ("field_unit",), model=model)
        lo, hi = r.ci95["field_unit"]
        hits += lo <= 1.73e7 <= hi
    assert hits >= 17  # P(fewer than 17 of 20 | 95 %) = 1.6 %


def test_estimate_and_interval_agree_with_linear_least_squares(paper):
    """At this noise the model is linear in field_unit: beta = J.e / J.J, se = s / |J|."""
    model = ModelAtData()
    probe = MeasuredData(voltage=V30, stroke=paper[0])
    h = 1e-6 * 1.73e7
    plus, minus = (model.predict(table1_design(field_unit=1.73e7 + sign * h), probe)["stroke"][0]
                   for sign in (1, -1))
    J = (plus - minus) / (2 * h)  # [m / (V/m)]
    for seed in range(3):
        e = np.random.default_rng(100 + seed).normal(0.0, STROKE_NOISE, V30.size)
        r = fit(MeasuredData(voltage=V30, stroke=paper[0] + e), table1_design(), ("field_unit",),
                model=model)
        beta = (J @ e) / (J @ J)
        se = math.sqrt(np.sum((e - J * beta) ** 2) / (V30.size - 1) / (J @ J))
        assert r.values["field_unit"] - 1.73e7 == pytest.approx(beta, abs=0.02 * se)
        assert r.stderr["field_unit"] == pytest.approx(se, rel=0.01)
        half = 0.5 * (r.ci95["field_unit"][1] - r.ci95["field_unit"][0])
        assert half == pytest.approx(2.0452296 * r.stderr["field_unit"], rel=1e-6)  # t(29)


def test_stroke_force_fit_recovers_the_shear_modulus(paper):
    data = MeasuredData(stroke=paper[0], force=_noisy(paper[1], FORCE_NOISE, seed=5))
    result = fit(data, table1_design(shear_modulus=10e3), ("shear_modulus",))
    lo, hi = result.ci95["shear_modulus"]
    assert lo < 15e3 < hi
    assert result.rms_by_dataset["force"] == pytest.approx(FORCE_NOISE, rel=0.3)
    assert result.nfev <= 10  # mu only rescales the model: one set of equilibria


def test_interval_shrinks_as_the_data_grow(paper):
    design = table1_design()
    act = Actuator(design)
    widths = []
    for n in (10, 40):
        volts = np.linspace(0.25e3, 2.9e3, n)
        strokes = free_stroke(act, volts)
        data = MeasuredData(voltage=volts, stroke=_noisy(strokes, STROKE_NOISE, seed=n))
        r = fit(data, design, ("field_unit",))
        widths.append(r.ci95["field_unit"][1] - r.ci95["field_unit"][0])
    # ~ sqrt(40 / 10) = 2 (times the ratio of t-quantiles, 2.26 / 2.02, and of the scatter)
    assert 1.5 < widths[0] / widths[1] < 3.0


def test_shape_constants_apex_height(paper):
    data = MeasuredData(voltage=V30, stroke=_noisy(paper[0], STROKE_NOISE, seed=1))
    start = apply_parameters(table1_design(), {"field_unit": 1.65e7, "apex_height": 1.7e-3})
    result = fit(data, start, ("field_unit", "apex_height"))
    for name, true in (("field_unit", 1.73e7), ("apex_height", 1.78e-3)):
        lo, hi = result.ci95[name]
        assert lo < true < hi, name
    assert result.covariance.shape == (2, 2)
    assert result.covariance[0, 1] > 0  # a taller dome and a larger field unit trade off


def test_gent_jm_is_recovered_from_noise_free_data():
    design = table1_design().with_membranes(material=Gent(jm=60.0))
    volts = np.linspace(0.5e3, 5.0e3, 12)
    data = MeasuredData(voltage=volts, stroke=free_stroke(Actuator(design), volts))
    result = fit(data, override(design, "jm", 70.0), ("jm",))
    assert result.values["jm"] == pytest.approx(60.0, rel=1e-8)
    assert result.design.top.material == Gent(jm=result.values["jm"])


# --- the paper's Table 1 values reproduce the curves ----------------------------------------------


def test_fits_on_table1_reproduce_the_papers_curves(paper):
    strokes, forces = paper
    # voltage curve, from a start whose maximum voltage lies below the data (the penalty path)
    start = table1_design(field_unit=1.6e7)
    assert ModelAtData().max_voltage(start) < V30[-1]
    r_v = fit(MeasuredData(voltage=V30, stroke=strokes), start, ("shear_modulus",))
    assert r_v.design.top.field_unit == pytest.approx(1.73e7, rel=1e-8)
    assert r_v.values["shear_modulus"] == pytest.approx(12.5e3, rel=5e-3)  # the paper's 12.5
    assert r_v.rms_residual < 1e-11
    # force curve
    r_f = fit(MeasuredData(stroke=strokes, force=forces), table1_design(), ("shear_modulus",))
    assert r_f.values["shear_modulus"] == pytest.approx(15e3, rel=1e-8)
    # the fitted designs, run through the protocol, give the curves back
    again = experiment(Actuator(r_v.design), Actuator(r_f.design), voltages=V30)
    np.testing.assert_allclose(again.column("stroke"), strokes, rtol=1e-8)
    np.testing.assert_allclose(again.column("blocking_force"), forces, rtol=1e-8)


@pytest.mark.slow
def test_joint_fit_with_one_design(paper):
    strokes, forces = paper
    data = MeasuredData(voltage=V30, stroke=strokes, force=forces)
    # one mu for both curves: a compromise between the paper's 12.5 and 15 kPa
    single = fit(data, table1_design(), ("shear_modulus",))
    assert MU_V < single.values["shear_modulus"] < 15e3
    assert single.rms_by_dataset["stroke"] > 1e-6 and single.rms_by_dataset["force"] > 1e-4
    # mu and eps: the force curve sets mu, the voltage curve sqrt(mu/eps): both curves exact
    both = fit(data, table1_design(), ("shear_modulus", "relative_permittivity"))
    assert both.values["shear_modulus"] == pytest.approx(15e3, rel=1e-6)
    assert both.design.top.field_unit == pytest.approx(1.73e7, rel=1e-6)
    assert both.values["relative_permittivity"] == pytest.approx(4.7 * 15e3 / MU_V, rel=1e-6)
    # (shear_modulus, field_unit) is the same design, parametrised differently
    alt = fit(data, table1_design(), ("shear_modulus", "field_unit"))
    assert alt.values["field_unit"] == pytest.approx(1.73e7, rel=1e-6)
    assert alt.design.top.relative_permittivity == pytest.approx(
        both.values["relative_permittivity"], rel=1e-6)


@pytest.mark.slow
def test_joint_fit_with_noise_weights_each_data_set_by_its_scatter():
    truth = override(table1_design(shear_modulus=15e3), "relative_permittivity", 5.66)
    exp = experiment(Actuator(truth), voltages=V30)
    data = MeasuredData(voltage=V30, stroke=_noisy(exp.column("stroke"), STROKE_NOISE, 21),
                        force=_noisy(exp.column("blocking_force"), FORCE_NOISE, 22))
    start = override(table1_design(shear_modulus=13e3), "relative_permittivity", 5.0)
    result = fit(data, start, ("shear_modulus", "relative_permittivity"))
    for name, true in (("shear_modulus", 15e3), ("relative_permittivity", 5.66)):
        lo, hi = result.ci95[name]
        assert lo < true < hi, name
    assert result.sigma["stroke"] == pytest.approx(STROKE_NOISE, rel=0.3)
    # the force model is evaluated at the measured (noisy) strokes: the force residuals carry
    # the stroke noise times the slope dF/dd as well (errors in variables)
    slope = np.gradient(exp.column("blocking_force"), exp.column("stroke"))
    expected = math.sqrt(FORCE_NOISE**2 + np.mean(slope**2) * STROKE_NOISE**2)
    assert result.sigma["force"] == pytest.approx(expected, rel=0.3)
    assert result.sigma["force"] > 1.2 * FORCE_NOISE
    # modelled at the model's free stroke instead, the forces feel no stroke reading error
    at_v = fit(data, result.design, ("shear_modulus", "relative_permittivity"), force_at="voltage")
    assert set(at_v.sigma) == {"stroke", "force_v"}
    assert at_v.sigma["force_v"] == pytest.approx(FORCE_NOISE, rel=0.3)
    for name, true in (("shear_modulus", 15e3), ("relative_permittivity", 5.66)):
        lo, hi = at_v.ci95[name]
        assert lo < true < hi, name
    assert result.rms_residual == pytest.approx(1.0, rel=0.1)  # weighted by the scatter
    # per data set in SI: each about its own scatter (the force one with the stroke noise)
    summary = result.summary()
    assert summary["rms_by_dataset"]["stroke"] == pytest.approx(STROKE_NOISE, rel=0.3)
    assert summary["rms_by_dataset"]["force"] == pytest.approx(expected, rel=0.3)


def test_bootstrap_is_seeded_and_brackets_the_estimate(paper):
    data = MeasuredData(stroke=paper[0], force=_noisy(paper[1], FORCE_NOISE, seed=5))
    a = fit(data, table1_design(), ("shear_modulus",), bootstrap=12, seed=3)
    b = fit(data, table1_design(), ("shear_modulus",), bootstrap=12, seed=3)
    c = fit(data, table1_design(), ("shear_modulus",), bootstrap=12, seed=4)
    assert a.ci95_bootstrap == b.ci95_bootstrap
    assert a.ci95_bootstrap != c.ci95_bootstrap
    lo, hi = a.ci95_bootstrap["shear_modulus"]
    assert lo < a.values["shear_modulus"] < hi
    assert a.bootstrap_values.shape == (12, 1)
    # the percentile interval is of the size of the Jacobian one
    jlo, jhi = a.ci95["shear_modulus"]
    assert 0.3 < (hi - lo) / (jhi - jlo) < 3.0


def test_residual_table(paper):
    data = MeasuredData(voltage=V30[:5], stroke=_noisy(paper[0][:5], STROKE_NOISE, 2),
                        lines=np.arange(10, 15))
    r = fit(data, table1_design(), ("field_unit",))
    table = r.residuals
    assert list(table["line"]) == [10, 11, 12, 13, 14]
    np.testing.assert_allclose(table["residual"], table["model"] - table["measured"], rtol=1e-12)
    assert r.rms_residual == pytest.approx(math.sqrt(np.mean(table["residual"] ** 2)), rel=1e-12)
    assert set(table["flag"]) == {"ok"}
    assert r.dof == 4


# --- failures ------------------------------------------------------------------------------------


def test_a_fit_ending_beyond_the_maximum_voltage_fails_clearly(paper):
    data = MeasuredData(voltage=V30, stroke=paper[0])
    start = table1_design(field_unit=1.4e7)  # maximum voltage 2.47 kV < 2.9 kV
    result = fit(data, start, ("field_unit",), max_nfev=1, throw=False)
    assert result.status == "beyond_max_voltage"
    assert "above the maximum voltage" in result.message
    assert (result.residuals["flag"] == "beyond_max_voltage").sum() >= 1
    with pytest.raises(FoldPassed, match="maximum voltage") as info:
        fit(data, start, ("field_unit",), max_nfev=1)
    assert info.value.limit == pytest.approx(result.max_voltage)


@pytest.mark.slow
def test_branch_end_is_not_called_a_snap_through():
    # a Gent design whose stable branch ends with the voltage still rising (Fold.kind
    # "branch_end" near 10.9 kV): points above it are beyond the branch, not a snap-through
    design = replace(table1_design(), top=replace(table1_design().top, material=Gent(40.0)),
                     bottom=replace(table1_design().bottom, material=Gent(40.0)))
    model = ModelAtData()
    fold = Actuator(design).max_voltage()
    assert fold.kind == "branch_end"
    assert model.max_voltage_kind(design) == "branch_end"
    assert model.max_voltage(design) == pytest.approx(fold.state.voltage, rel=1e-12)
    volts = np.array([0.3, 0.6, 1.4]) * fold.state.voltage
    data = MeasuredData(voltage=volts, stroke=np.array([2e-4, 5e-4, 1.6e-3]))
    result = fit(data, design, ("jm",), max_nfev=1, throw=False, model=model)
    assert result.status == "beyond_max_voltage"
    assert result.max_voltage_kind == "branch_end"
    assert "snap-through" in result.message and "not a snap-through" in result.message
    assert json.loads(result.to_json())["max_voltage_kind"] == "branch_end"


def test_a_numerically_degenerate_pair_is_not_identifiable(paper, monkeypatch):
    # without the up-front refusal, thickness and shear_modulus on voltage-stroke data (only
    # H sqrt(mu/eps) matters) correlate at |r| ~ 1 - 1e-13: the Jacobian test must catch it
    import hcde.fitting.static as fitting

    monkeypatch.setattr(fitting, "_check_identifiable", lambda kind, names: None)
    data = MeasuredData(voltage=V30[::3], stroke=_noisy(paper[0][::3], STROKE_NOISE, seed=2))
    result = fit(data, table1_design(), ("thickness", "shear_modulus"), throw=False)
    assert result.status == "not_identifiable", result.message
    assert "do not determine the constants independently" in result.message


def test_zero_degrees_of_freedom_is_not_ok(paper):
    data = MeasuredData(voltage=V30[10:11], stroke=paper[0][10:11])
    result = fit(data, table1_design(field_unit=1.7e7), ("field_unit",), throw=False)
    assert result.dof == 0 and result.status == "no_interval"
    assert "0 degrees of freedom" in result.message
    assert result.values["field_unit"] == pytest.approx(1.73e7, rel=1e-6)
    assert all(math.isnan(x) for x in result.ci95["field_unit"])


def test_not_converged_raises(paper):
    data = MeasuredData(voltage=V30, stroke=paper[0])
    with pytest.raises(NotConverged, match="least squares stopped"):
        fit(data, table1_design(field_unit=1.7e7), ("field_unit",), max_nfev=1)


@pytest.mark.parametrize(
    ("columns", "names", "match"),
    [
        ({"voltage", "stroke"}, ("shear_modulus", "relative_permittivity"), "sqrt\\(mu/eps\\)"),
        ({"stroke", "force"}, ("relative_permittivity",), "do not depend on the permittivity"),
        ({"voltage", "stroke", "force"},
         ("shear_modulus", "relative_permittivity", "field_unit"), "at most two"),
        ({"voltage", "stroke"}, ("jm",), "gent only"),
        ({"voltage", "stroke"}, ("thickness_of_glue",), "unknown design key"),
        ({"voltage", "stroke"}, (), "at least one"),
        # exact degeneracies: H sqrt(mu/eps) from voltage-stroke, mu A H from stroke-force
        ({"voltage", "stroke"}, ("thickness", "shear_modulus"), "H sqrt\\(mu/eps\\)"),
        ({"voltage", "stroke"}, ("relative_permittivity", "thickness"), "H sqrt"),
        ({"voltage", "stroke"}, ("thickness", "field_unit"), "H sqrt"),
        ({"stroke", "force"}, ("thickness", "shear_modulus"), "mu A H"),
        ({"stroke", "force"}, ("shear_modulus", "field_unit"), "mu A H"),
        ({"voltage", "stroke"}, ("shear_modulus", "top.shear_modulus"), "overlapping"),
        ({"voltage", "stroke", "force"}, ("prestretch", "bottom.prestretch"), "overlapping"),
    ],
)
def test_unfittable_requests_are_refused(columns, names, match):
    values = {"voltage": V30[:4], "stroke": np.full(4, 1e-4), "force": np.full(4, 1e-2)}
    data = MeasuredData(**{c: values[c] for c in columns})
    with pytest.raises(ConfigError, match=match):
        fit(data, table1_design(), names)


def test_parameters_apply_through_the_design_file_keys():
    d = apply_parameters(table1_design(), {"field_unit": 2e7, "shear_modulus": 20e3})
    assert d.top.shear_modulus == 20e3
    assert d.top.field_unit == pytest.approx(2e7, rel=1e-14)
    assert d.top.relative_permittivity == pytest.approx(20e3 / (4e14 * EPSILON_0), rel=1e-14)
    d = apply_parameters(table1_design(), {"field_unit": 2e7})  # eps kept, mu set
    assert d.top.relative_permittivity == 4.7
    assert design_value(d, "field_unit") == pytest.approx(2e7, rel=1e-14)
    d = apply_parameters(table1_design(), {"bottom.prestretch": 3.5, "apex_height": 2e-3})
    assert (d.top.prestretch, d.bottom.prestretch, d.apex_height) == (4.0, 3.5, 2e-3)
    with pytest.raises(ConfigError, match="differs between the membranes"):
        design_value(d, "prestretch")
    assert design_value(d, "bottom.prestretch") == 3.5


# --- the command line ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def vs_file(tmp_path_factory, paper):
    path = tmp_path_factory.mktemp("data") / "bench.csv"
    data = MeasuredData(voltage=V30[::3], stroke=_noisy(paper[0][::3], STROKE_NOISE, seed=8))
    write_data(path, data, units={"stroke": "um"}, comments=["synthetic, from the model"])
    return path


def test_cli_fit_writes_the_report_and_prints_json(vs_file, tmp_path, capsys):
    out = tmp_path / "report"
    code = main(["fit", str(vs_file), "--fit", "shear_modulus", "--out", str(out), "--json"])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert set(printed) == {"status", "message", "shear_modulus", "shear_modulus_ci95",
                            "rms_residual", "rms_by_dataset", "skipped_rows", "skipped"}
    assert printed["status"] == "ok" and printed["skipped_rows"] == 0
    # a single data set: the RMS residual is in metres, the same in both entries
    assert printed["rms_by_dataset"] == {"stroke": printed["rms_residual"]}
    assert printed["rms_residual"] == pytest.approx(STROKE_NOISE, rel=0.5)
    lo, hi = printed["shear_modulus_ci95"]
    assert lo < printed["shear_modulus"] < hi
    assert lo < MU_V < hi
    assert sorted(p.name for p in out.iterdir()) == ["fit.json", "fit.png", "fitted_design.toml",
                                                     "residuals.csv"]
    design = load_design(out / "fitted_design.toml")
    assert design.top.shear_modulus == printed["shear_modulus"]
    report = json.loads((out / "fit.json").read_text())
    assert report["status"] == "ok"
    assert report["parameters"]["shear_modulus"] == printed["shear_modulus"]
    assert report["parameters"]["shear_modulus_ci95"] == [lo, hi]
    assert report["units"] == {"shear_modulus": "Pa"}
    assert (out / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_fit_steps_zero_is_refused_not_the_default(vs_file, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["fit", str(vs_file), "--fit", "field_unit", "--out", str(out),
                 "--steps", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "steps" in err and "got 0" in err
    assert not out.exists()


def test_cli_fit_refuses_a_degenerate_pair_up_front(tmp_path, capsys):
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "synthetic_voltage_stroke.csv"
    out = tmp_path / "report"
    assert main(["fit", str(example), "--fit", "thickness,shear_modulus", "--out", str(out),
                 "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "H sqrt(mu/eps)" in err
    assert not out.exists()


def test_cli_fit_failure_leaves_no_output(vs_file, tmp_path, capsys):
    out = tmp_path / "report"
    code = main(["fit", str(vs_file), "--fit", "field_unit", "--initial", "field_unit=1.4e7 V/m",
                 "--max-nfev", "1", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hcde: error: fit:")
    assert not out.exists()


def test_cli_fit_failing_figure_leaves_no_output(vs_file, tmp_path, monkeypatch):
    import hcde.plotting.fit

    def broken(*args, **kwargs):
        raise RuntimeError("no figure today")

    monkeypatch.setattr(hcde.plotting.fit, "save_figure", broken)
    out = tmp_path / "report"
    out.mkdir()
    with pytest.raises(RuntimeError, match="no figure today"):
        main(["fit", str(vs_file), "--fit", "field_unit", "--out", str(out)])
    assert list(out.iterdir()) == []


def test_cli_fit_bad_data_is_one_line_naming_line_and_column(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("voltage [kV], stroke [mm]\n1, 0.05\n2, 0,26\n", encoding="utf-8")
    out = tmp_path / "report"
    assert main(["fit", str(path), "--fit", "shear_modulus", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "bad.csv line 3" in err and "3 cells" in err
    path.write_text("voltage [kV], stroke [N]\n1, 0.05\n", encoding="utf-8")
    assert main(["fit", str(path), "--fit", "shear_modulus", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "line 1, column 2 (stroke [N])" in err and "expected a length" in err
    assert not out.exists()


def test_cli_fit_refuses_unknown_names(vs_file, tmp_path, capsys):
    assert main(["fit", str(vs_file), "--fit", "glue", "--out", str(tmp_path / "o")]) == 2
    assert "unknown design key" in capsys.readouterr().err


@pytest.mark.slow
def test_the_synthetic_example_files_fit_back_to_their_constants(tmp_path):
    """examples/make_synthetic_data.py: the data say they are synthetic and fit back."""
    import importlib.util
    from pathlib import Path

    from hcde.io.data import read_data

    script = Path(__file__).resolve().parents[2] / "examples" / "make_synthetic_data.py"
    spec = importlib.util.spec_from_file_location("make_synthetic_data", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    vs, sf, joint = (read_data(p) for p in module.make(tmp_path))
    for data in (vs, sf, joint):
        assert data.comments[0] == "SYNTHETIC DATA - not measurements."
    checks = [
        (vs, ("shear_modulus",), {"shear_modulus": MU_V}),
        (sf, ("shear_modulus",), {"shear_modulus": 15e3}),
        (joint, ("shear_modulus", "field_unit"), {"shear_modulus": 15e3, "field_unit": 1.73e7}),
    ]
    # one noise draw per file and five constants: within 3 standard errors each (99.7 %);
    # the 95 % statement is the coverage test's
    for data, names, truth in checks:
        result = fit(data, table1_design(), names, force_at="voltage")
        for name, value in truth.items():
            z = (result.values[name] - value) / result.stderr[name]
            assert abs(z) < 3.0, (data.source, name, z)


def test_a_fitted_constant_whose_interval_spans_zero_is_not_ok():
    from hcde.fitting.static import fit
    from hcde.io.data import MeasuredData
    from hcde.materials import Gent
    from hcde.protocols.bench import free_stroke

    d = table1_design()
    gent = replace(d, top=replace(d.top, material=Gent(jm=300.0)),
                   bottom=replace(d.bottom, material=Gent(jm=300.0)))
    volts = np.linspace(200.0, 1500.0, 6)
    strokes = free_stroke(Actuator(gent), volts) + np.random.default_rng(1).normal(0, 2e-5, 6)
    data = MeasuredData(voltage=volts, stroke=strokes)
    result = fit(data, gent, ("jm",), throw=False)
    lo, hi = result.ci95["jm"]
    assert lo < 0 < hi
    assert result.status == "not_identifiable"
    assert result.message.startswith("the 95 % interval of jm, [")
    assert "spans zero: the data do not determine it" in result.message
    with pytest.raises(SolverError, match="spans zero"):
        fit(data, gent, ("jm",))


def test_fit_takes_initial_values_and_sigma_with_units(act):
    from hcde.fitting.static import fit
    from hcde.io.data import MeasuredData
    from hcde.protocols.bench import free_stroke

    volts = np.array([500.0, 1000.0, 1500.0, 2000.0])
    data = MeasuredData(voltage=volts, stroke=free_stroke(act, volts) * 1.001)
    given = fit(data, table1_design(), ("shear_modulus",), initial={"shear_modulus": "14 kPa"},
                sigma={"stroke": "1 um"}, throw=False)
    si = fit(data, table1_design(), ("shear_modulus",), initial={"shear_modulus": 14e3},
             sigma={"stroke": 1e-6}, throw=False)
    assert given.initial == si.initial == {"shear_modulus": 14e3}
    assert given.values == si.values and given.sigma == si.sigma == {"stroke": 1e-6}
    with pytest.raises(UnitError, match=r"^initial shear_modulus: expected a pressure, got "
                                        r"'14 mm' \(a length\)$"):
        fit(data, table1_design(), ("shear_modulus",), initial={"shear_modulus": "14 mm"})
