"""Branch-and-price against the strong MILP under a budget of uncertainty Γ (issue 14).

Usage::

    python benchmarks/bp_budget.py OUT.csv [--budgets 1,2,3] [--methods bp,milp] [--time-limit S]
        [--instances rc_201.1,rc_202.1,...] [--resume]

Solves every Potvin–Bengio instance (K = 6 vehicles of capacity 10, ε̂ = 5) at each budget
``Γ`` with each method, one solve at a time in this process, as ``rccvrptw solve FILE
--vehicles 6 --capacity 10 --epsilon 5 --budget G --method M --threads 1 --time-limit S``
does (warm start ``auto``: the construct heuristic at this size), and writes one CSV row per
solve (atomically, after every row): status, objective, bound, runtime, and for bp the nodes,
columns and labels. Objectives of the two methods are compared when both prove optimality.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path

import rccvrptw as rc
from rccvrptw.bench.instances import rc2_names, read_rc2
from rccvrptw.io.atomic import atomic_write_text

FIELDS = (
    "instance",
    "n",
    "budget",
    "method",
    "status",
    "objective",
    "bound",
    "runtime_s",
    "time_limit",
    "nodes",
    "columns",
    "labels",
)


def _rows(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _write(path: Path, rows: list[dict[str, object]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def solve_one(name: str, budget: int, method: str, time_limit: float) -> dict[str, object]:
    """One solve, as the command line runs it; its CSV row."""
    data = read_rc2(name, vehicles=6, capacity=10).replace(epsilon=5.0, budget=budget)
    res = rc.solve(data, method, time_limit=time_limit, threads=1)
    info = res.info
    return {
        "instance": name,
        "n": data.num_customers,
        "budget": budget,
        "method": method,
        "status": res.status,
        "objective": "" if res.objective is None else repr(res.objective),
        "bound": "" if res.bound is None else repr(res.bound),
        "runtime_s": f"{res.runtime_s:.4f}",
        "time_limit": time_limit,
        "nodes": getattr(info, "nodes", ""),
        "columns": getattr(info, "columns", ""),
        "labels": getattr(info, "labels", ""),
    }


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("output", type=Path)
    p.add_argument("--budgets", default="1,2,3")
    p.add_argument("--methods", default="bp,milp")
    p.add_argument("--time-limit", type=float, default=60.0)
    p.add_argument("--instances", default=None, help="comma-separated names (default all 30)")
    p.add_argument("--resume", action="store_true", help="keep the CSV's rows and skip them")
    args = p.parse_args(argv)
    names = args.instances.split(",") if args.instances else list(rc2_names())
    budgets = [int(g) for g in args.budgets.split(",")]
    methods = args.methods.split(",")
    rows: list[dict[str, object]] = list(_rows(args.output)) if args.resume else []
    done = {(r["instance"], int(r["budget"]), r["method"]) for r in rows}
    for name in names:
        for budget in budgets:
            for method in methods:
                if (name, budget, method) in done:
                    continue
                row = solve_one(name, budget, method, args.time_limit)
                rows.append(row)
                _write(args.output, rows)
                print(
                    f"{name:9} Γ={budget} {method:5} {row['status']:9} {row['objective']:>20} {row['runtime_s']:>9} s",
                    flush=True,
                )


if __name__ == "__main__":
    main(sys.argv[1:])
