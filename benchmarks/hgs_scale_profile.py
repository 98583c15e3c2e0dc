"""Local-search time and offspring per second of the hybrid genetic search, between two checkouts.

Usage::

    git worktree add /tmp/old 4447342          # or any other revision
    python benchmarks/hgs_scale_profile.py search /tmp/old 100,200,500,1000,2000
    python benchmarks/hgs_scale_profile.py offspring /tmp/old 20

``search``: on ``large_instance(n)`` of :mod:`rccvrptw.bench.hgs`, one local search from
``Split`` of a random giant tour, repeated (5 runs up to n = 500, 3 beyond), with the old
checkout, then with this one: the median CPU time, the mean objective reached and the move
evaluations per search. ``offspring``: ``solve(data, "hgs", time_limit=S, seed=s)`` for seeds
1 and 2 on ``large_instance(100)`` and Solomon R101 with 20 vehicles: offspring per second and
the objective. Each checkout runs in its own process (its numba cache warmed first); compare
ratios within one run (docs/hgs.md, "Speed at scale").
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

SEARCH = r"""
import inspect, json, sys, time
import numpy as np
from rccvrptw.bench.hgs import large_instance
from rccvrptw.hgs import LocalSearch, PenaltyManager, Split, compile_kernels, search_instance
from rccvrptw.hgs.params import SolveParams
compile_kernels()
n = int(sys.argv[1])
data = large_instance(n, seed=0)
comp = SolveParams()
inst = search_instance(data, comp.neighbourhood)
cost = PenaltyManager.for_instance(inst, comp.penalty).cost_evaluator()
rng = np.random.default_rng(0)
split = Split(inst, comp.search.split_load_factor)
if "partners" in inspect.signature(LocalSearch).parameters:
    search = LocalSearch(inst, rng, True, partners=comp.neighbourhood.swap_star_routes)
else:  # checkouts before SWAP* partners
    search = LocalSearch(inst, rng, True)
runs = 5 if n <= 500 else 3
starts = [split(rng.permutation(np.arange(1, n + 1, dtype=np.int64)), cost) for _ in range(runs)]
times, objectives = [], []
for start in starts:
    t0 = time.process_time()
    out = search(start, cost)
    times.append(time.process_time() - t0)
    objectives.append(out.objective)
print(json.dumps(dict(K=data.num_vehicles, cpu_s=float(np.median(times)), objective=float(np.mean(objectives)),
                      moves=search.move_evaluations / runs)))
"""

OFFSPRING = r"""
import json, sys
from rccvrptw import read_instance, solve
from rccvrptw.bench.hgs import large_instance
from rccvrptw.hgs import compile_kernels
compile_kernels()
name, seconds, seed = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
data = large_instance(100, seed=0) if name == "large100" else read_instance(name, vehicles=20)
res = solve(data, "hgs", time_limit=seconds, seed=seed)
info = res.info
print(json.dumps(dict(offspring_per_s=info.iterations / res.runtime_s, local_searches=info.local_searches,
                      objective=res.objective)))
"""


def _run(root: Path, code: str, *args: str) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(root)}
    out = subprocess.run(
        [sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=True, cwd=root
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str]) -> None:
    what, old = argv[0], Path(argv[1]).resolve()
    checkouts = (("old", old), ("new", HERE))
    if what == "search":
        for label, root in checkouts:
            for n in argv[2].split(","):
                row = _run(root, SEARCH, n)
                print(f"{label} n={n} " + " ".join(f"{k}={v:.4g}" for k, v in row.items()), flush=True)
        return
    seconds = argv[2]
    r101 = str(HERE / "benchmarks" / "solomon" / "R101.txt")
    for label, root in checkouts:
        for name in ("large100", r101):
            for seed in ("1", "2"):
                row = _run(root, OFFSPRING, name, seconds, seed)
                shown = "large_instance(100)" if name == "large100" else "R101"
                print(f"{label} {shown} seed={seed} " + " ".join(f"{k}={v:.6g}" for k, v in row.items()), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
