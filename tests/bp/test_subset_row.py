"""Limited-memory subset-row cuts of branch-and-price, against their definition and brute force."""

from __future__ import annotations

import itertools
import math
from unittest.mock import patch

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rccvrptw import InputError, ProblemData
from rccvrptw.bp import BpInfo, BpParams, solve_bp
from rccvrptw.bp import search as search_module
from rccvrptw.bp.costs import route_cost, route_costs
from rccvrptw.bp.pricing import STATUS_COMPLETE
from rccvrptw.bp.search import BranchAndPrice, _Node
from rccvrptw.bp.subset_row import SubsetRowCut, separate_subset_row_cuts, subset_row_coefficient
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.schedule import tables
from tests.bp.duals import Duals, feasible_routes, price, random_duals
from tests.bp.test_bp import _same_optimum
from tests.bp.test_cuts import _cut_instance, capacity_instances
from tests.bp.test_objective import weighted_instances
from tests.strategies import tiny_instances

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

Cut = tuple[frozenset[int], frozenset[int], float]  # customers, memory, price −σ


def _by_segments(route: tuple[int, ...], customers: frozenset[int], memory: frozenset[int]) -> int:
    """The coefficient by its direct definition: the route split at the customers outside the
    memory, each maximal stretch within it counting ⌊(visits of the three) / 2⌋."""
    total = visits = 0
    for v in route:
        if v not in memory:
            total += visits // 2
            visits = 0
        if v in customers:
            visits += 1
    return total + visits // 2


@st.composite
def cuts_and_routes(draw: st.DrawFn, customers: int = 8) -> tuple[frozenset[int], frozenset[int], tuple[int, ...]]:
    """Three customers, a memory holding them, and a route (repeats allowed, as ng-routes have)."""
    pool = list(range(1, customers + 1))
    members = frozenset(draw(st.lists(st.sampled_from(pool), min_size=3, max_size=3, unique=True)))
    memory = members | frozenset(draw(st.lists(st.sampled_from(pool), max_size=customers)))
    route = tuple(draw(st.lists(st.sampled_from(pool), min_size=1, max_size=12)))
    return members, memory, route


@settings(max_examples=300, deadline=None)
@given(case=cuts_and_routes())
def test_coefficient_is_the_definition(case: tuple[frozenset[int], frozenset[int], tuple[int, ...]]) -> None:
    """The state machine equals the stretches' count; with every customer in memory it is
    ⌊|r ∩ S| / 2⌋, and a smaller memory never gives more."""
    members, memory, route = case
    coef = subset_row_coefficient(route, members, memory)
    assert coef == _by_segments(route, members, memory)
    full = subset_row_coefficient(route, members, frozenset(range(1, 9)))
    assert full == sum(v in members for v in route) // 2
    assert 0 <= coef <= full
    assert SubsetRowCut(tuple(sorted(members)), memory).coefficient(route) == coef  # type: ignore[arg-type]


def test_coefficient_examples() -> None:
    """S = {1, 2, 3}: ``1 4 2`` counts 1 when 4 is in memory, 0 when not; ``1 2 3`` counts 1;
    ``1 2 3 1 2`` (an ng-route) counts 2."""
    s = frozenset({1, 2, 3})
    assert subset_row_coefficient((1, 4, 2), s, s | {4}) == 1
    assert subset_row_coefficient((1, 4, 2), s, s) == 0
    assert subset_row_coefficient((1, 2, 3), s, s) == 1
    assert subset_row_coefficient((1, 2, 3, 1, 2), s, s) == 2
    with pytest.raises(ValueError, match="three customers"):
        SubsetRowCut((1, 2, 3), frozenset({1, 2}))


@settings(max_examples=200, deadline=None)
@given(n=st.integers(3, 8), pick=st.data())
def test_every_cut_holds_for_every_plan(n: int, pick: st.DataObject) -> None:
    """Any partition of the customers into elementary routes (feasible or not) has at most one
    route of coefficient 1 and none above, whatever the memory."""
    members, memory, _ = pick.draw(cuts_and_routes(n))
    order = pick.draw(st.permutations(list(range(1, n + 1))))
    cuts = sorted(pick.draw(st.lists(st.integers(1, n - 1), unique=True, max_size=n - 1)))
    routes = [tuple(order[a:b]) for a, b in itertools.pairwise([0, *cuts, n])]
    assert sum(subset_row_coefficient(r, members, memory) for r in routes) <= 1


@st.composite
def open_instances(draw: st.DrawFn) -> ProblemData:
    """6 or 7 customers without windows, unit demands, capacity 3 or 4: many labels meet at
    each customer in different cut states, so a wrong dominance shows."""
    n = draw(st.integers(6, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    pts = rng.uniform(0, 20, size=(n + 1, 2))
    d = np.round(np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)), 1)
    demand = np.ones(n + 1)
    demand[0] = 0.0
    cap = float(draw(st.integers(3, 4)))
    return ProblemData(
        travel_time=d, ready=np.zeros(n + 1), due=np.full(n + 1, 1000.0), capacity=np.full(3, cap), demand=demand
    )


def _random_cuts(n: int, seed: int, count: int) -> list[Cut]:
    rng = np.random.default_rng(seed)
    out: list[Cut] = []
    for _ in range(count):
        members = frozenset(int(v) for v in rng.choice(np.arange(1, n + 1), size=3, replace=False))
        memory = members | frozenset(int(v) for v in np.flatnonzero(rng.random(n + 1) < 0.5) if v > 0)
        out.append((members, memory, float(rng.choice([0.0, rng.uniform(0, 80)]))))
    return out


def _kernel_arguments(n: int, cuts: list[Cut]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The labelling's subset-row arrays, cut ``c`` as bit ``c % 64`` of word ``c // 64``."""
    words = -(-len(cuts) // 64)
    visit = np.zeros((n + 1, words), dtype=np.uint64)
    memory = np.zeros((n + 1, words), dtype=np.uint64)
    prices = np.zeros(64 * words)
    for c, (members, mem, p) in enumerate(cuts):
        bit = np.uint64(1) << np.uint64(c % 64)
        for v in members:
            visit[v, c // 64] |= bit
        for v in mem:
            memory[v, c // 64] |= bit
        prices[c] = p
    return visit, memory, prices


def _routes(data: ProblemData, cap: float) -> list[tuple[tuple[int, ...], float, float]]:
    """Every feasible elementary route, its column cost and its load."""
    tab, costs = tables(data, "worst"), route_costs(data)
    return [(route, route_cost(tab, costs, route, cap), s.load) for route, s in feasible_routes(data, cap)]


def _reduced_cost(duals: Duals, cuts: list[Cut], route: tuple[int, ...], cost: float, load: float) -> float:
    paid = sum(p * subset_row_coefficient(route, members, mem) for members, mem, p in cuts)
    return duals.reduced_cost(cost, route, load) + paid


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=6, return_to_depot=None, budget=True)
    | weighted_instances(max_customers=6)
    | open_instances(),
    seed=st.integers(0, 2**31),
    count=st.sampled_from([1, 3, 10, 70]),
    bounded=st.booleans(),
)
def test_labelling_with_subset_rows_matches_brute_force(
    data: ProblemData, seed: int, count: int, bounded: bool
) -> None:
    """With random cut prices (one word of cuts, or two), the exact labelling finds brute force's
    least reduced cost over every elementary route, and every route it returns has its true
    reduced cost."""
    n = data.num_customers
    if n < 3:
        return
    duals = random_duals(data, seed)
    cuts = _random_cuts(n, seed, count)
    status, routes, lengths, rcs, _, min_rc, _ = price(
        data, duals, bounded=bounded, subset_rows=_kernel_arguments(n, cuts)
    )
    assert status == STATUS_COMPLETE
    every = {r: _reduced_cost(duals, cuts, r, cost, load) for r, cost, load in _routes(data, duals.capacity)}
    brute = min(every.values(), default=math.inf)
    if brute < -1e-9:
        assert rcs[0] == pytest.approx(brute, rel=1e-9, abs=1e-7)
    if bounded:  # the bounds drop labels: the least closing is exact only when negative
        assert min_rc >= brute - 1e-7
        if brute < -1e-9:
            assert min_rc == pytest.approx(brute, rel=1e-9, abs=1e-7)
    elif math.isfinite(brute):
        assert min_rc == pytest.approx(brute, rel=1e-9, abs=1e-7)
    else:
        assert math.isinf(min_rc)
    for r in range(routes.shape[0]):
        seq = tuple(int(v) for v in routes[r, : lengths[r]])
        assert rcs[r] == pytest.approx(every[seq], rel=1e-9, abs=1e-7)


@pytest.mark.parametrize("seed", [6, 7, 56, 62, 72, 73, 175, 341])
def test_dominance_with_cut_prices_keeps_the_optimum(seed: int) -> None:
    """Instances (found by a search over seeds) where a dominance ignoring the cut prices of the
    states misses the least reduced cost (6, 7, 175, 341 when a new label drops an old one,
    the others when an old one drops the new one): the labelling finds brute force's."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 20, size=(7, 2))
    d = np.round(np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)), 1)
    demand = np.array([0.0, *[1.0] * 6])
    data = ProblemData(
        travel_time=d, ready=np.zeros(7), due=np.full(7, 1000.0), capacity=np.full(3, 4.0), demand=demand
    )
    duals = random_duals(data, seed)
    cuts = _random_cuts(6, seed, 10)
    status, *_, min_rc, _ = price(data, duals, subset_rows=_kernel_arguments(6, cuts))
    assert status == STATUS_COMPLETE
    brute = min(_reduced_cost(duals, cuts, r, cost, load) for r, cost, load in _routes(data, duals.capacity))
    assert min_rc == pytest.approx(brute, rel=1e-9, abs=1e-7)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=6, return_to_depot=None), seed=st.integers(0, 2**31), exact=st.booleans())
def test_cuts_without_prices_leave_the_labels_unchanged(data: ProblemData, seed: int, exact: bool) -> None:
    """Cuts whose prices are all 0 give the labelling of no cut: the same routes, reduced costs
    and number of labels."""
    n = data.num_customers
    if n < 3:
        return
    duals = random_duals(data, seed)
    cuts = [(members, mem, 0.0) for members, mem, _ in _random_cuts(n, seed, 5)]
    plain = price(data, duals, exact, bounded=True)
    with_cuts = price(data, duals, exact, bounded=True, subset_rows=_kernel_arguments(n, cuts))
    for a, b in zip(plain, with_cuts, strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=tiny_instances(max_customers=6, return_to_depot=None) | open_instances(),
    seed=st.integers(0, 2**31),
    threshold=st.sampled_from([0.0, 5.0, 30.0, 200.0]),
    bounded=st.booleans(),
)
def test_arcs_left_unmarked_carry_no_route_below_the_threshold(
    data: ProblemData, seed: int, threshold: float, bounded: bool
) -> None:
    """With subset-row prices, every arc of every elementary route whose reduced cost is below
    the threshold is marked useful by a complete labelling (arc fixing stays valid)."""
    n = data.num_customers
    if n < 3:
        return
    duals = random_duals(data, seed)
    cuts = _random_cuts(n, seed, 8)
    useful = np.zeros((n + 1, n + 1), dtype=np.bool_)
    status, *_ = price(
        data, duals, bounded=bounded, threshold=threshold, useful=useful, subset_rows=_kernel_arguments(n, cuts)
    )
    assert status == STATUS_COMPLETE
    for route, cost, load in _routes(data, duals.capacity):
        if _reduced_cost(duals, cuts, route, cost, load) < threshold - 1e-7:
            assert all(useful[a, b] for a, b in itertools.pairwise((0, *route, 0))), route


def test_separation_finds_the_triangle() -> None:
    """Routes 1-2, 2-3 (through 4) and 3-1 at ½ each: S = {1, 2, 3} is violated by ½, its memory
    holds 4 (between 2 and 3), and the cut with that memory is violated by as much."""
    routes = [(1, 2), (2, 4, 3), (3, 1), (4,)]
    values = np.array([0.5, 0.5, 0.5, 0.5])
    cuts = separate_subset_row_cuts(routes, values, 4, max_cuts=5)
    assert cuts == [SubsetRowCut((1, 2, 3), frozenset({1, 2, 3, 4}))]
    assert sum(v * cuts[0].coefficient(r) for r, v in zip(routes, values, strict=True)) == pytest.approx(1.5)
    assert separate_subset_row_cuts(routes, values, 4, max_cuts=5, known=frozenset({(1, 2, 3)})) == []
    assert separate_subset_row_cuts(routes, np.array([1.0, 0.0, 0.0, 1.0]), 4, max_cuts=5) == []


@settings(max_examples=150, deadline=None)
@given(n=st.integers(3, 9), pick=st.data())
def test_separated_cuts_keep_their_full_memory_violation(n: int, pick: st.DataObject) -> None:
    """On random fractional route values, each cut returned is violated with its memory by as
    much as with the full memory, by more than the minimum."""
    pool = list(range(1, n + 1))
    routes = pick.draw(st.lists(st.lists(st.sampled_from(pool), min_size=1, max_size=6, unique=True), min_size=2))
    routes = [tuple(r) for r in routes]
    values = np.array(pick.draw(st.lists(st.sampled_from([0.25, 0.5, 0.75, 1.0]), min_size=len(routes))))
    values = values[: len(routes)]
    if values.size < len(routes):
        return
    full = frozenset(pool)
    for cut in separate_subset_row_cuts(routes, values, n, max_cuts=10):
        members = frozenset(cut.customers)
        frac = (values > 1e-6) & (values < 1 - 1e-6)
        lhs = sum(v * cut.coefficient(r) for r, v, f in zip(routes, values, frac, strict=True) if f)
        lhs_full = sum(
            v * subset_row_coefficient(r, members, full) for r, v, f in zip(routes, values, frac, strict=True) if f
        )
        assert lhs == pytest.approx(lhs_full) and lhs > 1.0 + 1e-2


@SETTINGS
@given(data=tiny_instances(max_customers=7, return_to_depot=None) | capacity_instances())
def test_bp_with_subset_rows_equals_enumeration(data: ProblemData) -> None:
    """bp with subset-row cuts separated at every node (also where the root found none) proves
    the enumeration's optimum; every cut it added holds for that optimal plan."""
    exact = solve_enumerate(data)
    added: list[SubsetRowCut] = []
    with patch.object(BranchAndPrice, "_add_subset_row_cuts", _separate_everywhere(added)):
        res = solve_bp(data, BpParams(mip_heuristic_time=0.0, capacity_cuts=False), time_limit=60)
    _same_optimum(exact, res)
    if exact.solution is not None:
        for cut in added:
            assert sum(cut.coefficient(tuple(r)) for r in exact.solution.routes if r) <= 1


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=weighted_instances(min_customers=4, windows=("none", "loose")))
def test_bp_with_subset_rows_equals_enumeration_for_any_weights(data: ProblemData) -> None:
    """With a weighted objective too (the dominance's nominal slack beside the cut prices)."""
    exact = solve_enumerate(data)
    with patch.object(BranchAndPrice, "_add_subset_row_cuts", _separate_everywhere([])):
        res = solve_bp(data, BpParams(mip_heuristic_time=0.0), time_limit=60)
    _same_optimum(exact, res)


_SEPARATE = BranchAndPrice._add_subset_row_cuts


def _separate_everywhere(added: list[SubsetRowCut]):  # type: ignore[no-untyped-def]
    """:meth:`BranchAndPrice._add_subset_row_cuts` at every node (as at the root: also when the
    root found none), the cuts it adds appended to ``added``."""

    def separate(self: BranchAndPrice, primal: np.ndarray) -> bool:
        nodes, self.nodes = self.nodes, 1
        before = len(self.master.subset_rows)
        try:
            return _SEPARATE(self, primal)
        finally:
            self.nodes = nodes
            added.extend(self.master.subset_rows[before:])

    return separate


def test_cuts_are_added_and_raise_the_root_bound() -> None:
    """On the cut instance the subset-row cuts close the root gap (82.05 without, the optimum
    83.2 with), and each added row has the state machine's coefficients in the master."""
    data = _cut_instance()
    on = solve_bp(data, BpParams(mip_heuristic_time=0.0), time_limit=60)
    off = solve_bp(data, BpParams(mip_heuristic_time=0.0, subset_row_cuts=False), time_limit=60)
    assert isinstance(on.info, BpInfo) and isinstance(off.info, BpInfo)
    assert on.info.subset_row_cuts > 0 and off.info.subset_row_cuts == 0
    assert on.objective == pytest.approx(off.objective, rel=1e-9)
    assert on.info.root_bound is not None and off.info.root_bound is not None
    assert on.info.root_bound > off.info.root_bound + 0.5
    _same_optimum(solve_enumerate(data), on)


def test_master_rows_hold_the_coefficients_and_duals_price_them() -> None:
    """After the root's column generation, every subset-row row of the master holds each
    column's coefficient, and HiGHS's reduced costs are the column costs less the arc prices,
    the fleet duals and the cuts' coefficients times their duals (the labelling's prices)."""
    search = BranchAndPrice(_cut_instance(), BpParams(mip_heuristic_time=0.0), math.inf, None)
    m = search.master
    search.column_generation(_Node(-math.inf, 0, frozenset(), 0, m.K))
    assert m.subset_rows
    m.add_routes([(1, 2, 3, 4), (4, 3, 2, 1), (5, 6, 7, 8)])  # new columns get their coefficients too
    ok, _, _, duals = m.solve_lp()
    assert ok
    matrix = m.h.getLp().a_matrix_
    dense = np.zeros((m.h.getNumRow(), m.h.getNumCol()))
    for col in range(m.h.getNumCol()):
        for p in range(matrix.start_[col], matrix.start_[col + 1]):
            dense[matrix.index_[p], col] = matrix.value_[p]
    for cut, row in zip(m.subset_rows, m.subset_row_rows, strict=True):
        assert np.all(dense[row, : m.artificials] == 0.0)
        assert [dense[row, m.artificials + c] for c in range(len(m.routes))] == [cut.coefficient(r) for r in m.routes]
    prices = m.arc_prices(duals)
    visit, memory, src_price = m.subset_row_state(duals)
    col_dual = np.asarray(m.h.getSolution().col_dual)[m.artificials :]
    fleet = duals[m.n : m.n + len(m.caps)]
    for c, route in enumerate(m.routes):
        paid = sum(
            -duals[row] * cut.coefficient(route) for cut, row in zip(m.subset_rows, m.subset_row_rows, strict=True)
        )
        collected = sum(prices[a, b] for a, b in itertools.pairwise((0, *route)))
        rows = m.fleet_coefficients(route)
        expected = m.costs[c] - collected - sum(fleet[t] for t in rows) + paid
        assert col_dual[c] == pytest.approx(expected, abs=1e-6)
    assert visit.shape == memory.shape and visit.shape[1] * 64 == src_price.size
    assert np.all(src_price >= 0.0)


def test_duals_older_than_a_cut_price_it_at_zero() -> None:
    """A subset-row cut added after the duals were computed is left out of the labelling."""
    search = BranchAndPrice(_cut_instance(), BpParams(mip_heuristic_time=0.0), math.inf, None)
    m = search.master
    search.column_generation(_Node(-math.inf, 0, frozenset(), 0, m.K))
    _, _, _, duals = m.solve_lp()
    before = m.subset_row_state(duals)
    m.add_subset_row_cuts([SubsetRowCut((1, 2, 3), frozenset(range(1, m.n + 1)))])
    after = m.subset_row_state(duals)
    assert all(np.array_equal(a, b) for a, b in zip(before, after, strict=True))


def test_limits_of_the_separation() -> None:
    """The master holds at most min(128, 2n) subset-row cuts: the search stops separating there."""
    search = BranchAndPrice(_cut_instance(), BpParams(mip_heuristic_time=0.0), math.inf, None)
    m = search.master
    members = list(itertools.combinations(range(1, m.n + 1), 3))[: 2 * m.n]
    m.add_subset_row_cuts([SubsetRowCut(s, frozenset(s)) for s in members])  # type: ignore[arg-type]
    with patch.object(search_module, "separate_subset_row_cuts", side_effect=AssertionError("not called")):
        assert search._add_subset_row_cuts(np.zeros(m.artificials + len(m.routes))) is False


def test_switch_must_be_a_boolean() -> None:
    with pytest.raises(InputError, match="subset_row_cuts"):
        BpParams(subset_row_cuts=1)  # type: ignore[arg-type]


def test_a_round_without_gain_ends_the_separation() -> None:
    """Once a round of subset-row cuts leaves a node's LP value where it was (here: cuts the LP
    solution does not violate), the node separates no more."""
    search = BranchAndPrice(_cut_instance(), BpParams(mip_heuristic_time=0.0, capacity_cuts=False), math.inf, None)
    m = search.master
    triples = iter(itertools.combinations(range(1, m.n + 1), 3))
    calls: list[int] = []

    def unviolated(routes, values, n, *, max_cuts, known):  # type: ignore[no-untyped-def]
        calls.append(len(m.subset_rows))
        for s in triples:
            cut = SubsetRowCut(s, frozenset(s))  # type: ignore[arg-type]
            if sum(v * cut.coefficient(r) for r, v in zip(routes, values, strict=True)) < 1.0 - 1e-6:
                return [cut]
        return []

    search.nodes = 1
    with patch.object(search_module, "separate_subset_row_cuts", unviolated):
        out = search.column_generation(_Node(-math.inf, 0, frozenset(), 0, m.K))
    assert out.solved and calls == [0] and len(m.subset_rows) == 1
