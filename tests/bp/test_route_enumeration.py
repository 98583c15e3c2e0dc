"""Route enumeration of branch-and-price (the routes below a reduced-cost gap and their MIP),
against brute force over every route and against the enumeration solver."""

from __future__ import annotations

import math
from dataclasses import replace
from unittest.mock import patch

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rccvrptw import ProblemData
from rccvrptw.bp import BpInfo, BpParams, solve_bp
from rccvrptw.bp import search as search_module
from rccvrptw.bp.master import Master, load_unit, longest_route
from rccvrptw.bp.pricing import STATUS_COMPLETE, window_bounds, window_step
from rccvrptw.bp.route_enumeration import STATUS_ROUTE_LIMIT, enumerate_routes
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.evaluate import evaluate_route
from rccvrptw.schedule import TOLERANCE, tables
from tests.bp.duals import Duals, feasible_routes, random_duals
from tests.bp.test_bp import _same_optimum
from tests.bp.test_cuts import _cut_instance, _reduced_cost_after, capacity_instances
from tests.strategies import tiny_instances


def _enumerate(data: ProblemData, duals: Duals, threshold: float, bounded: bool, max_routes: int = 10**6) -> tuple:  # type: ignore[type-arg]
    n = data.num_customers
    allowed = np.ones((n + 1, n + 1), dtype=np.bool_)
    np.fill_diagonal(allowed, False)
    longest = longest_route(data.demand[1:], duals.capacity) if bounded else 0
    return enumerate_routes(  # type: ignore[no-any-return]
        tables(data, "worst"), duals.capacity, duals.prices, duals.thresholds, duals.penalties, allowed,
        threshold, max_routes, 10_000_000, math.inf, longest, load_unit(data.demand[1:], duals.capacity),
    )  # fmt: skip


def _feasible_routes(data: ProblemData, capacity: float) -> list[tuple[tuple[int, ...], float, float]]:
    """Every elementary route within the windows, the return and ``capacity``: (route, latency, load)."""
    return [(route, s.latency, s.load) for route, s in feasible_routes(data, capacity)]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=6, return_to_depot=None),
    seed=st.integers(0, 2**31),
    threshold=st.sampled_from([-20.0, 0.0, 5.0, 30.0, 200.0, 1e9]),
    bounded=st.booleans(),
)
def test_every_route_below_the_gap_is_listed_or_replaced(
    data: ProblemData, seed: int, threshold: float, bounded: bool
) -> None:
    """Every listed route is elementary, feasible, below the threshold, with its true cost; every
    feasible route below the threshold is listed, or a listed route of the same customers has no
    larger reduced cost and no larger cost (random duals with cuts priced on arcs)."""
    duals = random_duals(data, seed)
    status, routes, lengths, rcs, costs, _labels = _enumerate(data, duals, threshold, bounded)
    assert status == STATUS_COMPLETE
    listed: dict[frozenset[int], list[tuple[float, float]]] = {}
    for r in range(routes.shape[0]):
        route = tuple(int(v) for v in routes[r, : lengths[r]])
        assert len(set(route)) == len(route)
        sched = evaluate_route(data, route, capacity=duals.capacity)
        assert sched.load <= duals.capacity + TOLERANCE and not np.any(sched.violation > TOLERANCE)
        assert costs[r] == pytest.approx(sched.latency, abs=1e-9)
        assert rcs[r] == pytest.approx(duals.reduced_cost(sched.latency, route, sched.load), abs=1e-7)
        assert rcs[r] < threshold
        listed.setdefault(frozenset(route), []).append((float(rcs[r]), float(costs[r])))
    assert list(rcs) == sorted(rcs)
    for route, latency, load in _feasible_routes(data, duals.capacity):
        rc = duals.reduced_cost(latency, route, load)
        if rc < threshold - 1e-7:
            same = listed.get(frozenset(route), [])
            assert any(r <= rc + 1e-7 and c <= latency + 1e-7 for r, c in same), route


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=5, budget=True, return_to_depot=None),
    seed=st.integers(0, 2**31),
    steps=st.sampled_from([8, 16, 64]),
)
def test_window_bounds_are_below_every_completion(data: ProblemData, seed: int, steps: int) -> None:
    """For every feasible elementary route and each split into a label and a completion, the
    completion adds at least ``G[j, ⌊leave / step⌋, m]`` to the label's reduced cost."""
    duals = random_duals(data, seed)
    cap = duals.capacity
    longest = longest_route(data.demand[1:], cap)
    n = data.num_customers
    allowed = np.ones((n + 1, n + 1), dtype=np.bool_)
    np.fill_diagonal(allowed, False)
    tab = tables(data, "worst")
    step = float(np.max(data.due[1:])) / steps
    closing = float(duals.penalties[-1] + np.minimum(duals.penalties[:-1], 0.0).sum())
    table = window_bounds(tab, duals.prices, allowed, closing, longest, step)
    assert window_step(tab, longest) >= 0.0
    for route, _latency, load in _feasible_routes(data, cap):
        after = _reduced_cost_after(data, duals.prices, route)
        fleet = sum(p for t, p in zip(duals.thresholds, duals.penalties) if load > t + TOLERANCE)
        total = after[-1][1] + fleet
        for k, (leave, cost) in enumerate(after):
            m = len(route) - k - 1
            index = min(max(math.floor(leave / step - 1e-9), 0), table.shape[1] - 1)
            assert total - cost >= table[route[k], index, m] - 1e-7


def test_route_limit_is_reported() -> None:
    """More routes below the threshold than ``max_routes``: the list is not complete."""
    data = _cut_instance()
    duals = random_duals(data, 3)
    status, routes, *_ = _enumerate(data, duals, 1e9, True, max_routes=5)
    assert status == STATUS_ROUTE_LIMIT and routes.shape[0] == 5


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=6, return_to_depot=None))
def test_the_pool_mip_over_every_route_is_the_optimum(data: ProblemData) -> None:
    """The set-partitioning MIP over every feasible route finds the enumeration solver's optimum."""
    exact = solve_enumerate(data)
    master = Master(data, BpParams())
    feasible = [(route, latency) for route, latency, _ in _feasible_routes(data, float(master.capacity))]
    pool = master.solve_pool([r for r, _ in feasible], [c for _, c in feasible], 30.0, 1e-9)
    assert pool.proven
    if exact.solution is None:
        assert pool.routes is None
        return
    assert pool.routes is not None
    assert sum(master.route_cost(r) or math.inf for r in pool.routes) == pytest.approx(exact.objective, rel=1e-9)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=7, return_to_depot=None) | capacity_instances(), warm=st.booleans())
def test_bp_enumerating_at_any_gap_keeps_the_optimum(data: ProblemData, warm: bool) -> None:
    """Enumeration tried at every gap (not only within 1 % of the root LP), with or without the
    optimal plan as the start, still proves the enumeration solver's optimum."""
    exact = solve_enumerate(data)
    start = exact.solution if warm else None
    with patch.object(search_module, "ENUMERATION_GAP", math.inf):
        params = BpParams(mip_heuristic_time=0.0, diving=False, route_enumeration=True)
        res = solve_bp(data, params, time_limit=60, initial_solution=start)
    _same_optimum(exact, res)


def test_enumeration_closes_the_search() -> None:
    """From the optimal plan, the enumeration's MIP proves it at the root and ends the search
    there, where the search without it branches (the cut instance: its root LP is fractional)."""
    data = _cut_instance()
    exact = solve_enumerate(data)
    params = BpParams(
        mip_heuristic_time=0.0, diving=False, arc_fixing=False, subset_row_cuts=False, route_enumeration=True
    )
    with patch.object(search_module, "ENUMERATION_GAP", math.inf):
        res = solve_bp(data, params, time_limit=60, initial_solution=exact.solution)
        off = solve_bp(data, replace(params, route_enumeration=False), time_limit=60, initial_solution=exact.solution)
    assert isinstance(res.info, BpInfo) and isinstance(off.info, BpInfo)
    assert res.info.routes_enumerated > 0 and res.info.nodes == 1 < off.info.nodes
    _same_optimum(exact, res)
