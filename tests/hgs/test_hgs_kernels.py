"""Compiled kernels against the evaluator: route schedules, move evaluation, split, crossover."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rccvrptw import ProblemData, evaluate_route
from rccvrptw.hgs import CostEvaluator, compile_kernels, kernels, search_instance
from rccvrptw.hgs.construction import nearest_feasible_routes
from rccvrptw.hgs.instance import route_state
from rccvrptw.schedule import TOLERANCE, schedule_route, tables
from tests.strategies import tiny_instances

compile_kernels()

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

UNIT = CostEvaluator(1.0, 1.0)


def _route_check(data: ProblemData, seq: list[int]) -> tuple[float, float, float, float]:
    return kernels.route_penalised_cost(search_instance(data), np.array(seq, dtype=np.int64), 0, UNIT)


def _late(data: ProblemData, seq: list[int]) -> bool:
    sched = evaluate_route(data, seq)
    return float(sched.violation.max(initial=0.0)) > TOLERANCE or sched.return_violation > TOLERANCE


@SETTINGS
@given(tiny_instances(max_customers=7, budget=True, return_to_depot=None), st.randoms(use_true_random=False))
def test_route_schedule_matches_evaluator(data: ProblemData, rnd) -> None:
    """Compiled route latency equals the evaluator's and warp is zero exactly when the windows hold."""
    seq = list(data.customers)
    rnd.shuffle(seq)
    seq = seq[: rnd.randint(1, len(seq))]
    lat, warp, load, _ = _route_check(data, seq)
    sched = evaluate_route(data, seq)
    late = _late(data, seq)
    assert (warp > TOLERANCE) == late
    assert load == sched.load
    if not late:
        assert abs(lat - sched.latency) <= 1e-12 * max(1.0, sched.latency)


@SETTINGS
@given(tiny_instances(max_customers=7, budget=True, return_to_depot=None), st.randoms(use_true_random=False))
def test_warped_schedule_matches_the_reference(data: ProblemData, rnd) -> None:
    """Latency and warp of the compiled time-warp schedule are the reference algebra's, bit for bit."""
    seq = list(data.customers)
    rnd.shuffle(seq)
    seq = seq[: rnd.randint(1, len(seq))]
    lat, warp, _, _ = _route_check(data, seq)
    ref = schedule_route(tables(data, "worst"), seq, warp=True)
    assert abs(lat - ref.latency) <= 1e-12 * max(1.0, lat)
    assert abs(warp - (float(ref.lateness.sum()) + ref.return_lateness)) <= 1e-9 * max(1.0, warp)


def _state(data: ProblemData, routes: list[list[int]]):
    inst = search_instance(data)
    st_ = route_state(inst)
    tour = np.array([c for r in routes for c in r], dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    rlen[: len(routes)] = [len(r) for r in routes]
    kernels.load_state(inst, st_, tour, rlen)
    return inst, st_


@SETTINGS
@given(tiny_instances(max_customers=8, budget=True, return_to_depot=None), st.randoms(use_true_random=False))
def test_move_evaluation_equals_full_evaluation(data: ProblemData, rnd) -> None:
    """Suffix evaluation of a rewritten route equals scheduling the rewritten route from scratch."""
    custs = list(data.customers)
    rnd.shuffle(custs)
    k = min(data.num_vehicles, len(custs))
    cuts = sorted(rnd.sample(range(1, len(custs)), k - 1)) if k > 1 else []
    routes = [custs[a:b] for a, b in zip([0, *cuts], [*cuts, len(custs)])]
    inst, st_ = _state(data, routes)
    r = rnd.randrange(len(routes))
    route = routes[r]
    L = len(route)
    i = rnd.randint(0, L)
    j = rnd.randint(i + 1, L + 1)
    others = [c for c in data.customers if c not in route[:i] and c not in route[j - 1 :]]
    ins = rnd.sample(others, rnd.randint(0, min(3, len(others))))
    pen = CostEvaluator(rnd.uniform(0.1, 10), rnd.uniform(0.1, 10))
    got = kernels.eval_move(inst, st_, r, i, np.array(ins, dtype=np.int64), j, pen)
    new_seq = route[:i] + ins + route[j - 1 :]
    _, _, _, want = kernels.route_penalised_cost(inst, np.array(new_seq, dtype=np.int64), r, pen)
    assert abs(got - want) <= 1e-7 * max(1.0, abs(want))
    sched = evaluate_route(data, new_seq)
    if not _late(data, new_seq):
        excess = max(0.0, sched.load - float(inst.capacity[r]))
        assert abs(got - (sched.latency + pen.capacity * excess)) <= 1e-7 * max(1.0, abs(got))


@SETTINGS
@given(tiny_instances(max_customers=8, budget=True, return_to_depot=None), st.randoms(use_true_random=False))
def test_split_cost_matches_routes(data: ProblemData, rnd) -> None:
    """Split returns at most K routes covering the tour, and its cost is the sum of their costs."""
    inst = search_instance(data)
    pen = CostEvaluator(3.0, 5.0)
    tour = np.array(rnd.sample(list(data.customers), data.num_customers), dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    cost = kernels.split(inst, tour, pen, 1.5, rlen)
    if not np.isfinite(cost):
        assert rlen.sum() == 0
        cost = kernels.split(inst, tour, pen, 1e12, rlen)
    assert rlen.sum() == data.num_customers
    total = 0.0
    m = 0
    for k in range(inst.num_slots):
        seg = tour[m : m + rlen[k]]
        m += rlen[k]
        if seg.size:
            total += kernels.route_penalised_cost(inst, seg, k, pen)[3]
    assert abs(total - cost) <= 1e-7 * max(1.0, cost)
    lat, warp, exc, plan_cost = kernels.plan_totals(inst, tour, rlen, pen)
    assert abs(plan_cost - cost) <= 1e-7 * max(1.0, cost)
    assert abs(pen.penalised_cost(lat, warp, exc) - plan_cost) <= 1e-9 * max(1.0, plan_cost)


def test_split_is_optimal_on_a_small_tour() -> None:
    """Split's cost is the minimum over every way to cut the tour into at most K routes."""
    import itertools

    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 10, size=(7, 2))
    data = ProblemData.from_coordinates(
        pts, ready=np.zeros(7), due=np.r_[100.0, rng.uniform(10, 30, 6)], capacity=[3, 3, 2], epsilon=0.5
    )
    inst = search_instance(data)
    pen = CostEvaluator(2.0, 4.0)
    tour = np.arange(1, 7, dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    cost = kernels.split(inst, tour, pen, 10.0, rlen)
    best = np.inf
    for k in range(1, inst.num_slots + 1):
        for cuts in itertools.combinations(range(1, 6), k - 1):
            bounds = [0, *cuts, 6]
            total = sum(
                kernels.route_penalised_cost(inst, tour[a:b], s, pen)[3]
                for s, (a, b) in enumerate(itertools.pairwise(bounds))
            )
            best = min(best, total)
    assert abs(cost - best) <= 1e-9 * max(1.0, best)


@settings(max_examples=50, deadline=None)
@given(st.integers(2, 30), st.data())
def test_ox_crossover_gives_a_permutation(n: int, draw) -> None:
    """Order crossover keeps the cut of the first parent and yields a permutation."""
    rng = np.random.default_rng(draw.draw(st.integers(0, 10**6)))
    p1 = rng.permutation(np.arange(1, n + 1))
    p2 = rng.permutation(np.arange(1, n + 1))
    a, b = (int(x) for x in rng.choice(n, 2, replace=False))
    out = kernels.ox_crossover(p1, p2, a, b, np.zeros(n, dtype=np.int64))
    assert sorted(out.tolist()) == list(range(1, n + 1))
    j = a
    while True:
        assert out[j] == p1[j]
        if j == b:
            break
        j = (j + 1) % n


@SETTINGS
@given(
    tiny_instances(max_customers=8, budget=True, return_to_depot=None),
    st.integers(0, 10**6),
    st.sampled_from([0.0, 0.1, 0.5, 1.0]),
    st.integers(1, 8),
)
def test_construction_covers_every_customer_and_is_feasible_without_leftovers(
    data: ProblemData, seed: int, urgency: float, vehicles: int
) -> None:
    """Every customer once; routes past ``vehicles`` hold only leftovers; no leftovers: every route passes."""
    inst = search_instance(data)
    vehicles = min(vehicles, inst.num_slots)
    noise = np.random.default_rng(seed).uniform(0.0, 5.0, size=data.num_customers + 1)
    tour = np.zeros(data.num_customers, dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    left = nearest_feasible_routes(inst, noise, urgency, vehicles, tour, rlen)
    assert sorted(tour.tolist()) == list(data.customers)
    assert rlen.sum() == data.num_customers
    assert rlen[vehicles:].sum() <= left
    m = 0
    for k in range(inst.num_slots):
        seg = tour[m : m + rlen[k]].tolist()
        m += rlen[k]
        if left == 0:
            assert not _late(data, seg)
            assert evaluate_route(data, seg).load <= inst.capacity[k] + TOLERANCE


@SETTINGS
@given(tiny_instances(max_customers=8, budget=True, return_to_depot=None), st.integers(0, 10**6))
def test_construction_places_leftovers_without_excess_where_vehicles_have_room(data: ProblemData, seed: int) -> None:
    """Routes built on one vehicle of a fleet of one per customer: the left-over customers go to the
    empty vehicles (or routes with room) rather than overload a route, so no route exceeds its capacity."""
    n = data.num_customers
    data = data.replace(vehicles=n, capacity=float(data.demand.max()))
    inst = search_instance(data)
    noise = np.random.default_rng(seed).uniform(0.0, 5.0, size=n + 1)
    tour = np.zeros(n, dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    nearest_feasible_routes(inst, noise, 0.1, 1, tour, rlen)
    assert sorted(tour.tolist()) == list(data.customers)
    m = 0
    for k in range(inst.num_slots):
        seg = tour[m : m + rlen[k]].tolist()
        m += rlen[k]
        assert evaluate_route(data, seg).load <= inst.capacity[k] + TOLERANCE
