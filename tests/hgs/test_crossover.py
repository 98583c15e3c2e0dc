"""The crossover operators: order crossover and SREX (whole routes of one parent into the other)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rccvrptw import InputError, ProblemData, evaluate, solve
from rccvrptw.hgs import PenaltyManager, PenaltyParams, compile_kernels, search_instance
from rccvrptw.hgs.crossover import SREX_FROM, crossover_for, order_crossover, srex
from rccvrptw.hgs.population import Individual
from rccvrptw.hgs.search import individual
from tests.strategies import tiny_instances

compile_kernels()


def _random_individual(data: ProblemData, rng: np.random.Generator) -> Individual:
    """A random plan: a permutation cut at random points over random vehicle slots."""
    inst = search_instance(data)
    n, k = data.num_customers, inst.num_slots
    tour = rng.permutation(np.arange(1, n + 1, dtype=np.int64))
    slots = rng.integers(0, k, size=n)
    rlen = np.bincount(slots, minlength=k).astype(np.int64)
    cost = PenaltyManager.for_instance(inst, PenaltyParams()).cost_evaluator()
    return individual(inst, tour, rlen, cost)


def _routes(tour: np.ndarray, rlen: np.ndarray) -> list[list[int]]:
    ends = np.cumsum(rlen)
    return [tour[e - m : e].tolist() for e, m in zip(ends.tolist(), rlen.tolist())]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_instances(max_customers=12, max_vehicles=5, return_to_depot=None), st.integers(0, 2**32 - 1))
def test_srex_child_is_a_plan_of_the_parents_routes(data: ProblemData, seed: int) -> None:
    """Every customer once, on at most the fleet's vehicles; every route of the child holds a
    route of the first parent in order, or is the route of the second parent on the same
    vehicle with the moved customers taken out (orphans may be put into either)."""
    rng = np.random.default_rng(seed)
    inst = search_instance(data)
    p1, p2 = _random_individual(data, rng), _random_individual(data, rng)
    tour, rlen = srex(inst, p1, p2, rng)
    n = data.num_customers
    assert sorted(tour.tolist()) == list(range(1, n + 1))
    assert rlen.shape == (inst.num_slots,) and rlen.sum() == n and (rlen >= 0).all()
    child = _routes(tour, rlen)
    where = {v: slot for slot, route in enumerate(child) for v in route}
    moved = [r for r in _routes(p1.tour, p1.rlen) if r and _subsequence(r, child[where[r[0]]])]
    assert moved, "at least one route of the first parent is moved whole"
    in_moved = {v for r in moved for v in r}
    second = _routes(p2.tour, p2.rlen)
    for slot, route in enumerate(child):
        if not route or any(_subsequence(r, route) for r in moved):
            continue
        # Otherwise a route of the second parent on its own vehicle: its customers not moved
        # keep their order (orphans may be put in between).
        kept = [v for v in second[slot] if v not in in_moved]
        assert kept and _subsequence(kept, route)


def _subsequence(part: list[int], whole: list[int]) -> bool:
    """Whether ``part`` appears in ``whole`` in order (other customers in between allowed)."""
    it = iter(whole)
    return all(v in it for v in part)


def test_srex_moves_routes_between_good_parents() -> None:
    """On two locally optimised plans of a 40-customer instance the child keeps most routes whole."""
    data = _medium_instance()
    a = solve(data, "hgs", max_iterations=20, seed=1, crossover="ox")
    b = solve(data, "hgs", max_iterations=20, seed=2, crossover="ox")
    inst = search_instance(data)
    cost = PenaltyManager.for_instance(inst, PenaltyParams()).cost_evaluator()

    def ind(sol) -> Individual:  # type: ignore[no-untyped-def]
        routes = [list(r) for r in sol.routes] + [[]] * (inst.num_slots - sol.num_routes)
        return individual(inst, np.array([v for r in routes for v in r]), np.array([len(r) for r in routes]), cost)

    pa, pb = ind(a.solution), ind(b.solution)
    whole = {tuple(r) for r in a.solution.routes} | {tuple(r) for r in b.solution.routes}
    rng = np.random.default_rng(0)
    for _ in range(20):
        tour, rlen = srex(inst, pa, pb, rng)
        child = [r for r in _routes(tour, rlen) if r]
        assert sum(tuple(r) in whole for r in child) >= 1


def _medium_instance() -> ProblemData:
    rng = np.random.default_rng(3)
    n = 40
    pts = rng.uniform(0, 100, size=(n + 1, 2))
    ready = np.r_[0.0, rng.uniform(0, 300, n)]
    return ProblemData.from_coordinates(
        pts, ready=ready, due=np.r_[2000.0, ready[1:] + 300], capacity=10, vehicles=8, name="medium"
    )


def test_order_crossover_keeps_a_permutation() -> None:
    """The order crossover's child is a permutation of the customers, with tours too."""
    data = _medium_instance()
    rng = np.random.default_rng(1)
    p1, p2 = _random_individual(data, rng), _random_individual(data, rng)
    child = order_crossover(p1, p2, rng)
    assert sorted(child.tolist()) == list(range(1, data.num_customers + 1))
    # Tours: the reload markers (0) between trips are left out.
    t1 = Individual(np.array([1, 2, 0, 3, 4, 0, 5]), np.array([7, 0]), 0.0, 0.0, 0.0)
    t2 = Individual(np.array([5, 4, 0, 3, 2, 1]), np.array([3, 3]), 0.0, 0.0, 0.0)
    for _ in range(10):
        assert sorted(order_crossover(t1, t2, rng).tolist()) == [1, 2, 3, 4, 5]


def test_auto_picks_srex_from_its_size_and_never_for_tours() -> None:
    """``auto`` is order crossover below SREX_FROM customers and with tours, SREX from it on;
    an explicit SREX on tours and an unknown name are refused."""
    small = search_instance(_medium_instance())
    assert crossover_for(small, "auto") == "ox" and crossover_for(small, "srex") == "srex"
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 100, size=(SREX_FROM + 1, 2))
    n = SREX_FROM
    large = ProblemData.from_coordinates(pts, ready=np.zeros(n + 1), due=np.full(n + 1, 1e6), capacity=20, vehicles=20)
    assert crossover_for(search_instance(large), "auto") == "srex"
    tours = search_instance(_medium_instance().replace(max_trips=2))
    assert crossover_for(tours, "auto") == "ox"
    with pytest.raises(InputError, match="does not apply to tours"):
        crossover_for(tours, "srex")
    with pytest.raises(InputError, match="crossover: must be one of"):
        solve(_medium_instance(), "hgs", max_iterations=1, crossover="pmx")


def test_srex_on_a_larger_instance_gives_a_feasible_plan() -> None:
    """``auto`` on 200 customers runs SREX; the plan passes the evaluator."""
    rng = np.random.default_rng(5)
    n = SREX_FROM
    pts = rng.uniform(0, 1000, size=(n + 1, 2))
    data = ProblemData.from_coordinates(
        pts,
        ready=np.zeros(n + 1),
        due=np.full(n + 1, 1e6),
        capacity=100,
        vehicles=30,
        demand=np.r_[0, rng.integers(1, 10, n)],
    )
    res = solve(data, "hgs", max_iterations=30, seed=0)
    assert res.status == "feasible"
    assert evaluate(data, res.solution).feasible
    assert res.objective == pytest.approx(evaluate(data, res.solution).total_latency, rel=1e-12)
