"""``rccvrptw simulate INSTANCE SOLUTION``: Monte Carlo execution of a plan (JSON or VRPLIB ``.sol``)."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    """Add the ``simulate`` subcommand."""
    from rccvrptw.cli.arguments import nonnegative_int, positive_float, positive_int
    from rccvrptw.cli.common import add_instance_arguments
    from rccvrptw.simulate import DISTRIBUTIONS

    p: argparse.ArgumentParser = sub.add_parser(
        "simulate",
        help="execute a plan under sampled travel times",
        description="Execute a plan many times under travel times sampled inside the uncertainty set given "
        "by --epsilon/--epsilon-matrix/--relative-epsilon and --budget (or resampled from observed "
        "traversals), starting every service as early as its window allows, and report on-time rate, "
        "lateness, latency distribution and idle time. Exit 0 on success, 2 on bad input.",
    )
    add_instance_arguments(p)
    p.add_argument(
        "solution", metavar="SOLUTION", help="plan to simulate: JSON or .sol, as written by `rccvrptw solve --output`"
    )
    p.add_argument("--samples", type=positive_int, default=10_000, metavar="N", help="executions (default 10000)")
    how = p.add_mutually_exclusive_group()
    how.add_argument(
        "--distribution",
        choices=DISTRIBUTIONS,
        default="uniform",
        help="law of each arc's deviation z in [-1, 1], travel time d̄ + z·ε (default uniform)",
    )
    how.add_argument(
        "--observed",
        metavar="SAMPLES.csv",
        help="resample observed traversals (CSV with origin,destination,travel_time) instead",
    )
    p.add_argument(
        "--scale",
        type=positive_float,
        default=0.5,
        help="truncnormal: standard deviation as a fraction of ε (default 0.5)",
    )
    p.add_argument("--seed", type=nonnegative_int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--output", metavar="FILE.json", help="write the summary and per-customer table as JSON")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the latency histogram and the per-customer on-time rates into FILE (format from the extension)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``simulate``; returns the exit code."""
    import json

    from rccvrptw.calibration import read_samples
    from rccvrptw.cli.common import load_instance
    from rccvrptw.io import read_solution
    from rccvrptw.io.atomic import atomic_write_text
    from rccvrptw.simulate import simulate

    if args.plot:
        from rccvrptw.plotting import figure_format

        figure_format(args.plot)  # a bad extension fails before the simulation, not after
    data = load_instance(args)
    solution = read_solution(args.solution, data)
    distribution: Any = read_samples(args.observed) if args.observed else args.distribution
    result = simulate(data, solution, args.samples, distribution=distribution, seed=args.seed, scale=float(args.scale))
    visited = len(solution.customers())
    print(f"{data.name}: plan {args.solution}, set {data.uncertainty.describe()}")
    if visited < data.num_customers:
        print(f"note: the plan visits {visited} of {data.num_customers} customers; only those are simulated")
    print(result.report())
    if args.output:
        doc = result.to_dict()
        doc = {
            "instance": data.name,
            "instance_file": str(args.instance),
            "solution_file": str(args.solution),
            "uncertainty": data.uncertainty.describe(),
            "budget": data.budget,
            "seed": args.seed,
            **doc,
        }
        atomic_write_text(args.output, json.dumps(doc, indent=2, ensure_ascii=False) + "\n")
        print(f"wrote {args.output}")
    if args.plot:
        from rccvrptw.plotting import save_simulation_figure

        print(f"wrote {save_simulation_figure(result, args.plot)}")
    return 0
