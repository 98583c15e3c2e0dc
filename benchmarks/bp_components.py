"""Ablation of branch-and-price's components (issue 14): cuts, subset-row cuts, completion bounds, arc fixing, diving.

Runs ``solve(data, "bp", time_limit=S, **switches)`` on each instance with every component on,
then with each one off in turn (or only with all on: ``on``), one run after another in this
process, and prints one CSV row per run::

    python benchmarks/bp_components.py rc2 rc_206.2,rc_204.1 [TIME_LIMIT] [on]
    python benchmarks/bp_components.py vrplib PATH/CMT1.vrp:5 [TIME_LIMIT] [on]
    python benchmarks/bp_components.py solomon R101,C101 [TIME_LIMIT] [on | COMPONENT,...]

(a list of components switches off only those, in turn, after the run with every one on;
``rc2``: Potvin–Bengio with K = 6, c = 10, ε = 0; ``vrplib``: ``path:vehicles``; ``solomon``:
the fleet of the best-known VRPTW solution, as ``rccvrptw bench solomon``.) Times are whole
solves, the default warm start included (HGS from 50 customers on: its plan varies with the
machine's load, so compare runs of one invocation).
"""

from __future__ import annotations

import sys

from rccvrptw import ProblemData, solve
from rccvrptw.bench.instances import read_rc2
from rccvrptw.io import read_instance

COMPONENTS = ("capacity_cuts", "subset_row_cuts", "completion_bounds", "arc_fixing", "diving")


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
    if sys.argv[4:] == ["on"]:
        offs: list[str | None] = [None]
    else:
        chosen = sys.argv[4].split(",") if len(sys.argv) > 4 else list(COMPONENTS)
        unknown = sorted(set(chosen) - set(COMPONENTS))
        if unknown:
            raise SystemExit(f"unknown components {unknown}: {', '.join(COMPONENTS)}")
        offs = [None, *chosen]
    print(
        "instance,off,status,objective,bound,root_bound,root_time_s,nodes,cuts,subset_row_cuts,arcs_fixed,"
        "warm_start_objective,runtime_s"
    )
    for data in _instances(kind, names):
        for off in offs:
            switches = {name: name != off for name in COMPONENTS}
            r = solve(data, "bp", time_limit=limit, display=False, **switches)
            info = r.info
            print(
                f"{data.name},{off or 'none'},{r.status},{r.objective},{r.bound},{info.root_bound},"
                f"{info.root_time_s},{info.nodes},{info.cuts},{info.subset_row_cuts},{info.arcs_fixed},"
                f"{info.warm_start_objective},{r.runtime_s:.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
