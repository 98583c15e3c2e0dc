"""``rccvrptw solve``: solve one instance and print (and optionally write) the plan.

Every method option is a flag whose name is the Python option's (``--max-iterations`` is
``max_iterations``); flags default to "not given", so :func:`rccvrptw.solve` sees only what
the user typed and rejects what does not apply to the method (exit 2).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rccvrptw.cli.common import add_instance_arguments, load_instance, nonnegative_int, positive_float, positive_int

__all__ = ["register", "run"]

#: Branch-and-price components a ``--no-…`` flag switches off: option name -> help.
_COMPONENT_SWITCHES = {
    "capacity_cuts": "do not add rounded capacity cuts to the master",
    "subset_row_cuts": "do not add subset-row cuts to the master",
    "completion_bounds": "keep every pricing label (no completion bounds)",
    "arc_fixing": "keep every arc after the root (no reduced-cost fixing)",
    "diving": "no dive for a plan after the root",
    "plan_search": "do not re-run HGS from the incumbent as the search goes on (after an HGS warm start)",
}
#: Components off by default that a ``--…`` flag switches on: option name -> help.
_COMPONENTS_OFF = {
    "route_enumeration": "list the routes below the root's gap and solve their MIP (off by default)",
}


#: Flags passed to ``solve`` as method options when given: flag dest -> option name.
_OPTIONS = {
    "formulation": "formulation",
    "gap": "gap",
    "threads": "threads",
    "solver": "solver",
    "log": "log",
    "max_iterations": "max_iterations",
    "max_no_improvement": "max_no_improvement",
    "seed": "seed",
    "crossover": "crossover",
    "memory_limit": "memory_limit",
    **{name: name for name in (*_COMPONENT_SWITCHES, *_COMPONENTS_OFF)},
}


def register(sub: Any) -> None:
    """Add the ``solve`` subcommand."""
    from rccvrptw.methods import method_names
    from rccvrptw.milp import FORMULATIONS

    p: argparse.ArgumentParser = sub.add_parser(
        "solve",
        help="solve one instance",
        description="Solve one instance. Exit 0 with a solution, 1 without (infeasible or none found), 2 on bad "
        "input or an option that does not apply to the method.",
    )
    add_instance_arguments(p)
    p.add_argument(
        "--method",
        choices=("auto", *method_names()),
        default="auto",
        help="solution method (default auto: branch-and-price where it applies, the strong MILP where only it "
        "does, e.g. delayed departures; HGS for instances too large to prove)",
    )
    p.add_argument("--time-limit", type=positive_float, metavar="S", help="time limit in seconds")
    p.add_argument(
        "--warm-start",
        choices=("auto", "construct", "hgs", "none"),
        help="initial plan for bp/milp: insertion heuristic, hybrid genetic search or none (default auto)",
    )
    goal = p.add_argument_group("objective (default: latency alone, the seed paper's)")
    goal.add_argument(
        "--objective",
        metavar="TERMS",
        help="weighted terms, e.g. latency=1,idle=0.5 (terms: latency, idle, distance, duration)",
    )
    goal.add_argument(
        "--delayed-departure",
        action="store_true",
        help="let routes leave the depot later than 0 when that lowers the objective",
    )
    goal.add_argument(
        "--limit",
        metavar="TERMS",
        help="upper bounds on terms of the plan, e.g. idle=120 (constraints, not costs)",
    )
    goal.add_argument(
        "--priority",
        metavar="ID=W,...",
        help="latency weights of customers (file ids), e.g. 7=3,12=2 (others keep the file's, default 1)",
    )
    exact = p.add_argument_group("exact methods (--method bp | milp)")
    exact.add_argument("--gap", type=float, help="relative optimality gap (default 1e-6)")
    exact.add_argument("--threads", type=positive_int, help="solver threads")
    exact.add_argument("--log", action="store_const", const=True, help="show the solver's log")
    bp = p.add_argument_group("branch-and-price (--method bp)")
    bp.add_argument(
        "--memory-limit",
        type=positive_float,
        metavar="MB",
        help="stop the search, with its plan, bound and gap, once the process holds MB megabytes",
    )
    for option, help_text in _COMPONENT_SWITCHES.items():
        bp.add_argument(
            f"--no-{option.replace('_', '-')}", dest=option, action="store_const", const=False, help=help_text
        )
    for option, help_text in _COMPONENTS_OFF.items():
        bp.add_argument(f"--{option.replace('_', '-')}", dest=option, action="store_const", const=True, help=help_text)
    milp = p.add_argument_group("MILP (--method milp)")
    milp.add_argument(
        "--formulation",
        choices=("auto", *sorted(FORMULATIONS)),
        help="MILP formulation (default auto: strong for one trip per vehicle from the depot at time 0, "
        "trips for several trips or vehicles starting mid-shift)",
    )
    milp.add_argument("--solver", help="Pyomo solver name (default highs)")
    hgs = p.add_argument_group("hybrid genetic search (--method hgs)")
    hgs.add_argument(
        "--max-iterations",
        "--iterations",
        dest="max_iterations",
        type=positive_int,
        metavar="N",
        help="stop after N offspring",
    )
    hgs.add_argument(
        "--max-no-improvement",
        "--no-improvement",
        dest="max_no_improvement",
        type=positive_int,
        metavar="N",
        help="stop after N iterations without improvement",
    )
    hgs.add_argument("--seed", type=nonnegative_int, help="random seed (default 0)")
    hgs.add_argument(
        "--crossover",
        choices=("auto", "ox", "srex"),
        help="order crossover (ox), selective route exchange (srex), or auto (default: srex from 200 customers "
        "on, ox below and with tours)",
    )
    hgs.add_argument("--stats", metavar="FILE.csv", help="write per-iteration statistics as CSV")
    hgs.add_argument("--no-progress", action="store_true", help="do not show the search's progress")
    p.add_argument(
        "--output",
        metavar="FILE",
        help="write the result atomically: JSON, or a VRPLIB solution for a .sol file",
    )
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the plan's routes and schedule side by side into FILE (format from the extension)",
    )
    p.add_argument("--quiet", action="store_true", help="print only the status line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``solve``; returns the exit code."""
    from rccvrptw.errors import InputError
    from rccvrptw.io import write_solution
    from rccvrptw.solve import solve

    if args.gap is not None and not 0 <= args.gap < 1:
        raise InputError(f"--gap: must be in [0, 1), got {args.gap}")
    options = {name: getattr(args, dest) for dest, name in _OPTIONS.items() if getattr(args, dest) is not None}
    if args.stats and args.method != "hgs":
        raise InputError(f"--stats: only --method hgs records statistics (method {args.method!r})")
    if args.plot:
        from rccvrptw.plotting import figure_format

        figure_format(args.plot)  # a bad extension fails before the solve, not after
    data = _with_objective(load_instance(args), args)
    display = _shows_progress(args, data)
    extra: dict[str, Any] = {}
    if args.warm_start is not None:
        extra["warm_start"] = args.warm_start
    result = solve(data, args.method, time_limit=args.time_limit, display=display, **extra, **options)
    if args.stats and result.statistics is not None:
        result.statistics.to_csv(args.stats)
    if args.quiet:
        print(f"{result.status} {result.objective if result.objective is not None else '-'}")
    else:
        print(result.summary())
    if args.output and result.solution is None and args.output.lower().endswith(".sol"):
        print(f"no solution ({result.status}): {args.output} not written (a .sol file holds routes)", file=sys.stderr)
    elif args.output:
        doc = result.to_dict()
        doc["instance_file"] = str(args.instance)
        write_solution(doc, args.output)
        if not args.quiet:
            print(f"wrote {args.output}")
    if args.plot:
        _plot(result, args.plot, quiet=args.quiet)
    return 0 if result.solution is not None and result.is_feasible() else 1


def _plot(result: Any, path: str, *, quiet: bool) -> None:
    """Write the routes and schedule figure of ``result``'s plan; without a plan, say so and write nothing."""
    if result.solution is None:
        print(f"no solution ({result.status}): {path} not written", file=sys.stderr)
        return
    from rccvrptw.plotting import save_solution_figure

    save_solution_figure(result.data, result, path)
    if not quiet:
        print(f"wrote {path}")


def _with_objective(data: Any, args: argparse.Namespace) -> Any:
    """``data`` with the objective of ``--objective``, ``--delayed-departure``, ``--limit`` and ``--priority``."""
    from rccvrptw.errors import InputError
    from rccvrptw.objective import Objective, parse_terms

    changes: dict[str, Any] = {}
    if args.objective is not None or args.delayed_departure:
        base = Objective.parse(args.objective) if args.objective is not None else data.objective
        changes["objective"] = Objective(**{**base.to_dict(), "delayed_departure": bool(args.delayed_departure)})
    if args.limit is not None:
        base = changes.get("objective", data.objective)
        changes["objective"] = base.limited(**parse_terms(args.limit, "--limit"))
    if args.priority is not None:
        priority = data.priority.copy()
        for item in args.priority.split(","):
            label, sep, weight = item.partition("=")
            try:
                node, value = int(label), float(weight)
            except ValueError:
                raise InputError(f"--priority {args.priority!r}: expected ID=WEIGHT items, got {item!r}") from None
            if not sep:
                raise InputError(f"--priority {args.priority!r}: expected ID=WEIGHT items, got {item!r}")
            index = data.index_of(node)
            if index == 0:
                raise InputError(f"--priority: node {node} is the depot, not a customer")
            priority[index] = value
        changes["priority"] = priority
    return data.replace(**changes) if changes else data


def _shows_progress(args: argparse.Namespace, data: Any) -> bool:
    """Whether the progress table is printed: for the genetic search (chosen or picked by ``auto``)."""
    from rccvrptw.solve import choose_method

    if args.no_progress or args.quiet:
        return False
    return args.method == "hgs" or (args.method == "auto" and choose_method(data)[0] == "hgs")
