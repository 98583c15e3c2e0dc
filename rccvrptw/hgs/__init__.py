"""Hybrid genetic search (Vidal 2012/2022) for the robust cumulative VRPTW, in numba.

Registered as ``method="hgs"`` (:data:`METHOD`); ``solve_hgs(data, ...)`` runs it directly.
Giant-tour chromosomes, an exact Bellman split into at most ``K`` routes, granular local
search (relocate, swap, 2-opt, 2-opt*, SWAP*) with move evaluation on the affected suffix of
a route, penalised time warp and capacity excess with adaptive penalties
(:class:`PenaltyManager`), feasible and infeasible sub-populations, biased fitness with
broken-pairs diversity, order crossover and repair (:class:`GeneticAlgorithm`). Tours of
several trips and vehicles starting mid-shift are searched as one route per vehicle with
reload markers between its trips ((:class:`Tours`)).
See ``docs/hgs.md``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution
from rccvrptw.hgs.genetic import GeneticAlgorithm, RunResult
from rccvrptw.hgs.instance import SearchInstance, Terms, Tours, search_instance
from rccvrptw.hgs.params import (
    HgsParams,
    NeighbourhoodParams,
    PenaltyParams,
    PopulationParams,
    SearchParams,
    SolveParams,
)
from rccvrptw.hgs.penalty import CostEvaluator, PenaltyManager
from rccvrptw.hgs.population import Individual, Population, broken_pairs_distance
from rccvrptw.hgs.search import LocalSearch, SearchMethod, Split
from rccvrptw.hgs.solver import DEFAULT_NO_IMPROVEMENT, HgsInfo, compile_kernels, run, supports
from rccvrptw.hgs.statistics import IterationRecord, Statistics
from rccvrptw.hgs.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement, StoppingCriterion
from rccvrptw.methods import Context, Method
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.schedule import infeasibility_reasons

__all__ = [
    "DEFAULT_NO_IMPROVEMENT",
    "METHOD",
    "CostEvaluator",
    "GeneticAlgorithm",
    "HgsInfo",
    "HgsParams",
    "Individual",
    "IterationRecord",
    "LocalSearch",
    "MaxIterations",
    "MaxRuntime",
    "MultipleCriteria",
    "NeighbourhoodParams",
    "NoImprovement",
    "PenaltyManager",
    "PenaltyParams",
    "Population",
    "PopulationParams",
    "RunResult",
    "SearchInstance",
    "SearchMethod",
    "SearchParams",
    "SolveParams",
    "Split",
    "Statistics",
    "StoppingCriterion",
    "Terms",
    "Tours",
    "broken_pairs_distance",
    "compile_kernels",
    "search_instance",
    "solve_hgs",
]

#: The method as registered in :data:`rccvrptw.methods.METHODS`.
METHOD = Method(
    name="hgs",
    params=HgsParams,
    run=run,
    supports=supports,
    exact=False,
    accepts_stop=True,
    accepts_initial_solution=True,
    description="hybrid genetic search (heuristic, any size; stops on a time limit or iteration criteria)",
)


def solve_hgs(
    data: ProblemData,
    *,
    time_limit: float | None = None,
    initial_solution: Solution | Iterable[Iterable[int]] | None = None,
    display: bool = False,
    **options: Any,
) -> Result:
    """Hybrid genetic search for the robust cumulative VRPTW, without the dispatcher.

    Parameters
    ----------
    data
        The instance; its uncertainty set (box ``ε`` or budget ``Γ``) is handled exactly.
    time_limit
        Seconds of search (the kernels' first-call compilation is not counted).
    initial_solution
        A plan (internal customer indices) inserted into the initial population; with tours
        (trips, mid-shift starts) a ``Solution(routes, vehicles=...)`` saying which vehicle
        drives each trip, unless the vehicles differ only by capacity.
    display
        Log progress at INFO level on ``rccvrptw.hgs.solver`` (about twice a second).
    **options
        Any field of :class:`HgsParams` (``seed``, ``max_iterations``,
        ``max_no_improvement``, ``callback``, ``min_pop_size``, ``num_neighbours``...).

    Returns
    -------
    Result
        Status ``feasible`` with the best plan found, checked by the evaluator (whose
        latency is the objective), ``no_solution``, or ``infeasible`` when
        :func:`rccvrptw.schedule.infeasibility_reasons` proves it; ``bound`` is ``None``;
        ``statistics`` is a :class:`Statistics`, ``info`` an :class:`HgsInfo`.

    References
    ----------
    T. Vidal (2022). Hybrid genetic search for the CVRP: open-source implementation and
    SWAP* neighborhood. Computers & Operations Research 140, 105643.
    T. Vidal, T. G. Crainic, M. Gendreau, C. Prins (2013). A hybrid genetic algorithm with
    adaptive diversity management for a large class of vehicle routing problems with
    time-windows. Computers & Operations Research 40(1).
    """
    if not isinstance(data, ProblemData):
        raise InputError(f"solve_hgs: expected ProblemData, got {type(data).__name__}")
    if time_limit is not None and not time_limit > 0:
        raise InputError(f"time_limit: must be a positive number of seconds, got {time_limit!r}")
    params = METHOD.make_params(**options)
    refused = supports(data)
    if refused is not None:
        raise InputError(refused)
    reasons = infeasibility_reasons(data)
    if reasons:
        return Result(data=data, status="infeasible", method="hgs", message="; ".join(reasons))
    start = None
    if initial_solution is not None:
        start = initial_solution if isinstance(initial_solution, Solution) else Solution(initial_solution)
    return run(data, params, Context.starting_now(time_limit, initial_solution=start, display=display))
