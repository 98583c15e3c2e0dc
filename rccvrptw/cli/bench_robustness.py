"""``rccvrptw bench robustness``: options of the price-of-robustness study (:mod:`rccvrptw.bench.robustness`)."""

from __future__ import annotations

import argparse
from typing import Any

from rccvrptw.cli.arguments import nonnegative_int, positive_float, positive_int
from rccvrptw.cli.bench import add_output_arguments

__all__ = ["register", "run"]


def register(studies: Any) -> None:
    """Add the ``robustness`` study."""
    from rccvrptw.bench.robustness import DEFAULT_INSTANCES
    from rccvrptw.simulate import DISTRIBUTIONS

    p: argparse.ArgumentParser = studies.add_parser(
        "robustness",
        help="price of robustness: nominal, budget and box plans, simulated",
        description="Plan nominal, budget (several Γ) and box plans for each instance and ε level, simulate "
        "each plan on the samples of every set, and tabulate worst-case objective against on-time rate "
        "and mean realised latency.",
    )
    p.add_argument(
        "--instances",
        nargs="+",
        default=list(DEFAULT_INSTANCES),
        metavar="NAME",
        help="Potvin-Bengio names (rc_207.4), instance files, or synthetic-N (default: %(default)s)",
    )
    p.add_argument("--data-dir", help="folder of the Potvin–Bengio rc_2*.txt files (default: the bundled copies)")
    p.add_argument("--vehicles", type=positive_int, default=6, help="fleet for TSPTW files (default 6)")
    p.add_argument("--capacity", type=positive_float, default=10.0, help="capacity for TSPTW files (default 10)")
    p.add_argument(
        "--epsilon",
        type=positive_float,
        nargs="+",
        default=[1.0, 2.0, 5.0],
        metavar="E",
        help="deviation levels ε (default 1 2 5)",
    )
    p.add_argument("--relative", action="store_true", help="read the levels as ρ, with ε = ρ·d̄ per arc")
    p.add_argument(
        "--gammas", type=positive_int, nargs="+", default=[1, 2, 3], metavar="G", help="budgets Γ (default 1 2 3)"
    )
    p.add_argument("--samples", type=positive_int, default=10_000, help="executions per plan and set (default 10000)")
    p.add_argument("--distribution", choices=DISTRIBUTIONS, default="uniform", help="deviation law (default uniform)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    p.add_argument("--time-limit", type=positive_float, default=60.0, help="seconds per solve (default 60)")
    add_output_arguments(p, "results/robustness.csv")
    p.add_argument(
        "--plot",
        metavar="PNG|DIR",
        help="also draw worst-case objective vs on-time rate and latency (a .png file, or a folder)",
    )
    p.set_defaults(func=run)


def _describe(finished: Any) -> list[str]:
    """One line per plan of the finished instance: level, set, status, objective, method, solve time."""
    lines = []
    for row in finished.rows:
        if row["sample_set"] != "box":
            continue
        obj = "-" if row["objective"] is None else f"{float(row['objective']):.2f}"
        level = f"{row['epsilon']:g}{'·d̄' if row['relative'] else ''}"
        lines.append(
            f"{row['instance']} ε={level} {row['plan']}: {row['status']} {obj} "
            f"({row['method']}, {float(row['solve_time_s']):.1f} s)"
        )
    return lines


def run(args: argparse.Namespace) -> int:
    """``rccvrptw bench robustness``; returns the exit code."""
    from rccvrptw.bench.results import ResultsWriter
    from rccvrptw.bench.robustness import COLUMNS, KEY, format_table, load_study_instance, run_study
    from rccvrptw.cli.bench import backend_of, run_sweep_command

    instances = [
        load_study_instance(s, vehicles=args.vehicles, capacity=args.capacity, directory=args.data_dir)
        for s in args.instances
    ]
    backend = backend_of(args)
    writer = ResultsWriter(args.output, COLUMNS, KEY, resume=args.resume)

    def study(**how: Any) -> None:
        run_study(
            instances,
            args.epsilon,
            args.gammas,
            relative=args.relative,
            samples=args.samples,
            distribution=args.distribution,
            seed=args.seed,
            time_limit=args.time_limit,
            writer=writer,
            **how,
        )

    code = run_sweep_command(args, study, _describe, backend=backend, title="bench robustness")
    if code is not None:
        return code
    rows = writer.rows()
    print(format_table(rows))
    print(f"wrote {args.output} ({len(rows)} rows)")
    if args.plot:
        from rccvrptw.plotting.robustness import save_robustness_figure

        print(f"wrote {save_robustness_figure(rows, args.plot)}")
    return 0
