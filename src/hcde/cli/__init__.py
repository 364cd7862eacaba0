"""The ``hcde`` command line.

Each subcommand lives in its own module of this package with a
``register(subparsers)`` function; :data:`COMMANDS` lists them. Errors of the
input (:class:`~hcde.errors.ConfigError`, any :class:`ValueError`), diagnosed
failures (:class:`~hcde.errors.HCDEError`) and outputs that cannot be written
(:class:`OSError`: no permission, a full disk) print one line and exit with
status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from hcde.errors import HCDEError

#: subcommand modules, in the order of ``hcde --help``
COMMANDS = (
    "reproduce",
    "solve",
    "sweep",
    "bistability",
    "envelope",
    "cycle",
    "experiment",
    "fit",
    "survey",
    "optimize",
    "creep",
    "relax",
    "drive",
    "snap_map",
    "frequency_response",
    "materials",
    "explore",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors: one line, exit 2
        self.exit(2, f"hcde: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from hcde import __version__

    parser = _Parser(prog="hcde", description="Hydrostatically coupled dielectric elastomer actuators.")
    parser.add_argument("--version", action="version", version=f"hcde {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"hcde.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"hcde.cli.{name}":
                continue  # a command not built yet
            raise
        module.register(sub)
    return parser


def run() -> None:
    """The ``hcde`` console script and ``python -m hcde``: :func:`main`, then the exit.

    A command that has ended its work cleanly (every file written and closed, no process
    left to stop) may say so (:func:`hcde.cli.common.allow_quick_exit`): the process then
    ends without Python's teardown of its modules, which with numba, matplotlib and pandas
    loaded takes ~0.4 s after the last output. ``main`` itself never exits (it is called
    in-process by tests and scripts). On a terminal, a run that compiles the kernels (the
    first one) says so as it starts compiling (:func:`hcde.jit.announce_compiling`).
    """
    from hcde.cli import common
    from hcde.jit import announce_compiling

    if sys.stderr.isatty():  # a person waiting at a terminal, not a log read by a program
        announce_compiling()
    code = main()
    if code == 0 and common.quick_exit_allowed():
        import os

        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):  # a closed or broken stream: the interpreter's own exit
            sys.exit(code)
        os._exit(0)
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from hcde.cli.common import allow_quick_exit, flush_notes

    allow_quick_exit(False)  # until the command says otherwise
    flush_notes(show=False)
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
    import os

    try:
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit
    except OSError:  # pragma: no cover
        pass


if __name__ == "__main__":  # pragma: no cover
    run()
