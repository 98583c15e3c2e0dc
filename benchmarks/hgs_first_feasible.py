"""Time to the first feasible plan of HGS on a scale instance with tight windows (1000 customers by default).

Usage::

    python benchmarks/hgs_first_feasible.py LAYOUT SECONDS SEED [OPTIONS_JSON [MOVED_SHARE]]
    python benchmarks/hgs_first_feasible.py random 30 0 '{"initial_time_share": 0.05}'
    python benchmarks/hgs_first_feasible.py random 30 0 '{}' 1.0
    CUSTOMERS=2000 python benchmarks/hgs_first_feasible.py clustered 60 0

One run of ``solve(scale_instance(N, layout=LAYOUT, windows="tight"), "hgs",
time_limit=SECONDS, seed=SEED, **OPTIONS)`` (kernels loaded from numba's cache first), printed
as one line: the options, the seconds of search to the first feasible plan (``nan``: none),
the objective, the offspring and offspring per second (docs/hgs.md, "SREX at scale").
``MOVED_SHARE`` replaces :data:`rccvrptw.hgs.crossover.MOVED_SHARE` for the run (how many
routes SREX may move). ``N`` is 1000, or the environment variable ``CUSTOMERS``.
"""

from __future__ import annotations

import json
import os
import sys

from rccvrptw import solve
from rccvrptw.bench.scale import scale_instance
from rccvrptw.hgs import HgsInfo, compile_kernels, crossover


def main(argv: list[str]) -> int:
    if len(argv) not in (3, 4, 5):
        print(__doc__, file=sys.stderr)
        return 2
    layout, seconds, seed = argv[0], float(argv[1]), int(argv[2])
    options = json.loads(argv[3]) if len(argv) >= 4 else {}
    if len(argv) == 5:
        crossover.MOVED_SHARE = float(argv[4])
    compile_kernels()
    n = int(os.environ.get("CUSTOMERS", "1000"))
    data = scale_instance(n, layout=layout, windows="tight", seed=0)
    res = solve(data, "hgs", time_limit=seconds, seed=seed, **options)
    info = res.info
    assert isinstance(info, HgsInfo)
    print(
        f"{layout} n={n} limit={seconds:g}s seed={seed} {options} moved_share={crossover.MOVED_SHARE:g} "
        f"feasible_s={info.time_to_feasible_s:.2f} "
        f"objective={res.objective} offspring={info.iterations} per_s={info.iterations / res.runtime_s:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
