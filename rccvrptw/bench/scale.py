"""The HGS scale study: ``rccvrptw bench scale`` (generated CCVRPTW and CCVRP, 100 to 2000 customers).

Instances (:func:`scale_instance`, named ``scale-n{n}-{layout}-{windows}-s{seed}``), every
one feasible by construction:

* **Points.** A 1000 × 1000 square, the depot at its centre. ``random``: customers uniform in
  the square. ``clustered`` (Solomon C style): ``max(2, round(√n / 2))`` centres uniform in
  ``[100, 900]²``, each customer around a centre drawn uniformly, Gaussian offset of standard
  deviation 40, clipped to the square. Travel time = Euclidean distance (unrounded), service
  time 10 at each customer, ε = 0 (nominal), free return (``return_to_depot`` off).
* **Demands and fleet.** Integer demands uniform in 1..10 (OR-Tools needs integers), capacity
  100, fleet ``⌈1.3 · total demand / 100⌉`` (as :func:`~rccvrptw.bench.hgs.large_instance`),
  or the planted plan's route count if that is larger (a few customers only).
* **Planted plan** (:func:`planted_solution`): the sweep heuristic — customers by polar angle
  around the depot, cut into routes whenever the next customer would exceed the capacity —
  then each route in nearest-neighbour order from the depot. Its schedule (no waiting) gives
  every customer a planted service start ``t``.
* **Windows.** ``tight``: ``[⌊t − a⌋, ⌈t + b⌉]`` with ``a, b`` uniform in ``[1, 30]``;
  ``wide``: the same with ``a, b`` in ``[1, 300]``; ready times clipped at 0. The planted plan
  arrives inside every window without waiting, so the instance is feasible; the depot's horizon
  (latest due + service + longest return) never binds. ``none`` is the CCVRP: ready 0 and every
  due time a horizon no plan reaches (the sum over nodes of their longest outgoing arc plus all
  service times).

Points and demands depend on ``(seed, n, layout)`` only, windows on ``windows`` too: the three
window regimes of one ``(n, layout, seed)`` share their customers.

The study (:func:`scale_study`) has two kinds of cases. **HGS**, per instance and HGS seed: one
run with the largest checkpoint as its time limit and the default parameters (but for the
``crossover`` option, recorded in its column; one setting per results file), recording the
best feasible objective at every checkpoint (from the run's anytime profile,
``Result.info.improvements``, on the search clock of the time limit), the time to the first
feasible plan, how far the run overran its time limit, iterations per second, the compile (cache
load) time, the peak memory, and the mean time of ``ls_runs`` local searches, each from
:class:`~rccvrptw.hgs.Split` of a random giant tour, by the runner's local search.
**OR-Tools**, per instance and checkpoint: :func:`~rccvrptw.bench.hgs.solve_ortools` with that
time limit (the optional ``bench`` extra; without it there are no OR-Tools rows, and the summary
says so). Each solver run happens in a fresh process, so ``peak_rss_mb`` is that run's own peak
(``ru_maxrss``); inside a daemonic worker (a Dask worker) that cannot start one, the run stays
in the worker and the figure is the worker's peak so far.

HGS records every improvement of its best feasible plan, from the initial population on, so
the objective at a checkpoint ``c`` is that of the last improvement at or before ``c`` seconds
of search (status ``feasible``), and a checkpoint before the first feasible plan is
``no_solution`` (there was no plan then). An improvement after the time limit counts at no
checkpoint. ``overrun_pct`` is ``100 · (runtime_s − limit) / limit``; the summary flags runs
that ended more than :data:`TIME_TOLERANCE` late.
"""

from __future__ import annotations

import importlib.util
import itertools
import math
import multiprocessing
import resource
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, TypeVar

import numpy as np
import pandas as pd

from rccvrptw.bench.results import ResultsWriter, as_frame, records
from rccvrptw.bench.sweep import START_METHOD, Backend, Case, Finished, run_sweep
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution
from rccvrptw.problem import ProblemData

__all__ = [
    "CHECKPOINTS",
    "LAYOUTS",
    "SCALE_COLUMNS",
    "SCALE_KEY",
    "SCALE_SOLVERS",
    "SIZES",
    "TIME_TOLERANCE",
    "WINDOWS",
    "check_resumed",
    "hgs_scale_case",
    "ls_growth",
    "ortools_available",
    "ortools_scale_case",
    "planted_solution",
    "scale_instance",
    "scale_name",
    "scale_study",
    "scale_sweep",
    "scale_table",
    "summarize_scale",
]

#: Customer counts of the study.
SIZES = (100, 200, 500, 1000, 2000)

#: Where the customers are: uniform in the square, or around a few centres.
LAYOUTS = ("random", "clustered")

#: Window regimes: the largest distance of a window end from the planted start (``none``: no windows).
WINDOWS: dict[str, float] = {"tight": 30.0, "wide": 300.0, "none": math.inf}

#: Seconds at which the objective is recorded; the largest is the HGS time limit.
CHECKPOINTS = (10.0, 30.0, 60.0, 120.0)

#: Solvers of the study (the ``solver`` column).
SCALE_SOLVERS = ("hgs", "ortools")

#: Columns of the results table, in order. One row per solver run and checkpoint.
SCALE_COLUMNS = (
    "instance",
    "n",
    "layout",
    "windows",
    "vehicles",
    "capacity",
    "solver",
    "seed",
    "crossover",
    "time_limit",
    "status",
    "objective",
    "runtime_s",
    "overrun_pct",
    "run_iterations",
    "iterations_per_s",
    "time_to_feasible_s",
    "ls_time_s",
    "ls_runs",
    "compile_s",
    "peak_rss_mb",
)
SCALE_KEY = ("instance", "solver", "seed", "time_limit")

#: Share of its time limit by which an HGS run may overrun it (issue 10: within 5 %); the summary
#: flags runs that ended later.
TIME_TOLERANCE = 0.05

_T = TypeVar("_T")

_SQUARE = 1000.0
_CAPACITY = 100.0
_SERVICE = 10.0
_CLUSTER_SD = 40.0
_LAYOUT_CODE = {"random": 1, "clustered": 2}
_WINDOWS_CODE = {"tight": 1, "wide": 2, "none": 3}


# ---------------------------------------------------------------------- instances


def scale_name(n: int, layout: str, windows: str, seed: int) -> str:
    """``scale-n{n}-{layout}-{windows}-s{seed}``."""
    return f"scale-n{n}-{layout}-{windows}-s{seed}"


def _check_instance(n: int, layout: str, windows: str, seed: int) -> None:
    if not (isinstance(n, (int, np.integer)) and n >= 2):
        raise InputError(f"sizes: a scale instance has at least 2 customers, got {n!r}")
    if layout not in LAYOUTS:
        raise InputError(f"layouts: unknown {layout!r}; choose from {', '.join(LAYOUTS)}")
    if windows not in WINDOWS:
        raise InputError(f"windows: unknown {windows!r}; choose from {', '.join(WINDOWS)}")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise InputError(f"seed: must be a non-negative integer, got {seed!r}")


def _customers(n: int, layout: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (depot first) and integer demands (depot 0) of ``(n, layout, seed)``."""
    rng = np.random.default_rng([int(seed), int(n), _LAYOUT_CODE[layout]])
    if layout == "random":
        pts = rng.uniform(0.0, _SQUARE, size=(n, 2))
    else:
        centres = rng.uniform(0.1 * _SQUARE, 0.9 * _SQUARE, size=(max(2, round(math.sqrt(n) / 2)), 2))
        around = centres[rng.integers(0, len(centres), size=n)]
        pts = np.clip(around + rng.normal(0.0, _CLUSTER_SD, size=(n, 2)), 0.0, _SQUARE)
    demand = np.r_[0.0, rng.integers(1, 11, size=n).astype(float)]
    return np.vstack([[_SQUARE / 2, _SQUARE / 2], pts]), demand


def _distances(pts: np.ndarray) -> np.ndarray:
    diff = pts[:, None, :] - pts[None, :, :]
    return np.sqrt((diff**2).sum(axis=2))  # as ProblemData.from_coordinates computes them


def _planted_routes(pts: np.ndarray, demand: np.ndarray, d: np.ndarray) -> list[list[int]]:
    """The sweep heuristic's routes (by angle, cut at the capacity), each in nearest-neighbour order."""
    n = len(pts) - 1
    angle = np.arctan2(pts[1:, 1] - pts[0, 1], pts[1:, 0] - pts[0, 0])
    order = np.argsort(angle, kind="stable") + 1
    groups: list[list[int]] = [[]]
    load = 0.0
    for c in order.tolist():
        if load + demand[c] > _CAPACITY:
            groups.append([])
            load = 0.0
        groups[-1].append(c)
        load += demand[c]
    routes: list[list[int]] = []
    for group in groups:
        left, route, at = set(group), [], 0
        while left:
            at = min(left, key=lambda c: (d[at, c], c))
            route.append(at)
            left.remove(at)
        routes.append(route)
    assert sum(map(len, routes)) == n
    return routes


def _vehicles(demand: np.ndarray, routes: Sequence[Sequence[int]]) -> int:
    """``⌈1.3 · total demand / capacity⌉``, or the planted plan's route count if larger."""
    return max(math.ceil(1.3 * demand.sum() / _CAPACITY), len(routes))


def _planted_starts(routes: Sequence[Sequence[int]], d: np.ndarray, n: int) -> np.ndarray:
    """Service starts of the planted plan (no waiting), index by customer (depot 0)."""
    start = np.zeros(n + 1)
    for route in routes:
        leave, prev = 0.0, 0
        for c in route:
            start[c] = leave + d[prev, c]
            leave, prev = start[c] + _SERVICE, c
    return start


def planted_solution(n: int, *, layout: str = "random", seed: int = 0) -> Solution:
    """The plan :func:`scale_instance` builds its windows around (feasible for every window regime)."""
    _check_instance(n, layout, "none", seed)
    pts, demand = _customers(n, layout, seed)
    return Solution(_planted_routes(pts, demand, _distances(pts)))


def scale_instance(n: int, *, layout: str = "random", windows: str = "tight", seed: int = 0) -> ProblemData:
    """A seeded instance of the scale study (layout in the module docstring), feasible by construction.

    Parameters
    ----------
    n
        Customers, at least 2.
    layout
        ``"random"`` (uniform in the square) or ``"clustered"`` (around a few centres).
    windows
        ``"tight"``, ``"wide"`` (windows around the planted plan's service starts) or ``"none"``
        (the CCVRP: no time windows).
    seed
        Instance number.

    Returns
    -------
    ProblemData
        Nominal, named ``scale-n{n}-{layout}-{windows}-s{seed}``.
    """
    _check_instance(n, layout, windows, seed)
    pts, demand = _customers(n, layout, seed)
    d = _distances(pts)
    routes = _planted_routes(pts, demand, d)
    service = np.r_[0.0, np.full(n, _SERVICE)]
    if windows == "none":
        horizon = float(math.ceil(d.max(axis=1).sum() + service.sum()) + 1)
        ready, due = np.zeros(n + 1), np.full(n + 1, horizon)
    else:
        rng = np.random.default_rng([int(seed), int(n), _LAYOUT_CODE[layout], _WINDOWS_CODE[windows]])
        start = _planted_starts(routes, d, n)
        width = WINDOWS[windows]
        ready = np.maximum(0.0, np.floor(start - rng.uniform(1.0, width, size=n + 1)))
        due = np.ceil(start + rng.uniform(1.0, width, size=n + 1))
        ready[0] = 0.0
        due[0] = float(math.ceil(due[1:].max() + _SERVICE + d[1:, 0].max()) + 1)
    return ProblemData.from_coordinates(
        pts,
        ready=ready,
        due=due,
        capacity=_CAPACITY,
        vehicles=_vehicles(demand, routes),
        demand=demand,
        service_time=service,
        name=scale_name(n, layout, windows, seed),
    )


# ---------------------------------------------------------------------- runs in a fresh process


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _in_fresh_process(run: Callable[..., _T], *args: Any) -> _T:
    """``run(*args)`` in a new process (its peak memory its own); in this one when it cannot have children."""
    if multiprocessing.current_process().daemon:
        return run(*args)
    executor = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context(START_METHOD))
    try:
        out = executor.submit(run, *args).result()
    except BaseException:
        processes = list(getattr(executor, "_processes", {}).values())  # no public way before Python 3.14
        executor.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            if process.is_alive():
                process.terminate()
        raise
    executor.shutdown(wait=True)
    return out


def _local_search_time(data: ProblemData, runs: int, seed: int) -> float:
    """Mean seconds of one local search from :class:`~rccvrptw.hgs.Split` of a random giant tour.

    The search is built as :func:`rccvrptw.hgs.solver.run` builds it, from the default
    parameters, but without a deadline: each search runs to its local optimum.
    """
    from rccvrptw.hgs import LocalSearch, PenaltyManager, SolveParams, Split, search_instance

    params = SolveParams()
    hood = params.neighbourhood
    inst = search_instance(data, hood)
    cost = PenaltyManager.for_instance(inst, params.penalty).cost_evaluator()
    rng = np.random.default_rng(seed)
    split = Split(inst, params.search.split_load_factor)
    search = LocalSearch(inst, rng, hood.swap_star, partners=hood.swap_star_routes)  # as the runner builds it
    n = data.num_customers
    for _ in range(runs):
        search(split(rng.permutation(np.arange(1, n + 1, dtype=np.int64)), cost), cost)
    return search.time_s / runs


def _hgs_run(
    n: int, layout: str, windows: str, instance_seed: int, seed: int, time_limit: float, ls_runs: int, crossover: str
) -> dict[str, Any]:
    """One HGS run: its improvements ``(seconds of search, objective)``, result and measurements."""
    from rccvrptw.hgs import HgsInfo, compile_kernels
    from rccvrptw.solve import solve

    data = scale_instance(n, layout=layout, windows=windows, seed=instance_seed)
    compile_s = compile_kernels()
    res = solve(data, "hgs", time_limit=time_limit, seed=seed, crossover=crossover)
    peak = _peak_rss_mb()
    info = res.info
    assert isinstance(info, HgsInfo)
    iterations = info.iterations
    return {
        "improvements": tuple(info.improvements),
        "time_to_feasible_s": info.time_to_feasible_s,
        "runtime_s": res.runtime_s,
        "overrun_pct": 100.0 * (res.runtime_s - time_limit) / time_limit,
        "run_iterations": iterations,
        "iterations_per_s": iterations / res.runtime_s if res.runtime_s > 0 else math.nan,
        "compile_s": compile_s,
        "peak_rss_mb": peak,
        "ls_time_s": _local_search_time(data, ls_runs, seed) if ls_runs else math.nan,
        "ls_runs": ls_runs,
    }


def _ortools_run(n: int, layout: str, windows: str, instance_seed: int, time_limit: float) -> dict[str, Any]:
    from rccvrptw.bench.hgs import solve_ortools

    data = scale_instance(n, layout=layout, windows=windows, seed=instance_seed)
    res = solve_ortools(data, time_limit)
    return {
        "status": res.status,
        "objective": res.objective,
        "runtime_s": res.runtime_s,
        "peak_rss_mb": _peak_rss_mb(),
    }


# ---------------------------------------------------------------------- cases


def ortools_available() -> bool:
    """Whether OR-Tools (the ``bench`` extra) can be imported."""
    return importlib.util.find_spec("ortools") is not None


def _check_checkpoints(checkpoints: Sequence[float]) -> tuple[float, ...]:
    values = tuple(float(c) for c in checkpoints)
    if not values:
        raise InputError("checkpoints: give at least one time in seconds")
    if not all(math.isfinite(c) and c > 0 for c in values):
        raise InputError(f"checkpoints: times must be positive seconds, got {','.join(f'{c:g}' for c in values)}")
    if any(b <= a for a, b in itertools.pairwise(values)):
        raise InputError(f"checkpoints: must increase, got {','.join(f'{c:g}' for c in values)}")
    return values


def check_resumed(rows: Iterable[dict[str, Any]], crossover: str) -> None:
    """Raise :class:`~rccvrptw.errors.InputError` when resumed HGS ``rows`` ran another crossover.

    One results file holds one crossover setting (the summary compares the HGS rows of an
    instance as seeds of one setting). Rows without the column predate the option: order crossover.
    """
    found = {str(r.get("crossover") or "ox") for r in rows if r.get("solver") == "hgs"}
    other = sorted(found - {crossover})
    if other:
        raise InputError(
            f"crossover: the results file holds HGS rows of crossover {', '.join(other)}, not {crossover}; "
            "give another --output for this setting"
        )


def _instance_columns(n: int, layout: str, windows: str, instance_seed: int) -> dict[str, Any]:
    data_vehicles, capacity = _fleet(n, layout, instance_seed)
    return dict(
        instance=scale_name(n, layout, windows, instance_seed),
        n=n,
        layout=layout,
        windows=windows,
        vehicles=data_vehicles,
        capacity=capacity,
    )


def _fleet(n: int, layout: str, seed: int) -> tuple[int, float]:
    """Vehicles and capacity of the instances of ``(n, layout, seed)`` (the same for every window regime)."""
    pts, demand = _customers(n, layout, seed)
    return _vehicles(demand, _planted_routes(pts, demand, _distances(pts))), _CAPACITY


def scale_sweep(
    *,
    sizes: Sequence[int] = SIZES,
    layouts: Sequence[str] = LAYOUTS,
    windows: Sequence[str] = tuple(WINDOWS),
    instance_seeds: Sequence[int] = (0,),
    seeds: Sequence[int] = (0,),
    checkpoints: Sequence[float] = CHECKPOINTS,
    ortools: bool = True,
    ls_runs: int = 3,
    crossover: str = "auto",
) -> list[Case]:
    """The sweep of :func:`scale_study`: per instance, one HGS case per seed, then one OR-Tools case per checkpoint.

    Raises
    ------
    InputError
        On a size below 2, an unknown layout or window regime, negative seeds, checkpoints that
        are not positive and increasing, ``ls_runs`` < 0, or an unknown ``crossover``.
    """
    cps = _check_checkpoints(checkpoints)
    from rccvrptw.hgs.params import check_crossover

    check_crossover(crossover)
    for n in sizes:
        _check_instance(n, LAYOUTS[0], "none", 0)
    for layout in layouts:
        _check_instance(2, layout, "none", 0)
    for regime in windows:
        _check_instance(2, LAYOUTS[0], regime, 0)
    for seed in (*instance_seeds, *seeds):
        if not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise InputError(f"seeds: must be non-negative integers, got {seed!r}")
    if not (isinstance(ls_runs, (int, np.integer)) and ls_runs >= 0):
        raise InputError(f"ls_runs: must be a non-negative integer, got {ls_runs!r}")
    out: list[Case] = []
    once = dict.fromkeys  # a value given twice is run once
    for n in once(sizes):
        for layout in once(layouts):
            for regime in once(windows):
                for iseed in once(instance_seeds):
                    spec = (int(n), layout, regime, int(iseed))
                    base = _instance_columns(*spec)
                    for seed in once(seeds):
                        hgs_key = {**base, "solver": "hgs", "seed": int(seed), "crossover": crossover}
                        keys = tuple({**hgs_key, "time_limit": c} for c in cps)
                        args = (hgs_key, spec, cps, int(ls_runs))
                        out.append(Case(f"{base['instance']} hgs seed={seed}", hgs_scale_case, args, keys))
                    if ortools:
                        for c in cps:
                            key = {**base, "solver": "ortools", "seed": None, "time_limit": c}
                            label = f"{base['instance']} ortools {c:g}s"
                            out.append(Case(label, ortools_scale_case, (key, spec), (key,)))
    return out


def _best_until(improvements: Sequence[tuple[float, float]], until: float) -> float | None:
    """Objective of the last improvement at or before ``until`` seconds of search (``None``: no plan yet)."""
    best: float | None = None
    for t, objective in improvements:
        if t > until:
            break
        best = objective
    return best


def hgs_scale_case(
    key: dict[str, Any],
    spec: tuple[int, str, str, int],
    checkpoints: tuple[float, ...],
    ls_runs: int,
    *,
    done: frozenset[int] = frozenset(),
) -> list[dict[str, Any]]:
    """The rows of one HGS run (time limit = the last checkpoint): one per checkpoint not in ``done``.

    ``key`` holds the instance's columns, ``solver``, ``seed`` and ``crossover``.
    """
    if len(done) == len(checkpoints):
        return []
    run = _in_fresh_process(_hgs_run, *spec, key["seed"], checkpoints[-1], ls_runs, key["crossover"])
    feasible_s = run["time_to_feasible_s"]
    common = {
        "runtime_s": run["runtime_s"],
        "overrun_pct": run["overrun_pct"],
        "run_iterations": run["run_iterations"],
        "iterations_per_s": run["iterations_per_s"],
        "time_to_feasible_s": feasible_s if math.isfinite(feasible_s) else None,
        "ls_time_s": run["ls_time_s"],
        "ls_runs": run["ls_runs"],
        "compile_s": run["compile_s"],
        "peak_rss_mb": run["peak_rss_mb"],
    }
    rows: list[dict[str, Any]] = []
    for index, c in enumerate(checkpoints):
        if index in done:
            continue
        objective = _best_until(run["improvements"], c)
        rows.append(
            {
                **key,
                "time_limit": c,
                "status": "no_solution" if objective is None else "feasible",
                "objective": objective,
                **common,
            }
        )
    return rows


def ortools_scale_case(
    key: dict[str, Any], spec: tuple[int, str, str, int], *, done: frozenset[int] = frozenset()
) -> list[dict[str, Any]]:
    """The row of one OR-Tools run of ``key["time_limit"]`` seconds."""
    if done:
        return []
    run = _in_fresh_process(_ortools_run, *spec, float(key["time_limit"]))
    return [{**key, **run}]


def scale_study(
    *,
    sizes: Sequence[int] = SIZES,
    layouts: Sequence[str] = LAYOUTS,
    windows: Sequence[str] = tuple(WINDOWS),
    instance_seeds: Sequence[int] = (0,),
    seeds: Sequence[int] = (0,),
    checkpoints: Sequence[float] = CHECKPOINTS,
    ortools: bool = True,
    ls_runs: int = 3,
    crossover: str = "auto",
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """HGS and OR-Tools on the generated instances, objective at every checkpoint (module docstring).

    Parameters
    ----------
    sizes, layouts, windows, instance_seeds
        The instances: every combination (:func:`scale_instance`).
    seeds
        HGS seeds per instance.
    checkpoints
        Increasing seconds; the last is the HGS time limit, each one an OR-Tools time limit.
    ortools
        Run OR-Tools too (needs the ``bench`` extra; see :func:`ortools_available`).
    ls_runs
        Local searches timed per HGS case (0: none).
    crossover
        The HGS ``crossover`` option (``"auto"``, ``"ox"`` or ``"srex"``), recorded in its column.
    writer, backend, progress
        As in :func:`~rccvrptw.bench.sweep.run_sweep`: rows already written are skipped; a
        resumed file must hold the same ``crossover`` (:func:`check_resumed`).

    Returns
    -------
    pandas.DataFrame
        The rows run now, columns :data:`SCALE_COLUMNS`.
    """
    sweep = scale_sweep(
        sizes=sizes,
        layouts=layouts,
        windows=windows,
        instance_seeds=instance_seeds,
        seeds=seeds,
        checkpoints=checkpoints,
        ortools=ortools,
        ls_runs=ls_runs,
        crossover=crossover,
    )
    if writer is not None:
        check_resumed(writer.rows(), crossover)
    rows = run_sweep(sweep, writer=writer, backend=backend, progress=progress)
    return pd.DataFrame(rows, columns=list(SCALE_COLUMNS))


# ---------------------------------------------------------------------- tables


_NUMERIC = (
    "n",
    "time_limit",
    "objective",
    "iterations_per_s",
    "time_to_feasible_s",
    "ls_time_s",
    "compile_s",
    "peak_rss_mb",
    "runtime_s",
    "overrun_pct",
)


def scale_table(rows: pd.DataFrame | Iterable[dict[str, Any]]) -> pd.DataFrame:
    """Per instance and checkpoint: HGS (mean and worst over seeds) against OR-Tools.

    Columns ``n, layout, windows, hgs, hgs_worst, hgs_feasible`` (seeds with a plan by then),
    ``seeds, ortools, rel_diff`` (``(hgs − ortools) / ortools``, on the mean) and ``hgs_better``
    (every seed has a plan and the worst is below OR-Tools', or OR-Tools has none; empty without
    an OR-Tools row or an HGS row).
    """
    frame = as_frame(rows, numeric=_NUMERIC)
    index = ["instance", "time_limit"]
    hgs = frame[frame["solver"] == "hgs"].copy()
    hgs["objective"] = hgs["objective"].where(hgs["status"] == "feasible")
    table = frame.groupby(index).agg(n=("n", "first"), layout=("layout", "first"), windows=("windows", "first"))
    runs = hgs.groupby(index).agg(
        hgs=("objective", "mean"),
        hgs_worst=("objective", "max"),
        hgs_feasible=("objective", "count"),
        seeds=("objective", "size"),
    )
    table = table.join(runs)
    for column in ("hgs_feasible", "seeds"):
        table[column] = pd.to_numeric(table[column], errors="coerce").fillna(0).astype(int)
    ort = frame[frame["solver"] == "ortools"].groupby(index)["objective"].min()
    has_ortools = frame[frame["solver"] == "ortools"].groupby(index).size()
    table["ortools"] = ort.reindex(table.index)
    table["rel_diff"] = (table["hgs"] - table["ortools"]) / table["ortools"].where(table["ortools"] != 0)
    all_feasible = table["hgs_feasible"] == table["seeds"]
    better = all_feasible & (table["ortools"].isna() | (table["hgs_worst"] < table["ortools"]))
    known = (has_ortools.reindex(table.index).fillna(0) > 0) & (table["seeds"] > 0)
    table["hgs_better"] = better.where(known)
    return table.sort_values(["n", "layout", "windows", "instance", "time_limit"])


def _runs(rows: pd.DataFrame | Iterable[dict[str, Any]]) -> pd.DataFrame:
    """One row per HGS run (its run-level columns; the checkpoint rows repeat them)."""
    frame = as_frame(rows, numeric=_NUMERIC)
    hgs = frame[frame["solver"] == "hgs"]
    return hgs.sort_values("time_limit").groupby(["instance", "seed"]).last().reset_index()


def ls_growth(rows: pd.DataFrame | Iterable[dict[str, Any]], *, small: int = 100, large: int = 1000) -> pd.DataFrame:
    """Per layout and window regime: mean local-search time at every size and the ratio ``large / small``.

    Columns: one per size (seconds, mean over instance seeds and HGS seeds), then
    ``ratio_{large}_{small}`` (NaN when either size is missing).
    """
    runs = _runs(rows)
    table = runs.pivot_table(index=["layout", "windows"], columns="n", values="ls_time_s", aggfunc="mean")
    table.columns = [int(c) for c in table.columns]
    ratio = f"ratio_{large}_{small}"
    if small in table.columns and large in table.columns:
        table[ratio] = table[large] / table[small]
    else:
        table[ratio] = math.nan
    return table


def _fmt(x: Any, spec: str) -> str:
    """``x`` formatted by ``spec``, or ``-`` of the same width when it is not a number."""
    width = int("".join(ch for ch in spec.split(".")[0] if ch.isdigit()) or 0)
    try:
        value = float(x)
    except (TypeError, ValueError):
        value = math.nan
    return format(value, spec) if math.isfinite(value) else "-".rjust(width)


def summarize_scale(
    rows: pd.DataFrame | Iterable[dict[str, Any]],
    *,
    ortools_note: str | None = None,
    small: int = 100,
    large: int = 1000,
) -> str:
    """The study as text: HGS against OR-Tools per instance and checkpoint, per-size run figures, LS growth.

    ``ortools_note`` is said when there are no OR-Tools rows (why: not installed, not asked for).
    """
    frame = as_frame(rows, numeric=_NUMERIC)
    if frame.empty or "solver" not in frame:
        return "no rows"
    lines = ["instance                              t_s          hgs    hgs_worst      ortools   rel_diff  better"]
    if "crossover" in frame:
        used = sorted({str(c or "ox") for c in frame.loc[frame["solver"] == "hgs", "crossover"]})
        if used:
            lines.insert(0, f"HGS crossover: {', '.join(used)}")
    table = scale_table(frame)
    for r in records(table):
        better = r["hgs_better"]
        known = not (better is None or (isinstance(better, float) and math.isnan(better)))
        flag = str(bool(better)) if known else "-"
        lines.append(
            f"{r['instance']:36} {r['time_limit']:5g} {_fmt(r['hgs'], '12.1f')} {_fmt(r['hgs_worst'], '12.1f')} "
            f"{_fmt(r['ortools'], '12.1f')} {_fmt(r['rel_diff'], '+10.4%')}  {flag}"
        )
    if not (frame["solver"] == "ortools").any():
        lines.append(f"OR-Tools: no rows{f' ({ortools_note})' if ortools_note else ''}; its columns are empty")
    else:
        compared = table["hgs_better"].dropna()
        lines.append(
            f"HGS better than OR-Tools (every seed) at {int(compared.astype(bool).sum())} of {len(compared)} "
            "instance x checkpoint pairs"
        )
    runs = _runs(frame)
    if runs.empty:
        return "\n".join(lines)
    lines.append("")
    lines.append(
        "instance                             runs  ls_time_s  iterations/s  t_feasible_s  overrun_pct  "
        "compile_s  peak_rss_mb"
    )
    for name, group in runs.sort_values(["n", "layout", "windows", "instance"]).groupby("instance", sort=False):
        lines.append(
            f"{name!s:36} {len(group):4d} {_fmt(group['ls_time_s'].mean(), '10.3f')} "
            f"{_fmt(group['iterations_per_s'].mean(), '13.2f')} {_fmt(group['time_to_feasible_s'].max(), '13.2f')} "
            f"{_fmt(group['overrun_pct'].max(), '+12.1f')} {_fmt(group['compile_s'].max(), '10.2f')} "
            f"{_fmt(group['peak_rss_mb'].max(), '12.0f')}"
        )
    late = runs[runs["overrun_pct"] > 100 * TIME_TOLERANCE]
    if late.empty:
        lines.append(f"every HGS run ended within {TIME_TOLERANCE:.0%} of its time limit")
    else:
        worst = late.sort_values("overrun_pct").iloc[-1]
        lines.append(
            f"LATE: {len(late)} of {len(runs)} HGS run(s) ended more than {TIME_TOLERANCE:.0%} after their time "
            f"limit (worst {worst['instance']} seed={int(float(worst['seed']))}: {float(worst['overrun_pct']):+.1f} %)"
        )
    growth = ls_growth(frame, small=small, large=large)
    ratio = f"ratio_{large}_{small}"
    for r in records(growth):
        value = r[ratio]
        grew = f"{value:.1f}x" if math.isfinite(value) else "n/a (needs both sizes)"
        lines.append(f"local search time n={small} -> n={large}, {r['layout']} {r['windows']}: {grew}")
    return "\n".join(lines)
