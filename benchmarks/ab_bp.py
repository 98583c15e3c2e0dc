"""A/B of branch-and-price between two checkouts, one process at a time.

Usage::

    git worktree add /tmp/old a6e1ac9          # or any other revision
    python benchmarks/ab_bp.py /tmp/old 2 rc_202.1,rc_204.2 [--epsilon 0,5] [--budget G]

Runs ``solve(data, "bp", threads=1)`` on each Potvin–Bengio instance (K = 6, c = 10) at each
ε, with the old checkout and with this one in fresh processes (the kernels loaded first on
rc_207.4), alternating which goes first from round to round, and prints per run whether both
took the same path (objective to the last bit, labels, nodes), their pricing times and wall
times, then the totals. Compare ratios within one run.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

CODE = r"""
import json, sys
import rccvrptw as rc
from rccvrptw.bench.instances import read_rc2
rc.solve(read_rc2("rc_207.4", vehicles=6, capacity=10), "bp", threads=1)  # load the kernels
name, eps, budget = sys.argv[1], float(sys.argv[2]), sys.argv[3]
data = read_rc2(name, vehicles=6, capacity=10).replace(epsilon=eps)
if budget != "none":
    data = data.replace(budget=int(budget))
res = rc.solve(data, "bp", threads=1)
info = res.info
print(json.dumps(dict(objective=res.objective.hex(), time=res.runtime_s, pricing=info.pricing_time_s,
                      labels=info.labels, nodes=info.nodes)))
"""


def run(root: Path, name: str, epsilon: float, budget: str) -> dict[str, object]:
    """One solve in a fresh process of the checkout at ``root``."""
    out = subprocess.run(
        [sys.executable, "-c", CODE, name, str(epsilon), budget],
        capture_output=True,
        text=True,
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        check=True,
    )
    row: dict[str, object] = json.loads(out.stdout.strip().splitlines()[-1])
    return row


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("old", type=Path)
    p.add_argument("rounds", type=int)
    p.add_argument("instances")
    p.add_argument("--epsilon", default="0,5")
    p.add_argument("--budget", default="none")
    args = p.parse_args(argv)
    sides = {"old": args.old.resolve(), "new": HERE}
    cases = [(name, float(e)) for name in args.instances.split(",") for e in args.epsilon.split(",")]
    pricing = {side: 0.0 for side in sides}
    wall = {side: 0.0 for side in sides}
    for rnd in range(args.rounds):
        order = list(sides) if rnd % 2 == 0 else list(reversed(sides))
        for name, eps in cases:
            rows = {side: run(sides[side], name, eps, args.budget) for side in order}
            old, new = rows["old"], rows["new"]
            same = all(old[k] == new[k] for k in ("objective", "labels", "nodes"))
            for side, row in rows.items():
                pricing[side] += float(row["pricing"])  # type: ignore[arg-type]
                wall[side] += float(row["time"])  # type: ignore[arg-type]
            print(
                f"{rnd} {name:9} ε={eps:g} same path {same}  labels {new['labels']}  nodes {new['nodes']}  "
                f"pricing old {old['pricing']:.3f} new {new['pricing']:.3f} s  wall old {old['time']:.2f} "
                f"new {new['time']:.2f} s",
                flush=True,
            )
    print(
        f"totals: pricing old {pricing['old']:.3f} new {pricing['new']:.3f} s "
        f"(× {pricing['new'] / pricing['old']:.3f}); wall old {wall['old']:.2f} new {wall['new']:.2f} s "
        f"(× {wall['new'] / wall['old']:.3f})"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
