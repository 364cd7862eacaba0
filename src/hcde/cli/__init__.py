"""The ``hcde`` command line.

Each subcommand lives in its own module of this package with a
``register(subparsers)`` function; :data:`COMMANDS` lists them with their help, and only
the module of the command run is imported. Errors of the
input (:class:`~hcde.errors.ConfigError`, any :class:`ValueError`), diagnosed
failures (:class:`~hcde.errors.HCDEError`) and outputs that cannot be written
(:class:`OSError`: no permission, a full disk) print one line and exit with
status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from hcde import __version__
from hcde.actuator import warm
from hcde.cli.common import (
    allow_quick_exit,
    flush_notes,
    plain_text,
    quick_exit_allowed,
    use_progress,
)
from hcde.errors import HCDEError
from hcde.io.output import NOTICES
from hcde.jit import announce_compiling, compile_alongside

#: the subcommands, in the order of ``hcde --help``: module name -> one-line help. The
#: command is the module's name with dashes (snap_map: ``hcde snap-map``)
COMMANDS = {
    "reproduce": "the paper's Sec. 6 figures (PNG + CSV) and a summary",
    "solve": "one equilibrium state (voltage and/or punch)",
    "sweep": "a voltage or punch sweep to CSV",
    "bistability": "critical fluid volume and bifurcation diagram",
    "envelope": "failure map over fluid volume and voltage",
    "cycle": "hysteresis loop of a voltage cycle 0 -> V -> 0",
    "experiment": "the bench protocol of Fig. 2: free stroke and blocking force",
    "fit": "fit design constants (shear_modulus, ...) to measured data",
    "survey": "map metrics of designs over a grid or a sample of parameters",
    "optimize": "best design of a survey's box for an objective under constraints",
    "cell": "a Braille cell of the design's dot against a specification (fit, travel, force)",
    "creep": "creep under a step voltage held from t = 0 (viscoelastic membranes)",
    "relax": "force relaxation under a held punch, or stroke creep under a held force",
    "drive": "drive by a voltage waveform: ramp (snap voltage), sine (hysteresis), or a "
             "table from CSV",
    "snap_map": "delayed snap-through time t* of a held step voltage, over voltage",
    "frequency_response": "small-signal stroke per volt over frequency (Bode)",
    "materials": 'list the named material sets (material = "NAME" in a design file)',
    "explore": "explore a design in the browser (a local web page on 127.0.0.1)",
}


class _Parser(argparse.ArgumentParser):
    def format_help(self):  # the commands' docstrings as plain text: no reST markup
        return plain_text(super().format_help())

    def error(self, message):  # argparse's own usage errors: one line, exit 2
        # "argument --points: must be ..." reads as the API's "points: must be ..."
        self.exit(2, f"hcde: error: {message.removeprefix('argument ')}\n")


def _command_of(argv: list[str]) -> str | None:
    """The module of the subcommand named in ``argv`` (its first word), or None."""
    for word in argv:
        if not word.startswith("-"):
            name = word.replace("-", "_")
            return name if name in COMMANDS else None
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser of ``hcde``: every subcommand listed, and the one ``argv`` names (all of
    them, without ``argv``) with its options.

    Only the named command's module is imported: each imports what its work needs, and
    ``hcde solve`` need not wait for the finite elements of ``frequency-response``.
    """
    parser = _Parser(prog="hcde", description="Hydrostatically coupled dielectric elastomer actuators.")
    parser.add_argument("--version", action="version", version=f"hcde {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    chosen = None if argv is None else _command_of(argv)
    for name, text in COMMANDS.items():
        if argv is None or name == chosen:
            importlib.import_module(f"hcde.cli.{name}").register(sub)
        else:
            sub.add_parser(name.replace("_", "-"), help=text)
    return parser


def run() -> None:
    """The ``hcde`` console script and ``python -m hcde``: :func:`main`, then the exit.

    A command that has ended its work cleanly (every file written and closed, no process
    left to stop) may say so (:func:`hcde.cli.common.allow_quick_exit`): the process then
    ends without Python's teardown of its modules, which with numba, matplotlib and pandas
    loaded takes ~0.4 s after the last output. ``main`` itself never exits (it is called
    in-process by tests and scripts). On a terminal, a run that compiles the kernels (the
    first one) says so as it starts compiling (:func:`hcde.jit.announce_compiling`), as
    progress does (:data:`hcde.io.output.NOTICES`: above a bar, not with --no-progress).
    """
    if sys.stderr.isatty():  # a person waiting at a terminal, not a log read by a program
        announce_compiling(NOTICES)
    # a first run: the second core compiles what follows a law's tangent kernel meanwhile
    compile_alongside(warm.START_ON, warm.command_for, wait_after=warm.WAIT_AFTER)
    code = main()
    if code == 0 and quick_exit_allowed():
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):  # a closed or broken stream: the interpreter's own exit
            sys.exit(code)
        os._exit(0)
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error, said on stderr: its status (--help exits 0)
        if exc.code in (0, None):
            raise
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    allow_quick_exit(False)  # until the command says otherwise
    flush_notes(show=False)
    use_progress(args)
    ended = False
    try:
        result = args.func(args)
        sys.stdout.flush()  # a full disk behind stdout fails here, not silently at exit
        flush_notes(show=True)
        ended = True
    except (HCDEError, ValueError) as exc:
        message = " ".join(str(exc).split())
        print(f"hcde: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hcde: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader (e.g. head) closed the pipe: not an error of ours
        sys.stderr.close()
        return 0
    except OSError as exc:  # an output the commands did not name themselves (stdout, a figure)
        print(f"hcde: error: {_os_message(exc)}", file=sys.stderr)
        _drop_stdout()
        return 2
    finally:
        if not ended:  # whatever the command said: its work did not end cleanly
            allow_quick_exit(False)
    return int(result or 0)


def _os_message(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename else ""
    return f"{where}cannot write the output: {exc.strerror or type(exc).__name__}"


def _drop_stdout() -> None:
    """After a failed write to stdout, leave nothing buffered for the exit to fail on again."""
    try:
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit
    except OSError:  # pragma: no cover
        pass


if __name__ == "__main__":  # pragma: no cover
    run()
