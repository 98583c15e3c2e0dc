"""``rccvrptw bench STUDY``: benchmark studies, each registered by its own module.

A study module defines ``register(subparsers)`` adding one or more study subcommands
(``paper``, ``rc2``, ``hgs-vs-milp``, ``solomon``, ``large``, ``robustness``), each with
``set_defaults(func=...)``. The studies themselves are plain functions in
:mod:`rccvrptw.bench` (cases in, pandas DataFrames out); these modules only parse options,
print progress and summaries, and draw figures.
"""

from __future__ import annotations

import argparse
from typing import Any

from rccvrptw.cli.runner import register_modules

__all__ = ["STUDY_MODULES", "add_output_arguments", "register"]

#: Modules that register benchmark studies; missing ones are skipped.
STUDY_MODULES = (
    "rccvrptw.cli.bench_paper",
    "rccvrptw.cli.bench_hgs",
    "rccvrptw.cli.bench_robustness",
)


def register(sub: Any) -> None:
    """Add the ``bench`` subcommand and every available study under it."""
    p: argparse.ArgumentParser = sub.add_parser(
        "bench", help="run a benchmark study", description="Run a benchmark study; results go to a CSV."
    )
    studies = p.add_subparsers(dest="study", metavar="STUDY", parser_class=type(p))
    register_modules(studies, STUDY_MODULES)

    def no_study(_args: argparse.Namespace) -> int:
        p.print_help()
        return 2

    p.set_defaults(func=no_study)


def add_output_arguments(p: argparse.ArgumentParser, default_output: str, *, quiet: bool = True) -> None:
    """``--output CSV --resume`` (and ``--quiet``) of every study."""
    p.add_argument("--output", default=default_output, metavar="CSV", help=f"results CSV (default {default_output})")
    p.add_argument("--resume", action="store_true", help="keep the CSV and skip rows already in it")
    if quiet:
        p.add_argument("--quiet", action="store_true", help="no per-row progress lines")
