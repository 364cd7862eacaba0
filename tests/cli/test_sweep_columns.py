"""A sweep's rows from the shots that solved them: the same columns as from the profiles,
the same CSV as before (names, units, text), the same verdicts as a solve."""

import io

import numpy as np
import pandas as pd
import pytest

from hcde import Actuator
from hcde.analysis import failure
from hcde.analysis.paths import punch_path, voltage_path
from hcde.cli import main
from hcde.design import table1_design
from hcde.io.output import csv_text
from hcde.materials import Gent
from hcde.results import CSV_FLOAT_FORMAT, QUANTITIES, state_table, unit_scales

#: the CSV header of ``hcde sweep`` (users' scripts read these names and units)
HEADER = [
    "voltage [V]", "voltage / (H sqrt(mu/eps))", "pressure [Pa]", "pressure / (mu H / A)",
    "apical_displacement [m]", "apical_displacement / A", "top_apex_height [m]",
    "top_apex_height / A", "bottom_apex_height [m]", "bottom_apex_height / A", "force [N]",
    "force / (mu A H)", "contact_radius [m]", "contact_radius / A",
    "reference_contact_radius [m]", "reference_contact_radius / A", "max_true_field [V/m]",
    "max_true_field / sqrt(mu/eps)", "top_volume [m^3]", "top_volume / A^3",
    "bottom_volume [m^3]", "bottom_volume / A^3", "stable", "stability", "status", "verdict",
    "overhang", "residual", "min_s1", "min_s2", "min_ds1_dl1", "max_stretch",
]


@pytest.fixture(scope="module")
def act():
    return Actuator()


@pytest.fixture(scope="module")
def paths(act):
    return {"ramp": voltage_path(act, points=12, to=3000.0),
            "whole branch": voltage_path(act, points=10),
            "punch": punch_path(act, to_force=0.02, points=5)}


def start_nodes(profile):
    """How many nodes the profile has before the shot's grid: the apex (R = 0), or the
    contact disc inside the punch's rim."""
    return int(np.searchsorted(profile.R, profile.contact_radius)) if profile.contact_radius \
        else 1


def test_the_columns_from_the_shot_are_the_profiles_extremes(act, paths):
    # the kernel's extremes are the fields at the nodes of the shot's grid; a profile has
    # the same nodes and its start before them (the apex, or the disc inside the punch's
    # rim, whose fields are the rim's). On the grid's nodes the two agree to round-off;
    # with the start they differ by at most the field's change from the start to the
    # first node (R = 1/n^2 from the apex: small, but not always below 1e-6 near the end
    # of a branch, where the apex nears loss of tension; the failure screen adds the apex)
    for name, path in paths.items():
        for state in path.states:
            top, bottom = act.raw_profiles(state)
            both = {"top": top, "bottom": bottom}
            columns = {
                "min_s1": (min, lambda p: p.s1, both),
                "min_s2": (min, lambda p: p.s2, both),
                "min_ds1_dl1": (min, lambda p: p.ds1_dl1, both),
                "max_stretch": (max, lambda p: np.maximum(p.l1, p.l2), both),
                "max_true_field": (max, lambda p: p.true_field, {"bottom": bottom}),
            }
            for key, (pick, field, profiles) in columns.items():
                got = (state.normalized(key) if key == "max_true_field"
                       else state.margins[key])
                k = {m: start_nodes(p) for m, p in profiles.items()}
                on_grid = pick(pick(field(p)[k[m]:]) for m, p in profiles.items())
                whole = pick(pick(field(p)) for p in profiles.values())
                step = max(abs(field(p)[k[m]] - field(p)[0]) for m, p in profiles.items())
                assert got == pytest.approx(on_grid, rel=1e-12, abs=1e-12), (name, key)
                assert abs(got - whole) <= step + 1e-12, (name, key)


def test_the_kernels_margins_are_the_profiles_and_every_failed_state_is_screened():
    # a breakdown field, a stretch limit and a law with a locking stretch: every mode
    design = table1_design().with_membranes(material=Gent(jm=120.0))
    gent = Actuator(design)
    path = voltage_path(gent, points=14)
    settings = {"breakdown_field": 6e7, "stretch_limit": 6.0}
    est = failure.kernel_margins(gent, path.states, **settings)
    flags = failure.may_fail(gent, path.states, **settings)
    assert not flags["locking"].all()  # Gent's locking is screened too, not profiled
    for i, state in enumerate(path.states):
        full = failure.margins(gent, state, **settings)
        for kind in ("loss_of_tension", "material_instability", "rupture", "breakdown",
                     "locking"):
            # the kernel's extreme inside the grid is the vertex of the parabola through its
            # node and the two beside it (continuous in the grid, issue 19.1): never above
            # the profile's least node value, below it by the grid's local curvature only
            # (up to ~1e-4 of the margin's scale where a branch ends near the apex and the
            # nodes straddle the extreme). So the screen is conservative: it sends a state to
            # the profiles no later than they would flag it
            with_profiles = getattr(full, kind).margin
            if not np.isfinite(est[kind][i]):  # out of tension: to the profiles
                assert flags[kind][i], (i, kind)
                continue
            assert est[kind][i] <= with_profiles + 1e-12, kind
            assert est[kind][i] == pytest.approx(with_profiles, rel=1e-6, abs=2e-4), kind
        for m in full.failed:
            assert flags[m.kind][i], (i, m.kind)


@pytest.mark.parametrize("jm", [40.0, 120.0])
def test_gent_locking_from_the_extremes_is_a_bound_equal_where_one_node_holds_them(jm):
    # I = l1^2 + l2^2 + (l1 l2)^-2 at the largest l1, l2 and areal stretch bounds every
    # node's I; where the largest stretches sit at one node (the inflated apex: Jm = 120)
    # it is that node's, where they part (Jm = 40, near the branch's end) a little above
    gent = Actuator(table1_design().with_membranes(material=Gent(jm=jm)))
    for path in (voltage_path(gent, points=14), punch_path(gent, to_force=0.02, points=6),
                 punch_path(gent, to_force=0.02, points=6, voltage=2000.0)):
        est = failure.kernel_margins(gent, path.states)["locking"]
        for i, state in enumerate(path.states):
            if not np.isfinite(est[i]):
                continue
            full = failure.margins(gent, state).locking.margin
            assert est[i] <= full + 1e-12
            assert est[i] == pytest.approx(full, abs=1e-12 if jm == 120.0 else 5e-4)


def test_a_breakdown_field_that_is_a_function_is_screened_from_the_areal_stretch(act, paths):
    states = paths["ramp"].states
    # a function whose margin falls as the areal stretch rises: exact, as a constant field
    for field in (lambda a: 1e8 + 0 * a, lambda a: 6e7 * (a / 16.0) ** 0.3):
        est = failure.kernel_margins(act, states, breakdown_field=field)["breakdown"]
        flags = failure.may_fail(act, states, breakdown_field=field)
        for i, state in enumerate(states):
            full = failure.margins(act, state, breakdown_field=field).breakdown
            assert est[i] == pytest.approx(full.margin, rel=1e-12, abs=1e-12)
            assert flags["breakdown"][i] == (not full.margin > failure.SCREEN_MARGIN)
    power = failure.kernel_margins(act, states,
                                   breakdown_field=failure.BreakdownField(1e8, 0.5))
    for i, state in enumerate(states):
        full = failure.margins(act, state, breakdown_field=failure.BreakdownField(1e8, 0.5))
        assert power["breakdown"][i] == pytest.approx(full.breakdown.margin, rel=1e-12,
                                                      abs=1e-12)
    # a power above 1 is least where the areal stretch is least, which the extremes do not
    # give: its margin at l1 l2 = 1 bounds it (a membrane in tension has l1 l2 > 1), and
    # only the states where that bound nears zero go to the profiles
    steep = failure.BreakdownField(3e6, 1.5)
    bound = failure.kernel_margins(act, states, breakdown_field=steep)["breakdown"]
    flags = failure.may_fail(act, states, breakdown_field=steep)
    assert not flags["breakdown"].all() and flags["breakdown"].any()
    for i, state in enumerate(states):
        full = failure.margins(act, state, breakdown_field=steep).breakdown
        assert bound[i] <= full.margin + 1e-12
        if full.failed:
            assert flags["breakdown"][i]


def test_a_gent_sweep_takes_profiles_only_where_a_margin_nears_failing(monkeypatch):
    gent = Actuator(table1_design().with_membranes(material=Gent(jm=120.0)))
    path = voltage_path(gent, points=20, to=3000.0)
    profiled = []
    real = failure.margins

    def counting(act, state, **kw):
        profiled.append(state)
        return real(act, state, **kw)

    monkeypatch.setattr(failure, "margins", counting)
    field = failure.BreakdownField(function=lambda a: 5e7 * (a / 16.0) ** 0.3)
    got = failure.path_failure(gent, path, breakdown_field=field)
    # only the states from the one before the first failed breakdown margin on
    monkeypatch.setattr(failure, "margins", real)
    series = [real(gent, s, breakdown_field=field).breakdown.margin for s in path.states]
    first = next(i for i, m in enumerate(series) if m <= 0)
    assert got.kind == "breakdown" and first - 1 <= got.position <= first
    assert 0 < len(profiled) <= len(path.states) - first + 1
    assert failure.path_failure(gent, voltage_path(gent, points=20, to=2000.0)) is None


@pytest.fixture(scope="module")
def gent_paths():
    gent = Actuator(table1_design().with_membranes(material=Gent(jm=40.0)))
    return gent, {"gent whole branch": voltage_path(gent, points=14),
                  "gent punch": punch_path(gent, to_force=0.02, points=5, voltage=2000.0)}


SETTINGS = ({"breakdown_field": 1.2e8}, {"breakdown_field": 6e7, "stretch_limit": 6.0}, {},
            {"breakdown_field": lambda a: 6e7 * (a / 16.0) ** 0.3},
            {"breakdown_field": failure.BreakdownField(4e6, 1.5)})


def test_the_first_failure_of_a_sweep_is_that_of_every_states_profiles(act, paths,
                                                                       gent_paths):
    # the reference: the margins of every state from its profiles, the first failure
    gent, more = gent_paths
    for name, path in [*paths.items(), *more.items()]:
        actuator = gent if name.startswith("gent") else act
        for settings in SETTINGS:
            got = failure.path_failure(actuator, path, **settings)
            series = [failure.margins(actuator, s, **settings) for s in path.states]
            first = None
            for kind in failure.KINDS:
                fails = [i for i, m in enumerate(series)
                         if getattr(m, kind) is not None and getattr(m, kind).failed]
                if fails and (first is None or fails[0] < first[0]):
                    first = (fails[0], kind)
            if first is None:
                assert got is None or got.margin is None, (name, settings)
            else:
                assert got is not None and got.kind == first[1], (name, settings)
                assert first[0] - 1 <= got.position <= first[0], (name, settings)


def test_the_table_is_the_states_own_numbers(paths):
    for path in paths.values():
        table = state_table(path.states)
        for i, state in enumerate(path.states):
            d = state.to_dict()
            for key, column in table.items():
                assert column[i] == d[key] or (np.isnan(column[i]) and np.isnan(d[key])), key


def test_the_csv_is_pandas_to_the_byte_with_the_same_names_and_units(paths):
    for path in paths.values():
        text = csv_text(path.columns(), float_format=CSV_FLOAT_FORMAT)
        assert text == path.to_frame().to_csv(index=False, float_format=CSV_FLOAT_FORMAT)
        frame = pd.read_csv(io.StringIO(text))
        assert list(frame.columns) == HEADER
        scales = unit_scales(path.states[0].design)
        for key, si, n in QUANTITIES:
            label = f"{key} / ({n})" if " " in n else f"{key} / {n}"
            assert np.allclose(frame[f"{key} [{si}]"], frame[label] * scales[key],
                               rtol=1e-14, atol=0.0)


def test_the_command_writes_the_same_header(tmp_path):
    out = tmp_path / "sweep.csv"
    assert main(["sweep", "voltage", "--to", "2 kV", "--points", "3", "--out", str(out)]) == 0
    assert out.read_text().splitlines()[0].split(",") == HEADER


@pytest.mark.parametrize("to", ["3 kV", "3.04 kV"])
def test_every_rows_verdict_is_that_of_a_solve_at_its_voltage(tmp_path, to):
    out = tmp_path / "sweep.csv"
    assert main(["sweep", "voltage", "--to", to, "--points", "9", "--out", str(out)]) == 0
    frame = pd.read_csv(out)
    act = Actuator()
    for _, row in frame.iterrows():
        state = act.solve(voltage=float(row["voltage [V]"]))
        assert row["verdict"] == state.verdict
        assert row["apical_displacement [m]"] == pytest.approx(state.apical_displacement,
                                                               rel=1e-7, abs=1e-12)


def test_the_kernels_margins_hold_to_the_end_of_the_branch_and_under_the_punch(act, paths):
    # near the end of the whole branch the apex nears loss of tension, and its fields
    # differ from the first node's by ~1e-4: the screen counts the apex itself
    settings = {"breakdown_field": 1e8, "stretch_limit": 5.0}
    for name, path in paths.items():
        est = failure.kernel_margins(act, path.states, **settings)
        for i, state in enumerate(path.states):
            full = failure.margins(act, state, **settings)
            for kind in ("loss_of_tension", "material_instability", "rupture", "breakdown"):
                assert est[kind][i] == pytest.approx(getattr(full, kind).margin, rel=1e-12,
                                                     abs=1e-12), (name, i, kind)
