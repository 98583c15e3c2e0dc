"""HGS with tours: several trips per vehicle, reload times, shift ends and mid-shift starts.

The kernels' tour walk is pinned to the evaluator (route costs, move evaluation, totals, on
plans drawn by :func:`rccvrptw.testing.tour_plans`), and the search to enumeration (the
oracle) on drawn tiny instances with trips and starts, nominal, box and budget.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw import testing
from rccvrptw.cli import main
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.hgs import CostEvaluator, compile_kernels, kernels, search_instance, solve_hgs
from rccvrptw.hgs.instance import route_state
from rccvrptw.hgs.solver import supports
from rccvrptw.objective import Objective
from rccvrptw.problem import VehicleStart
from tests.conftest import PB_DIR

compile_kernels(tours=True)

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def tour_instance(seed: int, n: int, k: int, *, uncertainty: str = "nominal", weighted: bool = False) -> rc.ProblemData:
    """A random tiny instance with trips, reloads, shifts and starts (free starts with parcels on board)."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n + 1, 2))
    d = np.round(np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)), 1)
    loose = rng.random() < 0.5
    width = 200.0 if loose else 30.0
    ready = np.round(rng.uniform(0, 40, size=n + 1)) * (0 if loose else 1)
    due = ready + width
    ready[0], due[0] = 0.0, 150.0
    caps = rng.integers(1, 4, size=k).astype(float)
    max_trips = int(rng.integers(1, 4))
    reload = float(rng.choice([0.0, 2.0, 5.0]))
    return_to_depot = bool(rng.random() < 0.5)
    shift_end = float(rng.choice([150.0, 100.0, 60.0]))
    customers = list(rng.permutation(np.arange(1, n + 1)).tolist())
    starts = []
    for v in range(k):
        kind = rng.integers(0, 4)
        if kind == 0:
            starts.append(VehicleStart())
        elif kind == 1:
            starts.append(VehicleStart(time=float(rng.integers(0, 10))))
        else:
            take = min(len(customers), int(rng.integers(0, int(caps[v]) + 1)))
            onboard = tuple(int(c) for c in customers[:take])
            customers = customers[take:]
            if kind == 2:
                starts.append(VehicleStart(time=float(rng.integers(0, 10)), onboard=onboard))
            else:
                spot = rng.uniform(0, 10, size=2)
                row = np.round(np.sqrt(((pts - spot) ** 2).sum(-1)), 1)
                dev = np.round(rng.uniform(0, 2, size=n + 1), 1) if uncertainty != "nominal" else None
                starts.append(
                    VehicleStart(time=float(rng.integers(0, 10)), travel_time=row, deviation=dev, onboard=onboard)
                )
    eps = 1.5 if uncertainty != "nominal" else 0.0
    budget = 1 if uncertainty == "budget" else None
    objective = Objective(latency=1.0, idle=0.5, distance=0.3, duration=0.2) if weighted else Objective()
    priority = [0.0, *rng.choice([1.0, 2.0], size=n).tolist()] if weighted else None
    data = rc.ProblemData(
        travel_time=d,
        ready=ready,
        due=due,
        capacity=caps,
        service_time=1.0,
        demand=1.0,
        epsilon=eps,
        budget=budget,
        return_to_depot=return_to_depot,
        max_trips=max_trips,
        reload_time=reload,
        shift_end=shift_end,
        starts=starts,
        objective=objective,
    )
    return data if priority is None else data.replace(priority=priority)


#: Drawn tiny instances with trips and starts (3–5 customers, 1–2 vehicles, capacity 2–4).
drawn = testing.instances(
    min_customers=3,
    max_customers=5,
    max_vehicles=2,
    uncertainty=("nominal", "box", "budget"),
    return_to_depot=None,
    trips=True,
    starts=True,
)

#: Own tiny instances (capacity 1–3, free starts with deviations, weighted objectives).
built = st.builds(
    tour_instance,
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 5),
    k=st.integers(1, 2),
    uncertainty=st.sampled_from(["nominal", "box", "budget"]),
    weighted=st.booleans(),
)

instances = st.one_of(drawn, built)


def oracle(data: rc.ProblemData) -> float:
    """The least objective over every feasible plan (enumeration; ``inf`` when none is)."""
    res = rc.solve(data, "enumerate")
    return math.inf if res.objective is None else float(res.objective)


# ---------------------------------------------------------------------- kernels against the evaluator


@st.composite
def instances_with_tours(draw: st.DrawFn) -> tuple[rc.ProblemData, list[list[list[int]]]]:
    """An instance and a plan of at most ``max_trips`` trips per vehicle (other rules not kept)."""
    data = draw(instances)
    plan = draw(testing.tour_plans(data))
    tours = [[list(t) for t in trips] for trips in plan.tours(data.num_vehicles)]
    for trips in tours:  # the search holds at most max_trips trips per vehicle: merge the last ones
        while len(trips) > data.max_trips:
            last = trips.pop()
            trips[-1] += last
    return data, tours


def _routes_of(inst, tours: list[list[list[int]]]) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """The kernels' tour (markers between trips, ``T − 1`` per route) and route lengths on the slots."""
    tour: list[int] = []
    rlen = []
    for v in inst.vehicle.tolist():
        route: list[int] = []
        for t, trip in enumerate(tours[v]):
            route += ([0] if t else []) + trip
        tour += route
        rlen.append(len(route))
    return np.array(tour, dtype=np.int64), np.array(rlen, dtype=np.int64)


@SETTINGS
@given(instances_with_tours())
def test_tour_costs_are_the_evaluators(case: tuple[rc.ProblemData, list[list[list[int]]]]) -> None:
    """A plan of tours costs in the kernels exactly what the evaluator says; feasible exactly when it is."""
    data, tours = case
    inst = search_instance(data)
    tour, rlen = _routes_of(inst, tours)
    pen = CostEvaluator(10.0, 10.0)
    obj, warp, exc, cost = kernels.plan_totals(inst, tour, rlen, pen)
    ev = evaluate(data, Solution.from_tours(tours))
    assert (warp <= 1e-6 and exc <= 1e-6) == ev.feasible, ev.reasons
    if ev.feasible:
        assert obj == pytest.approx(ev.objective, rel=1e-9, abs=1e-9)
        assert cost == pytest.approx(ev.objective, rel=1e-9, abs=1e-9)
    st_ = route_state(inst)
    kernels.load_state(inst, st_, tour, rlen)
    assert kernels.state_totals(inst, st_, pen) == pytest.approx((obj, warp, exc, cost), rel=1e-9, abs=1e-9)


@SETTINGS
@given(instances_with_tours(), st.integers(0, 2**32 - 1))
def test_tour_move_evaluation_is_exact(case: tuple[rc.ProblemData, list[list[list[int]]]], seed: int) -> None:
    """``eval_move`` of a rewrite (markers included) is the rewritten route's cost from scratch."""
    data, tours = case
    inst = search_instance(data)
    rng = np.random.default_rng(seed)
    tour, rlen = _routes_of(inst, tours)
    st_ = route_state(inst)
    kernels.load_state(inst, st_, tour, rlen)
    pen = CostEvaluator(float(rng.uniform(0.5, 50)), float(rng.uniform(0.5, 50)))
    r = int(rng.integers(inst.num_slots))
    length = int(rlen[r])
    route = st_.routes[r, 1 : length + 1].tolist()
    i = int(rng.integers(0, length + 1))
    j = int(rng.integers(i + 1, length + 2))
    # Markers only where the instance has tours: with one trip and no mid-shift start it is
    # single-wave (``inst.tours is None``), and node 0 is no marker there.
    nodes = [*([0] if inst.tours is not None else []), *range(1, data.num_customers + 1)]
    ins = [int(c) for c in rng.choice(nodes, size=int(rng.integers(0, 3)))]
    got = kernels.eval_move(inst, st_, r, i, np.array(ins, dtype=np.int64), j, pen)
    new = route[:i] + ins + route[j - 1 :]
    want = kernels.route_penalised_cost(inst, np.array(new, dtype=np.int64), r, pen)[3]
    assert got == pytest.approx(want, rel=1e-10, abs=1e-9)


# ---------------------------------------------------------------------- the search against the oracle


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances)
def test_hgs_is_feasible_and_never_beats_the_oracle(data: rc.ProblemData) -> None:
    best = oracle(data)
    res = rc.solve(data, "hgs", max_iterations=60, seed=1)
    if math.isinf(best):
        assert res.objective is None
        return
    assert res.status == "feasible", res.message
    assert res.objective is not None
    assert res.objective >= best - 1e-6 * max(1.0, abs(best))
    assert res.solution is not None
    assert data.is_single_wave or res.solution.vehicles is not None


def test_hgs_finds_the_optimum_of_most_tiny_tours() -> None:
    """On a fixed set of tiny instances (seed fixed) HGS reaches the oracle's optimum on nearly all."""
    cases = [
        tour_instance(
            seed, 3 + seed % 3, 1 + seed % 2, uncertainty=("nominal", "box", "budget")[seed % 3], weighted=seed % 4 == 0
        )
        for seed in range(12)
    ]
    hits = 0
    feasible = 0
    for data in cases:
        best = oracle(data)
        if math.isinf(best):
            continue
        feasible += 1
        res = rc.solve(data, "hgs", max_iterations=100, seed=1)
        assert res.objective is not None
        hits += res.objective <= best + 1e-6 * max(1.0, abs(best))
    assert feasible >= 6
    assert hits >= feasible - 1


# ---------------------------------------------------------------------- interface


def test_supports_tours_and_refuses_limits() -> None:
    data = tour_instance(3, 4, 2)
    assert supports(data) is None
    limited = data.replace(objective=Objective(latency=1.0, limits={"distance": 50.0}))
    assert supports(limited) is not None


def test_warm_start_with_vehicles_and_time_limit() -> None:
    """A plan with vehicles starts the search; it is never worse than that plan; the time limit holds."""
    data = tour_instance(5, 5, 2).replace(starts=None, max_trips=2, reload_time=1.0, return_to_depot=True)
    plan = Solution.from_tours([[(1, 2), (3,)], [(4, 5)]])
    start = evaluate(data, plan)
    res = solve_hgs(data, initial_solution=plan, max_iterations=30, seed=0)
    assert res.objective is not None
    if start.feasible:
        assert res.objective <= start.objective + 1e-9
    timed = rc.solve(data, "hgs", time_limit=1.0, seed=0)
    assert timed.runtime_s < 1.0 + 1.0


def test_warm_start_without_vehicles_needs_an_interchangeable_fleet() -> None:
    data = tour_instance(7, 4, 2)
    data = data.replace(starts=[VehicleStart(time=3.0), VehicleStart()])
    with pytest.raises(InputError, match="which vehicle"):
        solve_hgs(data, initial_solution=[[1, 2], [3, 4]], max_iterations=5, seed=0)


def test_warm_start_with_too_many_trips_is_an_input_error() -> None:
    data = tour_instance(5, 5, 2).replace(starts=None, max_trips=2, reload_time=1.0)
    plan = Solution.from_tours([[(1,), (2,), (3,)], [(4, 5)]])
    with pytest.raises(InputError, match="more than max_trips=2"):
        solve_hgs(data, initial_solution=plan, max_iterations=5, seed=0)


def test_cli_solves_tours_with_hgs(capsys: pytest.CaptureFixture[str]) -> None:
    """``--method hgs`` with trips: the plan (optimal here: enumeration's objective) names vehicles and trips."""
    args = ["solve", str(PB_DIR / "rc_207.4.txt"), "--vehicles", "2", "--capacity", "2", "--max-trips", "2"]
    args += ["--reload-time", "10", "--epsilon", "5", "--no-progress"]
    assert main([*args, "--method", "enumerate"]) == 0
    exact = capsys.readouterr().out
    assert main([*args, "--method", "hgs", "--max-iterations", "200", "--seed", "1"]) == 0
    out = capsys.readouterr().out
    assert "feasible" in out and "trip 1" in out
    objective = next(line for line in exact.splitlines() if line.startswith("objective"))
    assert objective in out
