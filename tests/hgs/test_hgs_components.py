"""Stopping criteria, parameters, population and statistics."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from rccvrptw import InputError
from rccvrptw.hgs import (
    CostEvaluator,
    Individual,
    MaxIterations,
    MaxRuntime,
    NoImprovement,
    PenaltyManager,
    PenaltyParams,
    Population,
    PopulationParams,
    SolveParams,
    broken_pairs_distance,
)


def test_max_iterations_counts_calls() -> None:
    """MaxIterations(3) lets three iterations run."""
    crit = MaxIterations(3)
    assert [crit(1.0) for _ in range(4)] == [False, False, False, True]


def test_no_improvement_resets_on_improvement() -> None:
    """NoImprovement counts only consecutive calls without a better cost."""
    crit = NoImprovement(2)
    assert not crit(5.0)
    assert not crit(5.0)
    assert not crit(4.0)
    assert not crit(4.0)
    assert crit(4.0)


def test_max_runtime_and_combination() -> None:
    """MaxRuntime stops after its time; ``|`` combines criteria."""
    crit = MaxRuntime(0.05) | MaxIterations(1000)
    assert not crit(math.inf)
    time.sleep(0.06)
    assert crit(math.inf)
    with pytest.raises(InputError, match="time_limit"):
        MaxRuntime(0)
    assert MaxRuntime.until(time.perf_counter() - 1.0)(math.inf)
    assert not MaxRuntime.until(time.perf_counter() + 60.0)(math.inf)


def test_params_from_kwargs_and_toml(tmp_path) -> None:
    """Flat keyword names and TOML sections reach the right component."""
    p = SolveParams.from_kwargs(min_pop_size=10, num_neighbours=5, target_feasible=0.3)
    assert p.population.min_pop_size == 10 and p.neighbourhood.num_neighbours == 5
    assert p.penalty.target_feasible == 0.3
    f = tmp_path / "p.toml"
    f.write_text("[population]\nmin_pop_size = 7\n[search]\nsplit_load_factor = 2.0\n")
    q = SolveParams.from_toml(f)
    assert q.population.min_pop_size == 7 and q.search.split_load_factor == 2.0


def _ind(routes: list[list[int]], n: int, lat: float, warp: float = 0.0) -> Individual:
    tour = np.array([c for r in routes for c in r], dtype=np.int64)
    rlen = np.zeros(3, dtype=np.int64)
    rlen[: len(routes)] = [len(r) for r in routes]
    assert tour.size == n
    return Individual(tour, rlen, lat, warp, 0.0)


def test_broken_pairs_distance() -> None:
    """Identical plans are at distance 0; reversing a route is not a change; moves are."""
    a = _ind([[1, 2, 3], [4, 5]], 5, 10.0)
    assert broken_pairs_distance(a, a) == 0.0
    assert broken_pairs_distance(a, _ind([[3, 2, 1], [4, 5]], 5, 10.0)) == 0.0
    assert broken_pairs_distance(a, _ind([[1, 2], [3, 4, 5]], 5, 10.0)) > 0.0


def test_population_survivor_selection_keeps_the_best() -> None:
    """After survivor selection the sub-population has μ members and the best one is kept."""
    params = PopulationParams(min_pop_size=3, generation_size=2)
    pop = Population(params)
    rng = np.random.default_rng(0)
    best = None
    for k in range(12):
        perm = rng.permutation(np.arange(1, 7)).tolist()
        ind = _ind([perm[:3], perm[3:]], 6, float(100 - k))
        best = ind
        pop.add(ind, CostEvaluator(1.0, 1.0))
    assert len(pop.feasible) <= 5
    assert best in pop.feasible.members
    pop.add(_ind([[1, 2, 3], [4, 5, 6]], 6, 5.0, warp=1.0), CostEvaluator(1.0, 1.0))
    assert len(pop.infeasible) == 1
    assert pop.select(rng) in pop.feasible.members + pop.infeasible.members


def test_cost_evaluator() -> None:
    """Penalised cost = latency + time_warp · warp + capacity · excess; boosting scales both weights."""
    ce = CostEvaluator(2.0, 3.0)
    ind = _ind([[1, 2], [3]], 3, 10.0, warp=0.5)
    assert ce.cost(ind) == 10.0 + 2.0 * 0.5
    assert ce.boosted(10.0) == CostEvaluator(20.0, 30.0)
    assert CostEvaluator(2.0, 3.0).penalised_cost(1.0, 1.0, 1.0) == 6.0


def test_penalty_manager_moves_towards_the_target() -> None:
    """Too few feasible outputs raise the weights, too many lower them, every update_frequency registrations."""
    params = PenaltyParams(target_feasible=0.5, update_frequency=4, penalty_increase=2.0, penalty_decrease=0.5)
    pm = PenaltyManager(params, CostEvaluator(8.0, 8.0))
    late = _ind([[1, 2], [3]], 3, 10.0, warp=1.0)
    ok = _ind([[1, 2], [3]], 3, 10.0)
    assert [pm.register(late) for _ in range(4)] == [False, False, False, True]
    assert pm.cost_evaluator() == CostEvaluator(16.0, 4.0)  # time always violated, capacity never
    assert pm.feasible_share == 0.0
    for _ in range(8):
        pm.register(ok)
    # Time share 1/2 (dead band: kept), then 2/3 (lowered); capacity lowered twice.
    assert pm.cost_evaluator() == CostEvaluator(8.0, 1.0)
    assert pm.booster_cost_evaluator() == CostEvaluator(8.0, 1.0).boosted(params.repair_booster)


def test_compile_is_announced_only_when_needed(monkeypatch, caplog) -> None:
    """A compile is announced once (a WARNING without ``announce``, so it shows with no logging setup,
    or through ``announce``); loading from numba's cache, or a second call, says nothing."""
    from rccvrptw import compiled
    from rccvrptw.hgs import solver

    monkeypatch.setattr(solver, "_COMPILE_TIME", [])
    monkeypatch.setattr(compiled, "is_cached", lambda dispatcher: False)
    with caplog.at_level("WARNING", logger="rccvrptw"):
        assert solver.compile_kernels() > 0.0
        assert solver.compile_kernels() == 0.0
    assert [r.getMessage() for r in caplog.records if r.levelname == "WARNING"] == [
        "compiling the search kernels (first run only; this takes about a minute)"
    ]
    caplog.clear()
    said: list[str] = []
    monkeypatch.setattr(solver, "_COMPILE_TIME", [])
    solver.compile_kernels(announce=said.append)
    assert said[0].startswith("compiling the search kernels") and not caplog.records
    said.clear()
    monkeypatch.setattr(solver, "_COMPILE_TIME", [])
    monkeypatch.setattr(compiled, "is_cached", lambda dispatcher: True)
    with caplog.at_level("INFO", logger="rccvrptw"):
        solver.compile_kernels(announce=said.append)
    assert not caplog.records and not [m for m in said if m.startswith("compiling")]


def test_numba_cache_probe_sees_the_kernels() -> None:
    """After a compile the cache probe finds the kernels (so warm processes stay silent)."""
    from rccvrptw.compiled import is_cached
    from rccvrptw.hgs import compile_kernels, kernels

    compile_kernels()
    assert is_cached(kernels.local_search)
