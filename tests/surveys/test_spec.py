"""The survey file: grids with units and dotted keys, the design it starts from, one-line
errors naming the key, seeded sampling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hcde import table1_design
from hcde.errors import ConfigError
from hcde.surveys.optimize import problem_from_survey
from hcde.surveys.spec import load_survey, loads_survey, unit_samples

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "survey.toml"


# --- the survey file -------------------------------------------------------------------------


def test_grid_parameters_with_units_and_dotted_keys():
    s = loads_survey("""
    [parameters]
    prestretch = { from = 3.0, to = 5.0, points = 5 }
    apex_height = { from = "1 mm", to = "2 mm", points = 4 }
    bottom.prestretch = { values = [3.5, 4.0] }
    [parameters.top]
    thickness = { from = "50 um", to = "70 um", points = 2 }
    [metrics]
    free_stroke = { voltage = "3 kV" }
    """)
    names = [p.name for p in s.parameters]
    assert names == ["prestretch", "apex_height", "bottom.prestretch", "top.thickness"]
    assert s.parameters[0].values == (3.0, 3.5, 4.0, 4.5, 5.0)
    assert s.parameters[1].values[0] == 1e-3 and s.parameters[1].values[-1] == 2e-3
    assert s.parameters[1].values[1] == pytest.approx(4e-3 / 3, rel=1e-15)
    assert s.parameters[3].values == (50e-6, 70e-6)
    assert s.shape == (5, 4, 2, 2) and s.n_points == 80
    assert s.metrics[0].voltage == 3000.0
    # C order over the parameters as listed; the point's design carries every value
    points = s.points()
    assert points[1] == {"prestretch": 3.0, "apex_height": 1e-3, "bottom.prestretch": 3.5,
                         "top.thickness": 70e-6}
    d = s.design_at(points[-1])
    assert (d.top.prestretch, d.bottom.prestretch) == (5.0, 4.0)
    assert d.top.thickness == 70e-6 and d.bottom.thickness == table1_design().bottom.thickness
    assert d.apex_height == 2e-3


def test_quoted_dotted_key_and_log_spacing():
    s = loads_survey("""
    [parameters]
    "bottom.shear_modulus" = { from = "10 kPa", to = "40 kPa", points = 3, spacing = "log" }
    [metrics]
    rest_pressure = {}
    """)
    p = s.parameters[0]
    assert p.name == "bottom.shear_modulus"
    assert p.values == pytest.approx((10e3, 20e3, 40e3), rel=1e-14)
    assert s.design_at({p.name: 20e3}).bottom.shear_modulus == 20e3
    assert s.design_at({p.name: 20e3}).top.shear_modulus == table1_design().top.shear_modulus


def test_membrane_keys_win_over_unscoped_keys_whatever_the_file_order():
    s = loads_survey("""
    [parameters]
    bottom.prestretch = { values = [3.5] }
    prestretch = { values = [4.5] }
    top.material = { values = ["gent"] }
    material = { values = ["neo-hookean"] }
    [metrics]
    rest_pressure = {}
    """)
    d = s.design_at(s.points()[0])
    assert (d.top.prestretch, d.bottom.prestretch) == (4.5, 3.5)
    assert d.top.material.name == "gent" and d.bottom.material.name == "neo-hookean"


def test_design_path_is_relative_to_the_survey_file(tmp_path):
    (tmp_path / "base.toml").write_text('based_on = "table1"\n[membrane]\nprestretch = 3.0\n'
                                        '[fluid]\napex_height = "1.5 mm"\n')
    (tmp_path / "s.toml").write_text('design = "base.toml"\n[metrics]\nrest_pressure = {}\n')
    s = load_survey(tmp_path / "s.toml")
    assert s.design.top.prestretch == 3.0 and s.design.apex_height == 1.5e-3
    assert s.n_points == 1 and s.points() == [{}]


@pytest.mark.parametrize(("text", "words"), [
    ("[parameters]\nprestrech = { from = 3, to = 4, points = 2 }", ["prestrech", "unknown"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, pionts = 2 }", ["prestretch", "pionts"]),
    ("[parameters]\nbottom.apex_height = { from = '1 mm', to = '2 mm', points = 2 }",
     ["bottom.apex_height", "fluid"]),
    ("[parameters]\napex_height = { from = 1, to = 2, points = 2 }", ["apex_height", "unit"]),
    ("[parameters]\nprestretch = { from = 4, to = 3, points = 2 }", ["prestretch", "above"]),
    ("[parameters]\nprestretch = { from = 3, to = 4 }", ["prestretch", "points"]),
    ("[metrics]\nfree_strok = {}", ["free_strok", "unknown metric kind"]),
    ("[metrics]\nfree_stroke = { voltag = '3 kV' }", ["free_stroke", "voltag"]),
    ("[metrics]\nfree_stroke = {}", ["free_stroke", "voltage"]),
    ("[metrics]\nblocking_force = {}", ["blocking_force", "exactly one"]),
    ("[sampling]\nmethod = 'sobol'", ["method", "sobol"]),
    ("[sampling]\nmethod = 'random'", ["samples"]),
    ("[optimize]\nobjectiv = 'free_stroke'", ["objectiv"]),
    ("[optimize]\nobjective = 'speed'\nmax_voltage = '3 kV'", ["objective", "speed"]),
    ("colour = 'red'", ["colour", "top-level"]),
    # output names that would overwrite a results variable or a parameter coordinate
    ("[metrics]\nstatus = { kind = 'free_stroke', voltage = '1 kV' }", ["status", "reserved"]),
    ("[metrics]\npoint = { kind = 'free_stroke', voltage = '1 kV' }", ["point", "reserved"]),
    # list values where a name is expected: one line, no TypeError
    ("[metrics]\nx = { kind = ['free_stroke'] }", ["x kind", "string"]),
    ("[metrics]\nobjective = { objective = ['work'], voltage = '1 kV' }", ["objective"]),
    ("[optimize]\nobjective = ['work']\nvoltage = '1 kV'", ["[optimize] objective"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 2 }\n"
     "[optimize]\nmethod = ['nelder-mead']\nvoltage = '1 kV'", ["[optimize] method"]),
    ("[sampling]\nmethod = ['grid']", ["[sampling] method"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 2, spacing = ['log'] }",
     ["prestretch", "spacing"]),
    # sizes checked when the file is read
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 2000000 }", ["points", "1000000"]),
    ("[parameters]\nprestretch = { from = 3, to = 4, points = 1000 }\n"
     "apex_height = { from = '1 mm', to = '2 mm', points = 1001 }", ["1001000 points"]),
    ("[sampling]\nmethod = 'random'\nsamples = 1000001", ["samples", "1000000"]),
    ("steps = 100001", ["steps", "100000"]),
    # a Gent constant on the neo-Hookean base design: every point would fail
    ("[parameters]\njm = { values = [40, 100] }", ["jm", "gent"]),
    ("[parameters]\nprestretch = { from = 3, to = 5, points = 2 }\n[metrics]\n"
     "prestretch = { kind = 'free_stroke', voltage = '1 kV' }", ["prestretch", "reserved"]),
])
def test_bad_survey_files_name_the_key(text, words):
    rest = "\n[metrics]\nrest_pressure = {}\n" if "[metrics]" not in text else ""
    with pytest.raises(ConfigError) as err:
        loads_survey(text + rest)
    message = str(err.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_latin_hypercube_fills_every_stratum_once_and_is_seeded():
    s = loads_survey("""
    [parameters]
    prestretch = { from = 3.0, to = 5.0 }
    apex_height = { from = "1 mm", to = "2 mm" }
    material = { values = ["neo-hookean", "gent"] }
    [sampling]
    method = "latin-hypercube"
    samples = 10
    seed = 7
    [metrics]
    rest_pressure = {}
    """)
    assert s.shape == (10,)
    u = unit_samples(s.sampling, 3)
    for j in range(3):  # one point in each tenth of every axis
        assert sorted(np.floor(u[:, j] * 10).astype(int)) == list(range(10))
    points = s.points()
    assert points == s.points()  # deterministic
    lam = np.array([p["prestretch"] for p in points])
    assert np.all((lam >= 3.0) & (lam < 5.0))
    assert sorted(np.floor((lam - 3.0) / 0.2).astype(int)) == list(range(10))
    assert {p["material"] for p in points} == {"neo-hookean", "gent"}
    other = loads_survey(s_text := """
    [parameters]
    prestretch = { from = 3.0, to = 5.0 }
    [sampling]
    method = "random"
    samples = 5
    seed = 1
    [metrics]
    rest_pressure = {}
    """)
    assert other.points() == loads_survey(s_text).points()
    assert other.points() != loads_survey(s_text.replace("seed = 1", "seed = 2")).points()


def test_examples_survey_file_is_valid():
    s = load_survey(EXAMPLE)
    assert s.n_points == 9 and s.design == table1_design()
    assert problem_from_survey(s).fold_margin == 0.05
    assert Path(s.source).name == "survey.toml"
