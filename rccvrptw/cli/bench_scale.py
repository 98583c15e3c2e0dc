"""``rccvrptw bench scale``: options of the HGS scale study (:mod:`rccvrptw.bench.scale`)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rccvrptw.cli.arguments import comma_list, nonnegative_int
from rccvrptw.cli.bench import add_output_arguments, as_number

__all__ = ["HELP_DEFAULTS", "register", "run_scale"]


#: The study's defaults as the help states them (``rccvrptw.bench.scale`` is imported only when
#: the study runs; a test checks that they agree).
HELP_DEFAULTS = {
    "sizes": "100,200,500,1000,2000",
    "layouts": "random,clustered",
    "windows": "tight,wide,none",
    "checkpoints": "10,30,60,120",
}


def register(studies: Any) -> None:
    """Add the ``scale`` study to ``rccvrptw bench``."""
    p = studies.add_parser(
        "scale",
        help="HGS from 100 to 2000 customers (generated CCVRPTW and CCVRP) against OR-Tools",
        description="Generated instances (every size x layout x window regime x instance seed), one HGS run per "
        "seed with the last checkpoint as its time limit (objective at every checkpoint, time per local search, "
        "iterations per second, time to a feasible plan, peak memory), and OR-Tools with each checkpoint as its "
        "time limit. Each solver run happens in a fresh process.",
    )
    p.add_argument("--sizes", type=comma_list(int, "--sizes"), help=f"customers (default {HELP_DEFAULTS['sizes']})")
    p.add_argument("--layouts", type=comma_list(str, "--layouts"), help=f"default {HELP_DEFAULTS['layouts']}")
    p.add_argument("--windows", type=comma_list(str, "--windows"), help=f"default {HELP_DEFAULTS['windows']}")
    p.add_argument(
        "--instance-seeds", type=comma_list(int, "--instance-seeds"), default=[0], help="instance seeds (default 0)"
    )
    p.add_argument("--seeds", type=comma_list(int, "--seeds"), default=[0], help="HGS seeds per instance (default 0)")
    p.add_argument(
        "--checkpoints",
        type=comma_list(float, "--checkpoints"),
        help="increasing seconds: objective recorded at each, the last is the HGS time limit, each one an "
        f"OR-Tools time limit (default {HELP_DEFAULTS['checkpoints']})",
    )
    p.add_argument(
        "--ls-runs",
        type=nonnegative_int,
        default=3,
        help="local searches from a random plan timed per HGS run (default 3; 0: none)",
    )
    p.add_argument(
        "--crossover",
        default="auto",
        help="HGS crossover: auto (SREX from 200 customers on), ox or srex (default auto); one per results file",
    )
    p.add_argument("--no-ortools", action="store_true", help="HGS only (OR-Tools needs the bench extra)")
    add_output_arguments(p, "results/bench_scale.csv")
    p.set_defaults(func=run_scale)


def _line(row: dict[str, Any]) -> str:
    seed = "" if row["seed"] is None else f" seed={row['seed']}"
    return (
        f"{row['instance']} {row['solver']}{seed} t={row['time_limit']:g}s {row['status']} "
        f"objective={as_number(row['objective']):.1f}"
    )


def run_scale(args: argparse.Namespace) -> int:
    """``rccvrptw bench scale``."""
    from rccvrptw.bench import scale
    from rccvrptw.bench.results import ResultsWriter
    from rccvrptw.bench.sweep import run_sweep
    from rccvrptw.cli.bench import backend_of, run_sweep_command

    def sweep_of(ortools: bool) -> list[Any]:
        return scale.scale_sweep(
            sizes=args.sizes or scale.SIZES,
            layouts=args.layouts or scale.LAYOUTS,
            windows=args.windows or tuple(scale.WINDOWS),
            instance_seeds=args.instance_seeds,
            seeds=args.seeds,
            checkpoints=args.checkpoints or scale.CHECKPOINTS,
            ortools=ortools,
            ls_runs=args.ls_runs,
            crossover=args.crossover,
        )

    sweep = sweep_of(False)  # bad options are errors before any warning, and before the results file is touched
    note = "not run: --no-ortools" if args.no_ortools else None
    if not args.no_ortools:
        if scale.ortools_available():
            sweep = sweep_of(True)
        else:
            note = "OR-Tools is not installed: pip install 'rccvrptw[bench]'"
            print(f"rccvrptw: warning: {note}; running HGS only", file=sys.stderr)
    backend = backend_of(args)
    writer = ResultsWriter(args.output, scale.SCALE_COLUMNS, scale.SCALE_KEY, resume=args.resume)
    scale.check_resumed(writer.rows(), args.crossover)

    def study(**how: Any) -> None:
        run_sweep(sweep, writer=writer, **how)

    def describe(finished: Any) -> list[str]:
        return [_line(row) for row in finished.rows]

    code = run_sweep_command(args, study, describe, backend=backend, title="bench scale")
    if code is not None:
        return code
    wanted = {writer.key_of(k) for case in sweep for k in case.keys}
    rows = [r for r in writer.rows() if writer.key_of(r) in wanted]
    print(scale.summarize_scale(rows, ortools_note=note))
    return 0
