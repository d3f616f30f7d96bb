"""The ``femhotspot`` command.

Exit status: 0 success, 2 bad input, 3 numerical failure (of the model), 4 sweep cases
lost to an infrastructure failure (a killed worker, a lost Dask scheduler: rerun to
retry them), 130 interrupted, 143 terminated; each failure prints one line on stderr
and no traceback (``--debug`` shows it).  This is the only module
that turns exceptions into exit codes.

The commands live in :mod:`.wave`, :mod:`.piston` and :mod:`.analysis`, what they
share in :mod:`._common`; this module builds the parser and turns exceptions into exit
codes.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from ..errors import EnergyLedgerWarning, InputError, NumericalError, RefinementWarning
from ._common import EXIT_INPUT, EXIT_NUMERICAL
from .analysis import (
    add_calibrate_command,
    add_fit_quasistatic_command,
    add_ignition_threshold_command,
    add_sensitivity_command,
    add_sweep_command,
)
from .piston import add_piston_command
from .wave import (
    add_cj_command,
    add_compare_command,
    add_endstate_command,
    add_export_command,
    add_hugoniot_command,
    add_presets_command,
    add_run_command,
)

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        # the report adds "femhotspot: error: "; a subcommand's parser names itself
        # ("endstate: ..."), the top-level one does not repeat the program's name
        sub = self.prog[len("femhotspot"):].strip() if self.prog.startswith("femhotspot") \
            else self.prog
        raise InputError(f"{sub + ': ' if sub else ''}{message} (see {self.prog} --help)")


class _Formatter(argparse.HelpFormatter):
    """--help shows each option's default, unless its help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (action.option_strings and "default" not in text.lower()
                and default not in (None, False, argparse.SUPPRESS, [])
                and not isinstance(action, argparse._HelpAction)):
            text += " (default: %(default)s)"
        return text


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``femhotspot`` command."""
    from .._version import __version__

    p = _Parser(prog="femhotspot",
                description="Steady compaction waves and grain-contact hot spots in "
                            "granular HMX.")
    p.add_argument("--version", action="version", version=f"femhotspot {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add = sub.add_parser

    def add_parser(name, **kw):
        # the one-line help of the command list is also the command's own description
        kw.setdefault("description", kw.get("help", "").rstrip(".") + ".")
        return _add(name, parents=[common], formatter_class=_Formatter, **kw)

    sub.add_parser = add_parser

    # one function per command, in the order of the command list
    for add in (add_endstate_command,
                add_cj_command,
                add_hugoniot_command,
                add_run_command,
                add_export_command,
                add_piston_command,
                add_sweep_command,
                add_fit_quasistatic_command,
                add_calibrate_command,
                add_sensitivity_command,
                add_ignition_threshold_command,
                add_presets_command,
                add_compare_command):
        add(sub)
    return p


def markdown_reference() -> str:
    """The command-line reference (docs/cli.md) from the parser itself: every command,
    its one-line purpose, usage and options with their defaults.  Regenerate the page
    with ``python -c "from femhotspot.cli import markdown_reference as m; print(m(),
    end='')" > docs/cli.md`` (tests/test_docs.py checks that it is current)."""
    import os

    width = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"          # usage lines wrap the same on every terminal
    try:
        p = build_parser()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        usages = {name: sp.format_usage() for name, sp in sub.choices.items()}
    finally:
        if width is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = width
    helps = {c.dest: c.help for c in sub._choices_actions}
    out = ["# Command line", "",
           "`femhotspot COMMAND [options]`; `femhotspot COMMAND --help` prints the same. "
           "Exit status: 0 success, 2 bad input, 3 numerical failure of the model, 4 sweep "
           "cases lost to the infrastructure (rerun to retry), 130 interrupted, 143 "
           "terminated (SIGTERM).", ""]
    for name, sp in sub.choices.items():
        out += [f"## `femhotspot {name}`", "", helps.get(name, "") + ".", "", "```text",
                usages[name].replace("usage: ", "").strip(), "```", "",
                "| option | default | what |", "|---|---|---|"]
        for a in sp._actions:
            if not a.option_strings or "--help" in a.option_strings:
                continue
            opt = ", ".join(f"`{o}`" for o in a.option_strings)
            if a.metavar:
                opt += f" `{a.metavar}`"
            default = "" if a.default in (None, False, argparse.SUPPRESS) or \
                isinstance(a.default, list) and not a.default else f"`{a.default}`"
            what = (a.help or "").replace("|", "/")
            if a.choices:
                what += f" (one of {', '.join(map(str, a.choices))})"
            out.append(f"| {opt} | {default} | {what} |")
        out.append("")
    return "\n".join(out)


class _Terminated(BaseException):
    """SIGTERM, turned into an exception so that temporary folders are removed."""


# SIGTERMs received by this process: a library that catches the _Terminated raised inside
# its code and raises its own error without chaining it still ends as "terminated".
_SIGNALLED: list[int] = []


def _install_sigterm():
    """Make SIGTERM unwind like Ctrl-C (cleanup runs), in the main thread only.

    Returns the previous handler (restored when :func:`main` returns), or None.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        _SIGNALLED.append(signum)
        raise _Terminated

    return signal.signal(signal.SIGTERM, handler)


def _interruption(exc: BaseException) -> type[BaseException] | None:
    """The Ctrl-C or SIGTERM behind an error raised while unwinding from it, if any.

    An interruption that lands inside a library's own cleanup surfaces as that library's
    error, with the interruption as its ``__context__``: SIGTERM while numpy's ``savez``
    closes a member makes ``ZipFile.close`` raise ValueError ("Can't close the ZIP file
    while there is an open writing handle").  Reported as a numerical failure (exit 3),
    that would blame the model for a signal; it is reported as the interruption, and so
    is any error after a SIGTERM was received (a library may re-raise without chaining).
    """
    if _SIGNALLED:
        return _Terminated
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, (KeyboardInterrupt, _Terminated)):
            return type(e)
        e = e.__cause__ or e.__context__
    return None


def _report_interruption(kind: type[BaseException], command: str | None = None) -> int:
    what = "terminated (SIGTERM)" if issubclass(kind, _Terminated) else "interrupted"
    if command == "sweep":
        # a sweep writes each case whole as it finishes: those are kept
        state = ("the cases that had finished are in the sweep folder, each whole; rerun "
                 "the same command to resume")
    else:
        state = "nothing was written (an existing output folder is as it was)"
    print(f"femhotspot: {what}; {state}", file=sys.stderr)
    return 143 if issubclass(kind, _Terminated) else 130


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    _SIGNALLED.clear()
    previous = _install_sigterm()
    try:
        with warnings.catch_warnings():
            # a warning is one line, as an error is; under --quiet the two whose content
            # summary.json records (energy_error_max, refinement_met) are not printed
            warnings.showwarning = _show_warning
            if "--quiet" in argv and not debug:
                for cat in (EnergyLedgerWarning, RefinementWarning):
                    warnings.filterwarnings("ignore", category=cat)
            rc = _main(argv, debug)
        if _SIGNALLED and rc == 0:
            # the handler's exception was swallowed where Python ignores exceptions (a
            # GC callback, a __del__) and the command ran to its end: say so
            print("femhotspot: terminated (SIGTERM), but the signal was swallowed by the "
                  "interpreter and the command had finished: its output was written "
                  "whole", file=sys.stderr)
            return 143
        return rc
    finally:
        if previous is not None:
            import signal

            signal.signal(signal.SIGTERM, previous)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Print a warning as one line, ``femhotspot: warning: ...`` (no source line)."""
    print(f"femhotspot: warning: {message}", file=sys.stderr if file is None else file)


def _main(argv: list[str], debug: bool) -> int:
    args = None
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "func", None) is None:
            build_parser().print_help(sys.stderr)
            print("femhotspot: error: no command given; choose one of the commands above "
                  "(femhotspot run is the main job)", file=sys.stderr)
            return EXIT_INPUT
        from .._jit import COMPILE_NOTE, compile_notice, missing_numba_note

        quiet = getattr(args, "quiet", False)
        if not quiet:
            note = missing_numba_note()
            if note:
                print(f"femhotspot: note: {note}", file=sys.stderr)

        def compiling() -> None:
            # for a person watching a terminal, whom a silent minute would puzzle; logs,
            # pipes and scripts that read stderr get nothing new
            if not quiet and sys.stderr.isatty():
                print(f"femhotspot: note: {COMPILE_NOTE}", file=sys.stderr, flush=True)

        with compile_notice(compiling):
            rc = args.func(args)
        sys.stdout.flush()          # a closed pipe shows here, inside the handler
        return rc
    except BrokenPipeError:
        # a reader that stops early (`femhotspot endstate --json | head`) is not an
        # error: no message; stdout goes to devnull so that the interpreter's own flush
        # at exit does not fail again; 141 = 128 + SIGPIPE, what a shell tool gives
        _silence_stdout()
        return EXIT_PIPE
    except (KeyboardInterrupt, _Terminated) as exc:
        return _report_interruption(type(exc), getattr(args, "command", None))
    except Exception as exc:
        kind = _interruption(exc)
        if kind is not None:
            return _report_interruption(kind, getattr(args, "command", None))
        return _report_error(exc, debug)


#: Exit status when stdout was closed by its reader (128 + SIGPIPE).
EXIT_PIPE = 141


def _silence_stdout() -> None:
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout without a descriptor (a test)
        pass


def _report_error(exc: Exception, debug: bool) -> int:
    """Print one line for a failure and return its exit status.

    Bad input always arrives as InputError (argparse's errors included) or OSError (a
    file); any other ValueError or RuntimeError comes from a numerical method (a SciPy
    root finder without a bracket, a LAPACK failure): a numerical failure, exit 3.
    Anything else is a bug and propagates with its traceback, as does every error under
    ``--debug``.
    """
    numerical = (NumericalError, ArithmeticError, RuntimeError, ValueError,
                 np.linalg.LinAlgError)
    if debug or not isinstance(exc, (InputError, OSError, *numerical)):
        raise exc
    if isinstance(exc, (InputError, OSError)):
        print(f"femhotspot: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    text = str(exc) or type(exc).__name__
    if not isinstance(exc, NumericalError):
        text = f"{type(exc).__name__}: {text}"
    print(f"femhotspot: numerical failure: {text}", file=sys.stderr)
    return EXIT_NUMERICAL
