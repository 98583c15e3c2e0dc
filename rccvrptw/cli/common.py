"""Options shared by subcommands: reading an instance and its uncertainty set."""

from __future__ import annotations

import argparse
from typing import Any

from rccvrptw.cli.arguments import nonnegative_float, nonnegative_int, positive_float, positive_int
from rccvrptw.errors import InputError
from rccvrptw.io import FORMATS, detect_format, read_instance
from rccvrptw.problem import ProblemData
from rccvrptw.uncertainty import UncertaintySet

__all__ = [
    "add_instance_arguments",
    "add_uncertainty_arguments",
    "load_instance",
    "nonnegative_float",
    "nonnegative_int",
    "positive_float",
    "positive_int",
    "uncertainty_option",
]


def add_instance_arguments(parser: argparse.ArgumentParser) -> None:
    """``INSTANCE --format --vehicles --capacity`` plus the uncertainty options."""
    parser.add_argument("instance", metavar="INSTANCE", help="instance file (TSPTW, Solomon or JSON)")
    parser.add_argument("--format", choices=FORMATS, default="auto", help="file format (default: detect)")
    parser.add_argument("--vehicles", type=positive_int, help="number of vehicles (required for TSPTW files)")
    parser.add_argument("--capacity", type=positive_float, help="capacity of every vehicle (required for TSPTW)")
    parser.add_argument(
        "--round",
        type=nonnegative_int,
        metavar="DECIMALS",
        dest="round_decimals",
        help="Solomon files: round travel times to this many decimals (default: unrounded)",
    )
    parser.add_argument(
        "--return-to-depot", action="store_true", help="routes must be back at the depot by its due time"
    )
    add_uncertainty_arguments(parser)


def add_uncertainty_arguments(parser: argparse.ArgumentParser) -> None:
    """Options that define the uncertainty set (``--epsilon | --epsilon-matrix | --relative-epsilon``)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--epsilon", type=nonnegative_float, default=0.0, help="box deviation ε on every arc (default 0)"
    )
    group.add_argument(
        "--epsilon-matrix",
        metavar="FILE",
        help="per-arc deviations ε: JSON from `rccvrptw calibrate`, a JSON list of rows, or a text matrix "
        "(depot + customers in instance order)",
    )
    group.add_argument(
        "--relative-epsilon",
        type=nonnegative_float,
        metavar="RHO",
        help="relative deviation: ε = RHO · d̄ on every arc",
    )
    parser.add_argument(
        "--budget",
        type=nonnegative_int,
        metavar="GAMMA",
        help="budget Γ: at most Γ arcs of a route deviate (default: box, every arc)",
    )


def uncertainty_option(args: argparse.Namespace) -> tuple[str, UncertaintySet]:
    """The uncertainty set given by the options, and the option that gave it (for messages).

    ``--epsilon 0`` without ``--budget`` (the default), or ``--budget 0``, is the nominal set.
    """
    from rccvrptw.uncertainty import Box, Budget, from_fields, read_epsilon_matrix

    matrix_file = getattr(args, "epsilon_matrix", None)
    rho = getattr(args, "relative_epsilon", None)
    deviation: dict[str, Any]
    if matrix_file is not None:
        option = "--epsilon-matrix"
        matrix, nodes = read_epsilon_matrix(matrix_file)
        deviation = {"epsilon": matrix, "nodes": nodes}
    elif rho is not None:
        option, deviation = "--relative-epsilon", {"rho": rho}
    else:
        option, deviation = "--epsilon", {}
    try:
        if not deviation:
            return option, from_fields(args.epsilon, args.budget)
        return option, Box(**deviation) if args.budget is None else Budget(args.budget, **deviation)
    except InputError as exc:
        raise InputError(f"{option}: {exc}") from exc


def load_instance(args: argparse.Namespace) -> ProblemData:
    """Read ``args.instance`` with the fleet and uncertainty options applied."""
    extra: dict[str, Any] = {}
    if args.round_decimals is not None:
        fmt = args.format
        if fmt == "auto":
            try:
                with open(args.instance, encoding="utf-8") as fh:
                    fmt = detect_format(fh.read(4096), args.instance)
            except OSError:
                fmt = "solomon"  # read_instance reports the missing file
        if fmt != "solomon":
            raise InputError("--round applies to Solomon files only")
        extra.update(decimals=args.round_decimals, rounding="round")
    data = read_instance(args.instance, args.format, vehicles=args.vehicles, capacity=args.capacity, **extra)
    option, uset = uncertainty_option(args)
    try:
        data = data.replace(uncertainty=uset)
    except InputError as exc:
        raise InputError(f"{option}: {exc}") from exc
    return data.replace(return_to_depot=True) if args.return_to_depot else data
