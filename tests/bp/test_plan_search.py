"""The plan search that branch-and-price re-runs from its incumbent (``BpParams.plan_search``)."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings

from rccvrptw import ProblemData, solve
from rccvrptw.bp import BpParams, solve_bp
from rccvrptw.bp import search as bp_search
from rccvrptw.construct import construct
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.evaluate import Solution, evaluate
from tests.strategies import tiny_instances


class Recorder:
    """A plan search that answers ``answer`` and records its calls."""

    def __init__(self, answer: Solution | None) -> None:
        self.answer = answer
        self.calls: list[tuple[Solution, float, int]] = []

    def __call__(self, plan: Solution, seconds: float, seed: int) -> Solution | None:
        self.calls.append((plan, seconds, seed))
        return self.answer


@pytest.fixture
def eager(monkeypatch: pytest.MonkeyPatch) -> None:
    """The plan search runs from the first LP on, however short."""
    monkeypatch.setattr(bp_search, "PLAN_SEARCH_AFTER", 0.0)
    monkeypatch.setattr(bp_search, "PLAN_SEARCH_LEAST", 0.0)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(data=tiny_instances(max_customers=6, return_to_depot=None))
def test_a_found_plan_becomes_the_incumbent(eager: None, data: ProblemData) -> None:
    """The optimum handed in by the plan search is taken, the search still proves it, and the
    calls start from the incumbent with growing seeds."""
    exact = solve_enumerate(data)
    start = construct(data)
    assume(exact.status == "optimal" and start is not None)
    search = Recorder(exact.solution)
    res = solve_bp(data, initial_solution=start, plan_search=search)
    assert res.status == "optimal" and res.is_feasible()
    assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
    assert search.calls and search.calls[0][0] == evaluate(data, start).solution
    assert [seed for _, _, seed in search.calls] == list(range(1, len(search.calls) + 1))
    assert all(seconds >= 0.0 for _, seconds, _ in search.calls)
    info = res.info
    assert info.plan_searches == len(search.calls)
    better = evaluate(data, start).objective > exact.objective + 1e-6 * max(1.0, exact.objective)
    assert info.plan_search_improvements == (1 if better else 0)


def _instance() -> ProblemData:
    import numpy as np

    pts = np.array([[0.0, 0.0], [4.0, 0.0], [5.0, 1.0], [0.0, 4.0], [1.0, 5.0], [3.0, 3.0]])
    return ProblemData.from_coordinates(pts, ready=[0] * 6, due=[100] * 6, capacity=3, vehicles=3, name="six")


def test_no_plan_or_an_infeasible_one_changes_nothing(eager: None) -> None:
    """A plan search that finds nothing, or answers a plan that breaks the capacity, leaves the
    incumbent as it was: the result is the proven optimum all the same."""
    data = _instance()
    start = construct(data)
    assert start is not None
    optimum = solve_bp(data).objective
    overloaded = Solution([list(data.customers)])
    assert not evaluate(data, overloaded).feasible
    for answer in (None, overloaded):
        search = Recorder(answer)
        res = solve_bp(data, initial_solution=start, plan_search=search)
        assert search.calls and res.info.plan_search_improvements == 0
        assert res.status == "optimal" and res.objective == pytest.approx(optimum)


def test_switched_off_or_without_an_incumbent_it_is_not_called(eager: None) -> None:
    """``plan_search=False`` never calls it; nor does a search without an incumbent to start from."""
    data = _instance()
    start = construct(data)
    search = Recorder(None)
    res = solve_bp(data, BpParams(plan_search=False), initial_solution=start, plan_search=search)
    assert res.status == "optimal" and not search.calls and res.info.plan_searches == 0
    res = solve_bp(data, plan_search=search)
    assert res.status == "optimal" and not search.calls


def test_a_quick_search_never_pays_for_it() -> None:
    """With the default schedule (first after 10 s) a search that ends sooner never calls it."""
    data = _instance()
    search = Recorder(None)
    res = solve_bp(data, initial_solution=construct(data), plan_search=search)
    assert res.status == "optimal" and res.runtime_s < bp_search.PLAN_SEARCH_AFTER
    assert not search.calls


def test_time_left_bounds_a_run(eager: None, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run gets at most half the time left before the deadline (and its share of the time spent)."""
    monkeypatch.setattr(bp_search, "PLAN_SEARCH_SHARE", 1e6)  # the share alone would be far more
    data = _instance()
    search = Recorder(None)
    res = solve_bp(data, initial_solution=construct(data), plan_search=search, time_limit=4.0)
    assert res.status == "optimal" and search.calls
    assert all(0.0 < seconds <= 0.5 * 4.0 for _, seconds, _ in search.calls)


def test_solve_wires_hgs_after_an_hgs_warm_start(eager: None, rc_207_4: ProblemData) -> None:
    """``solve(method="bp")`` after an HGS warm start re-runs HGS as its plan search."""
    res = solve(rc_207_4, "bp", warm_start="hgs", time_limit=30)
    assert res.status == "optimal" and res.info.warm_start == "hgs"
    assert res.info.plan_searches >= 1
    res = solve(rc_207_4, "bp", warm_start="construct", time_limit=30)
    assert res.status == "optimal" and res.info.plan_searches == 0


def test_the_hgs_plan_search_improves_or_keeps_a_plan(rc_207_4: ProblemData) -> None:
    """The plan search ``solve`` wires: feasible, never worse than the plan it starts from."""
    from rccvrptw.solve import _hgs_plan_search

    data = rc_207_4.replace(epsilon=2.0)
    search = _hgs_plan_search(data)
    start = construct(data)
    assert search is not None and start is not None
    found = search(start, 0.5, 3)
    assert found is not None and evaluate(data, found).feasible
    assert evaluate(data, found).objective <= evaluate(data, start).objective + 1e-9
