"""The ``rccvrptw`` command line: ``rccvrptw solve | pareto | bench | simulate | calibrate``.

Every subcommand lives in its own module with ``register(subparsers)``; bad input prints one
line to stderr and exits 2, never a traceback (``--debug`` shows it). The parser class and
the runner are public in :mod:`rccvrptw.cli.runner`, the argparse types in
:mod:`rccvrptw.cli.arguments`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from rccvrptw.cli.runner import Parser, register_modules, run_command

__all__ = ["build_parser", "main", "register_modules", "run_command"]

#: Subcommand modules, in the order shown by ``--help``; missing ones are skipped.
SUBCOMMANDS = (
    "rccvrptw.cli.solve",
    "rccvrptw.cli.pareto",
    "rccvrptw.cli.bench",
    "rccvrptw.cli.simulate",
    "rccvrptw.cli.calibrate",
)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser."""
    from rccvrptw import __version__

    parser = Parser(prog="rccvrptw", description="Robust cumulative CVRP with time windows.")
    parser.add_argument("--version", action="version", version=f"rccvrptw {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    register_modules(sub, SUBCOMMANDS)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rccvrptw`` console script; returns the exit code."""
    return run_command(build_parser(), argv, "rccvrptw")
