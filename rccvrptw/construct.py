"""A fast constructive heuristic: time-window-aware cheapest insertion for total latency.

Used as the default MIP start of the strong formulation. Customers are taken in a few
orders (by due time, by ready time, by distance from the depot); each is inserted at the
position of the route that increases the worst-case total latency least while keeping every
window and the route's capacity. A relocate pass then moves single customers while that
lowers the objective. The best plan found is re-checked by :func:`rccvrptw.evaluate`.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence

from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.schedule import IMPROVEMENT, route_latency, tables, within

__all__ = ["construct", "solve_construct"]

log = logging.getLogger(__name__)


class _RouteCost:
    """Worst-case latency of candidate sequences (``inf`` when infeasible), from the schedule algebra."""

    def __init__(self, data: ProblemData) -> None:
        self.tab = tables(data, "worst")

    def latency(self, route: Sequence[int]) -> float:
        """Worst-case total latency of ``route``, ``inf`` if a window (or the return) is missed."""
        return route_latency(self.tab, route)


def _insert_all(
    data: ProblemData, cost: _RouteCost, order: Sequence[int], caps: Sequence[float]
) -> list[list[int]] | None:
    """Cheapest feasible insertion of ``order`` into routes with capacities ``caps``."""
    q = data.demand.tolist()
    routes: list[list[int]] = [[] for _ in caps]
    loads = [0.0] * len(caps)
    lat = [0.0] * len(caps)
    for c in order:
        best = (math.inf, -1, -1)
        opened = False
        for k, route in enumerate(routes):
            if not within(loads[k] + q[c], caps[k]):
                continue
            if not route:
                # Empty routes are interchangeable up to capacity: try only the first of each size.
                if opened:
                    continue
                opened = True
            for pos in range(len(route) + 1):
                cand = [*route[:pos], c, *route[pos:]]
                delta = cost.latency(cand) - lat[k]
                if delta < best[0] - IMPROVEMENT:
                    best = (delta, k, pos)
        if best[1] < 0:
            return None
        _, k, pos = best
        routes[k].insert(pos, c)
        loads[k] += q[c]
        lat[k] += best[0]
    return routes


def _relocate(
    data: ProblemData, cost: _RouteCost, routes: list[list[int]], caps: Sequence[float], deadline: float
) -> list[list[int]]:
    """First-improvement relocate of single customers until no move lowers the latency."""
    q = data.demand.tolist()
    lat = [cost.latency(r) for r in routes]
    loads = [sum(q[c] for c in r) for r in routes]
    improved = True
    while improved and time.perf_counter() < deadline:
        improved = False
        for a in range(len(routes)):
            pos_a = 0
            while pos_a < len(routes[a]):
                c = routes[a][pos_a]
                without = routes[a][:pos_a] + routes[a][pos_a + 1 :]
                lat_without = cost.latency(without)
                gain_remove = lat[a] - lat_without
                best = (IMPROVEMENT, -1, -1)
                for b in range(len(routes)):
                    if b != a and not within(loads[b] + q[c], caps[b]):
                        continue
                    base = without if b == a else routes[b]
                    base_lat = lat_without if b == a else lat[b]
                    for pos in range(len(base) + 1):
                        if b == a and pos == pos_a:
                            continue
                        delta = cost.latency([*base[:pos], c, *base[pos:]]) - base_lat
                        if gain_remove - delta > best[0]:
                            best = (gain_remove - delta, b, pos)
                if best[1] >= 0:
                    _, b, pos = best
                    routes[a] = without
                    lat[a] = lat_without
                    loads[a] -= q[c]
                    routes[b].insert(pos, c)
                    lat[b] = cost.latency(routes[b])
                    loads[b] += q[c]
                    improved = True
                else:
                    pos_a += 1
    return routes


def construct(data: ProblemData, *, time_limit: float | None = 2.0) -> Solution | None:
    """Build a feasible plan quickly by time-window-aware cheapest insertion.

    Parameters
    ----------
    data
        The instance (worst case of its uncertainty set, as in the evaluator).
    time_limit
        Soft limit in seconds for the improvement phase (``None``: until no move improves).

    Returns
    -------
    Solution or None
        The best feasible plan found, or ``None`` if no insertion order led to one (this
        does not prove infeasibility).

    References
    ----------
    Solomon, M. M. (1987). Algorithms for the vehicle routing and scheduling problems with
    time window constraints. *Operations Research* 35(2), 254–265 (insertion heuristics).
    """
    t0 = time.perf_counter()
    deadline = math.inf if time_limit is None else t0 + time_limit
    cost = _RouteCost(data)
    caps = [float(data.capacity[k]) for k in data.vehicles_by_capacity]
    cust = list(data.customers)
    d0 = data.worst_travel_time[0]
    orders = [
        sorted(cust, key=lambda c: (data.due[c], data.ready[c], c)),
        sorted(cust, key=lambda c: (data.ready[c], data.due[c], c)),
        sorted(cust, key=lambda c: (d0[c], data.due[c], c)),
        sorted(cust, key=lambda c: (data.due[c] - data.ready[c], data.due[c], c)),
    ]
    best: Solution | None = None
    best_cost = math.inf
    for order in orders:
        routes = _insert_all(data, cost, order, caps)
        if routes is None:
            continue
        routes = _relocate(data, cost, routes, caps, deadline)
        sol = Solution(routes)
        ev = evaluate(data, sol)
        if ev.feasible and ev.objective < best_cost - IMPROVEMENT:
            best, best_cost = sol, ev.objective
        if time.perf_counter() > deadline:
            break
    log.debug(
        "construct: %s in %.3f s", "no plan" if best is None else f"latency {best_cost:.4f}", time.perf_counter() - t0
    )
    return best


def solve_construct(data: ProblemData, *, time_limit: float | None = 2.0) -> Result:
    """Run :func:`construct` and wrap its plan in a :class:`~rccvrptw.result.Result` (no bound)."""
    t0 = time.perf_counter()
    sol = construct(data, time_limit=time_limit)
    runtime = time.perf_counter() - t0
    if sol is None:
        return Result(
            data=data,
            status="no_solution",
            method="construct",
            runtime_s=runtime,
            message="insertion found no feasible plan (this does not prove infeasibility)",
        )
    ev = evaluate(data, sol)
    return Result(
        data=data,
        status="feasible",
        method="construct",
        objective=ev.objective,
        runtime_s=runtime,
        solution=sol,
        evaluation=ev,
    )
