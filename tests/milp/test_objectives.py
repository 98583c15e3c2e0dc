"""The strong MILP honours every objective term (priorities, idle time, distance, duration, delayed
departure) for nominal, box and budget sets: its optimum is enumeration's, and a plan's MIP start
is a feasible point of the model whose objective is the evaluator's."""

from __future__ import annotations

from typing import Any

import pyomo.environ as pyo
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from pyomo.repn import generate_standard_repn

import rccvrptw as rc
from rccvrptw.construct import construct
from rccvrptw.io import read_instance
from rccvrptw.milp import FORMULATIONS, MilpInfo, MilpParams, build_model, solve_milp, supports
from rccvrptw.objective import TERMS, Objective
from rccvrptw.testing import instances, plans
from tests.conftest import PB_DIR
from tests.test_objective import binding_limit

SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Random weights, latency weight 0 included (at least one term positive).
weights = st.fixed_dictionaries({t: st.sampled_from([0.0, 0.5, 1.0, 3.0]) for t in TERMS}).filter(
    lambda w: any(v > 0 for v in w.values())
)

tiny = instances(max_customers=5, uncertainty=("nominal", "box", "budget"), return_to_depot=None)


@st.composite
def weighted(draw: st.DrawFn, instances: st.SearchStrategy[rc.ProblemData] = tiny) -> rc.ProblemData:
    """A tiny instance with random weights, delayed departures or not, priorities 0, 1 or 4 and a depot service time."""
    data = draw(instances)
    objective = Objective(**draw(weights), delayed_departure=draw(st.booleans()))
    n = data.num_customers
    priority = [0.0, *draw(st.lists(st.sampled_from([0.0, 1.0, 4.0]), min_size=n, max_size=n))]
    service = data.service_time.copy()
    service[0] = draw(st.sampled_from([0.0, 3.0]))  # counted once per route by the telescoped idle time
    return data.replace(objective=objective, priority=priority, service_time=service)


def _same_optimum(exact: rc.Result, res: rc.Result) -> None:
    if exact.status == "infeasible":
        assert res.status == "infeasible"
        return
    assert res.status == "optimal"
    assert res.is_feasible()
    assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
    assert res.evaluation is not None and res.objective == res.evaluation.objective


@SETTINGS
@given(data=weighted())
@pytest.mark.parametrize("warm_start", ["none", "auto"])
def test_strong_optimum_is_enumerations(data: rc.ProblemData, warm_start: str) -> None:
    """Any weights, priorities, delayed departures, nominal/box/budget: the strong MILP's optimum is enumeration's."""
    _same_optimum(rc.solve(data, "enumerate"), rc.solve(data, "milp", warm_start=warm_start))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=weighted(), term=st.sampled_from(TERMS), quantile=st.floats(0.0, 1.0))
def test_strong_meets_term_limits_as_enumeration(data: rc.ProblemData, term: str, quantile: float) -> None:
    """A term limit is one linear row on the term's expression: the optimum under it is enumeration's."""
    data = data.replace(objective=Objective(**data.objective.weights))  # limits exclude delayed departures
    limited = binding_limit(data, term, quantile)
    if limited is None:
        return
    _same_optimum(rc.solve(limited, "enumerate"), rc.solve(limited, "milp"))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=weighted(), formulation=st.sampled_from(["strong-bigm", "strong-pos", "strong-plain"]))
def test_ablations_honour_the_objective(data: rc.ProblemData, formulation: str) -> None:
    """The ablations of the strong model build the same objective, so they reach the same optimum."""
    _same_optimum(rc.solve(data, "enumerate"), rc.solve(data, "milp", formulation=formulation, warm_start="none"))


def _violations(model: pyo.ConcreteModel, tol: float) -> list[str]:
    """Constraints and bounds the variables' current values break by more than ``tol``."""
    bad = []
    for con in model.component_data_objects(pyo.Constraint, active=True):
        body = pyo.value(con.body)
        if (con.lower is not None and body < pyo.value(con.lower) - tol) or (
            con.upper is not None and body > pyo.value(con.upper) + tol
        ):
            bad.append(con.name)
    for var in model.component_data_objects(pyo.Var):
        v = var.value
        if v is None or (var.lb is not None and v < var.lb - tol) or (var.ub is not None and v > var.ub + tol):
            bad.append(var.name)
    return bad


@settings(
    max_examples=80,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(
    data=weighted(
        instances(
            max_customers=5,
            windows=("none", "loose"),
            uncertainty=("nominal", "box", "budget"),
            return_to_depot=None,
        )
    ),
    formulation=st.sampled_from(["strong", "strong-bigm", "strong-pos", "strong-plain"]),
    draw=st.data(),
)
def test_start_is_a_model_point_of_the_evaluators_objective(data: rc.ProblemData, formulation: str, draw: Any) -> None:
    """A feasible plan's MIP start meets every constraint and the model's objective there is the evaluator's.

    With the optimum test, this pins the telescoped idle time, the last-start variables and the
    departures: the true schedule is a point of the model, and no point is cheaper.
    """
    plan = draw.draw(plans(data))
    ev = rc.evaluate(data, plan)
    assume(ev.feasible)
    built = build_model(data, formulation)
    values = built.start(plan)
    assert values, "the start of a feasible plan is usable"
    for var, value in values.items():
        var.set_value(value, skip_validation=True)
    assert _violations(built.model, 1e-7) == []
    assert pyo.value(built.model.obj) == pytest.approx(ev.objective, rel=1e-9, abs=1e-9)


def _waiting_customer(**objective: Any) -> rc.ProblemData:
    """One customer 10 away whose window opens at 100: leaving at 0 waits 90, leaving at 90 waits 0."""
    return rc.ProblemData.from_coordinates(
        [[0, 0], [10, 0]], ready=[0, 100], due=[500, 300], capacity=1, vehicles=1, objective=Objective(**objective)
    )


@pytest.mark.parametrize(
    ("objective", "expected"),
    [
        ({"latency": 1, "idle": 1}, 190.0),  # start 100, wait 90
        ({"latency": 1, "idle": 1, "delayed_departure": True}, 100.0),  # leave at 90
        ({"latency": 0, "duration": 2, "delayed_departure": True}, 20.0),  # 10 s of driving
        ({"latency": 0, "duration": 2}, 200.0),
        ({"latency": 0, "distance": 1}, 10.0),
    ],
)
def test_delayed_departure_by_hand(objective: dict[str, Any], expected: float) -> None:
    """The hand-checked costs of one waiting customer, with and without delayed departure."""
    data = _waiting_customer(**objective)
    res = solve_milp(data)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(expected)
    assert rc.solve(data, "enumerate").objective == pytest.approx(expected)


def test_return_counts_in_distance_and_duration() -> None:
    """With ``return_to_depot`` the way back is driven and ends the route; without, it costs nothing."""
    free = _waiting_customer(latency=0, distance=1, duration=1)
    back = free.replace(return_to_depot=True)
    assert solve_milp(free).objective == pytest.approx(10.0 + 100.0)
    assert solve_milp(back).objective == pytest.approx(20.0 + 110.0)


def test_warm_start_is_scored_on_the_objective() -> None:
    """The default warm start (insertion) is accepted and scored by the objective; the result is never worse."""
    data = read_instance(PB_DIR / "rc_205.1.txt", vehicles=6, capacity=10).replace(
        epsilon=5.0, objective=Objective(latency=1, idle=0.5, distance=1)
    )
    res = rc.solve(data, "milp", time_limit=120)
    info = res.info
    assert isinstance(info, MilpInfo)
    assert info.warm_start == "construct" and info.start_accepted
    start = construct(data)
    assert start is not None and info.warm_start_objective is not None
    assert info.warm_start_objective == pytest.approx(rc.evaluate(data, start).objective)
    assert res.objective is not None and res.objective <= info.warm_start_objective + 1e-9


def test_supports_every_objective_and_the_seed_refuses() -> None:
    """The strong model accepts any objective; the seed model, kept as published, refuses with a reason."""
    data = _waiting_customer(latency=1, idle=1)
    assert supports(data) is None
    with pytest.raises(rc.InputError, match=r"formulation 'seed'.*latency=1,idle=1.*formulation='strong'"):
        rc.solve(data, "milp", formulation="seed")
    weighted_only = _waiting_customer().replace(priority=[0.0, 2.0])
    with pytest.raises(rc.InputError, match="customer priorities"):
        solve_milp(weighted_only, MilpParams(formulation="seed"))
    assert rc.solve(weighted_only, "milp").objective == pytest.approx(200.0)


@pytest.mark.parametrize("formulation", sorted(set(FORMULATIONS) - {"seed"}))
def test_seed_objective_builds_the_seed_model(formulation: str) -> None:
    """With the seed's objective no term variable is built and the objective is Σ l[j,G], coefficient 1."""
    data = _waiting_customer().replace(epsilon=1.0, budget=1)
    m = build_model(data, formulation).model
    for name in ("departure", "nominal_start", "last_start", "nominal_prop", "last_low"):
        assert m.component(name) is None
    terms = generate_standard_repn(m.obj.expr)
    top = max(g for (_, g) in m.l)
    assert terms.constant == 0
    assert [(v.name, c) for v, c in zip(terms.linear_vars, terms.linear_coefs)] == [(m.l[1, top].name, 1)]


def test_priorities_weigh_worst_case_starts() -> None:
    """Priority 4 on a customer sends it first although its unweighted total is worse."""
    data = rc.ProblemData.from_coordinates(
        [[0, 0], [10, 0], [-20, 0]], ready=[0, 0, 0], due=[500, 500, 500], capacity=2, vehicles=1, epsilon=1.0
    )
    plain = solve_milp(data)
    assert plain.solution is not None and plain.solution.routes == ((1, 2),)
    urgent = solve_milp(data.replace(priority=[0.0, 1.0, 4.0]))
    assert urgent.solution is not None and urgent.solution.routes == ((2, 1),)
    assert urgent.objective == pytest.approx(rc.solve(data.replace(priority=[0.0, 1.0, 4.0]), "enumerate").objective)
