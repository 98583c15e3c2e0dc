"""Rounded capacity cuts and completion bounds of branch-and-price, against brute force."""

from __future__ import annotations

import itertools
import math
from unittest.mock import patch

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rccvrptw import InputError, ProblemData, evaluate
from rccvrptw.bp import BpInfo, BpParams, solve_bp
from rccvrptw.bp import search as search_module
from rccvrptw.bp.cuts import CapacityCut, entries, separate_capacity_cuts, vehicles_needed
from rccvrptw.bp.master import load_unit, longest_route
from rccvrptw.bp.params import COMPONENTS
from rccvrptw.bp.pricing import STATUS_COMPLETE, completion_bounds
from rccvrptw.bp.search import BranchAndPrice, _Node
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.schedule import TOLERANCE, tables
from rccvrptw.schedule_jit import advance, depart
from tests.bp.duals import feasible_routes, price, random_duals
from tests.bp.test_bp import _same_optimum
from tests.conftest import PB_DIR
from tests.strategies import tiny_instances

#: Plans where the capacity binds: up to 7 customers, demand 1 or 2, capacities 2 to 4.
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def test_entries_count_arcs_into_the_set() -> None:
    """``0 → 1 → 2 → 3 → 0`` enters {2} once, {1, 3} twice, {1, 2} once."""
    assert entries((1, 2, 3), frozenset({2})) == 1
    assert entries((1, 2, 3), frozenset({1, 3})) == 2
    assert entries((1, 2, 3), frozenset({1, 2})) == 1
    assert entries((4,), frozenset({1, 2})) == 0
    assert CapacityCut(frozenset({1, 3}), 2).coefficient((3, 2, 1)) == 2
    into = CapacityCut(frozenset({1, 3}), 2).arcs_into(5)
    for route in [(1, 2, 3), (3, 2, 1), (4,), (2, 4, 1, 3)]:  # the master's mask counts the same arcs
        path = (0, *route, 0)
        assert sum(into[a * 5 + b] for a, b in itertools.pairwise(path)) == entries(route, frozenset({1, 3}))


def test_vehicles_needed_rounds_up() -> None:
    demand = np.array([0.0, 3.0, 4.0, 2.0])
    assert vehicles_needed(demand, [1, 2], 7.0) == 1
    assert vehicles_needed(demand, [1, 2, 3], 7.0) == 2
    assert vehicles_needed(demand, [3], 7.0) == 1


def test_separation_finds_a_fractional_violation() -> None:
    """Three customers of demand 2 (capacity 4) on two half routes each: the set needs 2 vehicles,
    the flow enters it 1.5 times."""
    flows = np.zeros((4, 4))
    # routes 0-1-2-0, 0-2-3-0 and 0-3-1-0, each at 1/2: every customer covered once
    for route in ((1, 2), (2, 3), (3, 1)):
        for a, b in itertools.pairwise((0, *route, 0)):
            flows[a, b] += 0.5
    demand = np.array([0.0, 2.0, 2.0, 2.0])
    cuts = separate_capacity_cuts(flows, demand, 4.0, max_cuts=5)
    assert CapacityCut(frozenset({1, 2, 3}), 2) in cuts
    for cut in cuts:  # every cut returned is violated
        inflow = sum(flows[a, b] for a in range(4) for b in cut.customers if a not in cut.customers)
        assert cut.rhs - inflow > 1e-2
    assert separate_capacity_cuts(flows, demand, 4.0, max_cuts=5, known=frozenset(c.customers for c in cuts)) == []


@SETTINGS
@given(data=tiny_instances(max_customers=6, heterogeneous=False), pick=st.data())
def test_every_cut_holds_for_feasible_plans(data: ProblemData, pick: st.DataObject) -> None:
    """A feasible plan (the enumeration's optimum) enters any customer set at least ⌈q(S)/Q⌉ times."""
    res = solve_enumerate(data)
    if res.solution is None:
        return
    members = frozenset(pick.draw(st.lists(st.sampled_from(list(data.customers)), min_size=1, unique=True)))
    cut = CapacityCut(members, vehicles_needed(data.demand, members, float(data.capacity.max())))
    assert sum(cut.coefficient(tuple(r)) for r in res.solution.routes if r) >= cut.rhs


@SETTINGS
@given(
    data=tiny_instances(max_customers=7, return_to_depot=None),
    cuts=st.booleans(),
    bounds=st.booleans(),
    fixing=st.booleans(),
    diving=st.booleans(),
    warm=st.booleans(),
)
def test_bp_with_or_without_each_component_equals_enumeration(
    data: ProblemData, cuts: bool, bounds: bool, fixing: bool, diving: bool, warm: bool
) -> None:
    """Each component switched on or off, bp proves the enumeration's optimum (with a start, the
    root has an incumbent to fix arcs against)."""
    params = BpParams(
        capacity_cuts=cuts, completion_bounds=bounds, arc_fixing=fixing, diving=diving, mip_heuristic_time=0.0
    )
    exact = solve_enumerate(data)
    start = exact.solution if warm else None
    _same_optimum(exact, solve_bp(data, params, time_limit=60, initial_solution=start))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=6, return_to_depot=None),
    seed=st.integers(0, 2**31),
    threshold=st.sampled_from([0.0, 5.0, 30.0, 200.0]),
    bounded=st.booleans(),
)
def test_arcs_left_unmarked_carry_no_route_below_the_threshold(
    data: ProblemData, seed: int, threshold: float, bounded: bool
) -> None:
    """Every arc of every elementary route whose reduced cost is below the threshold is marked
    useful by a complete labelling (brute force over all routes)."""
    duals = random_duals(data, seed)
    n = data.num_customers
    cap = duals.capacity
    useful = np.zeros((n + 1, n + 1), dtype=np.bool_)
    status, *_ = price(data, duals, bounded=bounded, threshold=threshold, useful=useful)
    assert status == STATUS_COMPLETE
    for route, sched in feasible_routes(data, cap):
        if duals.reduced_cost(sched.latency, route, sched.load) < threshold - 1e-7:
            assert all(useful[a, b] for a, b in itertools.pairwise((0, *route, 0))), route


@st.composite
def capacity_instances(draw: st.DrawFn) -> ProblemData:
    """6–8 customers without windows, demands 1–3, capacity 3–6, the fewest vehicles or one more:
    about one in ten needs a capacity cut in its search."""
    n = draw(st.integers(6, 8))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    pts = rng.uniform(0, 20, size=(n + 1, 2))
    demand = rng.integers(1, 4, size=n + 1).astype(float)
    demand[0] = 0.0
    cap = float(rng.integers(3, 7))
    vehicles = math.ceil(demand.sum() / cap) + draw(st.integers(0, 1))
    return ProblemData.from_coordinates(
        pts,
        ready=np.zeros(n + 1),
        due=np.full(n + 1, 1000.0),
        capacity=cap,
        vehicles=vehicles,
        demand=demand,
        epsilon=draw(st.sampled_from([0.0, 0.0, 2.0])),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=capacity_instances())
def test_bp_with_cuts_equals_enumeration_where_capacity_binds(data: ProblemData) -> None:
    """bp with its cuts proves the enumeration's optimum where the capacity binds."""
    _same_optimum(solve_enumerate(data), solve_bp(data, BpParams(mip_heuristic_time=0.0), time_limit=60))


def test_cuts_are_added_and_the_optimum_kept() -> None:
    """An 8-customer instance whose root LP violates capacity cuts: two are added, the optimum is
    the enumeration's."""
    data = _cut_instance()
    res = solve_bp(data, BpParams(mip_heuristic_time=0.0), time_limit=60)
    assert isinstance(res.info, BpInfo) and res.info.cuts == 2
    _same_optimum(solve_enumerate(data), res)
    off = solve_bp(data, BpParams(mip_heuristic_time=0.0, capacity_cuts=False), time_limit=60)
    assert isinstance(off.info, BpInfo) and off.info.cuts == 0
    assert off.objective == pytest.approx(res.objective, rel=1e-9)


def _reduced_cost_after(data: ProblemData, prices: np.ndarray, route: tuple[int, ...]) -> list[tuple[float, float]]:
    """Per prefix of ``route``: (top-layer departure, reduced cost so far), as the labelling adds them."""
    tab = tables(data, "worst")
    leave = np.empty(tab.layers + 1)
    depart(tab, leave)
    out, prev, cost = [], 0, 0.0
    for v in route:
        start, _ = advance(tab, prev, v, leave, leave, False)
        cost += start - prices[prev, v]
        out.append((float(leave[-1]), cost))
        prev = v
    return out


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=5, budget=True),
    seed=st.integers(0, 2**31),
    unit=st.sampled_from([None, 0.5, 0.7, 1.5, 10.0]),
)
def test_completion_bounds_are_below_every_completion(data: ProblemData, seed: int, unit: float | None) -> None:
    """For every elementary route within capacity and each split into a label and a completion,
    the completion adds at least ``m·leave + F[j, room, m]`` to the label's reduced cost (the
    capacity on the library's grid or a coarser or finer one)."""
    duals = random_duals(data, seed)
    cap = duals.capacity
    longest = longest_route(data.demand[1:], cap)
    step = load_unit(data.demand[1:], cap) if unit is None else unit
    assert longest >= 1
    n = data.num_customers
    allowed = np.ones((n + 1, n + 1), dtype=np.bool_)
    np.fill_diagonal(allowed, False)
    closing = float(duals.penalties[-1] + np.minimum(duals.penalties[:-1], 0.0).sum())
    table = completion_bounds(tables(data, "worst"), duals.prices, allowed, cap, step, closing, longest)
    for size in range(1, n + 1):
        for route in itertools.permutations(range(1, n + 1), size):
            load = float(data.demand[list(route)].sum())
            if load > cap + TOLERANCE:
                continue
            steps = _reduced_cost_after(data, duals.prices, route)
            fleet = sum(p for t, p in zip(duals.thresholds, duals.penalties) if load > t + TOLERANCE)
            total = steps[-1][1] + fleet
            for k, (leave, cost) in enumerate(steps):
                m = size - k - 1
                room = (cap - float(data.demand[list(route[: k + 1])].sum())) / step
                r = min(max(math.ceil(room - TOLERANCE), 0), table.shape[1] - 1)
                assert total - cost >= m * leave + table[route[k], r, m] - 1e-7


def test_longest_route_and_load_unit() -> None:
    assert longest_route(np.array([3.0, 1.0, 2.0, 5.0]), 6.0) == 3
    assert longest_route(np.array([0.0, 0.0, 7.0]), 6.0) == 2
    assert longest_route(np.array([1.5, 1.0]), 6.0) == 2
    assert longest_route(np.array([1.0, -1.0]), 6.0) == 0  # a negative demand: no bounds
    assert longest_route(np.ones(3000), 3000.0) == 0  # the table would be too large
    assert load_unit(np.array([10.0, 20.0, 30.0]), 200.0) == 10.0  # the demands' gcd
    assert load_unit(np.array([7.0, 3.0]), 160.0) == 2.5  # at most 64 steps of capacity
    assert load_unit(np.array([1.5, 1.0]), 6.0) == 6.0 / 64
    assert load_unit(np.array([0.0]), 6.0) == 6.0


def test_bp_reports_the_same_optimum_with_every_component() -> None:
    """On a study instance (rc_205.1, 13 customers, K = 6, c = 10) the optimum does not depend on
    the components."""
    from rccvrptw.io import read_instance

    rc_205_1 = read_instance(PB_DIR / "rc_205.1.txt", vehicles=6, capacity=10)
    results = [
        solve_bp(rc_205_1, BpParams(capacity_cuts=c, completion_bounds=b), time_limit=120)
        for c, b in itertools.product([True, False], repeat=2)
    ]
    assert all(r.status == "optimal" for r in results)
    assert all(r.objective == pytest.approx(results[0].objective, rel=1e-9) for r in results)
    assert all(evaluate(rc_205_1, r.solution).feasible for r in results if r.solution is not None)


@pytest.mark.parametrize("name", COMPONENTS)
def test_switches_must_be_booleans(name: str) -> None:
    with pytest.raises(InputError, match=name):
        BpParams(**{name: 1})  # type: ignore[arg-type]


def _cut_instance() -> ProblemData:
    """8 customers without windows whose root LP violates capacity cuts (found by a search over seeds)."""
    rng = np.random.default_rng(48)
    pts = rng.uniform(0, 20, size=(9, 2))
    d = np.round(np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)), 1)
    demand = rng.integers(1, 4, size=9).astype(float)
    demand[0] = 0.0
    cap = float(rng.integers(3, 7))
    k = math.ceil(demand.sum() / cap) + int(rng.integers(0, 2))
    return ProblemData(
        travel_time=d, ready=np.zeros(9), due=np.full(9, 1000.0), capacity=np.full(k, cap), demand=demand
    )


def test_duals_older_than_a_cut_price_it_at_zero() -> None:
    """The root's duals, kept for arc fixing, are shorter than the rows once more cuts exist:
    a cut added later was not in that LP, so its dual counts as 0."""
    search = BranchAndPrice(_cut_instance(), BpParams(mip_heuristic_time=0.0), math.inf, None)
    m = search.master
    search.column_generation(_Node(-math.inf, 0, frozenset(), 0, m.K))
    _, _, _, duals = m.solve_lp()
    before = m.arc_prices(duals)
    m.add_cuts([CapacityCut(frozenset({1, 2}), 1)])
    assert np.array_equal(m.arc_prices(duals), before)


def test_arc_prices_give_highs_reduced_costs() -> None:
    """After the root's column generation with cuts (one with a positive dual), every column's
    reduced cost from HiGHS equals its cost less the arc prices along it and its fleet rows'
    duals: the prices the labelling is given are the master's."""
    search = BranchAndPrice(_cut_instance(), BpParams(mip_heuristic_time=0.0), math.inf, None)
    m = search.master
    search.column_generation(_Node(-math.inf, 0, frozenset(), 0, m.K))
    ok, _, _, duals = m.solve_lp()
    assert ok and m.cuts and np.max(duals[m.num_rows :]) > 1e-3
    prices = m.arc_prices(duals)
    col_dual = np.asarray(m.h.getSolution().col_dual)[m.artificials :]
    fleet = duals[m.n : m.n + len(m.caps)]
    for c, route in enumerate(m.routes):
        collected = sum(prices[a, b] for a, b in itertools.pairwise((0, *route)))
        collected += sum(cut.coefficient(route) * duals[row] for cut, row in zip(m.subset_rows, m.subset_row_rows))
        rows = m.fleet_coefficients(route)
        assert col_dual[c] == pytest.approx(m.costs[c] - collected - sum(fleet[t] for t in rows), abs=1e-6)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=7, return_to_depot=None) | capacity_instances())
def test_arc_fixing_at_any_gap_keeps_the_optimum(data: ProblemData) -> None:
    """Arc fixing tried at every gap (not only within 2 % of the root LP), from the optimal plan
    as the start, still proves the enumeration's optimum."""
    exact = solve_enumerate(data)
    with patch.object(search_module, "FIXING_GAP", math.inf):
        res = solve_bp(data, BpParams(mip_heuristic_time=0.0), time_limit=60, initial_solution=exact.solution)
    _same_optimum(exact, res)


def test_arc_fixing_removes_arcs_and_keeps_the_optimum() -> None:
    """From the optimal plan as the start, fixing removes arcs on the cut instance; same optimum
    (without subset-row cuts: with them the root LP is the optimum, and no gap is left to fix by)."""
    data = _cut_instance()
    exact = solve_enumerate(data)
    params = BpParams(mip_heuristic_time=0.0, subset_row_cuts=False)
    with patch.object(search_module, "FIXING_GAP", math.inf):
        res = solve_bp(data, params, time_limit=60, initial_solution=exact.solution)
    assert isinstance(res.info, BpInfo) and res.info.arcs_fixed > 0
    _same_optimum(exact, res)
