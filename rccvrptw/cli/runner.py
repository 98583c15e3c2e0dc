"""Running a command line: the argument parser class, exit codes and the command runner.

Public and small (standard library and :mod:`rccvrptw.errors` only), so that every command
line built on this library behaves alike: the ``rccvrptw`` command and ``robot-stack``
both parse with :class:`Parser` and run with :func:`run_command`.

Exit codes: 0 success, 1 no solution, 2 bad input (one line on stderr), 3 internal error,
130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence
from typing import Any

from rccvrptw.errors import InputError

__all__ = [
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


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors exit with :data:`EXIT_BAD_INPUT` and one line."""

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
    logging.basicConfig(level=logging.DEBUG if debug else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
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
