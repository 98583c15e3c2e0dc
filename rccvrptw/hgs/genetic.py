"""The genetic algorithm of the hybrid genetic search (as PyVRP's ``GeneticAlgorithm``).

Each iteration selects two parents by binary tournament, recombines them (order crossover
of their giant tours, then split into routes; or SREX, which exchanges whole routes: see
:mod:`rccvrptw.hgs.crossover`) and hands the child to the search method; the
result joins the population, and an infeasible one is repaired with some probability by a
search under boosted penalties. The penalty manager adapts the weights on the way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from rccvrptw.hgs.crossover import crossover_for, order_crossover, srex
from rccvrptw.hgs.instance import SearchInstance
from rccvrptw.hgs.params import SolveParams
from rccvrptw.hgs.penalty import PenaltyManager
from rccvrptw.hgs.population import Individual, Population
from rccvrptw.hgs.search import SearchMethod, Split, constructed, individual
from rccvrptw.hgs.statistics import IterationRecord, Statistics
from rccvrptw.methods import StoppingCriterion
from rccvrptw.schedule import IMPROVEMENT

__all__ = ["GeneticAlgorithm", "RunResult"]

#: A feasible plan replaces the best one when it is shorter by more than this share.
BETTER = IMPROVEMENT


@dataclass(frozen=True, eq=False)
class RunResult:
    """What one run found.

    Attributes
    ----------
    best
        The best feasible individual (``None`` when none was found).
    feasible
        The feasible individuals of the final population, best first.
    statistics
        One record per iteration.
    iterations, runtime_s, time_to_best_s
        Offspring generated, seconds of search, seconds until ``best`` was found.
    improvements
        ``(seconds of search, objective)`` each time the best feasible plan improved, the
        initial population included: the run's anytime profile.
    """

    best: Individual | None
    feasible: list[Individual]
    statistics: Statistics
    iterations: int
    runtime_s: float
    time_to_best_s: float
    improvements: tuple[tuple[float, float], ...] = ()


class GeneticAlgorithm:
    """Hybrid genetic search over giant tours with a pluggable search method.

    Parameters
    ----------
    inst
        The instance as the kernels see it.
    params
        Population, penalty and split settings.
    rng
        The run's only source of randomness.
    population, penalty_manager, search
        The population, the penalty weights and the search seam.
    initial_solutions
        Individuals educated and added first (e.g. a user's plan).
    """

    def __init__(
        self,
        inst: SearchInstance,
        params: SolveParams,
        rng: np.random.Generator,
        population: Population,
        penalty_manager: PenaltyManager,
        search: SearchMethod,
        initial_solutions: Sequence[Individual] = (),
    ) -> None:
        self.inst = inst
        self.params = params
        self.rng = rng
        self.population = population
        self.penalty_manager = penalty_manager
        self.search = search
        self.split = Split(inst, params.search.split_load_factor)
        self.crossover = crossover_for(inst, params.search.crossover)
        self.initial_solutions = list(initial_solutions)
        self._best: Individual | None = None
        self._t0 = time.perf_counter()
        self._time_to_best = math.nan
        self._improvements: list[tuple[float, float]] = []

    def run(
        self,
        stop: StoppingCriterion,
        *,
        deadline: float = math.inf,
        callback: Callable[[IterationRecord], None] | None = None,
    ) -> RunResult:
        """Search until ``stop`` says so (checked once per iteration with the best objective).

        The initial population is generated first, up to ``deadline`` (a
        ``time.perf_counter()`` value); ``callback`` sees every iteration's record.
        """
        self._t0 = time.perf_counter()
        self._initial_population(deadline)
        stats = Statistics()
        iteration = 0
        while len(self.population) > 0 and not stop(self._best_cost()):
            iteration += 1
            child = self._educate(self._offspring())
            record = self._record(iteration, child)
            stats.add(record)
            if callback is not None:
                callback(record)
        return RunResult(
            self._best,
            self.population.feasible_members(),
            stats,
            iteration,
            time.perf_counter() - self._t0,
            self._time_to_best,
            tuple(self._improvements),
        )

    def _best_cost(self) -> float:
        return self._best.objective if self._best is not None else math.inf

    def _initial_population(self, deadline: float) -> None:
        """The given solutions, then seeds by construction, then random giant tours.

        With a finite ``deadline`` the generation stops once it has used the share
        ``initial_time_share`` of the time, after the constructed seeds and two individuals at
        least: on large instances, where one search from a random plan takes seconds and ends
        far from feasible, the offspring then get the rest rather than the random plans.
        """
        for ind in self.initial_solutions:
            self._educate(ind)
        pop = self.params.population
        n = self.inst.num_customers
        start = time.perf_counter()
        until = start + pop.initial_time_share * (deadline - start) if math.isfinite(deadline) else math.inf
        seeds = self.params.search.constructed if self.inst.tours is None else 0
        for k in range(pop.initial_size_factor * pop.min_pop_size):
            now = time.perf_counter()
            if now >= deadline or (now >= until and k >= max(2, seeds)):
                break
            cost = self.penalty_manager.cost_evaluator()
            if k < seeds:
                self._educate(constructed(self.inst, k, self.rng, cost))
            else:
                self._educate(self.split(self.rng.permutation(np.arange(1, n + 1, dtype=np.int64)), cost))

    def _offspring(self) -> Individual:
        """The crossover of two tournament winners (order crossover then split, or SREX)."""
        p1 = self.population.select(self.rng)
        p2 = self.population.select(self.rng)
        cost = self.penalty_manager.cost_evaluator()
        if self.crossover == "srex":
            return individual(self.inst, *srex(self.inst, p1, p2, self.rng), cost)
        return self.split(order_crossover(p1, p2, self.rng), cost)

    def _educate(self, ind: Individual) -> Individual:
        """Search, register with the penalty manager, add; repair an infeasible result sometimes."""
        manager = self.penalty_manager
        ind = self.search(ind, manager.cost_evaluator())
        if manager.register(ind):
            self.population.update_costs(manager.cost_evaluator())
        self._offer(ind)
        if not ind.feasible and self.rng.random() < manager.params.repair_probability:
            fixed = self.search(ind, manager.booster_cost_evaluator())
            if fixed.feasible:
                self._offer(fixed)
        return ind

    def _offer(self, ind: Individual) -> None:
        self.population.add(ind, self.penalty_manager.cost_evaluator())
        best = self._best
        if ind.feasible and (best is None or ind.objective < best.objective - BETTER * max(1.0, abs(best.objective))):
            self._best = ind
            self._time_to_best = time.perf_counter() - self._t0
            self._improvements.append((self._time_to_best, ind.objective))

    def _record(self, iteration: int, ind: Individual) -> IterationRecord:
        cost = self.penalty_manager.cost_evaluator()
        feasible_avg, infeasible_avg = self.population.average_cost(cost)
        return IterationRecord(
            iteration=iteration,
            runtime_s=time.perf_counter() - self._t0,
            best_cost=self._best.objective if self._best is not None else math.nan,
            current_cost=cost.cost(ind),
            feasible_avg_cost=feasible_avg,
            infeasible_avg_cost=infeasible_avg,
            num_feasible=len(self.population.feasible),
            num_infeasible=len(self.population.infeasible),
            feasible_share=self.penalty_manager.feasible_share,
            penalty_time_warp=cost.time_warp,
            penalty_capacity=cost.capacity,
        )
