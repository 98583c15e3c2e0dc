"""Exact solution of tiny instances by enumeration: the test oracle (``method="enumerate"``).

Two stages. (1) A depth-first search over every customer sequence keeps, for each subset of
customers, the cheapest feasible single route visiting exactly that subset; a prefix that
misses a window is cut, since every extension of it is late too. (2) A dynamic program over
vehicles and subsets chooses which subsets the vehicles serve (each at most one route,
within its capacity). The schedules follow the evaluator's recursion, including the budget
layers, and the final plan is re-checked by :func:`rccvrptw.evaluate`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.evaluate import Solution, evaluate_route, route_objective, verified
from rccvrptw.methods import Context, Method
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.schedule import IMPROVEMENT, TOLERANCE, depart, extend, return_lateness, tables, within

__all__ = ["MAX_ENUMERATION_CUSTOMERS", "METHOD", "EnumerateParams", "best_single_routes", "solve_enumerate"]

#: Instances above this size are refused: the search grows like ``n!``.
MAX_ENUMERATION_CUSTOMERS = 9


def _visit_routes(data: ProblemData, visit: Callable[[int, list[int], float], None], deadline: float) -> None:
    """Call ``visit(mask, path, latency)`` for every feasible route (``latency``: its worst-case starts summed).

    A depth-first search over customer sequences within the largest capacity; a prefix that
    misses a window is cut, since every extension of it is late too.
    """
    n = data.num_customers
    tab = tables(data, "worst")
    due = data.due.tolist()
    dem = data.demand.tolist()
    max_cap = float(data.capacity.max())
    counter = [0]

    def dfs(prev: int, mask: int, leave: list[float], latency: float, load: float, path: list[int]) -> None:
        counter[0] += 1
        if counter[0] % 4096 == 0 and time.perf_counter() > deadline:
            raise TimeoutError
        for v in range(1, n + 1):
            bit = 1 << (v - 1)
            if mask & bit:
                continue
            new_load = load + dem[v]
            if not within(new_load, max_cap):
                continue
            _, start, new_leave, _late = extend(tab, leave, prev, v)
            if not within(start[-1], due[v]):
                continue
            new_lat = latency + start[-1]
            path.append(v)
            if return_lateness(tab, new_leave, v)[1] <= TOLERANCE:
                visit(mask | bit, path, new_lat)
            dfs(v, mask | bit, new_leave, new_lat, new_load, path)
            path.pop()

    dfs(0, 0, depart(tab), 0.0, 0.0, [])


def best_single_routes(data: ProblemData, deadline: float = math.inf) -> tuple[list[float], list[tuple[int, ...]]]:
    """Cheapest feasible route for every subset of customers (bit ``i-1`` = customer ``i``).

    Returns ``(cost, sequence)`` lists indexed by subset mask; ``inf`` where no feasible
    ordering exists (or the subset's demand exceeds the largest capacity).
    """
    n = data.num_customers
    # the seed's objective is summed along the search; any other is the evaluator's, per route
    weighted = not data.latency_only
    cost = [math.inf] * (1 << n)
    seq: list[tuple[int, ...]] = [()] * (1 << n)
    cost[0] = 0.0

    def keep(mask: int, path: list[int], latency: float) -> None:
        value = route_objective(data, path) if weighted else latency
        if value < cost[mask]:
            cost[mask] = value
            seq[mask] = tuple(path)

    _visit_routes(data, keep, deadline)
    return cost, seq


def _subset_loads(data: ProblemData) -> list[float]:
    """The demand of every subset of customers, by mask (bit ``i-1`` = customer ``i``)."""
    demand = data.demand.tolist()
    load = [0.0] * (1 << data.num_customers)
    for mask in range(1, 1 << data.num_customers):
        low = mask & -mask
        load[mask] = load[mask ^ low] + demand[low.bit_length()]
    return load


def _combine(data: ProblemData, cost: list[float], deadline: float) -> tuple[float, list[int]]:
    """Best assignment of disjoint subsets to vehicles covering every customer."""
    n = data.num_customers
    full = (1 << n) - 1
    load = _subset_loads(data)
    f = [math.inf] * (1 << n)
    f[0] = 0.0
    choice: list[list[int]] = []
    for cap in sorted(data.capacity.tolist()):
        g = f[:]
        pick = [0] * (1 << n)
        for s in range(1, full + 1):
            if time.perf_counter() > deadline:
                raise TimeoutError
            best = g[s]
            t = s
            while t:
                ct = cost[t]
                if ct < math.inf and within(load[t], cap):
                    rest = f[s ^ t]
                    if rest + ct < best - IMPROVEMENT:
                        best = rest + ct
                        pick[s] = t
                t = (t - 1) & s
            g[s] = best
        f = g
        choice.append(pick)
    if f[full] == math.inf:
        return math.inf, []
    subsets: list[int] = []
    s = full
    for pick in reversed(choice):
        t = pick[s]
        if t:
            subsets.append(t)
            s ^= t
    if s != 0:  # pragma: no cover - the DP's bookkeeping guarantees s == 0
        raise EvaluationMismatchError("enumeration: subset reconstruction failed")
    return f[full], subsets


#: A partial plan under term limits: its cost, its limited terms and its routes.
_Label = tuple[float, tuple[float, ...], tuple[tuple[int, ...], ...]]


def _insert(labels: list[_Label], label: _Label) -> None:
    """Add ``label`` to the non-dominated ``labels`` (lower cost and lower limited terms are better)."""
    cost, vec, _ = label
    for c, v, _ in labels:
        if c <= cost and all(a <= b for a, b in zip(v, vec)):
            return
    labels[:] = [x for x in labels if not (cost <= x[0] and all(a <= b for a, b in zip(vec, x[1])))]
    labels.append(label)


def _limited_routes(data: ProblemData, deadline: float) -> list[list[_Label]]:
    """Per subset mask, every route of it not dominated in (cost, limited terms)."""
    names = list(data.objective.limits)
    labels: list[list[_Label]] = [[] for _ in range(1 << data.num_customers)]

    def keep(mask: int, path: list[int], latency: float) -> None:
        terms = evaluate_route(data, path).terms
        _insert(labels[mask], (data.objective.combine(terms), tuple(terms[k] for k in names), (tuple(path),)))

    _visit_routes(data, keep, deadline)
    return labels


def _combine_limited(data: ProblemData, deadline: float) -> tuple[float, list[tuple[int, ...]]]:
    """The cheapest plan whose terms meet ``data.objective.limits``: :func:`_combine` over label sets.

    Under a limit the cheapest route of a subset may not be the one to use (a dearer one may
    have less of the limited term), so each subset keeps its non-dominated routes and each
    partial plan its non-dominated labels; a label over a limit is dropped at once (every
    term is non-negative, so it only grows).
    """
    n = data.num_customers
    full = (1 << n) - 1
    routes = _limited_routes(data, deadline)
    over_limits = data.objective.within_limits
    names = list(data.objective.limits)
    load = _subset_loads(data)
    f: list[list[_Label]] = [[] for _ in range(1 << n)]
    f[0] = [(0.0, tuple(0.0 for _ in names), ())]
    for cap in sorted(data.capacity.tolist()):
        g = [list(labels) for labels in f]
        for s in range(1, full + 1):
            if time.perf_counter() > deadline:
                raise TimeoutError
            t = s
            while t:
                if routes[t] and within(load[t], cap):
                    for cost, vec, plan in f[s ^ t]:
                        for c, v, r in routes[t]:
                            total = tuple(a + b for a, b in zip(vec, v))
                            if not over_limits(dict(zip(names, total))):
                                _insert(g[s], (cost + c, total, plan + r))
                t = (t - 1) & s
        f = g
    if not f[full]:
        return math.inf, []
    cost, _, plan = min(f[full], key=lambda label: label[0])
    return cost, list(plan)


def solve_enumerate(
    data: ProblemData,
    *,
    time_limit: float | None = None,
    max_customers: int = MAX_ENUMERATION_CUSTOMERS,
    progress: Callable[[str], None] | None = None,
) -> Result:
    """Solve a tiny instance exactly by enumeration.

    Parameters
    ----------
    data
        The instance; at most ``max_customers`` customers.
    time_limit
        Seconds; on expiry the result is ``no_solution`` (enumeration has no incumbent).
    max_customers
        Refuse larger instances (default :data:`MAX_ENUMERATION_CUSTOMERS`).

    Returns
    -------
    Result
        ``optimal`` with bound = objective, or ``infeasible``.
    """
    n = data.num_customers
    if n > max_customers:
        raise InputError(
            f"method 'enumerate' is for tiny instances (at most {max_customers} customers); "
            f"{data.name!r} has {n}: use method='milp' or 'hgs'"
        )
    t0 = time.perf_counter()
    deadline = math.inf if time_limit is None else t0 + time_limit
    try:
        if data.objective.limits:
            total, routes = _combine_limited(data, deadline)
        else:
            cost, seq = best_single_routes(data, deadline)
            total, subsets = _combine(data, cost, deadline)
            routes = [seq[t] for t in subsets]
    except TimeoutError:
        return Result(
            data=data,
            status="no_solution",
            method="enumerate",
            runtime_s=time.perf_counter() - t0,
            message=f"time limit of {time_limit:g} s reached",
        )
    runtime = time.perf_counter() - t0
    if total == math.inf:
        return Result(
            data=data,
            status="infeasible",
            method="enumerate",
            runtime_s=runtime,
            message="no assignment of customers to vehicles meets every window and capacity"
            + data.objective.limits_note(),
        )
    solution = Solution(routes)
    ev = verified(data, solution, total, "enumeration")
    if progress:
        progress(f"enumerated {n} customers in {runtime:.2f} s")
    obj = ev.objective
    return Result(
        data=data,
        status="optimal",
        method="enumerate",
        objective=obj,
        bound=obj,
        runtime_s=runtime,
        solution=solution,
        evaluation=ev,
    )


@dataclass(frozen=True)
class EnumerateParams:
    """Enumeration has no options: it is exact and needs none."""


def _supports(data: ProblemData) -> str | None:
    n = data.num_customers
    if n > MAX_ENUMERATION_CUSTOMERS:
        return (
            f"method 'enumerate' is for tiny instances (at most {MAX_ENUMERATION_CUSTOMERS} customers); "
            f"{data.name!r} has {n}: use method='bp', 'milp' or 'hgs'"
        )
    return None


def _run(data: ProblemData, params: EnumerateParams, ctx: Context) -> Result:
    return solve_enumerate(data, time_limit=ctx.time_limit)


#: The method as registered in :data:`rccvrptw.methods.METHODS`.
METHOD = Method(
    name="enumerate",
    params=EnumerateParams,
    run=_run,
    supports=_supports,
    exact=True,
    accepts_initial_solution=False,
    description="exact enumeration of every plan (tiny instances, the test oracle)",
)
