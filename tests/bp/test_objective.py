"""Branch-and-price under weighted objectives: enumeration's optima, column costs against the
evaluator, exact pricing against brute force, the seed's figures unchanged, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw.bp import METHOD, BpParams, solve_bp
from rccvrptw.bp.costs import plan_upper_bound, route_cost, route_costs
from rccvrptw.bp.pricing import STATUS_COMPLETE
from rccvrptw.evaluate import evaluate_route, route_objective
from rccvrptw.objective import TERMS, Objective
from rccvrptw.schedule import TOLERANCE, tables
from rccvrptw.testing import WINDOWS, instances
from tests.bp.duals import Duals, feasible_routes, price, random_duals
from tests.conftest import PB_DIR
from tests.test_enumeration import _all_plans
from tests.test_objective import binding_limit

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Non-negative weights, latency 0 included, at least one positive.
weights = st.fixed_dictionaries({t: st.sampled_from([0.0, 0.5, 1.0, 3.0]) for t in TERMS}).filter(
    lambda w: any(v > 0 for v in w.values())
)


@st.composite
def weighted_instances(
    draw: st.DrawFn, min_customers: int = 1, max_customers: int = 6, windows: tuple[str, ...] = WINDOWS
) -> rc.ProblemData:
    """Tiny nominal or box instances (windows of every kind, either return) with random weights and priorities."""
    data = draw(
        instances(
            min_customers=min_customers,
            max_customers=max_customers,
            windows=windows,
            uncertainty=("nominal", "box"),
            return_to_depot=None,
        )
    )
    n = data.num_customers
    priority = [0.0, *draw(st.lists(st.sampled_from([0.0, 1.0, 4.0]), min_size=n, max_size=n))]
    return data.replace(objective=Objective(**draw(weights)), priority=priority)


@st.composite
def weighted_routes(draw: st.DrawFn) -> tuple[rc.ProblemData, tuple[int, ...]]:
    """A weighted instance and a sequence of distinct customers (feasible or not)."""
    data = draw(weighted_instances())
    route = draw(st.permutations(list(data.customers)))
    return data, tuple(route[: draw(st.integers(1, len(route)))])


@SETTINGS
@given(data=weighted_instances() | weighted_instances(min_customers=4, windows=("none", "loose")))
def test_bp_equals_enumeration_for_any_weights(data: rc.ProblemData) -> None:
    """bp proves enumeration's optimum for random weights and priorities (nominal and box, either return;
    loose windows drawn apart as well, since tight ones often leave no plan)."""
    assert METHOD.supports(data) is None
    exact = rc.solve(data, "enumerate")
    res = solve_bp(data, time_limit=60)
    if exact.status == "infeasible":
        assert res.status == "infeasible" and res.solution is None
        return
    assert res.status == "optimal", res.message
    assert res.is_feasible()
    assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
    assert res.evaluation is not None and res.objective == res.evaluation.objective


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=weighted_instances(max_customers=5), term=st.sampled_from(TERMS), quantile=st.floats(0.0, 1.0))
def test_bp_meets_term_limits_as_enumeration(data: rc.ProblemData, term: str, quantile: float) -> None:
    """A term limit is a master row whose dual prices the term in the labelling: bp still proves
    enumeration's optimum (limits drawn between the term's least value and its value at the optimum)."""
    limited = binding_limit(data, term, quantile)
    if limited is None:
        return
    assert METHOD.supports(limited) is None
    exact = rc.solve(limited, "enumerate")
    res = solve_bp(limited, time_limit=60)
    assert res.status == exact.status == "optimal", res.message
    assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
    assert res.evaluation is not None and res.evaluation.feasible


@SETTINGS
@given(case=weighted_routes())
def test_column_cost_is_the_route_objective(case: tuple[rc.ProblemData, tuple[int, ...]]) -> None:
    """A column's cost is the evaluator's route objective at departure 0 (``inf`` exactly when infeasible)."""
    data, route = case
    tab = tables(data, "worst")
    cap = float(data.capacity.max())
    cost = route_cost(tab, route_costs(data), route, cap)
    sched = evaluate_route(data, route, capacity=cap, departure=0.0)
    feasible = (
        sched.load <= cap + TOLERANCE
        and not np.any(sched.violation > TOLERANCE)
        and not sched.return_violation > TOLERANCE
    )
    if not feasible:
        assert math.isinf(cost)
        return
    assert cost == pytest.approx(route_objective(data, route, 0.0), rel=1e-12, abs=1e-9)


def _brute_force_min(data: rc.ProblemData, duals: Duals) -> float:
    """Least reduced cost over every elementary feasible route, costs from the evaluator."""
    costs = (duals.reduced_cost(data.objective.combine(s.terms), seq, s.load) for seq, s in feasible_routes(data))
    return min(costs, default=math.inf)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=weighted_instances(max_customers=6), seed=st.integers(0, 2**31), exact=st.booleans())
def test_weighted_pricing_matches_brute_force(data: rc.ProblemData, seed: int, exact: bool) -> None:
    """Exact elementary labelling with a weighted objective finds brute force's least reduced cost
    (random duals); every route it returns carries its true column cost and reduced cost."""
    duals = random_duals(data, seed)
    cap = duals.capacity
    tab = tables(data, "worst")
    costs = route_costs(data)
    status, routes, lengths, rcs, col_costs, min_rc, _ = price(data, duals, exact)
    assert status == STATUS_COMPLETE
    brute = _brute_force_min(data, duals)
    if exact:
        if math.isinf(brute):
            assert math.isinf(min_rc)
        else:
            assert min_rc == pytest.approx(brute, rel=1e-9, abs=1e-7)
            if brute < -1e-9:
                assert rcs[0] == pytest.approx(brute, rel=1e-9, abs=1e-7)
    else:
        assert min_rc >= brute - 1e-7  # inf >= inf when no route closes
    for r in range(routes.shape[0]):
        seq = tuple(int(v) for v in routes[r, : lengths[r]])
        assert len(set(seq)) == len(seq)  # full memory: elementary
        # the label's cost is the same float as the master's column cost
        assert col_costs[r] == route_cost(tab, costs, seq, cap)
        assert col_costs[r] == pytest.approx(route_objective(data, seq, 0.0), rel=1e-12, abs=1e-9)
        load = float(data.demand[list(seq)].sum())
        assert rcs[r] == pytest.approx(duals.reduced_cost(col_costs[r], seq, load), abs=1e-7)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=weighted_instances(max_customers=4))
def test_plan_upper_bound_exceeds_every_plan(data: rc.ProblemData) -> None:
    """The artificial columns' scale is above the objective of every feasible plan (brute force)."""
    bound = plan_upper_bound(data)
    for plan in _all_plans(data.num_customers, data.num_vehicles):
        ev = rc.evaluate(data, plan)
        if ev.feasible:
            assert ev.objective <= bound


# ---------------------------------------------------------------------- the seed's figures

#: bp's optimum on main before weighted objectives (objective as float.hex, routes), K = 6, c = 10.
#: The routes of rc_205.1 are another optimal plan (same objective to the last bit) since the
#: route-count row has an artificial column in every master, which changes HiGHS's LP path.
_SEED_FIGURES = {
    ("rc_207.4", 0.0): ("0x1.ea0ff97247454p+7", [[1], [2], [3], [4], [5]]),
    ("rc_207.4", 5.0): ("0x1.0407fcb923a2ap+8", [[1], [2], [3], [4], [5]]),
    ("rc_205.1", 0.0): ("0x1.17f8d916872b0p+11", [[1, 10, 13], [3, 9], [6], [8], [11, 7, 2, 4, 5], [12]]),
    ("rc_205.1", 5.0): ("0x1.1a78d916872b0p+11", [[1, 7, 2, 4], [3, 10], [6, 9], [11, 8, 5], [12], [13]]),
}


@pytest.mark.parametrize(("name", "epsilon"), list(_SEED_FIGURES))
def test_default_objective_is_unchanged(name: str, epsilon: float) -> None:
    """With the seed's objective bp gives main's optimum to the last bit, and the pinned routes."""
    from rccvrptw.io import read_instance

    data = read_instance(PB_DIR / f"{name}.txt", vehicles=6, capacity=10).replace(epsilon=epsilon)
    assert data.latency_only
    res = solve_bp(data, BpParams(threads=1))
    objective, routes = _SEED_FIGURES[name, epsilon]
    assert res.status == "optimal"
    assert res.objective is not None and res.objective.hex() == objective
    assert res.solution is not None
    assert sorted(res.solution.to_labels(data)) == sorted(routes)


def test_weights_change_the_optimum(rc_207_4: rc.ProblemData) -> None:
    """Idle time weighed in: bp's optimum is enumeration's, and differs from the latency optimum's terms."""
    data = rc_207_4.replace(objective=Objective(latency=1, idle=0.5))
    res = solve_bp(data)
    exact = rc.solve(data, "enumerate")
    assert res.status == "optimal"
    assert res.objective == pytest.approx(exact.objective, rel=1e-9)
    terms = res.evaluation.terms
    assert res.objective == pytest.approx(terms["latency"] + 0.5 * terms["idle"], rel=1e-12)


# ---------------------------------------------------------------------- refusals


def test_delayed_departure_is_refused(rc_207_4: rc.ProblemData) -> None:
    """Delayed departures are refused with a reason naming them; the same weights at 0 are accepted."""
    data = rc_207_4.replace(objective=Objective(latency=1, idle=1, delayed_departure=True))
    reason = METHOD.supports(data)
    assert reason is not None and "delayed" in reason and "method='enumerate'" in reason
    with pytest.raises(rc.InputError, match="delayed"):
        solve_bp(data)
    assert METHOD.supports(rc_207_4.replace(objective=Objective(latency=1, idle=1))) is None
