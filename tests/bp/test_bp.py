"""Branch-and-price (``method="bp"``): enumeration optima, exact pricing, limits, refusals."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rccvrptw import InputError, ProblemData
from rccvrptw.bp import METHOD, BpInfo, BpParams, solve_bp
from rccvrptw.bp.pricing import STATUS_COMPLETE, STATUS_LABEL_LIMIT
from rccvrptw.construct import construct
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.evaluate import evaluate_route
from rccvrptw.result import Result
from rccvrptw.schedule import route_latency, tables
from tests.bp.duals import Duals, feasible_routes, price, random_duals
from tests.conftest import PB_DIR
from tests.strategies import tiny_instances

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def returning_instances(draw: st.DrawFn, max_customers: int = 7) -> ProblemData:
    """Tiny instances whose vehicles must be back by a horizon that binds (often)."""
    data = draw(tiny_instances(max_customers=max_customers, return_to_depot=True))
    worst = data.worst_travel_time
    back = data.service_time[1:] + worst[1:, 0]
    # between the latest direct return (each customer alone) and the latest return at all
    direct = np.maximum(data.service_time[0] + worst[0, 1:], data.ready[1:]) + back
    latest = np.maximum(direct, data.due[1:] + back)
    lo, hi = float(direct.max()), float(latest.max())
    due = np.array(data.due, dtype=np.float64)
    due[0] = math.ceil(10 * (lo + draw(st.floats(0.0, 1.0)) * (hi - lo))) / 10
    return data.replace(due=due)


def _same_optimum(exact: Result, res: Result) -> None:
    assert res.method == "bp" and res.formulation is None
    if exact.status == "infeasible":
        assert res.status == "infeasible"
        assert res.solution is None and res.bound is None
    else:
        assert res.status == "optimal", res.message
        assert res.is_feasible()
        assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
        assert res.gap is not None and res.gap <= 1e-6


@SETTINGS
@given(data=tiny_instances(max_customers=7, return_to_depot=None), warm=st.booleans())
def test_bp_equals_enumeration(data: ProblemData, warm: bool) -> None:
    """bp and enumeration agree on random tiny instances (box ε, any fleet, returns, with or without a start)."""
    exact = solve_enumerate(data)
    start = construct(data) if warm else None
    _same_optimum(exact, solve_bp(data, time_limit=60, initial_solution=start))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=returning_instances())
def test_bp_equals_enumeration_binding_return(data: ProblemData) -> None:
    """bp and enumeration agree when the return to the depot binds."""
    _same_optimum(solve_enumerate(data), solve_bp(data, time_limit=60))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=7, heterogeneous=False), ng=st.sampled_from([1, 2, 3]))
def test_small_ng_and_no_heuristic_equals_enumeration(data: ProblemData, ng: int) -> None:
    """Tiny ng-neighbourhoods (non-elementary columns) and no MIP heuristic still give the optimum."""
    exact = solve_enumerate(data)
    res = solve_bp(data, BpParams(ng_size=ng, mip_heuristic_time=0.0, strong_branching=0), time_limit=60)
    _same_optimum(exact, res)


def _brute_force_min(data: ProblemData, duals: Duals) -> float:
    """Least reduced cost over every elementary feasible route, by enumeration of sequences."""
    routes = feasible_routes(data)
    return min((duals.reduced_cost(sched.latency, seq, sched.load) for seq, sched in routes), default=math.inf)


def _price(
    data: ProblemData, seed: int, exact: bool = True, max_labels: int = 10_000_000, bounded: bool = False
) -> tuple:  # type: ignore[type-arg]
    duals = random_duals(data, seed)
    return price(data, duals, exact, max_labels=max_labels, bounded=bounded), duals


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=6, return_to_depot=None) | returning_instances(max_customers=6),
    seed=st.integers(0, 2**31),
    bounded=st.booleans(),
)
def test_pricing_matches_brute_force(data: ProblemData, seed: int, bounded: bool) -> None:
    """Exact elementary labelling finds the least reduced cost of brute force (random duals, cuts
    priced on arcs); with completion bounds, the least negative one."""
    (status, routes, lengths, rcs, lats, min_rc, _), duals = _price(data, seed, bounded=bounded)
    assert status == STATUS_COMPLETE
    brute = _brute_force_min(data, duals)
    if bounded:  # labels that cannot close below 0 are dropped: only a negative minimum is exact
        brute, min_rc = min(brute, 0.0), min(min_rc, 0.0)
    if math.isinf(brute):
        assert math.isinf(min_rc)
        return
    assert min_rc == pytest.approx(brute, rel=1e-9, abs=1e-7)
    tab = tables(data, "worst")
    for r in range(routes.shape[0]):
        seq = tuple(int(v) for v in routes[r, : lengths[r]])
        assert len(set(seq)) == len(seq)  # full memory: elementary
        assert lats[r] == pytest.approx(evaluate_route(data, seq).latency, abs=1e-9)
        # the label's latency is the same float as the schedule algebra's route cost
        assert lats[r] == route_latency(tab, seq, float(data.capacity.max()))
    if brute < -1e-9:
        assert rcs[0] == pytest.approx(brute, rel=1e-9, abs=1e-7)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=6, return_to_depot=None), seed=st.integers(0, 2**31))
def test_heuristic_pricing_returns_true_reduced_costs(data: ProblemData, seed: int) -> None:
    """Heuristic dominance finds no better than the exact minimum, and only true reduced costs."""
    (_, routes, lengths, rcs, lats, min_rc, _), duals = _price(data, seed, exact=False, bounded=True)
    (_, _, _, _, _, exact_min, _), _ = _price(data, seed)
    assert min_rc >= exact_min - 1e-9  # inf >= inf when no route closes
    for r in range(routes.shape[0]):
        seq = tuple(int(v) for v in routes[r, : lengths[r]])
        load = float(data.demand[list(seq)].sum())
        assert rcs[r] == pytest.approx(duals.reduced_cost(lats[r], seq, load), abs=1e-7)


def test_label_limit_is_reported(rc_207_4: ProblemData) -> None:
    """A pricing run stopped at its label limit says so."""
    (status, *_), _ = _price(rc_207_4, 0, max_labels=2)
    assert status == STATUS_LABEL_LIMIT


def test_label_limit_is_never_optimal(rc_207_4: ProblemData) -> None:
    """A node whose pricing hit the label cap does not prove its bound: the result is not optimal."""
    res = solve_bp(rc_207_4, BpParams(max_labels=1, mip_heuristic_time=0.0))
    assert res.status == "feasible"
    assert res.is_feasible()
    assert res.bound is None or res.bound < res.cost() - 1e-6
    assert isinstance(res.info, BpInfo) and res.info.label_limit_hits > 0


def test_memory_limit_stops_with_the_reason(rc_207_4: ProblemData) -> None:
    """Above its memory limit the search stops between nodes, keeps its plan and says why."""
    start = construct(rc_207_4)
    assert start is not None
    res = solve_bp(rc_207_4, BpParams(memory_limit=1.0), initial_solution=start)  # below any process
    assert res.status == "feasible" and res.is_feasible()
    assert res.info.stop_reason == "memory limit" and res.info.nodes == 0
    assert "memory limit 1 MB reached" in res.message
    assert res.info.peak_memory_mb > 1.0
    res = solve_bp(rc_207_4, BpParams(memory_limit=1.0))
    assert res.status == "no_solution" and res.solution is None
    assert "stopped without finding a feasible plan (memory limit 1 MB reached" in res.message
    roomy = solve_bp(rc_207_4, BpParams(memory_limit=1e6))
    assert roomy.status == "optimal" and roomy.info.stop_reason == "optimal"


def test_label_limit_is_the_stop_reason(rc_207_4: ProblemData) -> None:
    """A tree closed with unproven nodes names the label limit as what kept it from optimality."""
    res = solve_bp(rc_207_4, BpParams(max_labels=1, mip_heuristic_time=0.0))
    assert res.status == "feasible" and res.info.stop_reason == "label limit"
    assert "max_labels=1" in res.message


def test_result_info(rc_207_4: ProblemData) -> None:
    """A solved instance reports typed information: nodes, columns, the root bound, its history."""
    res = solve_bp(rc_207_4.replace(epsilon=2.0))
    assert res.status == "optimal" and res.solver == "highs"
    info = res.info
    assert isinstance(info, BpInfo)
    assert info.nodes >= 1 and info.columns >= rc_207_4.num_customers
    assert info.root_bound is not None and info.root_bound <= res.cost() + 1e-6
    assert info.pricing_calls >= 2 and info.lp_solves >= 1 and info.labels > 0
    assert info.warm_start == "none" and info.warm_start_objective is None
    lowers = [lb for _, lb, _ in info.bound_history]
    assert lowers == sorted(lowers)
    assert info.bound_history[-1][1] == pytest.approx(res.cost())


def test_initial_solution_is_reported(rc_207_4: ProblemData) -> None:
    """An initial plan is the first incumbent; its objective is reported."""
    start = construct(rc_207_4)
    assert start is not None
    res = solve_bp(rc_207_4, initial_solution=start)
    assert res.status == "optimal"
    assert res.info.warm_start == "given"
    assert res.info.warm_start_objective >= res.cost() - 1e-9


def test_infeasible_without_screening_reason() -> None:
    """Two customers reachable alone but not by one vehicle: branch-and-price proves infeasibility."""
    d = np.array([[0.0, 10.0, 10.0], [10.0, 0.0, 50.0], [10.0, 50.0, 0.0]])
    data = ProblemData(d, ready=[0, 10, 10], due=[1000, 12, 12], capacity=[5.0], demand=[0, 1, 1])
    res = solve_bp(data)
    assert res.status == "infeasible"
    assert res.solution is None and res.bound is None
    assert "no plan" in res.message


def test_screened_infeasible() -> None:
    """A customer out of reach is reported by the screening, without a search."""
    d = np.array([[0.0, 30.0], [30.0, 0.0]])
    data = ProblemData(d, ready=[0, 0], due=[100, 20], capacity=[5.0])
    res = solve_bp(data)
    assert res.status == "infeasible" and "directly from the depot" in res.message
    assert res.info is None


def test_budget_is_solved(rc_207_4: ProblemData) -> None:
    """A budget of uncertainty is supported: bp proves enumeration's optimum (``tests/bp/test_budget.py``
    has the property tests)."""
    data = rc_207_4.replace(epsilon=2.0, budget=2)
    assert METHOD.supports(data) is None
    res = solve_bp(data)
    ref = solve_enumerate(data)
    assert res.status == "optimal" and res.objective == pytest.approx(ref.objective, rel=1e-12)


def test_nominal_budget_is_accepted(rc_207_4: ProblemData) -> None:
    """Γ = 0 is the nominal problem, which bp solves."""
    data = rc_207_4.replace(epsilon=2.0, budget=0)
    assert METHOD.supports(data) is None
    res = solve_bp(data)
    ref = solve_enumerate(rc_207_4)
    assert res.status == "optimal" and res.objective == pytest.approx(ref.objective)


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("gap", 1.5),
        ("gap", -0.1),
        ("threads", 0),
        ("threads", True),
        ("log", "yes"),
        ("ng_size", -1),
        ("columns_per_iteration", -2),
        ("max_labels", 0),
        ("mip_heuristic_time", -1.0),
        ("mip_heuristic_time", math.inf),
        ("mip_heuristic_every", 0),
        ("strong_branching", -1),
        ("strong_branching_iterations", 2.5),
        ("memory_limit", 0),
        ("memory_limit", -5.0),
        ("memory_limit", math.inf),
        ("memory_limit", True),
    ],
)
def test_invalid_params_are_refused(option: str, value: object) -> None:
    """Every option is validated, and the message names it."""
    with pytest.raises(InputError, match=option):
        BpParams(**{option: value})  # type: ignore[arg-type]


def test_method_registration() -> None:
    """The registry entry: exact, takes an initial plan, no stopping criterion."""
    assert METHOD.name == "bp" and METHOD.params is BpParams
    assert METHOD.exact and METHOD.accepts_initial_solution and not METHOD.accepts_stop
    assert METHOD.make_params(ng_size=0) == BpParams(ng_size=0)
    with pytest.raises(InputError, match="do not apply"):
        METHOD.make_params(formulation="strong")


def test_invalid_time_limit_is_refused(rc_207_4: ProblemData) -> None:
    """A time limit must be a positive number of seconds."""
    with pytest.raises(InputError, match="time_limit"):
        solve_bp(rc_207_4, time_limit=0)


def test_thread_counts_in_one_process(rc_207_4: ProblemData) -> None:
    """Solves with different thread counts in one process all succeed (HiGHS's pool is matched)."""
    for threads in (None, 1, 2, None):
        assert solve_bp(rc_207_4.replace(epsilon=1.0), BpParams(threads=threads)).status == "optimal"


def test_time_limit_is_honoured() -> None:
    """A short time limit on a hard instance stops on time with a valid bound."""
    from rccvrptw.io import read_instance

    data = read_instance(PB_DIR / "rc_204.1.txt", vehicles=6, capacity=10)
    start = construct(data, time_limit=0.5)
    t0 = time.perf_counter()
    res = solve_bp(data, BpParams(threads=1), time_limit=2.0, initial_solution=start)
    elapsed = time.perf_counter() - t0
    assert elapsed < 4.0
    assert res.runtime_s < 4.0
    assert res.status in ("optimal", "feasible")
    assert res.is_feasible()
    assert res.bound is None or res.bound <= res.cost() + 1e-6
    if res.status == "feasible":
        assert "time limit" in res.message


def test_rc_204_3_is_proven(rc_204_3_data: ProblemData) -> None:
    """The wide-window rc_204.3 (K=6, c=10, ε=0) is proven optimal, below the strong model's 2123.33."""
    res = solve_bp(rc_204_3_data, BpParams(threads=1), time_limit=60)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(2118.0335, abs=1e-3)
    assert res.gap is not None and res.gap <= 1e-6


@pytest.fixture(scope="module")
def rc_204_3_data() -> ProblemData:
    """rc_204.3 with K = 6, c = 10."""
    from rccvrptw.io import read_instance

    return read_instance(PB_DIR / "rc_204.3.txt", vehicles=6, capacity=10)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "epsilon", "optimum"),
    [
        ("rc_204.1", 0.0, 7850.26735),
        ("rc_204.2", 0.0, 4282.65596),
        ("rc_203.2", 0.0, 8186.541),
        ("rc_204.3", 5.0, 2319.7692),
    ],
)
def test_wide_window_instances_are_proven(name: str, epsilon: float, optimum: float) -> None:
    """The wide-window RC2 instances the strong model cannot close are proven optimal."""
    from rccvrptw.io import read_instance

    data = read_instance(PB_DIR / f"{name}.txt", vehicles=6, capacity=10).replace(epsilon=epsilon)
    res = solve_bp(data, BpParams(threads=1), time_limit=120, initial_solution=construct(data))
    assert res.status == "optimal"
    assert res.objective == pytest.approx(optimum, abs=1e-3)
