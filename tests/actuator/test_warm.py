"""The kernels a first run's second process compiles are the ones a run then calls."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from hcde import Actuator
from hcde.actuator import fastpair, warm
from hcde.membrane import compiled as C
from hcde.membrane import kernel as K


def test_the_commands_name_the_law_of_the_tangent_being_compiled():
    stamp = "0123456789ab"
    assert warm.command_for(f"tangent__gent_rk4__{stamp}") == [
        sys.executable, "-m", "hcde.actuator.warm", "gent_rk4"]
    assert warm.command_for(f"tangent__neo_hookean_rk6__{stamp}") is None  # no compiled Newton
    assert warm.command_for(f"integrate__gent_rk4__{stamp}") is None
    assert warm.command_for("values_array__ogden__4") == [
        sys.executable, "-m", "hcde.actuator.warm", "ogden_rk4"]
    assert warm.law_code("mooney_rivlin_rk4") == 2
    assert warm.main(["no_such_law_rk4"]) == 2


def test_what_is_compiled_ahead_is_the_specialisation_a_solve_calls():
    # ahead of the run, as the second process does: then a solve adds no other
    # specialisation of the same functions (a signature that drifted from the calls would
    # be compiled ahead for nothing)
    warm.compile_after_tangent(0)
    plain = K.kernels(None, np.array([0.0]))["integrate"]
    C.precompile_newton()  # the first process's share, as it compiles it
    functions = {"integrate": plain, "membrane Newton": C._free_membrane_newton,
                 "pair Newton": fastpair._free_pair_newton}
    ahead = {name: list(fn.signatures) for name, fn in functions.items()}
    assert tuple(C.INTEGRATE_ARGS) in [tuple(s) for s in ahead["integrate"]]
    act = Actuator()
    state = act.solve(voltage="2 kV")
    assert state.status == "ok"
    for name, fn in functions.items():
        assert list(fn.signatures) == ahead[name], name


@pytest.mark.slow
def test_the_second_process_compiles_into_an_empty_cache(tmp_path):
    import os
    import subprocess

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-m", "hcde.actuator.warm", "neo_hookean_rk4"],
                          env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    names = {p.name.split("-")[0] for p in tmp_path.rglob("*.nbi")}
    assert any(n.startswith("kernel.integrate__neo_hookean_rk4") for n in names), names
    assert any(n.startswith("fastpair.free_pair_newton") for n in names), names
    # the first process's share
    assert not any("tangent__" in n or "free_membrane_newton" in n for n in names), names
