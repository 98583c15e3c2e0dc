"""A/B of the hybrid genetic search between two checkouts, one process at a time.

Usage::

    git worktree add /tmp/old 5c83c6e          # or any other revision
    python benchmarks/ab_hgs.py /tmp/old 10 RC101 R201

Runs ``solve(data, "hgs", time_limit=S, seed=0)`` on each Solomon instance with the old
checkout, then with this one, and prints move evaluations per second, offspring and the
objective. Compare ratios within one run; the machine should be otherwise idle.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

CODE = r"""
import json, sys
from rccvrptw import solve
from rccvrptw.io import read_instance
res = solve(read_instance(sys.argv[1]), "hgs", time_limit=float(sys.argv[2]), seed=0)
info = getattr(res, "info", None)
if info is not None:
    row = dict(iterations=info.iterations, mps=info.move_evaluations_per_s)
else:  # checkouts before the typed result information
    row = dict(iterations=res.extra["iterations"], mps=res.extra["move_evaluations_per_s"])
print(json.dumps(dict(objective=res.objective, **row)))
"""


def main(argv: list[str]) -> None:
    old, seconds, instances = Path(argv[0]).resolve(), argv[1], argv[2:]
    for name in instances:
        path = HERE / "benchmarks" / "solomon" / f"{name}.txt"
        for label, root in (("old", old), ("new", HERE)):
            out = subprocess.run(
                [sys.executable, "-c", CODE, str(path), seconds],
                capture_output=True,
                text=True,
                cwd=root,
                env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
                check=True,
            )
            row = json.loads(out.stdout.strip().splitlines()[-1])
            print(
                f"{name:8} {label}  {row['mps'] / 1e6:6.2f} M moves/s  {row['iterations']:6d} offspring  "
                f"objective {row['objective']}"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
