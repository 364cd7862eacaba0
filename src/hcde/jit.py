"""Where hcde's compiled code is cached, and what a first run says while it compiles.

The kernels are compiled by numba on their first call and cached on disk: next to their
source (``__pycache__``) where that is writable, else in numba's user-wide cache directory
(``~/.cache/numba`` on Linux); ``NUMBA_CACHE_DIR`` overrides both. A later run loads them
(a first run of ``hcde reproduce`` compiles for several seconds, a later one loads in a
fraction of a second).

:func:`ensure_cache_dir` runs when this module is imported (hcde imports it first,
before any compiled function is defined): with neither directory writable (a read-only
install and no writable home) numba refuses to define a cached function at all, so hcde
then caches in a directory of its own under the system's temporary directory.
:func:`announce_compiling` prints one line on the first compilation of a process (the
command line calls it). :func:`compile_alongside` has a second process compile, on the
other core, what a first run needs later; :func:`compile_without_vectorizers` compiles
hcde's functions without LLVM's vectorizers (the kernels' modules call it).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

#: what a first run prints, once, when it starts compiling
COMPILING_MESSAGE = "hcde: compiling the numerical kernels (first run only, ~10 s)..."


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def ensure_cache_dir() -> str | None:
    """Make sure numba can cache hcde's functions; returns the directory set, or None.

    Nothing is changed where ``NUMBA_CACHE_DIR`` is set, where the package's
    ``__pycache__`` is writable or where numba's user-wide cache directory is. Otherwise
    (numba would raise on the first cached function) numba's cache directory is set to
    ``hcde-numba-cache-<user>`` in the temporary directory.
    """
    if os.environ.get("NUMBA_CACHE_DIR") or _writable(Path(__file__).parent / "__pycache__"):
        return None  # decided without importing numba (0.3 s that `import hcde` need not pay)
    # lazy: numba is imported here only where the package's own directory is read-only
    from numba import config
    from numba.misc.appdirs import AppDirs  # lazy: as above

    if config.CACHE_DIR:
        return None

    if _writable(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)):
        return None
    user = str(os.getuid()) if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    fallback = Path(tempfile.gettempdir()) / f"hcde-numba-cache-{user}"
    if not _writable(fallback):
        return None  # nowhere to cache: numba says so
    config.CACHE_DIR = str(fallback)
    return config.CACHE_DIR


_STATE = {"listening": False, "announced": False}


def announce_compiling(stream=None, message: str = COMPILING_MESSAGE):
    """Print ``message`` to ``stream`` (stderr) when this process first compiles.

    numba signals a compilation only when it compiles (not when it loads a function
    from its cache), so a run that finds everything cached prints nothing. Returns the
    numba event listener (None if one listens already).
    """
    if _STATE["listening"]:
        return None
    # lazy: the listener is registered only on a terminal (numba is about to be imported)
    from numba.core import event

    class _FirstCompile(event.Listener):
        def on_start(self, ev):
            if not _STATE["announced"]:
                _STATE["announced"] = True
                print(message, file=sys.stderr if stream is None else stream, flush=True)

        def on_end(self, ev):
            pass

    listener = _FirstCompile()
    event.register("numba:compile", listener)
    _STATE["listening"] = True
    return listener


ensure_cache_dir()


_ALONGSIDE: dict = {"listening": False, "process": None, "waited": False}


def compile_alongside(start_on, command_for, *, wait_after=None, timeout: float = 120.0):
    """On a cold cache, compile in a second process while this one compiles.

    When this process first starts compiling a function whose qualified name starts with
    ``start_on`` (a prefix or a tuple of them), ``command_for(qualname)`` gives a command
    (or None) that compiles into the cache, in another process, what this one will need
    later. This one waits for it (at most ``timeout`` seconds) once it has compiled a
    function whose name starts with ``wait_after`` (default: ``start_on``), so that what
    follows loads from the cache rather than being compiled a second time. Once per
    process; a warm cache never starts it (numba signals only compilations). Whatever the
    other process did not write (it failed, it was slow) is compiled here as before:
    nothing depends on it but the time. Returns the listener (None if one is registered
    already).
    """
    if _ALONGSIDE["listening"]:
        return None
    import subprocess  # lazy: only a process that compiles starts another

    from numba.core import event  # lazy: as in announce_compiling

    wait_after = start_on if wait_after is None else wait_after

    def name_of(ev) -> str:
        return getattr(getattr(ev.data.get("dispatcher"), "py_func", None), "__qualname__", "")

    class _Alongside(event.Listener):
        def on_start(self, ev):
            if _ALONGSIDE["process"] is not None or not name_of(ev).startswith(start_on):
                return
            command = command_for(name_of(ev))
            if not command:
                return
            try:
                _ALONGSIDE["process"] = subprocess.Popen(
                    command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL)
            except OSError:
                _ALONGSIDE["process"] = False  # no second process: all is compiled here

        def on_end(self, ev):
            process = _ALONGSIDE["process"]
            if not process or _ALONGSIDE["waited"] or not name_of(ev).startswith(wait_after):
                return
            _ALONGSIDE["waited"] = True  # once: never again in this process
            try:
                process.wait(timeout)
            except subprocess.TimeoutExpired:
                pass  # it goes on writing the cache; what it has not written is compiled here

    listener = _Alongside()
    event.register("numba:compile", listener)
    _ALONGSIDE["listening"] = True
    return listener


_LEAN = {"listening": False}


def compile_without_vectorizers():
    """Compile hcde's own functions without LLVM's loop and SLP vectorizers.

    The kernels' loops run over 2 to 6 columns, stages or extremes: vectorizing them gains
    nothing (measured: the exact shots 0-6 % faster without) and costs about an eighth of a
    first run's compile time. Floating-point results are the same either way (without
    fast-math LLVM vectorizes no reduction). numba's switches are process-wide, so they are
    turned off only while a function of an ``hcde`` module compiles (numba compiles one
    function at a time, under its compiler lock) and restored after: other numba code in
    the same process compiles as it would without hcde. Returns the listener (None if one
    is registered already).
    """
    if _LEAN["listening"]:
        return None
    from numba.core import config, event  # lazy: called by the modules that define kernels

    class _Lean(event.Listener):
        depth = 0
        saved = None

        def on_start(self, ev):
            if self.depth == 0:
                module = getattr(getattr(ev.data.get("dispatcher"), "py_func", None),
                                 "__module__", "") or ""
                if module.split(".")[0] != "hcde":
                    return
                self.saved = (config.LOOP_VECTORIZE, config.SLP_VECTORIZE)
                config.LOOP_VECTORIZE = False
                config.SLP_VECTORIZE = False
            self.depth += 1

        def on_end(self, ev):
            if self.depth == 0:
                return
            self.depth -= 1
            if self.depth == 0:
                config.LOOP_VECTORIZE, config.SLP_VECTORIZE = self.saved

    listener = _Lean()
    event.register("numba:compile", listener)
    _LEAN["listening"] = True
    return listener
