"""The trips formulation against brute force over every tour: trips, reloads, mid-shift starts, every term."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pyomo.environ as pyo
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw import InputError, Objective, ProblemData, Solution, evaluate
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.methods import get_method
from rccvrptw.milp import FORMULATIONS, MilpParams, build_model, solve_milp
from rccvrptw.problem import VehicleStart
from rccvrptw.result import Result
from rccvrptw.schedule import TOLERANCE
from rccvrptw.solve import choose_method
from rccvrptw.testing import instances
from tests.strategies import tiny_instances

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])

TRIPS = MilpParams(formulation="trips")

#: Objectives drawn: the seed's, weighted terms (idle time and duration pin the schedule), priorities.
OBJECTIVES = (
    Objective(),
    Objective(latency=1.0, idle=1.0),
    Objective(latency=0.5, distance=1.0, duration=1.0),
    Objective(latency=0.0, idle=1.0, distance=0.2),
)


# ---------------------------------------------------------------------- the brute-force oracle


def _vehicle_tours(customers: list[int], max_trips: int) -> Iterator[list[list[int]]]:
    """Every tour of ``customers``: an order cut into at most ``max_trips`` non-empty trips."""
    if not customers:
        yield []
        return
    for order in itertools.permutations(customers):
        size = len(order)
        for count in range(1, min(max_trips, size) + 1):
            for cuts in itertools.combinations(range(1, size), count - 1):
                bounds = [0, *cuts, size]
                yield [list(order[a:b]) for a, b in itertools.pairwise(bounds)]


def _plans(data: ProblemData) -> Iterator[Solution]:
    """Every plan: each customer given to a vehicle, each vehicle's customers as any tour."""
    k = data.num_vehicles
    for owners in itertools.product(range(k), repeat=data.num_customers):
        shares = [[c for c, o in zip(data.customers, owners) if o == v] for v in range(k)]
        for tours in itertools.product(*(list(_vehicle_tours(share, data.max_trips)) for share in shares)):
            yield Solution.from_tours(tours)


def _brute_force(data: ProblemData) -> tuple[float, Solution] | None:
    """The least objective over every plan the evaluator (the judge) accepts, and a plan reaching it."""
    best: tuple[float, Solution] | None = None
    for plan in _plans(data):
        ev = evaluate(data, plan)
        if ev.feasible and (best is None or ev.objective < best[0] - 1e-9):
            best = (ev.objective, plan)
    return best


def _agrees(best: tuple[float, Solution] | None, res: Result) -> None:
    if best is None:
        assert res.status == "infeasible", res.message
        return
    assert res.status == "optimal", res.message
    assert res.is_feasible()
    assert res.objective == pytest.approx(best[0], rel=1e-6, abs=1e-6)


# ---------------------------------------------------------------------- instances with trips and starts


@st.composite
def _start(draw: st.DrawFn, data: ProblemData, v: int, free: list[int], rng: np.random.Generator) -> VehicleStart:
    """At the depot (maybe later, maybe with parcels), away empty, or away with parcels on board."""
    size = data.num_customers + 1
    kind = draw(st.sampled_from(["depot", "late", "loaded", "away", "away-loaded"]))
    time = 0.0 if kind == "depot" else float(draw(st.integers(0, 40)))
    onboard: list[int] = []
    if kind in ("loaded", "away-loaded") and free:
        room = float(data.capacity[v])
        for c in draw(st.permutations(free))[: draw(st.integers(1, 2))]:
            if data.demand[c] <= room:
                onboard.append(c)
                room -= float(data.demand[c])
        for c in onboard:
            free.remove(c)
    if kind in ("depot", "late", "loaded"):
        return VehicleStart(time=time, onboard=tuple(onboard))
    row = np.round(rng.uniform(1, 25, size=size), 1)
    deviation = None if data.is_nominal else np.round(rng.uniform(0, 3, size=size), 1)
    return VehicleStart(time=time, travel_time=row, deviation=deviation, onboard=tuple(onboard))


@st.composite
def trip_instances(
    draw: st.DrawFn,
    *,
    min_customers: int = 3,
    max_customers: int = 4,
    uncertainty: tuple[Any, ...] = ("nominal", "box", "budget"),
    limits: bool = True,
) -> ProblemData:
    """A tiny instance with trips (1–3), reload times, capacities 1–3, random starts and parcels on board."""
    base = draw(
        instances(
            min_customers=min_customers,
            max_customers=max_customers,
            max_vehicles=2,
            uncertainty=uncertainty,
            return_to_depot=None,
        )
    )
    k = base.num_vehicles
    capacity = [float(c) for c in draw(st.lists(st.integers(1, 3), min_size=k, max_size=k))]
    demand = np.minimum(base.demand, max(capacity))
    data = base.replace(
        capacity=capacity,
        demand=demand,
        max_trips=draw(st.integers(1, 3)),
        reload_time=float(draw(st.sampled_from([0, 3, 10]))),
        shift_end=float(draw(st.sampled_from([math.inf, 150.0]))),
        objective=draw(st.sampled_from(OBJECTIVES)),
    )
    if draw(st.booleans()):
        data = data.replace(
            priority=[
                0.0,
                *draw(
                    st.lists(st.sampled_from([0.0, 1.0, 3.0]), min_size=base.num_customers, max_size=base.num_customers)
                ),
            ]
        )
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    if draw(st.booleans()):
        free = list(data.customers)
        data = data.replace(starts=[draw(_start(data, v, free, rng)) for v in range(k)])
    if limits and draw(st.integers(0, 4)) == 0:
        term = draw(st.sampled_from(["latency", "idle", "distance", "duration"]))
        bound = float(draw(st.integers(0, 200)))
        data = data.replace(objective=data.objective.limited(**{term: bound}))
    return data


def _violation(model: pyo.ConcreteModel) -> float:
    """The largest violation of a bound or a row at the variables' current values."""
    worst = 0.0
    for var in model.component_data_objects(pyo.Var, descend_into=True):
        value = var.value
        if var.lb is not None:
            worst = max(worst, var.lb - value)
        if var.ub is not None:
            worst = max(worst, value - var.ub)
    for row in model.component_data_objects(pyo.Constraint, active=True, descend_into=True):
        body = pyo.value(row.body)
        if row.lower is not None:
            worst = max(worst, pyo.value(row.lower) - body)
        if row.upper is not None:
            worst = max(worst, body - pyo.value(row.upper))
    return worst


# ---------------------------------------------------------------------- the tests


@SETTINGS
@given(data=trip_instances())
def test_trips_equal_brute_force(data: ProblemData) -> None:
    """Random trips, reloads, starts, parcels, sets, objectives and limits: the optimum is brute force's."""
    _agrees(_brute_force(data), solve_milp(data, TRIPS, time_limit=120))


@SETTINGS
@given(data=trip_instances(limits=False))
def test_optimum_is_a_model_point_at_its_objective(data: ProblemData) -> None:
    """Brute force's optimum, encoded as a MIP start, meets every row at the evaluator's objective.

    This pins the model's constants (leads from free starts, departures after reloads, layers, the
    returns and every term) to the schedule algebra: nothing cuts off an optimum or prices it lower.
    """
    best = _brute_force(data)
    if best is None:
        return
    built = build_model(data, "trips")
    values: Any = built.start(best[1])
    assert len(values) == built.size.variables
    for var, value in values.items():
        var.set_value(value, skip_validation=True)
    assert _violation(built.model) <= TOLERANCE
    objective = pyo.value(next(built.model.component_data_objects(pyo.Objective)))
    assert objective == pytest.approx(best[0], rel=1e-9, abs=1e-9)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=5, budget=True, return_to_depot=None))
def test_one_trip_from_the_depot_is_the_strong_models_optimum(data: ProblemData) -> None:
    """With max_trips=1 and default starts the trips model's optimum is the strong model's."""
    strong = solve_milp(data, MilpParams(formulation="strong"), time_limit=60)
    trips = solve_milp(data, TRIPS, time_limit=60)
    assert trips.status == strong.status
    if strong.status == "optimal":
        assert trips.objective == pytest.approx(strong.objective, rel=1e-6, abs=1e-6)


def test_field_instance_unaffected(rc_207_4: ProblemData) -> None:
    """rc_207.4 (a single wave) still goes to the strong model by default; the trips model agrees."""
    default = solve_milp(rc_207_4)
    assert default.formulation == "strong" and default.objective == pytest.approx(245.0312, abs=1e-3)
    trips = solve_milp(rc_207_4, TRIPS)
    assert trips.formulation == "trips" and trips.status == "optimal"
    assert trips.objective == pytest.approx(default.objective, rel=1e-6)


def _second_wave() -> ProblemData:
    """Five customers, one robot of capacity 3 away with a parcel on board, one at the depot later."""
    pts = np.array([[0, 0], [4, 3], [-3, 4], [6, -2], [-5, -5], [2, 7]], dtype=float)
    data = ProblemData.from_coordinates(
        pts,
        ready=[0, 0, 10, 0, 20, 0],
        due=[300, 120, 150, 160, 200, 220],
        capacity=3,
        vehicles=2,
        service_time=1.0,
        epsilon=1.0,
        max_trips=3,
        reload_time=4.0,
        name="second-wave",
    )
    here = np.array([0.0, 1.0, 8.0, 3.0, 12.0, 6.0]) + 5.0
    return data.replace(
        starts=[VehicleStart(time=2.0, travel_time=here, onboard=(3,)), VehicleStart(time=5.0)],
        objective=Objective(latency=1.0, idle=0.5),
    )


def test_warm_start_is_accepted() -> None:
    """The robot re-planner's case: the current plan (vehicles given) is a MIP start HiGHS accepts."""
    data = _second_wave()
    best = _brute_force(data)
    assert best is not None
    start = Solution.from_tours([[[3], [1, 5]], [[2, 4]]])
    assert evaluate(data, start).feasible
    res = solve_milp(data, TRIPS, initial_solution=start)
    assert res.info.warm_start == "given" and res.info.start_accepted is True
    assert res.info.warm_start_objective == pytest.approx(evaluate(data, start).objective)
    assert res.status == "optimal" and res.objective == pytest.approx(best[0])
    via_solve = rc.solve(data, "milp", warm_start=best[1])
    assert via_solve.formulation == "trips" and via_solve.info.start_accepted is True
    assert via_solve.objective == pytest.approx(best[0])


def test_a_start_beyond_the_trip_limit_is_not_used() -> None:
    """A plan with more trips than max_trips is infeasible: it is not handed to the solver."""
    data = _second_wave().replace(max_trips=1)
    start = Solution.from_tours([[[3], [1, 5]], [[2, 4]]])
    res = solve_milp(data, TRIPS, initial_solution=start)
    assert res.info.start_accepted is None and res.info.warm_start_objective is None


def test_too_few_trips_is_infeasible() -> None:
    """One robot carrying one parcel at a time: three customers need three trips."""
    pts = np.array([[0, 0], [1, 0], [0, 2], [-3, 0]], dtype=float)
    data = ProblemData.from_coordinates(pts, ready=[0] * 4, due=[100] * 4, capacity=1, vehicles=1, max_trips=2)
    res = solve_milp(data, TRIPS)
    assert res.status == "infeasible" and res.solution is None
    assert "no plan meets every window, capacity, trip limit and shift" in res.message
    three = solve_milp(data.replace(max_trips=3), TRIPS)
    assert three.status == "optimal" and len(three.solution.routes) == 3
    assert three.objective == pytest.approx(_brute_force(data.replace(max_trips=3))[0])


def test_shift_end_bounds_the_returns_before_a_reload() -> None:
    """A return followed by another trip must be back by the shift's end; the last one need not be."""
    pts = np.array([[0, 0], [10, 0], [-10, 0]], dtype=float)
    data = ProblemData.from_coordinates(pts, ready=[0] * 3, due=[100] * 3, capacity=1, vehicles=1, max_trips=2)
    assert solve_milp(data.replace(shift_end=25.0), TRIPS).status == "optimal"  # back at 20, then 10 more out
    assert solve_milp(data.replace(shift_end=19.0), TRIPS).status == "infeasible"
    assert solve_milp(data.replace(shift_end=25.0, return_to_depot=True), TRIPS).status == "infeasible"


def test_idle_time_is_not_bought_with_a_later_departure() -> None:
    """Idle time alone: the second trip leaves at the first one's return plus the reload, never later.

    The second customer's window opens at 100; a model free to delay the second departure would
    wait at the depot instead of at the customer and report no idle time at all.
    """
    pts = np.array([[0, 0], [5, 0], [0, 5]], dtype=float)
    data = ProblemData.from_coordinates(
        pts,
        ready=[0, 0, 100],
        due=[400, 400, 400],
        capacity=1,
        vehicles=1,
        max_trips=2,
        reload_time=2.0,
        objective=Objective(latency=0.0, idle=1.0),
    )
    res = solve_milp(data, TRIPS)
    best = _brute_force(data)
    assert best is not None and best[0] > 50
    assert res.status == "optimal" and res.objective == pytest.approx(best[0])


# ---------------------------------------------------------------------- wiring


def test_default_formulation_follows_the_data() -> None:
    """formulation='auto' (the default) is strong for a single wave, trips otherwise; others refuse trips."""
    data = _second_wave()
    assert MilpParams().formulation == "auto"
    assert "trips" in FORMULATIONS
    # no warm start: the default one comes from HGS, another layer's business
    assert rc.solve(data, "milp", time_limit=60, warm_start="none").formulation == "trips"
    for name in ("strong", "seed", "strong-bigm", "strong-pos", "strong-plain"):
        with pytest.raises(InputError, match=r"one trip per vehicle.*formulation='trips'"):
            rc.solve(data, "milp", formulation=name, warm_start="none")
        with pytest.raises(InputError, match="formulation='trips'"):
            build_model(data, name)


def test_auto_chooses_the_trips_milp_and_says_why() -> None:
    """Branch-and-price refuses trips and starts, so auto runs the trips MILP and its message says so."""
    data = _second_wave()
    reason = get_method("bp").supports(data)
    assert reason is not None and "max_trips=3, vehicles starting mid-shift" in reason
    with pytest.raises(InputError, match=r"method 'bp'.*formulation='trips'"):
        rc.solve(data, "bp")
    method, why = choose_method(data)
    assert method == "milp" and why.startswith("trips MILP") and "branch-and-price" in why
    res = rc.solve(data, warm_start="none")
    assert res.method == "milp" and res.formulation == "trips" and res.status == "optimal"
    assert "auto chose trips MILP" in res.message


def test_delayed_departures_stay_with_the_strong_model(line3: ProblemData) -> None:
    """Delayed departures (single waves only) are refused by the trips formulation, named clearly."""
    data = line3.replace(objective=Objective(latency=1.0, idle=1.0, delayed_departure=True))
    with pytest.raises(InputError, match=r"formulation 'trips'.*delayed.*formulation='strong'"):
        solve_milp(data, TRIPS)
    assert solve_milp(data).formulation == "strong"


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=instances(
        min_customers=3,
        max_customers=6,
        max_vehicles=2,
        uncertainty=("nominal", "box", "budget"),
        return_to_depot=None,
        trips=True,
        starts=True,
    ),
    objective=st.sampled_from(OBJECTIVES),
)
def test_trips_equal_enumeration(data: ProblemData, objective: Objective) -> None:
    """The library's own strategies (trips, shifts, starts) up to 6 customers: enumeration's optimum."""
    data = data.replace(objective=objective)
    _agrees_with(solve_enumerate(data), solve_milp(data, TRIPS, time_limit=120))


def _agrees_with(exact: Result, res: Result) -> None:
    if exact.status == "infeasible":
        assert res.status == "infeasible", res.message
        return
    assert exact.status == "optimal"
    assert res.status == "optimal", res.message
    assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
