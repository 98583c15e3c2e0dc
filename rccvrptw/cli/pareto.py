"""``rccvrptw pareto``: the front of two objective terms (:func:`rccvrptw.pareto.pareto`).

The CSV is rewritten atomically after every new point, so an interrupted run leaves the
front found so far; ``--plans DIR`` writes each point's plan as JSON beside it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rccvrptw.cli.common import add_instance_arguments, load_instance, positive_float, positive_int

__all__ = ["register", "run"]


def register(sub: Any) -> None:
    """Add the ``pareto`` subcommand."""
    p: argparse.ArgumentParser = sub.add_parser(
        "pareto",
        help="the Pareto front of two objective terms (e.g. latency against idle time)",
        description="The front of two terms, both minimised: exact (ε-constraint on branch-and-price or the "
        "MILP, every point proven) for instances they solve, weighted sums on HGS beyond (approximate). "
        "Exit 0 with at least one point, 1 without, 2 on bad input.",
    )
    add_instance_arguments(p)
    p.add_argument(
        "--objectives",
        default="latency,idle",
        metavar="F1,F2",
        help="two of latency, idle, distance, duration; or latency,epsilon for the price of robustness "
        "(default latency,idle)",
    )
    p.add_argument(
        "--points",
        type=_points,
        metavar="N",
        help="exact fronts: N points (both ends and N-2 limits between; default: every point); "
        "weighted sums: N weights (default 11)",
    )
    p.add_argument(
        "--within",
        type=positive_float,
        metavar="FRACTION",
        help="exact fronts: only points whose first objective is at most (1 + FRACTION) times its optimum, "
        "e.g. 0.05 (the far end is not solved for)",
    )
    p.add_argument("--values", metavar="E1,E2,...", help="the ε values of a latency,epsilon front")
    p.add_argument(
        "--method",
        choices=("auto", "bp", "milp", "enumerate", "hgs"),
        default="auto",
        help="auto: the exact method where it applies, HGS beyond 150 customers",
    )
    p.add_argument("--time-limit", type=positive_float, metavar="S", help="seconds for the whole front")
    p.add_argument("--output", metavar="FRONT.csv", help="write the front (rewritten after every point)")
    p.add_argument("--plans", metavar="DIR", help="write each point's plan as DIR/point_K.json")
    p.add_argument("--plot", metavar="FRONT.png", help="draw the front into FILE (format from the extension)")
    p.add_argument("--quiet", action="store_true", help="print only the summary line")
    p.set_defaults(func=run)


def _points(text: str) -> int:
    value = positive_int(text)
    if value < 2:
        raise argparse.ArgumentTypeError(f"expected an integer >= 2, got {text!r}")
    return value


def _values(text: str | None) -> list[float] | None:
    from rccvrptw.errors import InputError

    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--values {text!r}: expected numbers separated by commas, e.g. 0,2.5,5") from None


def run(args: argparse.Namespace) -> int:
    """Run ``pareto``; returns the exit code."""
    from rccvrptw.errors import InputError
    from rccvrptw.pareto import Front, pareto

    objectives = tuple(name.strip() for name in args.objectives.split(","))
    if args.plot:
        from rccvrptw.plotting import figure_format

        figure_format(args.plot)  # a bad extension fails before the front, not after
    for name in (args.output, args.plans):
        if name is not None and not Path(name).parent.is_dir() and Path(name).parent != Path(""):
            raise InputError(f"{name}: the folder {Path(name).parent} does not exist")
    data = load_instance(args)

    def saved(front: Front) -> None:
        _write(front, args)

    front = pareto(
        data,
        objectives,
        points=args.points,
        values=_values(args.values),
        within=args.within,
        method=args.method,
        time_limit=args.time_limit,
        on_point=saved if (args.output or args.plans) else None,
    )
    _write(front, args)
    table = front.to_frame()
    if not args.quiet and len(table):
        shown = [*front.objectives, "proven", "status", "runtime_s"]
        print(table[shown].to_string(index=False))
    print(_summary(front))
    for message in front.messages:
        print(f"  {message}", file=sys.stderr)
    if args.plot:
        _plot(front, args.plot, quiet=args.quiet)
    return 0 if front.points else 1


def _summary(front: Any) -> str:
    proven = sum(p.proven for p in front.points)
    kind = "exact (ε-constraint)" if front.exact else "approximate (weighted sums)"
    state = "complete" if front.complete else "incomplete (stopped early)"
    return (
        f"front {front.objectives[0]} vs {front.objectives[1]}: {len(front.points)} points, {proven} proven, "
        f"{kind} on {front.method}, {state}, {front.runtime_s:.1f} s"
    )


def _write(front: Any, args: argparse.Namespace) -> None:
    """The CSV and the plans of ``front`` (each file written atomically)."""
    from rccvrptw.io import write_solution
    from rccvrptw.io.atomic import atomic_write_text

    if args.output:
        atomic_write_text(args.output, front.to_frame().to_csv(index=False))
    if args.plans:
        folder = Path(args.plans)
        folder.mkdir(parents=True, exist_ok=True)
        for k, point in enumerate(front.points):
            doc = point.result.to_dict()
            doc["instance_file"] = str(args.instance)
            doc["front_point"] = k
            write_solution(doc, folder / f"point_{k}.json")
        for stale in folder.glob("point_*.json"):  # points the front no longer has (renumbered)
            index = stale.stem.removeprefix("point_")
            if index.isdigit() and int(index) >= len(front.points):
                stale.unlink()


def _plot(front: Any, path: str, *, quiet: bool) -> None:
    from rccvrptw.plotting import save_front_figure

    if not front.points:
        print(f"no point on the front: {path} not written", file=sys.stderr)
        return
    save_front_figure(front.to_frame(), front.objectives, path)
    if not quiet:
        print(f"wrote {path}")
