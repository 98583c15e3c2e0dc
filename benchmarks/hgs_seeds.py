"""How close the construction's seeds come to feasible on a scale instance with tight windows.

Usage::

    python benchmarks/hgs_seeds.py N LAYOUT [SEEDS]
    python benchmarks/hgs_seeds.py 1000 clustered 16

For ``k = 0 .. SEEDS−1`` (default: the default of ``constructed``, 8): the ``k``-th seed of
``rccvrptw.hgs.search.constructed`` on ``scale_instance(N, layout=LAYOUT,
windows="tight")``, with the search's starting penalties, then one local search from it (no
time limit, so no timing is involved): one line per seed with the customers the route building
left over, the time warp and capacity excess of the seed, and those after the search (docs/hgs.md,
"First feasible plan at scale").
"""

from __future__ import annotations

import sys

import numpy as np

from rccvrptw.bench.scale import scale_instance
from rccvrptw.hgs import compile_kernels, search_instance
from rccvrptw.hgs.construction import nearest_feasible_routes
from rccvrptw.hgs.params import PenaltyParams, SearchParams
from rccvrptw.hgs.penalty import PenaltyManager
from rccvrptw.hgs.search import LocalSearch, individual, seed_settings


def main(argv: list[str]) -> int:
    if len(argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    n, layout = int(argv[0]), argv[1]
    seeds = int(argv[2]) if len(argv) == 3 else SearchParams.constructed
    compile_kernels()
    inst = search_instance(scale_instance(n, layout=layout, windows="tight", seed=0))
    cost = PenaltyManager.for_instance(inst, PenaltyParams()).cost_evaluator()
    search = LocalSearch(inst, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for k in range(seeds):
        settings = seed_settings(inst, k, rng)
        tour = np.zeros(n, dtype=np.int64)
        rlen = np.zeros(inst.num_slots, dtype=np.int64)
        left = nearest_feasible_routes(inst, *settings, tour, rlen)
        seed = individual(inst, tour, rlen, cost)
        after = search(seed, cost)
        print(
            f"{layout} n={n} seed {k} (urgency {settings.urgency}, vehicles {settings.vehicles} of "
            f"{inst.num_slots}): left over {left}; seed warp {seed.warp:.1f} excess {seed.excess:.1f}; "
            f"after search warp {after.warp:.1f} excess {after.excess:.1f}{' feasible' if after.feasible else ''}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
