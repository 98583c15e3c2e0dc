"""The HGS driver: evaluator-checked results, enumeration optima, determinism, stopping, options."""

from __future__ import annotations

import csv
import itertools
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from rccvrptw import InputError, ProblemData, evaluate, solve
from rccvrptw.enumeration import solve_enumerate
from rccvrptw.hgs import (
    METHOD,
    GeneticAlgorithm,
    HgsInfo,
    HgsParams,
    LocalSearch,
    MaxIterations,
    NoImprovement,
    PenaltyManager,
    PenaltyParams,
    Population,
    SolveParams,
    Split,
    Statistics,
    compile_kernels,
    kernels,
    search_instance,
    solve_hgs,
)
from rccvrptw.hgs.instance import route_state, workspace
from rccvrptw.methods import Context
from tests.strategies import tiny_instances

compile_kernels()


@pytest.mark.parametrize("crossover", ["ox", "srex"])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=tiny_instances(max_customers=7, budget=True, return_to_depot=None))
def test_hgs_finds_the_enumeration_optimum(crossover: str, data: ProblemData) -> None:
    """On tiny instances HGS's plan (with either crossover) passes the evaluator and matches the
    enumeration optimum."""
    exact = solve_enumerate(data)
    res = solve_hgs(data, max_iterations=150, seed=1, min_pop_size=10, generation_size=10, crossover=crossover)
    if exact.status == "optimal":
        assert res.status == "feasible"
        assert res.evaluation is not None and res.evaluation.feasible
        assert res.objective == pytest.approx(evaluate(data, res.solution).total_latency, rel=1e-12)
        assert res.objective == pytest.approx(exact.objective, rel=1e-6, abs=1e-6)
    else:
        assert res.status in ("infeasible", "no_solution")
        assert res.solution is None


def test_rc_207_4_optimum(rc_207_4: ProblemData) -> None:
    """The smallest RC2 instance: the known optimum, through solve(method='hgs')."""
    res = solve(rc_207_4, "hgs", max_iterations=200, seed=0)
    exact = solve(rc_207_4, "enumerate")
    assert res.status == "feasible" and res.bound is None
    assert res.objective == pytest.approx(exact.objective, rel=1e-9)


def test_same_seed_same_result(rc_207_4: ProblemData) -> None:
    """Same seed and iteration limit give the identical plan and statistics."""
    a = solve_hgs(rc_207_4, max_iterations=100, seed=7)
    b = solve_hgs(rc_207_4, max_iterations=100, seed=7)
    assert a.solution == b.solution
    assert [r.current_cost for r in a.statistics.records] == [r.current_cost for r in b.statistics.records]


def _medium(n: int = 40, seed: int = 0) -> ProblemData:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 100, size=(n + 1, 2))
    ready = np.r_[0.0, rng.uniform(0, 300, n)]
    return ProblemData.from_coordinates(
        pts, ready=ready, due=np.r_[2000.0, ready[1:] + 300], capacity=10, vehicles=6, epsilon=2.0, name="medium"
    )


def test_time_limit_is_honoured() -> None:
    """A 1 s limit stops the search within 10 % (compilation excluded)."""
    data = _medium()
    t0 = time.perf_counter()
    res = solve_hgs(data, time_limit=1.0, seed=0)
    wall = time.perf_counter() - t0
    assert res.status == "feasible"
    assert res.runtime_s <= 1.1
    assert wall <= 1.1 + res.info.compile_s + 0.5  # plus the final evaluator check


def test_no_improvement_and_iterations_combine(rc_207_4: ProblemData) -> None:
    """The first criterion met stops the search."""
    res = solve_hgs(rc_207_4, max_iterations=1000, max_no_improvement=20, seed=0)
    assert res.info.iterations <= 20
    res = solve_hgs(rc_207_4, max_iterations=5, max_no_improvement=1000, seed=0)
    assert res.info.iterations == 5


def test_statistics_to_csv(tmp_path, rc_207_4: ProblemData) -> None:
    """Per-iteration statistics are written as CSV, one row per iteration."""
    res = solve_hgs(rc_207_4, max_iterations=30, seed=0)
    path = tmp_path / "stats.csv"
    res.statistics.to_csv(path)
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 30
    assert {"best_cost", "feasible_share", "penalty_time_warp", "penalty_capacity"} <= set(rows[0])


def test_initial_solution_is_used(line3: ProblemData) -> None:
    """An initial plan is accepted and the result is never worse than it."""
    start = [[1, 2], [3]]
    res = solve_hgs(line3, max_iterations=0, initial_solution=start)
    assert res.objective <= evaluate(line3, start).total_latency + 1e-9


def test_heterogeneous_fleet_budget_and_return() -> None:
    """Heterogeneous capacities, Γ-budget uncertainty and the return to the depot give evaluator-feasible plans."""
    data = _medium(30, seed=4).replace(capacity=[12, 8, 6, 6, 5], budget=2, return_to_depot=True)
    res = solve_hgs(data, max_iterations=60, seed=2)
    assert res.status == "feasible"
    assert evaluate(data, res.solution).feasible


def test_bad_options_are_refused(line3: ProblemData) -> None:
    """Unknown options, bad seeds and bad limits raise InputError naming them."""
    with pytest.raises(InputError, match="'population_size' do not apply to method 'hgs'"):
        solve_hgs(line3, max_iterations=1, population_size=3)
    with pytest.raises(InputError, match="seed"):
        solve_hgs(line3, max_iterations=1, seed=-1)
    with pytest.raises(InputError, match="max_iterations"):
        solve_hgs(line3, max_iterations=-2)
    with pytest.raises(InputError, match="min_pop_size"):
        SolveParams.from_kwargs(min_pop_size=0)


def test_infeasible_instance_is_reported() -> None:
    """Total demand above the fleet's capacity gives status 'infeasible' without a plan."""
    data = ProblemData.from_coordinates(
        [[0, 0], [1, 0], [2, 0]], ready=[0, 0, 0], due=[100, 100, 100], capacity=1, vehicles=1
    )
    res = solve_hgs(data, max_iterations=5)
    assert res.status == "infeasible" and res.solution is None


def test_callback_and_display(capsys, rc_207_4: ProblemData) -> None:
    """The callback sees every iteration; display prints a progress table on stdout (no logging setup)."""
    seen = []
    res = solve_hgs(rc_207_4, time_limit=1.2, seed=0, display=True, callback=seen.append)
    assert len(seen) == res.info.iterations == len(res.statistics)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("hgs: ProblemData(")
    heading = next(i for i, line in enumerate(lines) if line.split()[:2] == ["Iters", "Time"])
    rows = lines[heading + 2 : -1]
    assert len(rows) >= 2  # about two a second, plus the last
    assert all(len(r.split()) == 9 for r in rows)
    assert int(rows[-1].split()[0]) == res.info.iterations
    assert lines[-1].startswith(f"hgs: {res.info.iterations} iterations in ")
    assert lines[-1].endswith(f" s; best {res.objective:.4f}")


def test_registry_entry() -> None:
    """``hgs`` is registered as a heuristic that takes a stop criterion and an initial plan."""
    assert METHOD.name == "hgs" and METHOD.params is HgsParams
    assert not METHOD.exact and METHOD.accepts_stop and METHOD.accepts_initial_solution
    params = METHOD.make_params(seed=4, min_pop_size=7, num_neighbours=5, swap_star=False)
    assert params.components.population.min_pop_size == 7
    assert params.components.neighbourhood == params.components.neighbourhood.__class__(5, swap_star=False)
    with pytest.raises(InputError, match="gap"):
        METHOD.make_params(gap=0.1)


def test_supports_every_uncertainty_set(rc_207_4: ProblemData) -> None:
    """Nominal, box and budget sets are all handled."""
    for data in (rc_207_4.replace(epsilon=0.0), rc_207_4.replace(epsilon=2.0), rc_207_4.replace(budget=1)):
        assert METHOD.supports(data) is None


def test_runner_with_context_stop_and_initial_plan(rc_207_4: ProblemData) -> None:
    """The runner honours ``ctx.stop`` (combined with params) and starts from ``ctx.initial_solution``."""
    start = evaluate(rc_207_4, [[c] for c in rc_207_4.customers]).solution
    ctx = Context.starting_now(None, stop=MaxIterations(7), initial_solution=start)
    res = METHOD.run(rc_207_4, HgsParams(seed=0, max_iterations=50), ctx)
    assert res.status == "feasible" and res.info.iterations == 7
    assert res.objective <= evaluate(rc_207_4, start).total_latency + 1e-9
    res = METHOD.run(rc_207_4, HgsParams(seed=0, max_iterations=3), Context.starting_now(None, stop=NoImprovement(50)))
    assert res.info.iterations == 3


def test_typed_info_and_statistics(rc_207_4: ProblemData) -> None:
    """``Result.info`` is an :class:`HgsInfo` with the run's counters; statistics stay a Statistics."""
    res = solve_hgs(rc_207_4, max_iterations=10, seed=5)
    info = res.info
    assert isinstance(info, HgsInfo) and isinstance(res.statistics, Statistics)
    assert info.iterations == 10 and info.seed == 5 and info.compile_s >= 0.0
    assert info.local_searches >= 10 and info.move_evaluations == res.statistics.move_evaluations > 0
    assert 0.0 <= info.time_to_best_s <= res.runtime_s
    assert info.move_evaluations_per_s == pytest.approx(info.move_evaluations / info.local_search_time_s)


def test_solve_params_and_toml(tmp_path, rc_207_4: ProblemData) -> None:
    """``solve_params=`` and TOML files give the same run as the flat options."""
    flat = solve_hgs(rc_207_4, max_iterations=20, seed=2, min_pop_size=8, num_neighbours=4)
    given = solve_hgs(
        rc_207_4, max_iterations=20, seed=2, solve_params=SolveParams.from_kwargs(min_pop_size=8, num_neighbours=4)
    )
    f = tmp_path / "p.toml"
    f.write_text("[population]\nmin_pop_size = 8\n[neighbourhood]\nnum_neighbours = 4\n")
    toml = METHOD.run(rc_207_4, HgsParams.from_toml(f, max_iterations=20, seed=2), Context())
    costs = [r.current_cost for r in flat.statistics.records]
    assert (
        costs == [r.current_cost for r in given.statistics.records] == [r.current_cost for r in toml.statistics.records]
    )
    with pytest.raises(InputError, match="not both"):
        HgsParams(min_pop_size=3, solve_params=SolveParams())


def test_no_criterion_uses_the_default_stop(line3: ProblemData) -> None:
    """With no criterion at all the search stops after DEFAULT_NO_IMPROVEMENT idle iterations."""
    from rccvrptw.hgs import DEFAULT_NO_IMPROVEMENT

    res = solve_hgs(line3, min_pop_size=2, generation_size=2, initial_size_factor=1)
    assert res.status == "feasible"
    assert res.info.iterations >= DEFAULT_NO_IMPROVEMENT


def test_scale_options_are_checked() -> None:
    """SWAP*'s partner count and the initial population's time share are validated."""
    for bad in (0, 1.5, True):
        with pytest.raises(InputError, match="swap_star_routes"):
            SolveParams.from_kwargs(swap_star_routes=bad)
    for bad in (0.0, 1.5, -0.1):
        with pytest.raises(InputError, match="initial_time_share"):
            SolveParams.from_kwargs(initial_time_share=bad)


def _random_start(data: ProblemData, seed: int = 0):  # type: ignore[no-untyped-def]
    inst = search_instance(data)
    cost = PenaltyManager.for_instance(inst, PenaltyParams()).cost_evaluator()
    rng = np.random.default_rng(seed)
    start = Split(inst, 1.5)(rng.permutation(np.arange(1, data.num_customers + 1, dtype=np.int64)), cost)
    return inst, cost, rng, start


def test_local_search_budget_bounds_its_work() -> None:
    """A local search stops within one customer's moves of its budget, and past its deadline does nothing."""
    data = _medium(60, seed=3)
    inst, cost, rng, start = _random_start(data)
    free = LocalSearch(inst, rng)
    free(start, cost)
    assert free.move_evaluations > 2000  # so the budget below binds
    st, ws = route_state(inst), workspace(inst)
    tour, rlen = start.tour.copy(), start.rlen.copy()
    order = rng.permutation(np.arange(1, data.num_customers + 1, dtype=np.int64))
    kernels.local_search(inst, st, ws, tour, rlen, order, cost, 8, 2000)
    one_customer = inst.neighbours.shape[1] * 40 + inst.num_slots
    assert 2000 <= ws.counters[1] <= 2000 + one_customer
    assert sorted(tour.tolist()) == list(range(1, data.num_customers + 1))
    late = LocalSearch(inst, rng, deadline=time.perf_counter() - 1.0)
    out = late(start, cost)
    assert late.move_evaluations == 0
    assert np.array_equal(out.tour, start.tour) and np.array_equal(out.rlen, start.rlen)


def test_improvements_trace_the_best_plan() -> None:
    """HgsInfo.improvements: times rising, objectives falling, ending at the result's objective."""
    data = _medium(40, seed=1)
    res = solve_hgs(data, max_iterations=60, seed=0)
    trace = res.info.improvements
    assert trace and res.status == "feasible"
    times = [t for t, _ in trace]
    values = [v for _, v in trace]
    assert times == sorted(times) and all(b < a for a, b in itertools.pairwise(values))
    assert values[-1] == pytest.approx(res.objective, rel=1e-9)
    assert res.info.time_to_feasible_s == times[0]
    assert res.info.time_to_best_s == times[-1]


class _SlowSearch:
    """A search method that takes 20 ms and changes nothing (counts its calls)."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, individual, cost_evaluator):  # type: ignore[no-untyped-def]
        self.calls += 1
        time.sleep(0.02)
        return individual


def test_initial_population_keeps_to_its_time_share() -> None:
    """Under a deadline the initial population stops at its share of the time, after two plans at least."""
    data = _medium(30, seed=2)
    inst = search_instance(data)
    params = SolveParams.from_kwargs(initial_time_share=0.1)
    search = _SlowSearch()
    rng = np.random.default_rng(0)
    manager = PenaltyManager.for_instance(inst, params.penalty)
    ga = GeneticAlgorithm(inst, params, rng, Population(params.population), manager, search)
    ga.run(MaxIterations(0), deadline=time.perf_counter() + 1.0)
    planned = params.population.initial_size_factor * params.population.min_pop_size
    assert 2 <= search.calls < planned  # 100 planned at 20 ms would take 2 s


@pytest.mark.parametrize("seeds", [0, 1, 8])
def test_initial_population_educates_every_constructed_seed_within_the_deadline(seeds: int) -> None:
    """The share does not cut the construction's seeds short (only the random plans); the deadline does."""
    data = _medium(30, seed=2)
    inst = search_instance(data)
    params = SolveParams.from_kwargs(initial_time_share=0.01, constructed=seeds, repair_probability=0.0)
    search = _SlowSearch()
    manager = PenaltyManager.for_instance(inst, params.penalty)
    ga = GeneticAlgorithm(inst, params, np.random.default_rng(0), Population(params.population), manager, search)
    ga.run(MaxIterations(0), deadline=time.perf_counter() + 1.0)  # the share ends after 10 ms
    assert search.calls == max(2, seeds)
    search = _SlowSearch()
    ga = GeneticAlgorithm(inst, params, np.random.default_rng(0), Population(params.population), manager, search)
    ga.run(MaxIterations(0), deadline=time.perf_counter() + 0.05)  # the deadline ends it after about 3 plans
    assert 1 <= search.calls <= max(2, min(seeds, 4))
