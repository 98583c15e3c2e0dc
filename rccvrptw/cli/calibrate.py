"""``rccvrptw calibrate SAMPLES.csv``: nominal travel times and ε from observed traversals."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register", "run"]


def _level(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}") from None
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"must be in (0, 1], got {text}")
    return value


def register(sub: Any) -> None:
    """Add the ``calibrate`` subcommand."""
    from rccvrptw.calibration import CALIBRATION_METHODS
    from rccvrptw.cli.arguments import positive_int

    p: argparse.ArgumentParser = sub.add_parser(
        "calibrate",
        help="estimate nominal travel times and ε from observed traversals",
        description="Read a CSV of traversals (columns origin, destination, travel_time; node ids as in "
        "the instance file) and write the nominal matrix (mean per arc) and ε (largest absolute deviation, "
        "or a quantile of it) as JSON, readable by --epsilon-matrix.",
    )
    p.add_argument("samples", metavar="SAMPLES.csv", help="traversal log with origin,destination,travel_time")
    p.add_argument("--output", metavar="FILE.json", required=True, help="write the calibration here (atomically)")
    p.add_argument(
        "--method", choices=CALIBRATION_METHODS, default="max", help="ε = max |deviation| (default) or a quantile"
    )
    p.add_argument("--quantile", type=_level, default=0.95, help="level for --method quantile (default 0.95)")
    p.add_argument(
        "--min-samples", type=positive_int, default=2, metavar="N", help="least traversals per arc (default 2)"
    )
    p.add_argument("--sep", default=",", help="CSV field separator (default ',')")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``calibrate``; returns the exit code."""
    import numpy as np

    from rccvrptw.calibration import calibrate, read_samples
    from rccvrptw.io.atomic import atomic_write_text

    samples = read_samples(args.samples, sep=args.sep)
    cal = calibrate(samples, method=args.method, quantile=args.quantile, min_samples=args.min_samples)
    atomic_write_text(args.output, cal.to_json())
    off = ~np.eye(cal.num_nodes, dtype=bool)
    how = "max |deviation|" if cal.method == "max" else f"{cal.quantile:g} quantile of |deviation|"
    print(
        f"calibrated {cal.num_nodes} nodes, {int(off.sum())} arcs from {len(samples)} traversals "
        f"({int(cal.counts[off].min())}-{int(cal.counts[off].max())} per arc)"
    )
    print(
        f"nominal travel time: mean {cal.nominal[off].mean():.4g}, range {cal.nominal[off].min():.4g}-"
        f"{cal.nominal[off].max():.4g}"
    )
    print(f"epsilon ({how}): mean {cal.epsilon[off].mean():.4g}, max {cal.epsilon[off].max():.4g}")
    print(f"wrote {args.output}")
    return 0
