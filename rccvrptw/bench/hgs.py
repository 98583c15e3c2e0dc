"""HGS benchmark studies: ``rccvrptw bench hgs-vs-milp | solomon | large``.

*hgs-vs-milp* — every instance of the exact studies (the paper's synthetic study A, its five
RC2 instances, all 30 RC2 instances), each at the requested ``ε``: the reference optimum
comes from the enumeration oracle (n ≤ 9) or the MILP (counted only when proven), then HGS
runs with several seeds; one row per instance × ε × seed.

*solomon* — the 56 Solomon 100-customer instances as cumulative VRPTW (fleet = the vehicle
count of each instance's best-known VRPTW solution, capacity from the file, ε = 0): HGS
against OR-Tools routing (guided local search, latency objective through a soft upper bound
of 0 on every customer's time cumul), same time limit. OR-Tools is the optional ``bench``
extra and is imported only here.

*large* — a seeded random 1000-customer instance: feasibility, iteration rate, move
evaluations per second, peak memory.
"""

from __future__ import annotations

import logging
import math
import resource
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

import numpy as np
import pandas as pd

from rccvrptw.bench.instances import Folder, read_solomon, solomon_fleet
from rccvrptw.bench.results import ResultsWriter, as_frame, records
from rccvrptw.bench.sweep import Backend, Case, Finished, run_sweep
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.schedule import tables

__all__ = [
    "EXACT_PARTS",
    "LARGE_COLUMNS",
    "MILP_COLUMNS",
    "SOLOMON_COLUMNS",
    "SOLOMON_SOLVERS",
    "exact_cases",
    "hgs_vs_milp",
    "hgs_vs_milp_case",
    "hgs_vs_milp_sweep",
    "hgs_vs_milp_table",
    "large_case",
    "large_instance",
    "large_study",
    "large_sweep",
    "load_optima",
    "reference_optimum",
    "solomon_case",
    "solomon_cases",
    "solomon_study",
    "solomon_sweep",
    "solomon_table",
    "solve_ortools",
    "summarize_hgs_vs_milp",
    "summarize_solomon",
]

log = logging.getLogger(__name__)

#: Columns of the ``hgs-vs-milp`` results table, in order.
MILP_COLUMNS = (
    "study",
    "instance",
    "n",
    "vehicles",
    "capacity",
    "epsilon",
    "reference_method",
    "reference",
    "reference_runtime_s",
    "seed",
    "status",
    "objective",
    "rel_diff",
    "matched",
    "time_to_best_s",
    "runtime_s",
    "iterations",
    "compile_s",
)
MILP_KEY = ("study", "instance", "vehicles", "epsilon", "seed")

#: Columns of the ``solomon`` results table, in order.
SOLOMON_COLUMNS = (
    "instance",
    "n",
    "vehicles",
    "capacity",
    "solver",
    "seed",
    "time_limit",
    "status",
    "objective",
    "routes",
    "runtime_s",
    "iterations",
    "move_evaluations_per_s",
    "compile_s",
)
SOLOMON_KEY = ("instance", "solver", "seed", "time_limit")

#: Columns of the ``large`` results table, in order.
LARGE_COLUMNS = (
    "instance",
    "n",
    "vehicles",
    "seed",
    "time_limit",
    "status",
    "objective",
    "routes",
    "runtime_s",
    "min_pop_size",
    "iterations",
    "iterations_per_s",
    "local_searches",
    "local_searches_per_s",
    "move_evaluations_per_s",
    "compile_s",
    "peak_rss_mb",
)
LARGE_KEY = ("instance", "seed", "time_limit")

#: Relative difference to the optimum that counts as "found".
MATCH_TOL = 1e-6


#: Parts of the exact studies: the paper's synthetic study, its five RC2 instances, all 30.
EXACT_PARTS = ("A", "B", "rc2")


def _num(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _hgs_info(result: Result, *names: str) -> dict[str, Any]:
    """Fields of the run's :class:`~rccvrptw.hgs.HgsInfo` (``None`` without one, e.g. screened out)."""
    info = result.info
    return {name: None if info is None else getattr(info, name) for name in names}


# ---------------------------------------------------------------------- hgs-vs-milp


def exact_cases(
    parts: Sequence[str], *, seeds_a: int = 10, directory: Folder | None = None
) -> Iterator[tuple[str, ProblemData]]:
    """``(part, instance)`` of the exact studies: ``A`` (synthetic n=11), ``B`` (paper's RC2), ``rc2`` (all 30)."""
    from rccvrptw.bench.paper import PAPER_RC2, paper_cases, rc2_cases

    unknown = [p for p in parts if p not in EXACT_PARTS]
    if unknown:
        raise InputError(f"parts: unknown {', '.join(map(repr, unknown))}; choose from {', '.join(EXACT_PARTS)}")
    for part in parts:
        if part == "A":
            for case in paper_cases(seeds=seeds_a):
                yield "A", case.data
        elif part == "B":
            for case in rc2_cases(PAPER_RC2, directory=directory):
                yield "B", case.data
        else:
            for case in rc2_cases(directory=directory, study="rc2"):
                yield "rc2", case.data


def reference_optimum(data: ProblemData, *, milp_time_limit: float = 120.0) -> tuple[str, float, float]:
    """``(method, proven optimum or NaN, seconds)``: enumeration up to 8 customers, else the strong MILP."""
    import time

    from rccvrptw.enumeration import MAX_ENUMERATION_CUSTOMERS
    from rccvrptw.solve import solve

    t0 = time.perf_counter()
    if data.num_customers <= min(8, MAX_ENUMERATION_CUSTOMERS):
        method, res = "enumerate", solve(data, "enumerate")
    else:
        method = "milp-strong"
        res = solve(data, "milp", formulation="strong", time_limit=milp_time_limit, warm_start="none")
    value = res.objective if res.status == "optimal" and res.objective is not None else math.nan
    return method, float(value), time.perf_counter() - t0


def load_optima(path: str) -> dict[tuple[str, float], float]:
    """Proven optima from a ``bench paper``/``bench rc2`` CSV (status optimal or gap ≤ 1e-6), by (instance, ε)."""
    frame = as_frame(pd.read_csv(path, dtype={"instance": str}), numeric=("gap", "objective", "epsilon"))
    proven = (frame["status"] == "optimal") | (frame["gap"] <= MATCH_TOL)
    best = frame[proven & frame["objective"].notna()].groupby(["instance", "epsilon"])["objective"].min()
    return {(str(r["instance"]), float(r["epsilon"])): float(r["objective"]) for r in records(best.to_frame())}


def _relative(objective: float | None, reference: float) -> float:
    if objective is None:
        return math.nan
    if reference == 0:
        return 0.0 if objective == 0 else math.nan
    return (objective - reference) / abs(reference) if math.isfinite(reference) else math.nan


def hgs_vs_milp_sweep(
    cases: Iterable[tuple[str, ProblemData]],
    *,
    epsilons: Sequence[float] = (0.0, 5.0),
    seeds: int = 5,
    time_limit: float = 2.0,
    max_no_improvement: int = 1000,
    milp_time_limit: float = 120.0,
    optima: dict[tuple[str, float], float] | None = None,
    instances: Sequence[str] | None = None,
) -> list[Case]:
    """The sweep of :func:`hgs_vs_milp`: one case per part × instance × ε (its reference, then every seed)."""
    optima = optima or {}
    out: list[Case] = []
    seen: set[tuple[str, str, float]] = set()
    for study, base in cases:
        for eps in epsilons:
            if (instances and base.name not in instances) or (study, base.name, eps) in seen:
                continue
            seen.add((study, base.name, eps))
            data = base.replace(epsilon=eps)
            key = dict(study=study, instance=data.name, vehicles=data.num_vehicles, epsilon=eps)
            known = optima.get((data.name, eps))
            args = (key, data, seeds, time_limit, max_no_improvement, milp_time_limit, known)
            keys = tuple({**key, "seed": s} for s in range(seeds))
            out.append(Case(f"{study} {data.name} eps={eps:g}", hgs_vs_milp_case, args, keys))
    return out


def hgs_vs_milp_case(
    key: dict[str, Any],
    data: ProblemData,
    seeds: int,
    time_limit: float,
    max_no_improvement: int,
    milp_time_limit: float,
    known: float | None,
    *,
    done: frozenset[int] = frozenset(),
) -> list[dict[str, Any]]:
    """The rows of one instance at one ε: the reference optimum (``known``, or solved), then HGS per seed."""
    from rccvrptw.solve import solve

    if known is not None:
        method, ref, ref_t = "csv", known, math.nan
    else:
        method, ref, ref_t = reference_optimum(data, milp_time_limit=milp_time_limit)
    rows: list[dict[str, Any]] = []
    for seed in (s for s in range(seeds) if s not in done):
        res = solve(data, "hgs", time_limit=time_limit, max_no_improvement=max_no_improvement, seed=seed)
        rel = _relative(res.objective, ref)
        rows.append(
            {
                **key,
                "n": data.num_customers,
                "capacity": float(data.capacity.max()),
                "reference_method": method,
                "reference": ref,
                "reference_runtime_s": ref_t,
                "seed": seed,
                "status": res.status,
                "objective": res.objective,
                "rel_diff": rel,
                "matched": bool(math.isfinite(rel) and rel <= MATCH_TOL),
                "runtime_s": res.runtime_s,
                **_hgs_info(res, "time_to_best_s", "iterations", "compile_s"),
            }
        )
    return rows


def hgs_vs_milp(
    cases: Iterable[tuple[str, ProblemData]],
    *,
    epsilons: Sequence[float] = (0.0, 5.0),
    seeds: int = 5,
    time_limit: float = 2.0,
    max_no_improvement: int = 1000,
    milp_time_limit: float = 120.0,
    optima: dict[tuple[str, float], float] | None = None,
    instances: Sequence[str] | None = None,
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """HGS with seeds ``0..seeds-1`` against the proven optimum of every case at every ``ε``.

    Parameters
    ----------
    cases
        ``(part, instance)`` pairs (:func:`exact_cases`).
    epsilons
        Box deviations.
    seeds, time_limit, max_no_improvement
        HGS runs per instance and their stopping criteria.
    milp_time_limit
        Seconds of the reference MILP (only proven optima count).
    optima
        Known optima by ``(instance, ε)`` (:func:`load_optima`), used instead of solving.
    instances
        Only these instance names.
    writer, backend, progress
        Rows already written are skipped; new rows are appended as their case finishes
        (:func:`~rccvrptw.bench.sweep.run_sweep`); where the cases run; called per finished case.

    Returns
    -------
    pandas.DataFrame
        The rows run now, columns :data:`MILP_COLUMNS`.
    """
    sweep = hgs_vs_milp_sweep(
        cases,
        epsilons=epsilons,
        seeds=seeds,
        time_limit=time_limit,
        max_no_improvement=max_no_improvement,
        milp_time_limit=milp_time_limit,
        optima=optima,
        instances=instances,
    )
    rows = run_sweep(sweep, writer=writer, backend=backend, progress=progress)
    return pd.DataFrame(rows, columns=list(MILP_COLUMNS))


def hgs_vs_milp_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Per study and ε: runs, runs with a proven reference, matched, worst relative difference,
    median and max time to the best plan of the matched runs."""
    frame = as_frame(rows, numeric=("epsilon", "reference", "rel_diff", "time_to_best_s"))
    frame["proven"] = np.isfinite(frame["reference"])
    frame["matched"] = frame["proven"] & (frame["matched"].astype(str) == "True")
    frame["rel_proven"] = frame["rel_diff"].where(frame["proven"])
    frame["t_best"] = frame["time_to_best_s"].where(frame["matched"])
    return frame.groupby(["study", "epsilon"]).agg(
        runs=("proven", "size"),
        proven=("proven", "sum"),
        matched=("matched", "sum"),
        worst_rel_diff=("rel_proven", "max"),
        t_best_median_s=("t_best", "median"),
        t_best_max_s=("t_best", "max"),
    )


def summarize_hgs_vs_milp(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> str:
    """:func:`hgs_vs_milp_table` as text."""
    lines = ["study   eps  runs  proven  matched  worst_rel_diff  t_best_median_s  t_best_max_s"]
    for r in records(hgs_vs_milp_table(rows)):
        lines.append(
            f"{r['study']:6} {r['epsilon']:4g} {int(r['runs']):5d} {int(r['proven']):7d} {int(r['matched']):8d} "
            f"{r['worst_rel_diff']:15.3e} {r['t_best_median_s']:16.3f} {r['t_best_max_s']:13.3f}"
        )
    return "\n".join(lines)


# ---------------------------------------------------------------------- solomon


def solomon_cases(names: Iterable[str] | None = None, *, directory: Folder | None = None) -> Iterator[ProblemData]:
    """Solomon instances with the fleet of their best-known VRPTW solution (default: all 56, bundled)."""
    fleet = solomon_fleet(directory)
    wanted = [n.upper() for n in names] if names else sorted(fleet)
    unknown = [n for n in wanted if n not in fleet]
    if unknown:
        raise InputError(f"instances: {', '.join(unknown)} not in the Solomon fleet table; choose e.g. C101, RC208")
    for name in wanted:
        yield read_solomon(name, vehicles=fleet[name], directory=directory)


def solve_ortools(data: ProblemData, time_limit: float, *, scale: float = 100.0) -> Result:
    """OR-Tools routing on the latency objective (guided local search, ``time_limit`` seconds).

    Travel times ``d̄ + ε`` and service times are scaled by ``scale`` and rounded up, so every
    plan OR-Tools accepts is feasible for the exact data. First solution by parallel cheapest
    insertion (path-cheapest-arc finds none with the tight fleets of the Solomon study);
    customers may be dropped at a prohibitive penalty so that a first solution always exists,
    and a final plan that drops any is reported as ``no_solution``. Each customer's time cumul carries
    a soft upper bound 0 with coefficient ``scale`` (the latency), the arc cost (the scaled
    travel time) only guides the search. Budget uncertainty is not modelled (box only).
    The plan is scored by :func:`rccvrptw.evaluate`.

    Raises
    ------
    InputError
        If OR-Tools is not installed (``pip install 'rccvrptw[bench]'``) or ``data`` has a budget.
    """
    import time

    try:
        from ortools.constraint_solver import pywrapcp, routing_enums_pb2
    except ImportError:  # pragma: no cover - depends on the environment
        raise InputError("OR-Tools is not installed: pip install 'rccvrptw[bench]' (or pip install ortools)") from None
    tab = tables(data, "worst")
    if tab.layers > 0:
        raise InputError("solve_ortools: budget uncertainty is not supported; use the box (budget=None)")
    n, K = data.num_customers, data.num_vehicles
    w = tab.base  # one layer: d̄, or d̄ + ε for a box
    srv = tab.service
    transit = np.ceil((w + srv[:, None]) * scale - 1e-9).astype(np.int64)
    if not data.return_to_depot:
        transit[:, 0] = 0
    np.fill_diagonal(transit, 0)
    horizon = math.ceil(max(float(data.due.max()), float(data.due[0])) * scale) + int(transit.max()) + 1
    manager = pywrapcp.RoutingIndexManager(n + 1, K, 0)
    routing = pywrapcp.RoutingModel(manager)
    tlist = transit.tolist()

    def time_cb(i: int, j: int) -> int:
        return tlist[manager.IndexToNode(i)][manager.IndexToNode(j)]

    cb = routing.RegisterTransitCallback(time_cb)
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    routing.AddDimension(cb, horizon, horizon, True, "time")
    tdim = routing.GetDimensionOrDie("time")
    dem = [round(q) for q in data.demand.tolist()]
    if not np.allclose(data.demand, np.round(data.demand)):
        raise InputError("solve_ortools: demands must be integers")
    dcb = routing.RegisterUnaryTransitCallback(lambda i: dem[manager.IndexToNode(i)])
    routing.AddDimensionWithVehicleCapacity(dcb, 0, [int(c) for c in data.capacity.tolist()], True, "load")
    for v in range(1, n + 1):
        idx = manager.NodeToIndex(v)
        lo = math.ceil(float(data.ready[v]) * scale - 1e-9)
        hi = math.floor(float(data.due[v]) * scale + 1e-9)
        tdim.CumulVar(idx).SetRange(lo, hi)
        tdim.SetCumulVarSoftUpperBound(idx, 0, int(scale))
    # Dropping a customer is allowed at a prohibitive price: it lets the first-solution
    # heuristic finish with tight fleets; a plan that still drops one counts as no solution.
    drop = int(scale * (n + 1) * horizon)
    for v in range(1, n + 1):
        routing.AddDisjunction([manager.NodeToIndex(v)], drop)
    s0 = math.ceil(float(srv[0]) * scale)
    for k in range(K):
        tdim.CumulVar(routing.Start(k)).SetRange(0, 0)
        end_hi = math.floor(float(data.due[0]) * scale) if data.return_to_depot else horizon
        tdim.CumulVar(routing.End(k)).SetRange(0, end_hi)
    if s0:
        raise InputError("solve_ortools: a depot service time is not supported")
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PARALLEL_CHEAPEST_INSERTION
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(time_limit * 1000))
    t0 = time.perf_counter()
    sol = routing.SolveWithParameters(params)
    runtime = time.perf_counter() - t0
    if sol is None:
        return Result(data=data, status="no_solution", method="ortools", runtime_s=runtime, message="no solution")
    routes: list[list[int]] = []
    for k in range(K):
        idx = routing.Start(k)
        r: list[int] = []
        idx = sol.Value(routing.NextVar(idx))
        while not routing.IsEnd(idx):
            r.append(manager.IndexToNode(idx))
            idx = sol.Value(routing.NextVar(idx))
        routes.append(r)
    ev = evaluate(data, Solution(routes))
    if not ev.feasible:
        return Result(
            data=data, status="no_solution", method="ortools", runtime_s=runtime, message="; ".join(ev.reasons[:3])
        )
    return Result(
        data=data,
        status="feasible",
        method="ortools",
        objective=ev.objective,
        runtime_s=runtime,
        solution=ev.solution,
        evaluation=ev,
    )


#: Solvers of the solomon study.
SOLOMON_SOLVERS = ("hgs", "ortools")


def solomon_sweep(
    cases: Iterable[ProblemData],
    *,
    solvers: Sequence[str] = SOLOMON_SOLVERS,
    time_limit: float = 60.0,
    seed: int = 0,
) -> list[Case]:
    """The sweep of :func:`solomon_study`: one case per instance and solver."""
    unknown = [s for s in solvers if s not in SOLOMON_SOLVERS]
    if unknown:
        raise InputError(f"solvers: unknown {', '.join(map(repr, unknown))}; choose from {', '.join(SOLOMON_SOLVERS)}")
    out: list[Case] = []
    for data in cases:
        for solver in solvers:
            key = dict(instance=data.name, solver=solver, seed=seed, time_limit=time_limit)
            out.append(Case(f"{data.name} {solver}", solomon_case, (key, data), (key,)))
    return out


def solomon_case(key: dict[str, Any], data: ProblemData, *, done: frozenset[int] = frozenset()) -> list[dict[str, Any]]:
    """One row of the solomon study: ``key["solver"]`` on ``data`` for ``key["time_limit"]`` seconds."""
    from rccvrptw.solve import solve

    if done:
        return []
    time_limit, seed = float(key["time_limit"]), int(key["seed"])
    if key["solver"] == "hgs":
        res = solve(data, "hgs", time_limit=time_limit, seed=seed)
        info = _hgs_info(res, "iterations", "move_evaluations_per_s", "compile_s")
    else:
        res, info = solve_ortools(data, time_limit), {}
    row = {
        **key,
        "n": data.num_customers,
        "vehicles": data.num_vehicles,
        "capacity": float(data.capacity.max()),
        "status": res.status,
        "objective": res.objective,
        "routes": len(res.solution.routes) if res.solution is not None else None,
        "runtime_s": res.runtime_s,
        **info,
    }
    return [row]


def solomon_study(
    cases: Iterable[ProblemData],
    *,
    solvers: Sequence[str] = SOLOMON_SOLVERS,
    time_limit: float = 60.0,
    seed: int = 0,
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """HGS and OR-Tools on every case with the same time limit: one row per instance and solver.

    Returns
    -------
    pandas.DataFrame
        The rows run now, columns :data:`SOLOMON_COLUMNS`.
    """
    sweep = solomon_sweep(cases, solvers=solvers, time_limit=time_limit, seed=seed)
    rows = run_sweep(sweep, writer=writer, backend=backend, progress=progress)
    return pd.DataFrame(rows, columns=list(SOLOMON_COLUMNS))


def solomon_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Per instance: the objective of each solver and ``rel_diff = (hgs − ortools) / ortools``."""
    frame = as_frame(rows, numeric=("objective",))
    table = frame.groupby(["instance", "solver"])["objective"].min().unstack("solver")
    table = table.reindex(columns=list(SOLOMON_SOLVERS))
    table["rel_diff"] = (table["hgs"] - table["ortools"]) / table["ortools"].where(table["ortools"] != 0)
    return table


def summarize_solomon(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> str:
    """Per instance HGS vs OR-Tools, then: HGS better on how many, median and worst relative difference."""
    table = solomon_table(rows)
    lines = ["instance        hgs      ortools   rel_diff (hgs-ortools)/ortools"]
    for r in records(table):
        lines.append(f"{r['instance']:8} {r['hgs']:12.2f} {r['ortools']:12.2f} {r['rel_diff']:+10.4%}")
    rel = table["rel_diff"].dropna()
    hgs_ok, ort_ok = table["hgs"].notna(), table["ortools"].notna()
    lines.append(
        f"instances {len(table)}; both feasible {len(rel)}; HGS better on {int((rel < 0).sum())}; "
        f"feasible only for HGS {int((hgs_ok & ~ort_ok).sum())}, only for OR-Tools {int((ort_ok & ~hgs_ok).sum())}"
    )
    if len(rel):
        lines.append(f"relative difference: median {rel.median():+.4%}, worst {rel.max():+.4%}, best {rel.min():+.4%}")
    return "\n".join(lines)


# ---------------------------------------------------------------------- large


def large_instance(n: int = 1000, *, seed: int = 0, vehicles: int | None = None) -> ProblemData:
    """A seeded random instance: uniform points in 1000 × 1000, windows of width 1500 over a 4000 horizon.

    Demands 1..10, capacity 100, ``vehicles`` defaults to ``⌈1.3 · total demand / 100⌉``.
    """
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 1000, size=(n + 1, 2))
    pts[0] = 500.0
    ready = np.r_[0.0, np.round(rng.uniform(0, 2500, n))]
    due = np.r_[10000.0, ready[1:] + 1500.0]
    demand = np.r_[0.0, rng.integers(1, 11, n).astype(float)]
    k = vehicles if vehicles is not None else math.ceil(1.3 * demand.sum() / 100.0)
    return ProblemData.from_coordinates(
        pts,
        ready=ready,
        due=due,
        capacity=100.0,
        vehicles=k,
        demand=demand,
        service_time=np.r_[0.0, np.full(n, 10.0)],
        name=f"random-n{n}-s{seed}",
    )


def large_sweep(
    *,
    customers: int = 1000,
    instance_seed: int = 0,
    seed: int = 0,
    time_limit: float = 120.0,
    min_pop_size: int = 10,
) -> list[Case]:
    """The sweep of :func:`large_study`: its one case."""
    name = f"random-n{customers}-s{instance_seed}"
    key = dict(instance=name, seed=seed, time_limit=time_limit)
    args = (key, customers, instance_seed, min_pop_size)
    return [Case(name, large_case, args, (key,))]


def large_case(
    key: dict[str, Any], customers: int, instance_seed: int, min_pop_size: int, *, done: frozenset[int] = frozenset()
) -> list[dict[str, Any]]:
    """The row of :func:`large_study` (the peak memory is the process's that runs it)."""
    from rccvrptw.hgs import compile_kernels
    from rccvrptw.solve import solve

    if done:
        return []
    data = large_instance(customers, seed=instance_seed)
    compile_s = compile_kernels()
    res = solve(
        data,
        "hgs",
        time_limit=float(key["time_limit"]),
        seed=int(key["seed"]),
        min_pop_size=min_pop_size,
        generation_size=2 * min_pop_size,
        initial_size_factor=1,
    )
    info = _hgs_info(res, "iterations", "local_searches", "move_evaluations_per_s")
    per_s = 1.0 / res.runtime_s if res.runtime_s > 0 else math.nan
    row = {
        **key,
        "n": data.num_customers,
        "vehicles": data.num_vehicles,
        "status": res.status,
        "objective": res.objective,
        "routes": len(res.solution.routes) if res.solution is not None else None,
        "runtime_s": res.runtime_s,
        "min_pop_size": min_pop_size,
        **info,
        "iterations_per_s": (info["iterations"] or 0) * per_s,
        "local_searches_per_s": (info["local_searches"] or 0) * per_s,
        "compile_s": compile_s,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
    return [row]


def large_study(
    *,
    customers: int = 1000,
    instance_seed: int = 0,
    seed: int = 0,
    time_limit: float = 120.0,
    min_pop_size: int = 10,
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """HGS on :func:`large_instance`: feasibility, iteration rate, move evaluations per second, peak memory.

    The kernels are compiled first (``compile_s``), so the time limit is all search. The
    population is smaller than the default (μ = ``min_pop_size``, λ = 2μ, initial population μ):
    one local search takes seconds at this size. The run is one case of a sweep, so it can
    run on a worker (``backend``); ``peak_rss_mb`` is then that worker's.

    Returns
    -------
    pandas.DataFrame
        One row (none when ``writer`` has it already), columns :data:`LARGE_COLUMNS`.
    """
    sweep = large_sweep(
        customers=customers,
        instance_seed=instance_seed,
        seed=seed,
        time_limit=time_limit,
        min_pop_size=min_pop_size,
    )
    rows = run_sweep(sweep, writer=writer, backend=backend, progress=progress)
    return pd.DataFrame(rows, columns=list(LARGE_COLUMNS))
