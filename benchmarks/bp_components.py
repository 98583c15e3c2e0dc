"""Ablation of branch-and-price's components (issue 14): ``rccvrptw.bp.params.COMPONENTS``.

Runs ``solve(data, "bp", time_limit=S, **switches)`` on each instance with the default
components, then with each one switched in turn (off when on by default, on when off; only
the defaults: ``on``; one component: its name), one run after another in this process, and
prints one CSV row per run (``changed``: ``-name`` off, ``+name`` on)::

    python benchmarks/bp_components.py rc2 rc_206.2,rc_204.1 [TIME_LIMIT] [on]
    python benchmarks/bp_components.py vrplib PATH/CMT1.vrp:5 [TIME_LIMIT] [on]
    python benchmarks/bp_components.py solomon R101,C101 [TIME_LIMIT] [on | COMPONENT,...]

(``rc2``: Potvin–Bengio with K = 6, c = 10, ε = 0; ``vrplib``: ``path:vehicles``; ``solomon``:
the fleet of the best-known VRPTW solution, as ``rccvrptw bench solomon``.) ``THREADS=1`` in
the environment gives HiGHS one thread (as ``--threads 1``, for two runs side by side on 2
cores). Times are whole solves, the default warm start included (HGS from 50 customers on: its
plan varies with the machine's load, so compare runs of one invocation).
"""

from __future__ import annotations

import os
import sys

from rccvrptw import ProblemData, solve
from rccvrptw.bench.instances import read_rc2
from rccvrptw.bp.params import COMPONENTS, BpParams
from rccvrptw.io import read_instance


def _instances(kind: str, names: list[str]) -> list[ProblemData]:
    if kind == "rc2":
        return [read_rc2(name, vehicles=6, capacity=10) for name in names]
    if kind == "vrplib":
        out = []
        for spec in names:
            path, vehicles = spec.rsplit(":", 1)
            out.append(read_instance(path, vehicles=int(vehicles)))
        return out
    if kind == "solomon":
        from rccvrptw.bench.hgs import solomon_cases

        return list(solomon_cases(names))
    raise SystemExit(f"unknown kind {kind!r}: rc2, vrplib or solomon")


def main() -> None:
    kind, names = sys.argv[1], sys.argv[2].split(",")
    limit = float(sys.argv[3]) if len(sys.argv) > 3 else 600.0
    # "on": the defaults only; "NAME,...": the defaults, then each NAME switched; else each component
    which = sys.argv[4] if len(sys.argv) > 4 else ""
    chosen = [] if which == "on" else which.split(",") if which else list(COMPONENTS)
    unknown = sorted(set(chosen) - set(COMPONENTS))
    if unknown:
        raise SystemExit(f"unknown components {unknown}: on or some of {', '.join(COMPONENTS)}")
    flips: list[str | None] = [None, *chosen]
    defaults = BpParams()
    print(
        "instance,changed,status,objective,bound,root_bound,root_time_s,nodes,cuts,subset_row_cuts,arcs_fixed,"
        "routes_enumerated,warm_start_objective,plan_searches,plan_search_time_s,plan_search_improvements,runtime_s"
    )
    threads = {"threads": int(os.environ["THREADS"])} if os.environ.get("THREADS") else {}
    for data in _instances(kind, names):
        for flip in flips:
            switches = {name: getattr(defaults, name) != (name == flip) for name in COMPONENTS}
            r = solve(data, "bp", time_limit=limit, display=False, **switches, **threads)
            info = r.info
            changed = "none" if flip is None else ("+" if switches[flip] else "-") + flip
            print(
                f"{data.name},{changed},{r.status},{r.objective},{r.bound},{info.root_bound},{info.root_time_s},"
                f"{info.nodes},{info.cuts},{info.subset_row_cuts},{info.arcs_fixed},{info.routes_enumerated},"
                f"{info.warm_start_objective},{info.plan_searches},{info.plan_search_time_s:.2f},"
                f"{info.plan_search_improvements},{r.runtime_s:.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
