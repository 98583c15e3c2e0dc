"""``rccvrptw bench paper | rc2``: options of the scalability study (:mod:`rccvrptw.bench.paper`)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from rccvrptw.cli.arguments import comma_list, positive_float, positive_int
from rccvrptw.cli.bench import add_output_arguments
from rccvrptw.errors import InputError

__all__ = ["register", "run_paper", "run_rc2"]


def _add_common(p: argparse.ArgumentParser, *, default_output: str, default_vehicles: str) -> None:
    p.add_argument(
        "--formulations",
        type=comma_list(str, "--formulations"),
        default=["strong"],
        help="comma-separated, run side by side: MILP formulations (seed, strong, ...) and setpart "
        "(branch-and-price, method bp; 'bp' is recorded as setpart). Default strong",
    )
    p.add_argument(
        "--time-limit", type=positive_float, default=60.0, metavar="S", help="per solve, seconds (default 60)"
    )
    p.add_argument(
        "--epsilon",
        type=comma_list(float, "--epsilon"),
        default=None,
        help="comma-separated box deviations ε (default: paper 0,5; rc2 0)",
    )
    p.add_argument(
        "--vehicles",
        type=comma_list(positive_int, "--vehicles"),
        default=None,
        help=f"comma-separated fleet sizes K (default {default_vehicles})",
    )
    p.add_argument("--capacity", type=positive_float, help="capacity of every vehicle (default: the study's rule)")
    p.add_argument("--threads", type=positive_int, help="solver threads")
    p.add_argument(
        "--warm-start",
        choices=("auto", "construct", "hgs", "none"),
        default="auto",
        help="initial plan (default auto: see `rccvrptw solve --help`; none for the seed model)",
    )
    p.add_argument("--data-dir", help="folder of the Potvin–Bengio rc_2*.txt files (default: the bundled copies)")
    add_output_arguments(p, default_output)
    p.add_argument("--plot", metavar="DIR", help="write the study's figures as PNG files into DIR")


def register(studies: Any) -> None:
    """Add the ``paper`` and ``rc2`` studies to ``rccvrptw bench``."""
    from rccvrptw.bench.generate import REGIMES

    p = studies.add_parser(
        "paper",
        help="the seed paper's scalability study (A: synthetic n=11, B: five RC2 instances)",
        description="Study A: synthetic n=11 instances, K in {2,4,6,8,10}, c=ceil(2n/K), 10 per K and "
        "window regime. Study B: rc_204.3, rc_207.4, rc_205.1, rc_203.1, rc_202.1 with K=6, c=10. "
        "Each at eps 0 and 5.",
    )
    _add_common(p, default_output="results/bench_paper.csv", default_vehicles="A: 2,4,6,8,10; B: 6")
    p.add_argument("--part", choices=("A", "B", "AB"), default="AB", help="which part to run (default both)")
    p.add_argument("--seeds", type=positive_int, default=10, help="instances per K and regime in A (default 10)")
    p.add_argument("--customers", type=positive_int, default=11, help="customers per instance in A (default 11)")
    p.add_argument(
        "--regimes",
        type=comma_list(str, "--regimes"),
        default=list(REGIMES),
        help="window regimes in A (default tight,loose)",
    )
    p.add_argument(
        "--instances", type=comma_list(str, "--instances"), help="RC2 instances for B (default the paper's five)"
    )
    p.set_defaults(func=run_paper)

    q = studies.add_parser(
        "rc2",
        help="all 30 Potvin–Bengio RC2 instances (K=6, c=10 by default)",
        description="Every rc_2*.txt Potvin–Bengio instance with K vehicles of capacity c.",
    )
    _add_common(q, default_output="results/bench_rc2.csv", default_vehicles="6")
    q.add_argument("--instances", type=comma_list(str, "--instances"), help="instance names (default all 30)")
    q.set_defaults(func=run_rc2)


def _num(value: Any) -> float | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _row_line(row: dict[str, Any]) -> str:
    obj, gap = _num(row.get("objective")), _num(row.get("gap"))
    return (
        f"{row['instance']:<24} K={row['vehicles']:<3} eps={row['epsilon']:<4g} {row['formulation']:<12} "
        f"{row['status']:<11} obj={'-' if obj is None else f'{obj:.2f}':<10} "
        f"gap={'-' if gap is None else f'{gap:.2e}':<9} {float(row['runtime_s']):7.2f} s"
    )


def _describe(finished: Any) -> list[str]:
    return [_row_line(row) for row in finished.rows]


def _options(args: argparse.Namespace, epsilons: list[float]) -> dict[str, Any]:
    """The :func:`rccvrptw.bench.paper.paper_sweep` options given on the command line."""
    from rccvrptw.bench.paper import check_formulations

    try:
        formulations = check_formulations(args.formulations)
    except InputError as exc:
        raise InputError(f"--formulations: {exc}") from None
    return dict(
        formulations=formulations,
        epsilons=epsilons,
        time_limit=args.time_limit,
        threads=args.threads,
        warm_start=args.warm_start,
    )


def _sweep(args: argparse.Namespace, cases: list[Any], study: str) -> int:
    """Run the sweep (``--jobs`` / ``--dask``, with progress) into ``--output``, then summarise and plot."""
    from rccvrptw.bench.paper import COLUMNS, KEY
    from rccvrptw.bench.results import ResultsWriter
    from rccvrptw.bench.sweep import run_sweep
    from rccvrptw.cli.bench import backend_of, run_sweep_command

    backend = backend_of(args)
    writer = ResultsWriter(args.output, COLUMNS, KEY, resume=args.resume)

    def study_call(**how: Any) -> None:
        run_sweep(cases, writer=writer, threads=args.threads or 1, **how)

    code = run_sweep_command(args, study_call, _describe, backend=backend, title=f"bench {study}")
    return code if code is not None else _finish(args, writer, study)


def _finish(args: argparse.Namespace, writer: Any, study: str) -> int:
    from rccvrptw.bench.paper import summarize

    rows: list[dict[str, Any]] = [dict(r) for r in writer.rows()]
    if not rows:
        print("no rows")
        return 1
    print()
    print(summarize(rows))
    print(f"\nresults: {writer.path}")
    if args.plot:
        from rccvrptw.plotting.bench import save_bench_figures

        for path in save_bench_figures(rows, args.plot, prefix=study):
            print(f"wrote {path}")
    return 0


def _paper_a_cases(args: argparse.Namespace) -> Any:
    from rccvrptw.bench.generate import REGIMES, paper_capacity
    from rccvrptw.bench.paper import paper_cases

    unknown = [r for r in args.regimes if r not in REGIMES]
    if unknown:
        raise InputError(f"--regimes: unknown {', '.join(unknown)}; choose from {', '.join(REGIMES)}")
    vehicles = args.vehicles or [2, 4, 6, 8, 10]
    cap = None if args.capacity is None else int(args.capacity)
    for k in vehicles:
        c = paper_capacity(args.customers, k) if cap is None else cap
        if c * k < args.customers:
            raise InputError(f"--vehicles {k} with capacity {c} cannot carry {args.customers} customers")
    return paper_cases(
        customers=args.customers, vehicles=vehicles, seeds=args.seeds, regimes=args.regimes, capacity=cap
    )


def run_paper(args: argparse.Namespace) -> int:
    """``rccvrptw bench paper``."""
    from rccvrptw.bench.paper import PAPER_RC2, paper_sweep, rc2_cases

    options = _options(args, args.epsilon if args.epsilon is not None else [0.0, 5.0])
    cases_a = _paper_a_cases(args) if "A" in args.part else []
    cases_b = (
        rc2_cases(
            args.instances or PAPER_RC2,
            directory=args.data_dir,
            vehicles=args.vehicles or [6],
            capacity=args.capacity or 10.0,
            study="B",
        )
        if "B" in args.part
        else []
    )
    return _sweep(args, paper_sweep([*cases_a, *cases_b], **options), "paper")


def run_rc2(args: argparse.Namespace) -> int:
    """``rccvrptw bench rc2``."""
    from rccvrptw.bench.paper import paper_sweep, rc2_cases

    options = _options(args, args.epsilon if args.epsilon is not None else [0.0])
    cases = rc2_cases(
        args.instances,
        directory=args.data_dir,
        vehicles=args.vehicles or [6],
        capacity=args.capacity or 10.0,
        study="rc2",
    )
    return _sweep(args, paper_sweep(cases, **options), "rc2")
