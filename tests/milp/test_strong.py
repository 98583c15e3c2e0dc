"""The strong formulation against enumeration and the seed model; layers, warm starts, arc elimination."""

from __future__ import annotations

import importlib.util
import itertools
from typing import Any

import numpy as np
import pyomo.environ as pyo
import pytest
from hypothesis import HealthCheck, given, settings

from rccvrptw import InputError, ProblemData, Solution, evaluate, solve
from rccvrptw.arcs import eliminate_arcs
from rccvrptw.construct import construct
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.methods import get_method
from rccvrptw.milp import FORMULATIONS, METHOD, MilpInfo, MilpParams, build_model, solve_milp
from rccvrptw.result import Result
from rccvrptw.schedule import TOLERANCE, schedule_route, tables
from rccvrptw.uncertainty import Budget
from tests.strategies import tiny_instances

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _same_optimum(exact: Result, res: Result) -> None:
    if exact.status == "infeasible":
        assert res.status == "infeasible"
    else:
        assert res.status == "optimal"
        assert res.is_feasible()
        assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
        assert res.gap is not None and res.gap <= 1e-6


def _milp(data: ProblemData, formulation: str) -> Result:
    return solve_milp(data, MilpParams(formulation=formulation), time_limit=60)


@SETTINGS
@given(data=tiny_instances(max_customers=6, return_to_depot=None))
def test_strong_equals_seed_and_enumeration(data: ProblemData) -> None:
    """Strong, seed and enumeration agree on random tiny instances (box ε, any fleet)."""
    exact = solve_enumerate(data)
    _same_optimum(exact, _milp(data, "strong"))
    _same_optimum(exact, _milp(data, "seed"))


@SETTINGS
@given(data=tiny_instances(max_customers=5, budget=True, return_to_depot=None))
def test_strong_budget_equals_enumeration(data: ProblemData) -> None:
    """With a budget Γ the layered strong model's optimum equals enumeration with the DP."""
    _same_optimum(solve_enumerate(data), _milp(data, "strong"))


def _deviating_instance(gamma: int | None, return_to_depot: bool) -> ProblemData:
    """Five customers, per-arc deviations: each extra deviation changes the optimum, and so does the return."""
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 20, size=(6, 2))
    return ProblemData.from_coordinates(
        pts,
        ready=[0, 0, 10, 0, 20, 0],
        due=[54, 300, 300, 300, 300, 300],
        capacity=3,
        vehicles=2,
        service_time=1.0,
        epsilon=np.round(rng.uniform(1, 6, size=(6, 6)), 1),
        budget=gamma,
        return_to_depot=return_to_depot,
    )


@pytest.mark.parametrize("return_to_depot", [False, True])
@pytest.mark.parametrize("gamma", [0, 1, 2, 3, 4, 6, 9, None])
def test_each_budget_layer_counts(gamma: int | None, return_to_depot: bool) -> None:
    """Γ = 0..4, Γ = n + 1 (the layer cap), Γ beyond it and the box: every formulation reaches enumeration's optimum."""
    data = _deviating_instance(gamma, return_to_depot)
    exact = solve_enumerate(data)
    assert exact.status == "optimal"
    for name in FORMULATIONS:
        if name != "seed" or gamma is None or gamma == 0:
            _same_optimum(exact, _milp(data, name))


@settings(max_examples=15, deadline=None)
@given(data=tiny_instances(max_customers=5, budget=True))
def test_variants_agree(data: ProblemData) -> None:
    """Every strong variant (ablations included) reaches the enumeration optimum."""
    exact = solve_enumerate(data)
    for name in ("strong-bigm", "strong-pos", "strong-plain"):
        _same_optimum(exact, _milp(data, name))


@SETTINGS
@given(data=tiny_instances(max_customers=6, budget=True, return_to_depot=None))
def test_arc_elimination_keeps_optimal_arcs(data: ProblemData) -> None:
    """No arc used by an enumeration optimum is eliminated, and tightened ready times stay below its starts."""
    exact = solve_enumerate(data)
    if exact.solution is None:
        return
    arcset = eliminate_arcs(data)
    kept = set(arcset.arcs)
    tab = tables(data, "worst")
    for route in exact.solution.routes:
        assert all((i, j) in kept for i, j in itertools.pairwise([0, *route, 0]))
        # Layer 0 of the worst view: the box's worst case, a budget's nominal schedule.
        for c, start in zip(route, schedule_route(tab, route).start[:, 0]):
            assert arcset.ready[c] <= start + TOLERANCE


@SETTINGS
@given(data=tiny_instances(max_customers=6, budget=True))
def test_layers_match_evaluator(data: ProblemData) -> None:
    """The model's latency layers are the worst view's: they end in the evaluator's worst-case starts."""
    tab = tables(data, "worst")
    if data.is_nominal or data.budget is None:
        assert tab.layers == 0
    else:
        assert isinstance(data.uncertainty, Budget)
        assert tab.layers == min(int(data.budget), data.num_customers + 1)
    route = list(data.customers)
    starts = schedule_route(tab, route).start
    sched = evaluate(data, [route]).routes[0]
    assert starts.shape == (len(route), tab.layers + 1)
    np.testing.assert_array_equal(starts[:, -1], sched.service_start)
    if tab.layers:
        np.testing.assert_array_equal(starts[:, 0], sched.nominal_service_start)
    assert build_model(data, "strong").size.latency_layers == tab.layers + 1


def _violation(model: pyo.ConcreteModel) -> float:
    """Largest violation of a constraint or a variable bound at the model's current values."""
    worst = 0.0
    for con in model.component_data_objects(pyo.Constraint, active=True):
        body = pyo.value(con.body)
        if con.has_lb():
            worst = max(worst, pyo.value(con.lower) - body)
        if con.has_ub():
            worst = max(worst, body - pyo.value(con.upper))
    for var in model.component_data_objects(pyo.Var):
        if var.lb is not None:
            worst = max(worst, var.lb - var.value)
        if var.ub is not None:
            worst = max(worst, var.value - var.ub)
    return worst


@settings(max_examples=25, deadline=None)
@given(data=tiny_instances(max_customers=6, budget=True, return_to_depot=None))
def test_mip_start_satisfies_every_model(data: ProblemData) -> None:
    """The optimum, encoded as a MIP start, satisfies every constraint at the evaluator's objective.

    This pins each formulation's constants (layers, srv + d, big-M, tightened windows, the
    return) to the schedule algebra: no model cuts off the true optimum or prices it lower.
    """
    exact = solve_enumerate(data)
    if exact.solution is None:
        return
    names = [f for f in FORMULATIONS if f != "seed" or data.budget is None or data.is_nominal]
    for name in names:
        built = build_model(data, name)
        values: Any = built.start(exact.solution)
        assert len(values) == built.size.variables, name
        for var, value in values.items():
            var.set_value(value, skip_validation=True)
        assert _violation(built.model) <= TOLERANCE, name
        objective = pyo.value(next(built.model.component_data_objects(pyo.Objective)))
        assert objective == pytest.approx(exact.objective, rel=1e-9, abs=1e-9), name


@SETTINGS
@given(data=tiny_instances(max_customers=6))
def test_warm_start_never_worsens(data: ProblemData) -> None:
    """Given a feasible start, the result is at least as good as the start, even at a tiny time limit."""
    exact = solve_enumerate(data)
    if exact.solution is None:
        return
    optimum = Solution([list(r) for r in exact.solution.routes])
    for start in (optimum, _single_route_plan(data)):
        if not evaluate(data, start).feasible:
            continue
        start_obj = evaluate(data, start).total_latency
        res = solve_milp(data, time_limit=0.5, initial_solution=start)
        assert res.objective is not None and res.objective <= start_obj + 1e-6
        assert res.info.warm_start == "given"
        assert res.info.warm_start_objective == pytest.approx(start_obj)


def _single_route_plan(data: ProblemData) -> Solution:
    return Solution([sorted(data.customers, key=lambda c: (data.due[c], c))])


def test_paper_instance_and_start_accepted(rc_207_4: ProblemData) -> None:
    """rc_207.4 (K=6, c=10): strong gives the known optimum and HiGHS accepts the construction start."""
    start = construct(rc_207_4)
    assert start is not None
    res = solve_milp(rc_207_4, initial_solution=start)
    assert res.formulation == "strong" and isinstance(res.info, MilpInfo)
    assert res.status == "optimal" and res.objective == pytest.approx(245.0312, abs=1e-3)
    assert res.info.warm_start == "given" and res.info.start_accepted is True
    none = solve_milp(rc_207_4)
    assert none.info.warm_start == "none" and none.info.start_accepted is None
    assert none.info.warm_start_objective is None


def test_heterogeneous_fleet_uses_types() -> None:
    """Two vehicle types: the model indexes arcs by type and the big vehicle takes the long route."""
    pts = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [0, 1]], dtype=float)
    data = ProblemData.from_coordinates(pts, ready=[0] * 5, due=[100] * 5, capacity=[3.0, 1.0, 1.0])
    res = solve_milp(data)
    exact = solve_enumerate(data)
    assert res.status == "optimal" and res.objective == pytest.approx(exact.objective)
    assert res.info.size.vehicle_types == 2


def test_registry() -> None:
    """The method is registered with its typed parameters; the default formulation is chosen by the data."""
    assert get_method("milp") is METHOD
    assert METHOD.params is MilpParams and METHOD.exact and METHOD.accepts_initial_solution
    assert not METHOD.accepts_stop
    assert MilpParams().formulation == "auto"
    assert tuple(FORMULATIONS) == ("strong", "seed", "strong-bigm", "strong-pos", "strong-plain", "trips")
    assert METHOD.make_params(formulation="seed", gap=1e-4) == MilpParams(formulation="seed", gap=1e-4)
    with pytest.raises(InputError, match="do not apply to method 'milp'"):
        METHOD.make_params(seed=1)


# ---------------------------------------------------------------- through rccvrptw.solve (wiring in solve.py)


def test_solve_milp_default_warm_start(rc_207_4: ProblemData) -> None:
    """method='milp' starts the strong model from construction and the seed model from nothing."""
    res = solve(rc_207_4, "milp")
    assert res.status == "optimal" and res.objective == pytest.approx(245.0312, abs=1e-3)
    assert res.info.warm_start == "construct" and res.info.start_accepted is True
    seed = solve(rc_207_4, "milp", formulation="seed")
    assert seed.info.warm_start == "none" and seed.info.start_accepted is None
    none = solve(rc_207_4, "milp", warm_start=None)
    assert none.info.warm_start == "none"


def test_warm_start_choices(rc_207_4: ProblemData) -> None:
    """Unknown warm-start names are refused; 'hgs' says clearly when the module is missing."""
    with pytest.raises(InputError, match="warm_start 'greedy'"):
        solve(rc_207_4, "milp", warm_start="greedy")
    if importlib.util.find_spec("rccvrptw.hgs") is None:
        with pytest.raises(InputError, match="hgs"):
            solve(rc_207_4, "milp", warm_start="hgs")


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("rccvrptw.hgs") is None, reason="rccvrptw.hgs not installed")
def test_hgs_warm_start(rc_207_4: ProblemData) -> None:
    """warm_start='hgs' takes the start from the genetic search and still proves the optimum."""
    res = solve(rc_207_4, "milp", warm_start="hgs", time_limit=10)
    assert res.status == "optimal" and res.objective == pytest.approx(245.0312, abs=1e-3)
    assert res.info.warm_start == "hgs" and res.info.start_accepted is True
