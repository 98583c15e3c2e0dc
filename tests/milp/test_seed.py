"""The seed paper's MILP against the enumeration oracle; the shared solve path of every formulation."""

from __future__ import annotations

import pytest
from hypothesis import given, settings

from rccvrptw import InputError, ProblemData
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.methods import Context
from rccvrptw.milp import METHOD, MilpParams, build_model, solve_milp, supports
from rccvrptw.milp.solver import RawSolve
from tests.strategies import tiny_instances

SEED = MilpParams(formulation="seed")


@settings(max_examples=40, deadline=None)
@given(data=tiny_instances(max_customers=6, return_to_depot=None))
def test_seed_equals_enumeration(data: ProblemData) -> None:
    """The seed MILP's optimum equals enumeration's (or both say infeasible)."""
    exact = solve_enumerate(data)
    milp = solve_milp(data, SEED, time_limit=60)
    if exact.status == "infeasible":
        assert milp.status == "infeasible"
    else:
        assert milp.status == "optimal"
        assert milp.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
        assert milp.is_feasible()
        assert milp.gap is not None and milp.gap <= 1e-6


def test_paper_instance(rc_207_4: ProblemData) -> None:
    """rc_207.4 at K = 6, c = 10 solves to the enumeration optimum."""
    res = solve_milp(rc_207_4, SEED)
    assert res.status == "optimal" and res.objective == pytest.approx(245.0312, abs=1e-3)
    assert res.method == "milp" and res.formulation == "seed" and res.solver == "highs"
    assert res.info.formulation == "seed" and res.info.size.binaries > 0


def test_warm_start_is_accepted(rc_207_4: ProblemData) -> None:
    """A feasible plan given as initial solution is passed to HiGHS and accepted."""
    start = solve_enumerate(rc_207_4).solution
    res = solve_milp(rc_207_4, SEED, initial_solution=start)
    assert res.status == "optimal" and res.info.start_accepted is True
    assert res.info.warm_start == "given"
    assert res.info.warm_start_objective == pytest.approx(245.0312, abs=1e-3)


def test_seed_refuses_budget() -> None:
    """The seed model is box-only and says so, whichever way it is reached; the method itself supports budgets."""
    d = ProblemData(travel_time=[[0, 1], [1, 0]], ready=[0, 0], due=[9, 9], capacity=1, vehicles=1, epsilon=1, budget=1)
    with pytest.raises(InputError, match="box uncertainty only"):
        build_model(d, "seed")
    with pytest.raises(InputError, match=r"box uncertainty only.*formulation='strong'"):
        solve_milp(d, SEED)
    with pytest.raises(InputError, match="box uncertainty only"):
        METHOD.run(d, SEED, Context())
    assert supports(d) is None and METHOD.supports(d) is None
    assert solve_milp(d).status == "optimal"


def test_unknown_solver_and_formulation(rc_207_4: ProblemData) -> None:
    """Unknown solver or formulation names give clear errors; 'setpart' points to method='bp'."""
    with pytest.raises(InputError, match=r"not installed|not a Pyomo solver"):
        solve_milp(rc_207_4, MilpParams(formulation="seed", solver="no_such_solver"))
    with pytest.raises(InputError, match=r"formulation 'nope'.*strong, seed"):
        MilpParams(formulation="nope")
    with pytest.raises(InputError, match="method='bp'"):
        MilpParams(formulation="setpart")
    with pytest.raises(InputError, match="formulation 'nope'"):
        build_model(rc_207_4, "nope")


@pytest.mark.parametrize(
    ("option", "value", "match"),
    [
        ("gap", 1.5, "gap"),
        ("gap", -0.1, "gap"),
        ("threads", 0, "threads"),
        ("threads", True, "threads"),
        ("solver", "", "solver"),
        ("log", "yes", "log"),
        ("solver_options", ["presolve"], "solver_options"),
    ],
)
def test_params_are_validated(option: str, value: object, match: str) -> None:
    """Every field of MilpParams is checked when the parameters are made."""
    with pytest.raises(InputError, match=match):
        MilpParams(**{option: value})  # type: ignore[arg-type]


def test_time_limit_is_validated(rc_207_4: ProblemData) -> None:
    """solve_milp refuses a non-positive time limit."""
    with pytest.raises(InputError, match="time_limit"):
        solve_milp(rc_207_4, time_limit=0)


def _stopped_without_incumbent(*_args: object, **_kwargs: object) -> RawSolve:
    return RawSolve("no_solution", None, 100.0, 0.0, False, "timeLimit")


def test_time_limit_without_solution_is_no_solution(rc_207_4: ProblemData, monkeypatch: pytest.MonkeyPatch) -> None:
    """A solver stopping without incumbent gives no_solution, or the MIP start when one was given."""
    monkeypatch.setattr("rccvrptw.milp.base.run_model", _stopped_without_incumbent)
    res = solve_milp(rc_207_4, SEED, time_limit=1)
    assert res.status == "no_solution" and res.solution is None and "time limit" in res.message
    start = solve_enumerate(rc_207_4).solution
    kept = solve_milp(rc_207_4, SEED, time_limit=1, initial_solution=start)
    assert kept.status == "feasible" and kept.is_feasible()
    assert kept.objective == pytest.approx(245.0312, abs=1e-3) and kept.bound == 100.0


def test_changing_threads_between_solves(rc_207_4: ProblemData) -> None:
    """Solves with different thread counts in one process all succeed (HiGHS's pool is reset)."""
    for threads in (None, 1, 2, None):
        assert solve_milp(rc_207_4, MilpParams(formulation="seed", threads=threads)).status == "optimal"
    assert solve_milp(rc_207_4, MilpParams(threads=1)).status == "optimal"
    assert solve_milp(rc_207_4).status == "optimal"
