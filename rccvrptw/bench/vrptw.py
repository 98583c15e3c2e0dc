"""The classical VRPTW study: ``rccvrptw bench vrptw``, HGS against PyVRP on the Solomon instances.

With distance as the only objective (``Objective(latency=0, distance=1)``), the return to the
depot constrained and no uncertainty, the problem is the classical VRPTW. Each of the 56
Solomon instances is read on the matrix of its best-known distances (the DIMACS convention:
every arc's Euclidean length truncated to one decimal), with the fleet of the best-known
solution, and solved by our HGS (``solve(data, "hgs")``) and by PyVRP (the optional
``pyvrp`` extra, imported only here) with the same time limit, one solve at a time. PyVRP
works in integers: it is given the same matrix, windows and service times times 10
(:data:`PYVRP_SCALE`), exactly. Every plan of either solver is scored by
:func:`rccvrptw.evaluate`; the row's distance is the evaluator's
``terms["distance"]`` and its gap is to the best-known distance of
``vrptw_bks_distance_lkh3_x10.csv`` (:func:`~rccvrptw.bench.instances.solomon_best_known`).
"""

from __future__ import annotations

import math
import os
import re
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from rccvrptw.bench.instances import BestKnown, Folder, read_solomon, solomon_best_known
from rccvrptw.bench.results import ResultsWriter, as_frame, read_rows, records
from rccvrptw.bench.sweep import Case, Finished, Sequential, run_sweep
from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.evaluate import Solution, evaluate, verified
from rccvrptw.objective import Objective
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result

__all__ = [
    "CLASSES",
    "PYVRP_MIN_VERSION",
    "PYVRP_SCALE",
    "VRPTW_COLUMNS",
    "VRPTW_KEY",
    "VRPTW_OBJECTIVE",
    "VRPTW_SOLVERS",
    "PyvrpInfo",
    "drop_refused",
    "instance_class",
    "pyvrp_model",
    "require_pyvrp",
    "solve_hgs",
    "solve_pyvrp",
    "summarize_vrptw",
    "vrptw_case",
    "vrptw_cases",
    "vrptw_class_table",
    "vrptw_instance",
    "vrptw_study",
    "vrptw_sweep",
]

#: The classical VRPTW objective: total distance driven, nothing else.
VRPTW_OBJECTIVE = Objective(latency=0, distance=1)

#: PyVRP's integers are our times × this factor: exact on the truncated-to-one-decimal matrix.
PYVRP_SCALE = 10

#: The oldest PyVRP whose modelling interface (locations, ``Model.add_location``) this module uses.
PYVRP_MIN_VERSION = (0, 14)

#: The Solomon classes, in the order they are reported.
CLASSES = ("C1", "C2", "R1", "R2", "RC1", "RC2")

#: Columns of the ``vrptw`` results table, in order.
VRPTW_COLUMNS = (
    "instance",
    "class",
    "n",
    "vehicles",
    "capacity",
    "solver",
    "seed",
    "time_limit",
    "status",
    "feasible",
    "distance",
    "best_known",
    "gap_percent",
    "routes",
    "solver_distance",
    "runtime_s",
    "compile_s",
    "message",
)
VRPTW_KEY = ("instance", "solver", "seed", "time_limit")

#: Relative tolerance between a solver's reported distance and the evaluator's.
DISTANCE_RTOL = 1e-9

_CLASS = re.compile(r"^(RC|R|C)([12])\d\d$")


def instance_class(name: str) -> str:
    """The Solomon class of an instance name: ``RC204`` -> ``RC2``, ``C101`` -> ``C1``."""
    match = _CLASS.match(name.upper())
    if match is None:
        raise InputError(f"instance {name!r}: not a Solomon name (C101 ... RC208), so it has no class")
    return match.group(1) + match.group(2)


# ---------------------------------------------------------------------- instances


def vrptw_instance(name: str, best: BestKnown, *, directory: Folder | None = None) -> ProblemData:
    """The Solomon instance ``name`` as a classical VRPTW, on the matrix of its best-known distance.

    Arcs truncated to one decimal (the convention of ``best``), the best-known fleet, the
    return to the depot constrained (by the depot's due time), distance the only objective.
    """
    data = read_solomon(name, vehicles=best.vehicles, directory=directory, decimals=1, rounding="truncate")
    return data.replace(return_to_depot=True, objective=VRPTW_OBJECTIVE, name=name.upper())


def vrptw_cases(
    names: Iterable[str] | None = None,
    *,
    classes: Iterable[str] | None = None,
    directory: Folder | None = None,
) -> Iterator[tuple[ProblemData, float]]:
    """``(instance, best-known distance)`` of the study: every instance of the table (default all 56),
    or those ``names``, or those of ``classes`` (``C1`` ... ``RC2``); both given: the instances in both."""
    table = solomon_best_known(directory)
    wanted = [n.upper() for n in names] if names else sorted(table)
    unknown = [n for n in wanted if n not in table]
    if unknown:
        raise InputError(
            f"instances: {', '.join(unknown)} not in the best-known table; choose from its {len(table)} (e.g. C101)"
        )
    if classes is not None:
        chosen = [c.upper() for c in classes]
        bad = [c for c in chosen if c not in CLASSES]
        if bad:
            raise InputError(f"classes: unknown {', '.join(bad)}; choose from {', '.join(CLASSES)}")
        wanted = [n for n in wanted if instance_class(n) in chosen]
        if not wanted:
            raise InputError(f"no instance of the classes {', '.join(chosen)} among those selected")
    for name in wanted:
        yield vrptw_instance(name, table[name], directory=directory), table[name].distance


# ---------------------------------------------------------------------- PyVRP


def require_pyvrp() -> Any:
    """The ``pyvrp`` module, or a clear :class:`~rccvrptw.errors.InputError` if it is missing or too old."""
    from importlib.metadata import PackageNotFoundError, version

    wanted = ".".join(map(str, PYVRP_MIN_VERSION))
    try:
        import pyvrp
    except ImportError:
        raise InputError(f"PyVRP is not installed: pip install 'pyvrp>={wanted}'") from None
    try:
        installed = version("pyvrp")
    except PackageNotFoundError:  # pragma: no cover - an unpackaged checkout
        return pyvrp
    numbers = tuple(int(p) for p in re.findall(r"\d+", installed)[:2])
    if numbers < PYVRP_MIN_VERSION:
        raise InputError(f"PyVRP {installed} is too old for this study: pip install 'pyvrp>={wanted}'")
    return pyvrp


def _scaled(values: np.ndarray, what: str) -> np.ndarray:
    """``values × PYVRP_SCALE`` as integers, refusing values off the ``1 / PYVRP_SCALE`` grid."""
    scaled = np.rint(np.asarray(values, dtype=np.float64) * PYVRP_SCALE)
    if not np.all(np.isfinite(scaled)):
        raise InputError(f"PyVRP: {what} must be finite")
    off = np.abs(scaled / PYVRP_SCALE - values) > 1e-9 * np.maximum(1.0, np.abs(values))
    if np.any(off):
        raise InputError(
            f"PyVRP: {what} are not multiples of 1/{PYVRP_SCALE} (e.g. {float(np.asarray(values)[off][0])!r}), "
            f"so PyVRP's integers cannot carry them exactly; read the instance with decimals=1, rounding='truncate'"
        )
    return scaled.astype(np.int64)


def pyvrp_model(data: ProblemData) -> Any:
    """The classical VRPTW ``data`` as a ``pyvrp.Model``, every time × :data:`PYVRP_SCALE`, exactly.

    Node ``i`` of ``data`` is PyVRP location ``i`` (the depot is location 0, customer ``i``
    client ``i − 1``); distance and duration of arc ``i → j`` are both ``d̄[i, j]``, and a
    vehicle type per capacity of the fleet.

    Raises
    ------
    InputError
        If PyVRP is missing, or ``data`` is not a classical VRPTW: an uncertainty set, a free
        return (``return_to_depot=False``), an objective other than distance alone, a depot
        service time, non-integer demands or capacities, or times off the 0.1 grid.
    """
    pyvrp = require_pyvrp()
    if not data.is_nominal:
        raise InputError("PyVRP: the classical VRPTW has no uncertainty; use the nominal set (epsilon=0)")
    if not data.return_to_depot:
        raise InputError("PyVRP: the classical VRPTW constrains the return; set return_to_depot=True")
    if data.objective != VRPTW_OBJECTIVE:
        raise InputError(
            f"PyVRP: it minimises distance alone, not the objective {data.objective.describe()}; "
            "use Objective(latency=0, distance=1)"
        )
    if data.service_time[0] != 0:
        raise InputError("PyVRP: a depot service time is not supported")
    for what, values in (("demands", data.demand[1:]), ("capacities", data.capacity)):
        if not np.array_equal(values, np.round(values)):
            raise InputError(f"PyVRP: {what} must be integers")
    travel = _scaled(data.travel_time, "travel times")
    np.fill_diagonal(travel, 0)
    ready, due = _scaled(data.ready, "ready times"), _scaled(data.due, "due times")
    service = _scaled(data.service_time, "service times")
    model = pyvrp.Model()
    points = data.coordinates if data.coordinates is not None else np.zeros((data.num_customers + 1, 2))
    locations = [model.add_location(x=float(x), y=float(y)) for x, y in points]
    depot = model.add_depot(locations[0], tw_early=int(ready[0]), tw_late=int(due[0]))
    for i in data.customers:
        model.add_client(
            locations[i],
            delivery=round(float(data.demand[i])),
            service_duration=int(service[i]),
            tw_early=int(ready[i]),
            tw_late=int(due[i]),
        )
    for capacity, count in data.vehicle_types:
        model.add_vehicle_type(
            num_available=count,
            capacity=round(capacity),
            start_depot=depot,
            end_depot=depot,
            tw_early=int(ready[0]),
            tw_late=int(due[0]),
        )
    for i, frm in enumerate(locations):
        for j, to in enumerate(locations):
            if i != j:
                model.add_edge(frm, to, distance=int(travel[i, j]), duration=int(travel[i, j]))
    return model


@dataclass(frozen=True)
class PyvrpInfo:
    """What PyVRP reports about its best plan: distance (our units), feasibility, iterations."""

    distance: float
    feasible: bool
    iterations: int


def solve_pyvrp(data: ProblemData, time_limit: float, seed: int = 0) -> Result:
    """PyVRP on the classical VRPTW ``data`` (:func:`pyvrp_model`) for ``time_limit`` seconds.

    PyVRP's best plan is converted to ours and scored by the evaluator; a plan PyVRP calls
    feasible must be feasible for the evaluator, at the same distance (PyVRP's ÷
    :data:`PYVRP_SCALE`), else :class:`~rccvrptw.errors.EvaluationMismatchError` (a bug in the
    conversion). A best plan that is infeasible (PyVRP found none within the time) is
    reported ``no_solution``, with the evaluator's reasons (PyVRP's warning that its
    penalties reached their bound, which says the same, is not shown).
    """
    start = time.perf_counter()
    model = pyvrp_model(data)
    from pyvrp.exceptions import PenaltyBoundWarning
    from pyvrp.stop import MaxRuntime

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PenaltyBoundWarning)
        found = model.solve(MaxRuntime(time_limit), seed=seed, collect_stats=False, display=False)
    runtime = time.perf_counter() - start
    best = found.best
    routes = [[activity.idx + 1 for activity in route if activity.is_client()] for route in best.routes()]
    complete = best.num_clients() == data.num_customers
    feasible = bool(best.is_feasible()) and complete
    info = PyvrpInfo(distance=best.distance() / PYVRP_SCALE, feasible=feasible, iterations=found.num_iterations)
    ev = verified(data, Solution(routes), info.distance, "PyVRP", feasible=info.feasible)
    if info.feasible and not math.isclose(info.distance, ev.terms["distance"], rel_tol=DISTANCE_RTOL, abs_tol=1e-9):
        raise EvaluationMismatchError(
            f"PyVRP reports distance {info.distance!r}, the evaluator {ev.terms['distance']!r}"
        )
    if not ev.feasible:
        return Result(
            data=data,
            status="no_solution",
            method="pyvrp",
            runtime_s=runtime,
            solution=ev.solution,
            evaluation=ev,
            message="; ".join(ev.reasons[:3]),
            info=info,
        )
    return Result(
        data=data,
        status="feasible",
        method="pyvrp",
        objective=ev.objective,
        runtime_s=runtime,
        solution=ev.solution,
        evaluation=ev,
        info=info,
    )


# ---------------------------------------------------------------------- HGS


def solve_hgs(data: ProblemData, time_limit: float, seed: int = 0) -> Result:
    """Our HGS on ``data``: ``solve(data, "hgs", time_limit=..., seed=...)``.

    Raises :class:`~rccvrptw.errors.InputError` while HGS does not honour the distance objective.
    """
    from rccvrptw.solve import solve

    return solve(data, "hgs", time_limit=time_limit, seed=seed)


#: The solvers of the study by name: ``solver(data, time_limit, seed) -> Result``.
VRPTW_SOLVERS: dict[str, Callable[[ProblemData, float, int], Result]] = {"hgs": solve_hgs, "pyvrp": solve_pyvrp}


# ---------------------------------------------------------------------- the study


def vrptw_sweep(
    cases: Iterable[tuple[ProblemData, float]],
    *,
    solvers: Sequence[str] = tuple(VRPTW_SOLVERS),
    time_limit: float = 60.0,
    seed: int = 0,
) -> list[Case]:
    """The sweep of :func:`vrptw_study`: one case per instance and solver (instance-major)."""
    unknown = [s for s in solvers if s not in VRPTW_SOLVERS]
    if unknown:
        raise InputError(f"solvers: unknown {', '.join(map(repr, unknown))}; choose from {', '.join(VRPTW_SOLVERS)}")
    if not solvers:
        raise InputError("solvers: name at least one of " + ", ".join(VRPTW_SOLVERS))
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"time_limit: must be a positive number of seconds, got {time_limit!r}")
    if "pyvrp" in solvers:
        require_pyvrp()
    out: list[Case] = []
    for data, best in cases:
        for solver in dict.fromkeys(solvers):
            key = dict(instance=data.name, solver=solver, seed=seed, time_limit=time_limit)
            out.append(Case(f"{data.name} {solver}", vrptw_case, (key, data, best), (key,)))
    return out


def vrptw_case(
    key: dict[str, Any], data: ProblemData, best_known: float, *, done: frozenset[int] = frozenset()
) -> list[dict[str, Any]]:
    """The row of one instance and solver: the evaluator's distance of its plan and the gap to ``best_known``.

    A solver that refuses the instance (an :class:`~rccvrptw.errors.InputError`, e.g. HGS
    before it honours the distance objective) gives a row of status ``refused`` with the reason in ``message``.
    """
    if done:
        return []
    row: dict[str, Any] = {
        **key,
        "class": instance_class(data.name),
        "n": data.num_customers,
        "vehicles": data.num_vehicles,
        "capacity": float(data.capacity.max()),
        "best_known": best_known,
        "feasible": False,
    }
    solver = VRPTW_SOLVERS[key["solver"]]
    start = time.perf_counter()
    try:
        res = solver(data, float(key["time_limit"]), int(key["seed"]))
    except InputError as exc:
        return [{**row, "status": "refused", "runtime_s": time.perf_counter() - start, "message": str(exc)}]
    row.update(status=res.status, runtime_s=res.runtime_s, message=res.message)
    if isinstance(res.info, PyvrpInfo):
        row["solver_distance"] = res.info.distance
    else:
        row["solver_distance"] = res.objective
        row["compile_s"] = getattr(res.info, "compile_s", None)
    if res.solution is None:
        return [row]
    ev = evaluate(data, res.solution)
    distance = ev.terms["distance"]
    row.update(distance=distance, routes=res.solution.num_routes, feasible=ev.feasible)
    if ev.feasible:
        row["gap_percent"] = _gap_percent(distance, best_known)
    else:
        row["status"] = "no_solution" if res.status == "no_solution" else "infeasible"
        row["message"] = res.message or "; ".join(ev.reasons[:3])
    return [row]


def _gap_percent(distance: float, best_known: float) -> float:
    """``100 (distance − best) / best``; 0 when they differ by float noise only (totals of 0.1 steps)."""
    if math.isclose(distance, best_known, rel_tol=DISTANCE_RTOL, abs_tol=1e-9):
        return 0.0
    return 100.0 * (distance - best_known) / best_known


def vrptw_study(
    cases: Iterable[tuple[ProblemData, float]],
    *,
    solvers: Sequence[str] = tuple(VRPTW_SOLVERS),
    time_limit: float = 60.0,
    seed: int = 0,
    writer: ResultsWriter | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """HGS and PyVRP on every classical VRPTW case, the same time limit each, one solve at a time.

    The cases run one after the other in this process (no worker processes): both solvers
    get the same machine for the same seconds, so their gaps compare.

    Parameters
    ----------
    cases
        ``(instance, best-known distance)`` pairs (:func:`vrptw_cases`).
    solvers
        Names in :data:`VRPTW_SOLVERS` (default both).
    time_limit, seed
        Seconds per instance and solver; the solvers' random seed.
    writer, progress
        Rows already written are skipped; new rows are appended as their case finishes
        (:func:`~rccvrptw.bench.sweep.run_sweep`); called per finished case.

    Returns
    -------
    pandas.DataFrame
        The rows run now, columns :data:`VRPTW_COLUMNS`.
    """
    sweep = vrptw_sweep(cases, solvers=solvers, time_limit=time_limit, seed=seed)
    rows = run_sweep(sweep, writer=writer, backend=Sequential(), progress=progress)
    return pd.DataFrame(rows, columns=list(VRPTW_COLUMNS))


def drop_refused(path: str | os.PathLike[str]) -> int:
    """Remove the ``refused`` rows from the results CSV at ``path`` (atomically); return how many.

    Run before resuming (``--resume``), so that a solver that refused instances in an
    earlier run (HGS before it honoured the distance objective) gets them again. A missing
    file is left alone.
    """
    if not Path(path).exists():
        return 0
    rows = read_rows(path)
    kept = [row for row in rows if row.get("status") != "refused"]
    if len(kept) < len(rows):
        ResultsWriter(path, VRPTW_COLUMNS, VRPTW_KEY, resume=True).rewrite(kept)
    return len(rows) - len(kept)


def vrptw_class_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Per class (and ``all``) and solver: instances, feasible, mean gap % of the feasible rows;
    and ``mean_gap_both_percent``, the mean over the instances every solver of the table solved."""
    frame = as_frame(rows, numeric=("gap_percent",))
    frame["ok"] = frame["feasible"].astype(str) == "True"
    frame["gap"] = frame["gap_percent"].where(frame["ok"])
    solved = frame[frame["ok"]].groupby("instance")["solver"].nunique()
    both = set(solved[solved == frame["solver"].nunique()].index)
    frame["gap_both"] = frame["gap"].where(frame["instance"].isin(both))
    every = frame.assign(**{"class": "all"})
    table = (
        pd.concat([frame, every])
        .groupby(["class", "solver"])
        .agg(
            instances=("instance", "nunique"),
            feasible=("ok", "sum"),
            mean_gap_percent=("gap", "mean"),
            mean_gap_both_percent=("gap_both", "mean"),
        )
    )
    order = [c for c in (*CLASSES, "all") if c in table.index.get_level_values("class")]
    return table.reindex(order, level="class")


def summarize_vrptw(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> str:
    """Per instance and solver (distance, vehicles, gap), then the mean gap per class and solver, and
    with both solvers the difference of their mean gaps on the instances both solved."""
    frame = as_frame(rows, numeric=("distance", "gap_percent", "runtime_s", "best_known"))
    lines = ["instance solver  status       distance  best_known  routes    gap_%  runtime_s"]
    for r in records(frame.set_index(["instance", "solver"])):
        routes = "" if pd.isna(r["routes"]) or r["routes"] == "" else str(int(float(r["routes"])))
        lines.append(
            f"{r['instance']:8} {r['solver']:7} {r['status']:10} {r['distance']:10.1f} {r['best_known']:11.1f} "
            f"{routes:>7} {r['gap_percent']:+8.3f} {r['runtime_s']:10.1f}"
        )
    lines.append("")
    lines.append("class  solver  instances  feasible  mean_gap_%  mean_gap_%_where_all_solved")
    table = vrptw_class_table(frame)
    for r in records(table):
        lines.append(
            f"{r['class']:6} {r['solver']:7} {int(r['instances']):9d} {int(r['feasible']):9d} "
            f"{r['mean_gap_percent']:+11.3f} {r['mean_gap_both_percent']:+28.3f}"
        )
    if {"hgs", "pyvrp"} <= set(frame["solver"]):
        gaps = {str(k): float(v) for k, v in table.xs("all", level="class")["mean_gap_both_percent"].items()}
        both = frame[frame["feasible"].astype(str) == "True"].groupby("instance")["solver"].nunique()
        count = int((both == frame["solver"].nunique()).sum())
        difference = gaps["hgs"] - gaps["pyvrp"]
        lines.append(f"mean gap, hgs - pyvrp, on the {count} instance(s) every solver solved: {difference:+.3f} points")
    refused = frame[frame["status"] == "refused"]
    for solver, group in refused.groupby("solver"):
        lines.append(f"{solver} refused {len(group)} instance(s): {group['message'].iloc[0]}")
    return "\n".join(lines)
