"""Where the compiled code is cached and what a first run says (hcde.jit), and the compiled
iterations' calls of the kernels by address (hcde.membrane.compiled)."""

import io
from pathlib import Path

import numpy as np
import pytest
from numba import config, njit
from numba.core import event
from numba.core.errors import TypingError

from hcde import jit
from hcde.membrane import compiled as C
from hcde.membrane import kernel as K
from hcde.membrane.model import Membrane


def test_no_writable_cache_directory_falls_back_to_the_temporary_directory(monkeypatch, tmp_path):
    # a read-only install and no writable home: numba would refuse to define cached functions
    monkeypatch.setattr(config, "CACHE_DIR", "")
    monkeypatch.setattr(jit.tempfile, "gettempdir", lambda: str(tmp_path))
    real = jit._writable
    monkeypatch.setattr(jit, "_writable", lambda path: str(path).startswith(str(tmp_path))
                        and real(path))
    chosen = jit.ensure_cache_dir()
    assert chosen is not None and Path(chosen).parent == tmp_path
    assert config.CACHE_DIR == chosen and Path(chosen).is_dir()


def test_a_writable_package_or_a_set_cache_directory_is_left_alone(monkeypatch, tmp_path):
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    assert jit.ensure_cache_dir() is None and config.CACHE_DIR == str(tmp_path)
    monkeypatch.setattr(config, "CACHE_DIR", "")
    monkeypatch.setattr(jit, "_writable", lambda path: True)
    assert jit.ensure_cache_dir() is None and config.CACHE_DIR == ""


def test_the_first_compilation_is_announced_once(monkeypatch):
    monkeypatch.setattr(jit, "_STATE", {"listening": False, "announced": False})
    stream = io.StringIO()
    listener = jit.announce_compiling(stream, "compiling...")
    assert jit.announce_compiling(stream, "compiling...") is None  # one listener, one line

    @njit
    def twice(x):
        return 2 * x

    @njit
    def thrice(x):
        return 3 * x

    try:
        assert twice(2) == 4 and thrice(2) == 6
    finally:
        event.unregister("numba:compile", listener)
    assert stream.getvalue() == "compiling...\n"


def test_kernels_called_by_address_give_the_kernels_own_shots():
    m = Membrane()
    fns = m.compiled_kernels()
    tangent, integrate = C.kernel_addresses(fns)

    @njit
    def by_address(t, i, mp, out_t, jac, out_i):
        prof = np.empty((0, 6))
        want = np.array([0, 1], dtype=np.int64)
        apex = np.int64(0)
        a = C.call_tangent(t, (mp, apex, 4.3, 0.6, 0.05, 0.0, 120, apex, out_t, prof, want, jac))
        b = C.call_integrate(i, (mp, apex, 4.3, 0.6, 0.05, 0.0, 120, apex, out_i, prof))
        return a, b

    out_t, out_i, jac = np.empty(K.N_OUT), np.empty(K.N_OUT), np.zeros((5, 2))
    assert by_address(tangent, integrate, m.kernel_parameters, out_t, jac, out_i) == (0, 0)
    direct = m.shot(K.APEX, 4.3, 0.6, 0.05, 0.0, (0, 1))
    np.testing.assert_array_equal(out_t, direct.out)
    np.testing.assert_array_equal(out_i, direct.out)
    np.testing.assert_array_equal(jac, direct.jac)


def test_a_kernel_called_with_arguments_of_other_types_does_not_compile():
    @njit
    def wrong(t, mp, out):
        prof = np.empty((0, 6), dtype=np.float32)  # not the kernel's float64 profile
        return C.call_integrate(t, (mp, 0, 4.3, 0.6, 0.0, 0.0, 120, 0, out, prof))

    with pytest.raises(TypingError, match="called with"):
        wrong(0, np.zeros(2), np.empty(K.N_OUT))


def test_a_second_process_compiles_alongside_and_is_waited_for(monkeypatch, tmp_path):
    import sys

    monkeypatch.setattr(jit, "_ALONGSIDE", {"listening": False, "process": None, "waited": False})
    marker = tmp_path / "done"
    script = (f"import pathlib, time; time.sleep(0.5); "
              f"pathlib.Path({str(marker)!r}).write_text('written')")
    asked = []

    def command_for(name):
        asked.append(name)
        return [sys.executable, "-c", script]

    def compiled(name, value):
        def fn(x):
            return x + value

        fn.__qualname__ = name
        return njit(fn)

    listener = jit.compile_alongside(("alongside_start", "alongside_wait"), command_for,
                                     wait_after="alongside_wait")
    try:
        assert jit.compile_alongside("alongside_start", command_for) is None  # once
        assert compiled("unrelated", 1)(1) == 2
        assert asked == [] and jit._ALONGSIDE["process"] is None
        assert compiled("alongside_start_one", 2)(1) == 3
        # started, not waited for: its first function is not the one to wait after
        assert asked == ["alongside_start_one"] and not jit._ALONGSIDE["waited"]
        assert compiled("alongside_wait_one", 3)(1) == 4
        # that one's compilation ended only once the other process had
        assert marker.read_text() == "written" and jit._ALONGSIDE["process"].returncode == 0
        assert compiled("alongside_start_two", 4)(1) == 5
        assert compiled("alongside_wait_two", 5)(1) == 6
        assert asked == ["alongside_start_one"]  # once per process
    finally:
        event.unregister("numba:compile", listener)


def test_hcde_functions_compile_without_vectorizers_and_others_as_before():
    jit.compile_without_vectorizers()  # registered already (the kernels' modules call it)
    seen = {}

    class Recorder(event.Listener):
        def on_start(self, ev):
            seen[ev.data["dispatcher"].py_func.__name__] = (config.LOOP_VECTORIZE,
                                                            config.SLP_VECTORIZE)

        def on_end(self, ev):
            pass

    def ours(x):
        return x + 1.0

    def theirs(x):
        return x + 2.0

    ours.__module__ = "hcde.membrane.somewhere"
    before = (config.LOOP_VECTORIZE, config.SLP_VECTORIZE)
    recorder = Recorder()
    event.register("numba:compile", recorder)
    try:
        assert njit(ours)(1.0) == 2.0
        assert njit(theirs)(1.0) == 3.0
    finally:
        event.unregister("numba:compile", recorder)
    assert seen["ours"] == (False, False)
    assert seen["theirs"] == before
    assert (config.LOOP_VECTORIZE, config.SLP_VECTORIZE) == before


_SHOTS = """
import sys
import numpy as np
from hcde import jit
if sys.argv[1] == "vectorized":
    jit._LEAN["listening"] = True  # as numba compiles by default
from hcde.membrane.model import Membrane
from hcde.materials.laws import Gent
m = Membrane()
g = Membrane(material=Gent(jm=30.0))
rows = []
for mem in (m, g):
    for s, p in ((4.3, 0.6), (4.6, 1.1)):
        shot = mem.shot(0, s, p, 0.05, 0.0, (0, 1, 2), exact=True, extremes=True)
        rows.append(np.concatenate([shot.out, shot.jac.ravel()]))
print(np.concatenate(rows).tobytes().hex())
"""


@pytest.mark.slow
def test_the_shots_are_the_same_to_the_bit_without_vectorizers(tmp_path):
    import os
    import subprocess
    import sys

    out = {}
    for kind in ("lean", "vectorized"):
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / kind)}
        out[kind] = subprocess.run([sys.executable, "-c", _SHOTS, kind], env=env, check=True,
                                   capture_output=True, text=True, timeout=1200).stdout
    assert out["lean"] and out["lean"] == out["vectorized"]
