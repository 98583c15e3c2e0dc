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
    parser.add_argument("instance", metavar="INSTANCE", help="instance file (TSPTW, Solomon, VRPLIB .vrp or JSON)")
    parser.add_argument(
        "--format", choices=FORMATS, default="auto", help="file format (default: detect from the contents)"
    )
    parser.add_argument(
        "--vehicles",
        type=positive_int,
        help="number of vehicles (required for TSPTW files and VRPLIB files without VEHICLES or '-kN' in the name)",
    )
    parser.add_argument("--capacity", type=positive_float, help="capacity of every vehicle (required for TSPTW)")
    parser.add_argument(
        "--round",
        type=nonnegative_int,
        metavar="DECIMALS",
        dest="round_decimals",
        help="Solomon and VRPLIB EUC_2D files: round travel times to this many decimals (default: unrounded; "
        "--round 0 is VRPLIB's integer convention)",
    )
    parser.add_argument(
        "--return-to-depot", action="store_true", help="routes must be back at the depot by its due time"
    )
    trips = parser.add_argument_group("trips (default: one trip per vehicle, as in the seed paper)")
    trips.add_argument(
        "--max-trips",
        type=positive_int,
        metavar="T",
        help="trips a vehicle may make, reloading at the depot between them",
    )
    trips.add_argument(
        "--reload-time", type=nonnegative_float, metavar="S", help="time to reload at the depot between trips"
    )
    trips.add_argument(
        "--shift-end",
        type=nonnegative_float,
        metavar="S",
        help="every return followed by another trip (and the last with --return-to-depot) by this time",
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


def _instance_format(args: argparse.Namespace) -> str:
    """The format given by ``--format``, or detected from the file's beginning (``auto``)."""
    if args.format != "auto":
        return str(args.format)
    try:
        with open(args.instance, encoding="utf-8") as fh:
            return detect_format(fh.read(4096), args.instance)
    except (OSError, UnicodeDecodeError):
        return "auto"  # read_instance reports the unreadable file


def load_instance(args: argparse.Namespace) -> ProblemData:
    """Read ``args.instance`` with the fleet and uncertainty options applied."""
    extra: dict[str, Any] = {}
    fmt = _instance_format(args)
    if args.round_decimals is not None:
        if fmt not in ("solomon", "vrplib", "auto"):
            raise InputError("--round applies to VRPLIB and Solomon files only")
        extra.update(decimals=args.round_decimals, rounding="round")
    fleet = dict(vehicles=args.vehicles, capacity=args.capacity)
    data = read_instance(args.instance, args.format, **fleet, **extra)
    option, uset = uncertainty_option(args)
    try:
        data = data.replace(uncertainty=uset)
    except InputError as exc:
        raise InputError(f"{option}: {exc}") from exc
    if fmt == "vrplib" and not data.is_nominal:
        # Windows of a file without any are opened up to a horizon computed on the worst-case
        # travel times of the set the reader is given: read again with this one.
        data = read_instance(args.instance, "vrplib", **fleet, **extra, uncertainty=uset)
    changes: dict[str, Any] = {"return_to_depot": True} if args.return_to_depot else {}
    for flag in ("max_trips", "reload_time", "shift_end"):
        value = getattr(args, flag, None)
        if value is not None:
            changes[flag] = value
    if "reload_time" in changes and changes.get("max_trips", data.max_trips) == 1:
        raise InputError("--reload-time applies between trips: give --max-trips T with T >= 2")
    return data.replace(**changes) if changes else data
