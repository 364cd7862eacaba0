"""The quick paths to a state (ramps, the compiled Newton) stop at the end of a branch and
agree with the traced fold; an actuator pickles with its branch."""

from dataclasses import replace

import pytest

from hcde import Actuator, FoldPassed, table1_design
from hcde.analysis.paths import voltage_path
from hcde.materials import Gent


def _rising_to_its_end():
    """A stiff Gent bottom: the branch ends (stretch or tension) with the voltage rising."""
    t1 = table1_design()
    return replace(t1, bottom=replace(t1.bottom, material=Gent(1.0), prestretch=1.3))


def test_no_quick_path_goes_past_the_end_of_a_branch_that_rises_to_its_end():
    design = _rising_to_its_end()
    limit = Actuator(design).max_voltage()
    assert limit.kind == "branch_end"
    above = 1.3 * limit.si
    with pytest.raises(FoldPassed):
        Actuator(design).solve(voltage=above)  # a fresh actuator: the ramp first
    path = voltage_path(Actuator(design), points=5, to=above)
    assert path.status == "beyond_max_voltage" and path.parameter == "arclength"
    # the end itself, asked for by its own voltage, is the end state on every path
    sweep = voltage_path(Actuator(design), points=5, to=limit.si)
    assert sweep.status == "ok" and sweep.states[-1].verdict == "end"


@pytest.mark.parametrize("thickness", [60.6e-6, 10e-6], ids=["table1", "thin-top"])
def test_the_maximum_voltage_is_the_fold_state_whichever_path_asks(thickness):
    t1 = table1_design()
    design = replace(t1, top=replace(t1.top, thickness=thickness))
    vmax = Actuator(design).max_voltage().si
    traced = Actuator(design)
    traced.max_voltage()
    for factor in (1.0, 1.0 + 1e-13):
        assert Actuator(design).solve(voltage=vmax * factor).verdict == "fold"  # fresh
        assert traced.solve(voltage=vmax * factor).verdict == "fold"


def test_an_actuator_pickles_with_its_branch_traced_and_traces_it_again():
    import pickle

    act = Actuator()
    vmax = act.max_voltage().si
    copy = pickle.loads(pickle.dumps(act))
    assert copy.rest().pressure == act.rest().pressure
    assert copy.max_voltage().si == pytest.approx(vmax, rel=1e-12)
    assert copy.solve(voltage=2500.0).apical_displacement == pytest.approx(
        act.solve(voltage=2500.0).apical_displacement, rel=1e-12)
