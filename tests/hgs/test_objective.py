"""HGS and the composite objective: kernel route costs, move evaluation and split against the
evaluator and from-scratch recomputation, HGS against enumeration, and the refused delayed departure."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw.cli import main
from rccvrptw.evaluate import evaluate_route, route_objective
from rccvrptw.hgs import CostEvaluator, compile_kernels, kernels, search_instance, solve_hgs
from rccvrptw.hgs.instance import route_state, workspace
from rccvrptw.methods import get_method
from rccvrptw.objective import TERMS, Objective
from rccvrptw.schedule import TOLERANCE, schedule_route
from tests.conftest import PB_DIR
from tests.strategies import tiny_instances

compile_kernels()
compile_kernels(weighted=True)

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])

weights = st.fixed_dictionaries({t: st.sampled_from([0.0, 0.5, 1.0, 3.0]) for t in TERMS}).filter(
    lambda w: any(v > 0 for v in w.values())
)
priorities = st.lists(st.sampled_from([0.0, 1.0, 2.5]), min_size=8, max_size=8)


def _weighted(data: rc.ProblemData, w: dict[str, float], prio: list[float]) -> rc.ProblemData:
    return data.replace(objective=Objective(**w), priority=[0.0, *prio[: data.num_customers]])


def _late(data: rc.ProblemData, seq: list[int]) -> bool:
    sched = evaluate_route(data, seq)
    return float(sched.violation.max(initial=0.0)) > TOLERANCE or sched.return_violation > TOLERANCE


def _warped_reference(data: rc.ProblemData, seq: list[int]) -> tuple[float, float]:
    """(objective, warp) of the time-warp schedule on the search's tables, from the reference algebra.

    The same terms as the evaluator on the warped schedule: weighted latency on the top layer,
    waits, distance and duration on layer 0.
    """
    inst = search_instance(data)
    times = schedule_route(inst.tab, seq, warp=True)
    obj, prio, d = data.objective, data.priority, data.travel_time
    latency = sum(prio[c] * s for c, s in zip(seq, times.start[:, -1], strict=True))
    idle = sum(max(0.0, data.ready[c] - a) for c, a in zip(seq, times.arrival[:, 0], strict=True))
    path = [0, *seq, 0] if data.return_to_depot else [0, *seq]
    distance = sum(d[i, j] for i, j in itertools.pairwise(path))
    end = times.back[0] if data.return_to_depot else times.start[-1, 0] + data.service_time[seq[-1]]
    cost = obj.combine({"latency": latency, "idle": idle, "distance": distance, "duration": end})
    return cost, float(times.lateness.sum()) + times.return_lateness


def _random_route(data: rc.ProblemData, rnd) -> list[int]:
    seq = list(data.customers)
    rnd.shuffle(seq)
    return seq[: rnd.randint(1, len(seq))]


# ---------------------------------------------------------------------- one route


@SETTINGS
@given(
    tiny_instances(max_customers=7, budget=True, return_to_depot=None),
    weights,
    priorities,
    st.randoms(use_true_random=False),
)
def test_route_cost_is_the_evaluators_objective(data: rc.ProblemData, w, prio, rnd) -> None:
    """A route's kernel cost is :func:`route_objective` when on time, plus the penalties otherwise."""
    data = _weighted(data, w, prio)
    seq = _random_route(data, rnd)
    pen = CostEvaluator(rnd.uniform(0.1, 10), rnd.uniform(0.1, 10))
    obj, warp, load, cost = kernels.route_penalised_cost(search_instance(data), np.array(seq, dtype=np.int64), 0, pen)
    late = _late(data, seq)
    assert (warp > TOLERANCE) == late
    excess = max(0.0, load - float(search_instance(data).capacity[0]))
    assert cost == pytest.approx(obj + pen.time_warp * warp + pen.capacity * excess, rel=1e-12, abs=1e-12)
    want, want_warp = _warped_reference(data, seq)
    assert obj == pytest.approx(want, rel=1e-9, abs=1e-9)
    assert warp == pytest.approx(want_warp, rel=1e-9, abs=1e-9)
    if not late:
        assert obj == pytest.approx(route_objective(data, seq), rel=1e-9, abs=1e-9)


def test_seed_objective_keeps_plain_latency() -> None:
    """With the seed's objective the kernels' route objective is the worst-case latency, bit for bit."""
    data = rc.ProblemData.from_coordinates(
        [[0, 0], [3, 4], [6, 8], [1, 9]], ready=[0, 0, 30, 0], due=[200, 50, 60, 90], capacity=[5], epsilon=1.5
    )
    seq = [1, 2, 3]
    obj, *_ = kernels.route_penalised_cost(search_instance(data), np.array(seq), 0, CostEvaluator(1.0, 1.0))
    assert obj == evaluate_route(data, seq).latency
    weighted = data.replace(objective=Objective(latency=1, idle=1, distance=1, duration=1))
    obj_w, *_ = kernels.route_penalised_cost(search_instance(weighted), np.array(seq), 0, CostEvaluator(1.0, 1.0))
    assert obj_w == pytest.approx(route_objective(weighted, seq), rel=1e-12)
    assert obj_w > obj


# ---------------------------------------------------------------------- moves, state and split


def _state(data: rc.ProblemData, routes: list[list[int]]):
    inst = search_instance(data)
    st_ = route_state(inst)
    tour = np.array([c for r in routes for c in r], dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    rlen[: len(routes)] = [len(r) for r in routes]
    kernels.load_state(inst, st_, tour, rlen)
    return inst, st_, tour, rlen


def _random_routes(data: rc.ProblemData, rnd) -> list[list[int]]:
    custs = list(data.customers)
    rnd.shuffle(custs)
    k = min(data.num_vehicles, len(custs))
    cuts = sorted(rnd.sample(range(1, len(custs)), k - 1)) if k > 1 else []
    return [custs[a:b] for a, b in zip([0, *cuts], [*cuts, len(custs)])]


@SETTINGS
@given(
    tiny_instances(max_customers=8, budget=True, return_to_depot=None),
    weights,
    priorities,
    st.randoms(use_true_random=False),
)
def test_move_evaluation_equals_recomputation(data: rc.ProblemData, w, prio, rnd) -> None:
    """A rewritten route's cost from the stored prefix equals scheduling it from scratch (and the
    evaluator's objective when on time); the state's totals equal the plan's from scratch."""
    data = _weighted(data, w, prio)
    routes = _random_routes(data, rnd)
    inst, st_, tour, rlen = _state(data, routes)
    pen = CostEvaluator(rnd.uniform(0.1, 10), rnd.uniform(0.1, 10))
    totals = kernels.state_totals(inst, st_, pen)
    assert totals == pytest.approx(kernels.plan_totals(inst, tour, rlen, pen), rel=1e-9, abs=1e-9)
    r = rnd.randrange(len(routes))
    route = routes[r]
    L = len(route)
    i = rnd.randint(0, L)
    j = rnd.randint(i + 1, L + 1)
    others = [c for c in data.customers if c not in route[:i] and c not in route[j - 1 :]]
    ins = rnd.sample(others, rnd.randint(0, min(3, len(others))))
    got = kernels.eval_move(inst, st_, r, i, np.array(ins, dtype=np.int64), j, pen)
    new_seq = route[:i] + ins + route[j - 1 :]
    _, _, _, want = kernels.route_penalised_cost(inst, np.array(new_seq, dtype=np.int64), r, pen)
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
    if new_seq and not _late(data, new_seq):
        excess = max(0.0, evaluate_route(data, new_seq).load - float(inst.capacity[r]))
        assert got == pytest.approx(route_objective(data, new_seq) + pen.capacity * excess, rel=1e-9, abs=1e-9)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_instances(max_customers=7, budget=True, return_to_depot=None), weights, priorities, st.integers(0, 10**6))
def test_local_search_state_matches_the_plan(data: rc.ProblemData, w, prio, seed: int) -> None:
    """After a local search, the incrementally kept totals equal the returned plan's from scratch,
    and a feasible plan's objective is the evaluator's."""
    data = _weighted(data, w, prio)
    inst = search_instance(data)
    rng = np.random.default_rng(seed)
    tour = rng.permutation(np.arange(1, data.num_customers + 1, dtype=np.int64))
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    pen = CostEvaluator(float(rng.uniform(0.5, 20)), float(rng.uniform(0.5, 20)))
    kernels.split(inst, tour, pen, np.inf, rlen)
    order = rng.permutation(np.arange(1, data.num_customers + 1, dtype=np.int64))
    obj, warp, exc, cost = kernels.local_search(inst, route_state(inst), workspace(inst), tour, rlen, order, pen, 8, -1)
    assert (obj, warp, exc, cost) == pytest.approx(kernels.plan_totals(inst, tour, rlen, pen), rel=1e-9, abs=1e-9)
    if warp <= TOLERANCE and exc <= TOLERANCE:
        routes = [tour[a:b].tolist() for a, b in itertools.pairwise(np.r_[0, np.cumsum(rlen)]) if b > a]
        ev = rc.evaluate(data, routes)
        assert ev.feasible and ev.objective == pytest.approx(obj, rel=1e-9, abs=1e-9)


@SETTINGS
@given(
    tiny_instances(max_customers=6, budget=True, return_to_depot=None),
    weights,
    priorities,
    st.randoms(use_true_random=False),
)
def test_split_is_optimal_for_the_objective(data: rc.ProblemData, w, prio, rnd) -> None:
    """Split's cost is the least, over every cut of the tour into at most K routes, of the routes'
    costs from scratch; ``plan_totals`` of its cut is that cost."""
    data = _weighted(data, w, prio)
    inst = search_instance(data)
    pen = CostEvaluator(rnd.uniform(0.5, 10), rnd.uniform(0.5, 10))
    n = data.num_customers
    tour = np.array(rnd.sample(list(data.customers), n), dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    cost = kernels.split(inst, tour, pen, np.inf, rlen)
    best = np.inf
    for k in range(1, inst.num_slots + 1):
        for cuts in itertools.combinations(range(1, n), k - 1):
            bounds = [0, *cuts, n]
            total = sum(
                kernels.route_penalised_cost(inst, tour[a:b], s, pen)[3]
                for s, (a, b) in enumerate(itertools.pairwise(bounds))
            )
            best = min(best, total)
    assert cost == pytest.approx(best, rel=1e-9, abs=1e-9)
    assert kernels.plan_totals(inst, tour, rlen, pen)[3] == pytest.approx(cost, rel=1e-9, abs=1e-9)


# ---------------------------------------------------------------------- the search


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_instances(max_customers=6, budget=True, return_to_depot=None), weights, priorities)
def test_hgs_finds_the_enumeration_optimum_for_every_objective(data: rc.ProblemData, w, prio) -> None:
    """On tiny instances HGS's objective is the evaluator's and equals enumeration's optimum."""
    data = _weighted(data, w, prio)
    exact = rc.solve(data, "enumerate")
    res = solve_hgs(data, max_iterations=150, seed=1, min_pop_size=10, generation_size=10)
    if exact.status == "optimal":
        assert res.status == "feasible" and res.evaluation is not None and res.evaluation.feasible
        assert res.objective == rc.evaluate(data, res.solution).objective
        assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
    else:
        assert res.status in ("infeasible", "no_solution") and res.solution is None


def test_hgs_trades_latency_for_idle_time() -> None:
    """Two customers whose windows open late: with idle time weighed heavily, HGS serves them on
    one route (filling the wait) where latency alone sends two robots."""
    data = rc.ProblemData.from_coordinates(
        [[0, 0], [10, 0], [0, 10]], ready=[0, 40, 40], due=[500, 200, 200], capacity=2, vehicles=2
    )
    seed = rc.solve(data, "hgs", max_iterations=50, seed=0)
    idle = data.replace(objective=Objective(latency=1, idle=10))
    res = rc.solve(idle, "hgs", max_iterations=50, seed=0)
    assert res.objective == pytest.approx(rc.solve(idle, "enumerate").objective)
    assert seed.solution is not None and res.solution is not None
    assert seed.solution.num_routes == 2 and res.solution.num_routes == 1


# ---------------------------------------------------------------------- refused


def test_delayed_departure_is_refused(rc_207_4: rc.ProblemData) -> None:
    data = rc_207_4.replace(objective=Objective(latency=1, idle=1, delayed_departure=True))
    assert get_method("hgs").supports(data) is not None
    with pytest.raises(rc.InputError, match="method 'hgs' evaluates routes that leave the depot at time 0"):
        rc.solve(data, "hgs")
    with pytest.raises(rc.InputError, match="delayed departures"):
        search_instance(data)


def test_cli_delayed_departure_exits_2(capsys) -> None:
    args = ["solve", str(PB_DIR / "rc_207.4.txt"), "--vehicles", "6", "--capacity", "10", "--method", "hgs"]
    code = main([*args, "--objective", "latency=1,idle=1", "--delayed-departure", "--iterations", "5"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "delayed departures" in err[0] and "Traceback" not in err[0]
