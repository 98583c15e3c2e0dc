"""The enumeration oracle against a naive brute force over all plans."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings

from rccvrptw import InputError, ProblemData, evaluate, solve
from tests.strategies import tiny_instances


def _all_plans(n: int, k: int) -> itertools.chain[list[list[int]]]:
    """Every way to split ordered customers into at most k non-empty routes."""

    def gen() -> list[list[list[int]]]:
        out: list[list[list[int]]] = []
        for perm in itertools.permutations(range(1, n + 1)):
            for cuts in range(min(k, n)):
                for pos in itertools.combinations(range(1, n), cuts):
                    bounds = [0, *pos, n]
                    out.append([list(perm[a:b]) for a, b in itertools.pairwise(bounds)])
        return out

    return itertools.chain(gen())


def _brute_force(data: ProblemData) -> float:
    best = math.inf
    for plan in _all_plans(data.num_customers, data.num_vehicles):
        ev = evaluate(data, plan)
        if ev.feasible:
            best = min(best, ev.total_latency)
    return best


@settings(max_examples=60, deadline=None)
@given(data=tiny_instances(max_customers=5, budget=True, return_to_depot=None))
def test_enumeration_equals_brute_force(data: ProblemData) -> None:
    """Enumeration's optimum equals the best evaluator cost over all plans (or both infeasible)."""
    res = solve(data, "enumerate")
    best = _brute_force(data)
    if best == math.inf:
        assert res.status == "infeasible"
    else:
        assert res.status == "optimal"
        assert res.objective == pytest.approx(best, abs=1e-9)
        assert res.is_feasible() and res.bound == res.objective


def test_paper_instance(rc_207_4: ProblemData) -> None:
    """rc_207.4 with 6 vehicles: every customer gets its own robot when that is fastest."""
    res = solve(rc_207_4, "enumerate")
    assert res.status == "optimal" and res.objective == pytest.approx(245.0312, abs=1e-3)


def test_refuses_large_instances() -> None:
    """More than the enumeration limit is refused with a pointer to the other methods."""
    import numpy as np

    n = 12
    d = ProblemData(
        travel_time=np.ones((n + 1, n + 1)), ready=[0] * (n + 1), due=[99] * (n + 1), capacity=n, vehicles=1
    )
    with pytest.raises(InputError, match="use method='bp', 'milp' or 'hgs'"):
        solve(d, "enumerate")


def test_infeasible_reports_reason() -> None:
    """An unreachable customer is reported as infeasible, naming the customer."""
    d = ProblemData(travel_time=[[0, 5], [5, 0]], ready=[0, 0], due=[9, 3], capacity=1, vehicles=1)
    res = solve(d, "enumerate")
    assert res.status == "infeasible" and "customer 1" in res.message
