"""Exact solution of tiny instances by enumeration: the test oracle (``method="enumerate"``).

Two stages. (1) A depth-first search over every customer sequence keeps, for each subset of
customers, the cheapest feasible single route visiting exactly that subset; a prefix that
misses a window is cut, since every extension of it is late too. (2) A dynamic program over
vehicles and subsets chooses which subsets the vehicles serve (each at most one route,
within its capacity). The schedules follow the evaluator's recursion, including the budget
layers, and the final plan is re-checked by :func:`rccvrptw.evaluate`.

With several trips or vehicles that start mid-shift (``not data.is_single_wave``) stage (1)
runs once per vehicle over whole *tours*: after any stop the search may also go back to the
depot, reload and begin the next trip (at most ``max_trips``), the first trip leaves from the
vehicle's start and holds its parcels on board; stage (2) then picks one tour per vehicle.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.evaluate import Solution, evaluate_route, route_objective, tour_objective, verified
from rccvrptw.methods import Context, Method
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.schedule import IMPROVEMENT, TOLERANCE, depart, extend, fleet, return_lateness, tables, within

__all__ = [
    "MAX_ENUMERATION_CUSTOMERS",
    "METHOD",
    "EnumerateParams",
    "best_single_routes",
    "best_tours",
    "solve_enumerate",
]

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


#: One vehicle's tour: its trips in order.
_Tour = tuple[tuple[int, ...], ...]


def _visit_tours(
    data: ProblemData, vehicle: int, visit: Callable[[int, list[list[int]], float], None], deadline: float
) -> None:
    """Call ``visit(mask, trips, latency)`` for every feasible tour of ``vehicle``.

    A depth-first search over customer sequences with a reload at the depot allowed after any
    stop; a prefix that misses a window (or a return its horizon) is cut. The tours visited
    deliver the vehicle's parcels on board on their first trip (only those when it starts away).
    """
    n = data.num_customers
    tab = tables(data, "worst")
    fl = fleet(data, "worst")
    due = data.due.tolist()
    dem = data.demand.tolist()
    cap = float(data.capacity[vehicle])
    owner = fl.onboard.tolist()
    onboard = sum(1 << (c - 1) for c in range(1, n + 1) if owner[c] == vehicle)
    only_onboard = bool(fl.away[vehicle] and fl.loaded[vehicle])
    reload = float(fl.reload[vehicle])
    horizon = float(fl.horizon[vehicle])
    counter = [0]

    def dfs(prev: int, mask: int, leave: list[float], latency: float, load: float, trips: list[list[int]]) -> None:
        counter[0] += 1
        if counter[0] % 4096 == 0 and time.perf_counter() > deadline:
            raise TimeoutError
        first = len(trips) == 1
        trip = trips[-1]
        origin = fl.origin(vehicle, 0) if first and not trip else None
        for v in range(1, n + 1):
            bit = 1 << (v - 1)
            if mask & bit or (owner[v] >= 0 and owner[v] != vehicle) or (first and only_onboard and not onboard & bit):
                continue
            new_load = load + dem[v]
            if not within(new_load, cap):
                continue
            _, start, new_leave, _late = extend(tab, leave, prev, v, origin=origin)
            if not within(start[-1], due[v]):
                continue
            new_mask = mask | bit
            new_lat = latency + start[-1]
            trip.append(v)
            delivered = not first or (new_mask & onboard) == onboard
            back, late = return_lateness(tab, new_leave, v)
            if delivered and late <= TOLERANCE and (not tab.return_to_depot or within(back, horizon)):
                visit(new_mask, trips, new_lat)
            dfs(v, new_mask, new_leave, new_lat, new_load, trips)
            if delivered and len(trips) < fl.max_trips and within(back, horizon):
                trips.append([])
                dfs(0, new_mask, depart(tab, back + reload), new_lat, 0.0, trips)
                trips.pop()
            trip.pop()

    start_leave = (
        [float(fl.start_time[vehicle])] * (tab.layers + 1) if only_onboard else depart(tab, fl.first_departure(vehicle))
    )
    dfs(0, 0, start_leave, 0.0, 0.0, [[]])


def best_tours(data: ProblemData, vehicle: int, deadline: float = math.inf) -> tuple[list[float], list[_Tour]]:
    """Cheapest feasible tour of ``vehicle`` for every subset of customers (bit ``i-1`` = customer ``i``).

    The empty tour costs 0 unless the vehicle has parcels on board (then ``inf``).
    """
    n = data.num_customers
    weighted = not data.latency_only
    cost = [math.inf] * (1 << n)
    seq: list[_Tour] = [()] * (1 << n)
    if not data.starts[vehicle].onboard:
        cost[0] = 0.0

    def keep(mask: int, trips: list[list[int]], latency: float) -> None:
        value = tour_objective(data, vehicle, trips) if weighted else latency
        if value < cost[mask]:
            cost[mask] = value
            seq[mask] = tuple(tuple(t) for t in trips)

    _visit_tours(data, vehicle, keep, deadline)
    return cost, seq


def _combine_tours(data: ProblemData, deadline: float) -> tuple[float, list[_Tour]]:
    """One tour per vehicle covering every customer once, at least cost (a DP over vehicles and subsets)."""
    n = data.num_customers
    full = (1 << n) - 1
    f = [math.inf] * (1 << n)
    f[0] = 0.0
    picks: list[tuple[list[int], list[_Tour]]] = []
    for v in range(data.num_vehicles):
        cost, seq = best_tours(data, v, deadline)
        g = [math.inf] * (1 << n)
        pick = [0] * (1 << n)
        for s in range(full + 1):
            if time.perf_counter() > deadline:
                raise TimeoutError
            best = math.inf
            t = s
            while True:
                ct = cost[t]
                if ct < math.inf and f[s ^ t] + ct < best - IMPROVEMENT:
                    best = f[s ^ t] + ct
                    pick[s] = t
                if t == 0:
                    break
                t = (t - 1) & s
            g[s] = best
        f = g
        picks.append((pick, seq))
    if f[full] == math.inf:
        return math.inf, []
    tours: list[_Tour] = [()] * data.num_vehicles
    s = full
    for v in reversed(range(data.num_vehicles)):
        pick, seq = picks[v]
        tours[v] = seq[pick[s]]
        s ^= pick[s]
    return f[full], tours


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
    if data.objective.limits and not data.is_single_wave:
        raise InputError(_LIMITS_WITH_TOURS)
    t0 = time.perf_counter()
    deadline = math.inf if time_limit is None else t0 + time_limit
    vehicles: list[int] | None = None
    try:
        if not data.is_single_wave:
            total, tours = _combine_tours(data, deadline)
            vehicles = [v for v, tour in enumerate(tours) for _ in tour]
            routes = [trip for tour in tours for trip in tour]
        elif data.objective.limits:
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
    solution = Solution(routes, vehicles)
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


_LIMITS_WITH_TOURS = (
    "method 'enumerate' does not combine term limits with several trips or mid-shift starts; "
    "use method='milp' (formulation 'trips'), or weigh the term instead"
)


@dataclass(frozen=True)
class EnumerateParams:
    """Enumeration has no options: it is exact and needs none."""


def _supports(data: ProblemData) -> str | None:
    n = data.num_customers
    if data.objective.limits and not data.is_single_wave:
        return _LIMITS_WITH_TOURS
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
