"""``rccvrptw.testing``: the public strategies draw valid instances and plans, and shrink."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, find, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw.errors import InputError
from rccvrptw.testing import instances, instances_with_plans, plans, uncertainty_sets


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances_with_plans(max_customers=5, max_vehicles=3, uncertainty=("nominal", "box", "budget")))
def test_plans_visit_every_customer_once_within_the_fleet(case) -> None:
    """A drawn plan is a partition of the customers into at most K routes, and the evaluator takes it."""
    data, plan = case
    assert 1 <= data.num_customers <= 5 and 1 <= data.num_vehicles <= 3
    assert sorted(c for r in plan.routes for c in r) == list(data.customers)
    assert plan.num_routes <= data.num_vehicles
    ev = rc.evaluate(data, plan)
    assert ev.feasible or ev.reasons


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_enumeration_is_no_worse_than_any_drawn_plan(draws) -> None:
    """The optimum is at most the cost of every feasible drawn plan (the oracle use of the strategies)."""
    data = draws.draw(instances(max_customers=4, max_vehicles=2))
    best = rc.solve(data, method="enumerate")
    for _ in range(5):
        ev = rc.evaluate(data, draws.draw(plans(data)))
        if ev.feasible:
            assert best.is_feasible() and best.objective <= ev.total_latency + 1e-6


def test_failures_shrink_to_small_instances() -> None:
    """Hypothesis finds a minimal instance for a property that fails from 3 customers on: exactly 3."""
    found = find(instances(max_customers=6), lambda d: d.num_customers >= 3, settings=settings(max_examples=500))
    assert found.num_customers == 3
    assert found.coordinates is not None and float(abs(found.coordinates).sum()) == 0.0  # all at the origin
    assert found.is_nominal


def test_options_are_checked() -> None:
    """Impossible ranges and unknown kinds are errors when the strategy is drawn from."""
    for bad in (
        instances(min_customers=3, max_customers=2),
        instances(max_vehicles=0),
        instances(windows=("narrow",)),
    ):
        with pytest.raises(InputError):
            find(bad, lambda _d: True)
    with pytest.raises(InputError, match="kinds"):
        uncertainty_sets(3, ("interval",))  # type: ignore[arg-type]


@given(st.data())
@settings(max_examples=20, deadline=None)
def test_uncertainty_kinds_are_respected(data_strategy) -> None:
    """Asking for budget sets only gives budget sets; nominal only, the nominal set."""
    budget = data_strategy.draw(uncertainty_sets(4, ("budget",)))
    assert isinstance(budget, rc.Budget) and budget.gamma >= 1
    assert isinstance(data_strategy.draw(uncertainty_sets(4, ("nominal",))), rc.Nominal)
