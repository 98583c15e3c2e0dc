"""Running a command line: the argument parser class, exit codes and the command runner.

Public and small (standard library and :mod:`rccvrptw.errors` only), so that every command
line built on this library behaves alike: the ``rccvrptw`` command and ``robot-stack``
both parse with :class:`Parser` and run with :func:`run_command`.

Exit codes: 0 success, 1 no solution, 2 bad input (one line on stderr), 3 internal error,
130 interrupted.

Every :class:`Parser` accepts ``--debug``, so it may stand before or after a subcommand.
It shows tracebacks and sends the debug log of the library's own loggers
(:data:`DEBUG_LOGGERS`) to stderr; no other logger (numba's, Pyomo's, the root logger) is
touched.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import sys
from collections.abc import Iterator, Sequence
from typing import Any

from rccvrptw.errors import InputError

__all__ = [
    "DEBUG_LOGGERS",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_NO_SOLUTION",
    "EXIT_OK",
    "Parser",
    "register_modules",
    "run_command",
]

#: Exit codes: a solution, none found, bad input or usage, an internal error, interrupted.
EXIT_OK, EXIT_NO_SOLUTION, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

#: The loggers ``--debug`` sends to stderr at DEBUG level.
DEBUG_LOGGERS = ("rccvrptw", "robot_stack")


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors exit with :data:`EXIT_BAD_INPUT` and one line.

    Every parser of this class (the command and each subcommand) has ``--debug``; a
    subcommand's copy leaves the value alone unless given, so the flag works anywhere.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # absent unless given, at whichever level: ``run_command`` reads a missing one as False
        self.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show tracebacks and debug logs",
        )

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def register_modules(subparsers: Any, names: Sequence[str]) -> None:
    """Call ``register(subparsers)`` of every module in ``names`` that is present.

    A module that does not exist is skipped (so a command can list optional parts); an
    import error inside a present module is raised.
    """
    for name in names:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(subparsers)


def run_command(parser: argparse.ArgumentParser, argv: Sequence[str] | None, prog: str) -> int:
    """Parse ``argv`` and run the chosen subcommand (``args.func(args)``), turning errors into exit codes.

    Bad input (:class:`~rccvrptw.errors.InputError`) prints one line on stderr and returns 2;
    an interrupt returns 130; any other exception prints one line and returns 3. With
    ``--debug`` (an ``args.debug`` attribute) logging goes to DEBUG and errors re-raise.
    Without a subcommand the help goes to stderr and the result is 2.
    """
    args = parser.parse_args(argv)
    debug = bool(getattr(args, "debug", False))
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        with _debug_log(debug):
            return int(args.func(args))
    except InputError as exc:
        if debug:
            raise
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # e.g. piped into `head`
        return EXIT_OK
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:
        if debug:
            raise
        print(f"{prog}: internal error: {type(exc).__name__}: {exc} (rerun with --debug for details)", file=sys.stderr)
        return EXIT_INTERNAL


@contextlib.contextmanager
def _debug_log(debug: bool) -> Iterator[None]:
    """With ``debug``, the library's own loggers write DEBUG records to stderr while the command runs."""
    if not debug:
        yield
        return
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    loggers = [logging.getLogger(name) for name in DEBUG_LOGGERS]
    saved = [(lg.level, lg.propagate) for lg in loggers]
    for lg in loggers:
        lg.addHandler(handler)
        lg.setLevel(logging.DEBUG)
        lg.propagate = False
    try:
        yield
    finally:
        for lg, (level, propagate) in zip(loggers, saved, strict=True):
            lg.removeHandler(handler)
            lg.setLevel(level)
            lg.propagate = propagate
