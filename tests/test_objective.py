"""Objectives beyond latency: the weights, every term against a plain recomputation, the best
departure against a fine grid, enumeration against brute force, and methods that refuse."""

from __future__ import annotations

import copy
import itertools
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rccvrptw as rc
from rccvrptw.evaluate import best_departure, evaluate_route, route_objective
from rccvrptw.objective import TERMS, Objective
from rccvrptw.schedule import departure_breakpoints, tables
from rccvrptw.testing import instances, instances_with_plans
from tests.test_enumeration import _all_plans

weights = st.fixed_dictionaries({t: st.sampled_from([0.0, 0.5, 1.0, 3.0]) for t in TERMS}).filter(
    lambda w: any(v > 0 for v in w.values())
)


# ---------------------------------------------------------------------- the weights


def test_default_is_the_seed_objective() -> None:
    assert Objective().is_latency and Objective().weights == {"latency": 1.0, "idle": 0, "distance": 0, "duration": 0}
    assert not Objective(latency=2).is_latency and not Objective(delayed_departure=True).is_latency
    assert Objective.parse("idle=0.5, latency=1") == Objective(latency=1, idle=0.5)
    assert Objective.parse("distance=2").latency == 0.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("latency=-1", "finite number >= 0"),
        ("latency=nan", "finite number >= 0"),
        ("idle=inf", "finite number >= 0"),
        ("latency=0", "at least one term"),
        ("speed=1", "unknown term 'speed'"),
        ("latency=1,latency=2", "given twice"),
        ("latency", "term=value"),
        ("latency=fast", "not a number"),
    ],
)
def test_bad_weights_are_errors(text: str, match: str) -> None:
    with pytest.raises(rc.InputError, match=match):
        Objective.parse(text)


def test_bad_priorities_are_errors(rc_207_4: rc.ProblemData) -> None:
    with pytest.raises(rc.InputError, match="priority"):
        rc_207_4.replace(priority=-1.0)
    with pytest.raises(rc.InputError, match="priority"):
        rc_207_4.replace(priority=[1.0, 2.0])
    with pytest.raises(rc.InputError, match="objective"):
        rc_207_4.replace(objective="latency")


# ---------------------------------------------------------------------- the terms


def _nominal_walk(data: rc.ProblemData, route: list[int], departure: float) -> tuple[list[float], list[float]]:
    """Arrival and start at each stop on nominal travel times, written out plainly."""
    d, ready, service = data.travel_time, data.ready, data.service_time
    t, prev = departure + service[0], 0
    arrivals, starts = [], []
    for c in route:
        a = t + d[prev, c]
        s = max(a, ready[c])
        arrivals.append(a)
        starts.append(s)
        t, prev = s + service[c], c
    return arrivals, starts


@settings(max_examples=150, deadline=None)
@given(
    instances_with_plans(uncertainty=("nominal", "box", "budget"), return_to_depot=None),
    st.lists(st.sampled_from([0.0, 1.0, 2.5]), min_size=10, max_size=10),
)
def test_terms_match_a_plain_recomputation(case, priorities) -> None:
    """idle, distance and duration from the nominal walk; latency = Σ priority × promised start."""
    data, plan = case
    data = data.replace(priority=[0.0, *priorities[: data.num_customers]], objective=Objective(latency=0, idle=1))
    ev = rc.evaluate(data, plan)
    idle = distance = duration = latency = 0.0
    for sched in ev.routes:
        route = list(sched.customers)
        arrivals, starts = _nominal_walk(data, route, 0.0)
        idle += sum(s - a for a, s in zip(arrivals, starts, strict=True))
        path = [0, *route, 0] if data.return_to_depot else [0, *route]
        distance += sum(data.travel_time[i, j] for i, j in itertools.pairwise(path))
        end = starts[-1] + data.service_time[route[-1]]
        duration += end + (data.travel_time[route[-1], 0] if data.return_to_depot else 0.0)
        latency += sum(data.priority[c] * s for c, s in zip(route, sched.service_start, strict=True))
    assert ev.terms == pytest.approx({"latency": latency, "idle": idle, "distance": distance, "duration": duration})
    assert ev.objective == pytest.approx(idle)


@settings(max_examples=80, deadline=None)
@given(instances_with_plans())
def test_default_objective_is_total_latency_exactly(case) -> None:
    data, plan = case
    ev = rc.evaluate(data, plan)
    assert ev.objective == ev.total_latency == ev.terms["latency"]
    assert all(r.departure == 0.0 for r in ev.routes)


# ---------------------------------------------------------------------- the best departure


@settings(max_examples=50, deadline=None)
@given(
    instances_with_plans(uncertainty=("nominal", "box", "budget"), return_to_depot=None),
    weights,
)
def test_best_departure_beats_every_departure_on_a_fine_grid(case, w) -> None:
    """Breakpoints are multiples of 0.1 here (rounded travel times, integer windows), so a 0.1 grid
    up to the latest feasible departure holds the exact optimum: nothing on it is cheaper."""
    data, plan = case
    data = data.replace(objective=Objective(**w, delayed_departure=True))
    for route in map(list, plan.routes):
        at_zero = evaluate_route(data, route, departure=0.0)
        feasible = not (at_zero.violation > 1e-6).any() and at_zero.return_violation <= 1e-6
        best = best_departure(data, route)
        if not feasible:
            assert best == 0.0
            continue
        chosen = evaluate_route(data, route)
        assert chosen.departure == best and not (chosen.violation > 1e-6).any()
        assert chosen.return_violation <= 1e-6
        cost = route_objective(data, route, best)
        _, latest = departure_breakpoints(tables(data, "evaluate"), route)
        for t in np.round(np.arange(0.0, min(latest, 260.0) + 0.1, 0.1), 1):
            sched = evaluate_route(data, route, departure=float(t))
            if (sched.violation > 1e-6).any() or sched.return_violation > 1e-6:
                assert t > latest - 1e-6  # the latest feasible departure is exact
                continue
            assert cost <= route_objective(data, route, float(t)) + 1e-6


def test_delayed_departure_removes_pointless_waiting() -> None:
    """One customer 10 away whose window opens at 50: leaving at 40 saves 40 of idle time, keeps the latency."""
    data = rc.ProblemData.from_coordinates(
        [[0, 0], [10, 0]], ready=[0, 50], due=[500, 100], capacity=1, vehicles=1
    ).replace(objective=Objective(latency=1, idle=1, delayed_departure=True))
    ev = rc.evaluate(data, [[1]])
    assert ev.routes[0].departure == 40.0
    assert ev.terms["idle"] == 0.0 and ev.terms["latency"] == 50.0
    assert rc.evaluate(data.replace(objective=Objective(latency=1, idle=1)), [[1]]).terms["idle"] == 40.0


# ---------------------------------------------------------------------- solvers


def _brute_force(data: rc.ProblemData) -> float:
    best = math.inf
    for plan in _all_plans(data.num_customers, data.num_vehicles):
        ev = rc.evaluate(data, plan)
        if ev.feasible:
            best = min(best, ev.objective)
    return best


@settings(max_examples=60, deadline=None)
@given(
    instances(max_customers=4, uncertainty=("nominal", "box", "budget"), return_to_depot=None),
    weights,
    st.booleans(),
    st.lists(st.sampled_from([0.0, 1.0, 4.0]), min_size=4, max_size=4),
)
def test_enumeration_equals_brute_force_for_every_objective(data, w, delayed, priorities) -> None:
    data = data.replace(
        objective=Objective(**w, delayed_departure=delayed), priority=[0.0, *priorities[: data.num_customers]]
    )
    res = rc.solve(data, "enumerate")
    best = _brute_force(data)
    if best == math.inf:
        assert res.status == "infeasible"
    else:
        assert res.status == "optimal" and res.objective == pytest.approx(best, rel=1e-9, abs=1e-9)
        assert res.evaluation is not None and res.evaluation.objective == pytest.approx(res.objective)


def binding_limit(data: rc.ProblemData, term: str, quantile: float) -> rc.ProblemData | None:
    """``data`` with a limit on ``term`` between its least value and its value at the optimum
    (enumeration, the oracle pinned to brute force below), or ``None`` when no plan exists."""
    best = rc.solve(data, "enumerate")
    if best.evaluation is None:
        return None
    alone = Objective(**{t: float(t == term) for t in TERMS})
    low = rc.solve(data.replace(objective=alone), "enumerate").objective
    assert low is not None
    high = best.evaluation.terms[term]
    return data.replace(objective=data.objective.limited(**{term: low + quantile * (high - low)}))


def _feasible_terms(data: rc.ProblemData) -> list[tuple[float, dict[str, float]]]:
    """(objective, terms) of every feasible plan, by brute force."""
    out = []
    for plan in _all_plans(data.num_customers, data.num_vehicles):
        ev = rc.evaluate(data, plan)
        if ev.feasible:
            out.append((ev.objective, ev.terms))
    return out


@settings(max_examples=50, deadline=None)
@given(
    instances(max_customers=4, uncertainty=("nominal", "box", "budget"), return_to_depot=None),
    weights,
    st.sampled_from(TERMS),
    st.floats(0.0, 1.0),
)
def test_enumeration_meets_term_limits_as_brute_force(data, w, limited, quantile) -> None:
    """The cheapest plan whose ``limited`` term is at most a limit drawn among the plans' own values."""
    plans = _feasible_terms(data.replace(objective=Objective(**w)))
    if not plans:
        return
    values = sorted(t[limited] for _, t in plans)
    bound = values[int(quantile * (len(values) - 1))]
    data = data.replace(objective=Objective(**w, limits={limited: bound}))
    best = min(obj for obj, t in plans if t[limited] <= bound + 1e-7 * max(1.0, bound))
    res = rc.solve(data, "enumerate")
    assert res.status == "optimal" and res.objective == pytest.approx(best, rel=1e-9, abs=1e-9)
    assert res.evaluation is not None and res.evaluation.terms[limited] <= bound + 1e-7 * max(1.0, bound)


def test_a_limit_no_plan_meets_is_infeasible_with_the_reason(rc_207_4: rc.ProblemData) -> None:
    small = rc_207_4.replace(objective=Objective(limits={"distance": 1.0}))
    plan = rc.solve(rc_207_4, "bp").solution
    ev = rc.evaluate(small, plan)
    assert not ev.feasible and any("distance" in r and "exceeds its limit 1" in r for r in ev.reasons)


@pytest.mark.parametrize(
    ("limits", "match"),
    [
        ({"speed": 1.0}, "unknown term 'speed'"),
        ({"idle": -1.0}, "finite number >= 0"),
        ({"idle": math.nan}, "finite number >= 0"),
        ([("idle", 1.0)], "must map terms"),
    ],
)
def test_bad_limits_are_errors(limits, match: str) -> None:
    with pytest.raises(rc.InputError, match=match):
        Objective(limits=limits)
    with pytest.raises(rc.InputError, match="delayed departures"):
        Objective(limits={"idle": 1.0}, delayed_departure=True)


def test_limits_parse_and_round_trip() -> None:
    obj = Objective.parse("latency=1", limits="idle=120,distance=300")
    assert dict(obj.limits) == {"idle": 120.0, "distance": 300.0} and obj.limit("duration") == math.inf
    assert Objective(**obj.to_dict()) == obj and hash(Objective(**obj.to_dict())) == hash(obj)
    assert obj.describe() == "latency=1, idle <= 120, distance <= 300"
    assert obj.limited(idle=50).limits == {"idle": 50.0, "distance": 300.0}
    assert not obj.is_latency
    assert pickle.loads(pickle.dumps(obj)) == obj and copy.deepcopy(obj) == obj  # worker processes


@pytest.mark.parametrize("method", ["hgs"])
def test_methods_that_do_not_honour_delayed_departures_refuse_them(method: str, rc_207_4: rc.ProblemData) -> None:
    for variant in (
        rc_207_4.replace(objective=Objective(delayed_departure=True)),
        rc_207_4.replace(objective=Objective(latency=1, idle=1, delayed_departure=True), priority=2.0),
    ):
        with pytest.raises(rc.InputError, match=f"method '{method}'.* not delayed departures"):
            rc.solve(variant, method)


def test_auto_picks_a_method_that_honours_the_objective(rc_207_4: rc.ProblemData) -> None:
    """auto goes to an exact method whose ``supports`` takes the objective; beyond their size, HGS
    must take it too, or the error says why."""
    res = rc.solve(rc_207_4.replace(objective=Objective(latency=1, distance=1)))
    assert res.method in ("bp", "milp") and res.status == "optimal"
    assert res.objective == pytest.approx(rc.solve(res.data, "enumerate").objective)
    assert res.to_dict()["terms"] == pytest.approx(res.evaluation.terms)
    rng = np.random.default_rng(0)
    big = rc.ProblemData.from_coordinates(
        rng.uniform(0, 100, size=(160, 2)), ready=[0] * 160, due=[1e5] * 160, capacity=200, vehicles=3
    ).replace(objective=Objective(idle=1, delayed_departure=True))
    with pytest.raises(rc.InputError, match="beyond the exact methods' 150, and method 'hgs'"):
        rc.solve(big)
