"""The runner of ``method="hgs"``: stopping, compilation, the genetic algorithm, the checked result."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rccvrptw.compiled import announce_compile
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, assign_vehicles, verified
from rccvrptw.hgs import kernels
from rccvrptw.hgs.construction import nearest_feasible_routes
from rccvrptw.hgs.genetic import GeneticAlgorithm, RunResult
from rccvrptw.hgs.instance import DELAYED_DEPARTURE, SearchInstance, route_state, search_instance, workspace
from rccvrptw.hgs.params import HgsParams
from rccvrptw.hgs.penalty import CostEvaluator, PenaltyManager
from rccvrptw.hgs.population import Individual, Population
from rccvrptw.hgs.search import LocalSearch, individual
from rccvrptw.hgs.statistics import IterationRecord
from rccvrptw.hgs.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement
from rccvrptw.methods import Context, StoppingCriterion
from rccvrptw.objective import Objective
from rccvrptw.problem import ProblemData, VehicleStart
from rccvrptw.progress import Column, ProgressTable
from rccvrptw.result import Result

__all__ = ["DEFAULT_NO_IMPROVEMENT", "HgsInfo", "compile_kernels", "run", "supports"]

log = logging.getLogger(__name__)

#: Iterations without improvement used when no stopping criterion is given.
DEFAULT_NO_IMPROVEMENT = 2000

#: Seconds between two progress lines with ``display``.
_DISPLAY_EVERY = 0.5

_COMPILE_TIME: list[float] = []
_WEIGHTED_COMPILE_TIME: list[float] = []
_TOURS_COMPILE_TIME: list[float] = []


@dataclass(frozen=True)
class HgsInfo:
    """What a hybrid genetic search run reports besides its plan (``Result.info``).

    Attributes
    ----------
    compile_s
        Seconds spent compiling (or loading) the kernels; not part of the time limit.
    iterations
        Offspring generated after the initial population.
    time_to_best_s
        Seconds of search until the returned plan's cost was first reached.
    time_to_feasible_s
        Seconds of search until the first feasible plan (``nan`` if none).
    improvements
        ``(seconds of search, objective)`` each time the best feasible plan improved, from the
        initial population on: the objective reached by any time, without a callback.
    local_searches, local_search_time_s
        Local searches run (initial population and repairs included) and their time.
    move_evaluations, move_evaluations_per_s
        Moves evaluated by the local search, in total and per second of local search.
    seed
        The seed of the run.
    """

    compile_s: float
    iterations: int
    time_to_best_s: float
    time_to_feasible_s: float
    improvements: tuple[tuple[float, float], ...]
    local_searches: int
    local_search_time_s: float
    move_evaluations: int
    move_evaluations_per_s: float
    seed: int


def supports(data: ProblemData) -> str | None:
    """HGS handles nominal, box and budget uncertainty, any fleet, tours and every weighted objective.

    Every term of :class:`~rccvrptw.objective.Objective` is evaluated by the kernels as the
    evaluator defines it, for single trips from the depot at 0 and for tours of several trips
    from mid-shift starts (``max_trips``, reload times, shift ends, ``starts``); delayed
    departures are refused (routes leave when their vehicle can), and so are term limits
    (``Objective.limits``).
    """
    if data.objective.delayed_departure:
        return DELAYED_DEPARTURE
    if data.objective.limits:
        return (
            f"method 'hgs' optimises weighted terms, not term limits ({data.objective.describe()}): "
            "a limit is a constraint its penalties do not model; use method='bp' or 'milp' "
            "(exact, under 150 customers), or weigh the term instead"
        )
    return None


# ---------------------------------------------------------------------- compilation


def compile_kernels(
    announce: Callable[[str], None] | None = None, *, weighted: bool = False, tours: bool = False
) -> float:
    """Compile (or load from numba's cache) every kernel on a tiny instance; seconds spent.

    The first call in a process pays the cost; later calls return 0. The search's time
    accounting starts after this. When the kernels are not cached yet, the wait is announced
    through ``announce`` (see :func:`rccvrptw.compiled.announce_compile`). ``weighted``
    prepares the kernels' variant for objectives other than the seed's instead
    (:class:`~rccvrptw.hgs.instance.SearchInstance` ``composite``), compiled separately so that
    the seed's search keeps its plain loops. ``tours`` prepares the variant for tours of several
    trips and mid-shift starts (``inst.tours``), compiled separately again.
    """
    done = _TOURS_COMPILE_TIME if tours else _WEIGHTED_COMPILE_TIME if weighted else _COMPILE_TIME
    if done:
        return 0.0
    dispatchers: tuple[object, ...] = (kernels.local_search, kernels.split, nearest_feasible_routes)
    if tours:  # as for the weighted twins, the tour kernels' cache says whether the variant is compiled
        dispatchers = (kernels.local_search, kernels.split_tours, kernels._update_route_tours)
    elif weighted:  # the twins exist only in the weighted variant: their cache says whether it is compiled
        dispatchers += (kernels._eval_mod_weighted, kernels._update_route_weighted, kernels._split_from_weighted)
    what = (
        "the search kernels for tours"
        if tours
        else "the search kernels for weighted objectives"
        if weighted
        else "the search kernels"
    )
    announce_compile(dispatchers, what, "three minutes" if tours else "a minute", announce)
    t0 = time.perf_counter()
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [0.0, 2.0], [1.0, 1.0]])
    tiny = ProblemData.from_coordinates(
        pts, ready=[0, 0, 1, 0, 0], due=[50, 9, 9, 9, 9], capacity=[3, 2], epsilon=0.5, budget=1
    )
    if weighted or tours:
        tiny = tiny.replace(objective=Objective(latency=1, idle=1, distance=1, duration=1))
    if tours:
        row = np.array([1.0, 0.5, 1.0, 2.0, 1.0])
        away = VehicleStart(time=1.0, travel_time=row, deviation=np.full(5, 0.5), onboard=(1,))
        tiny = tiny.replace(max_trips=2, reload_time=0.5, starts=[away, VehicleStart()])
    _exercise(search_instance(tiny), CostEvaluator(1.0, 1.0))
    elapsed = time.perf_counter() - t0
    done.append(elapsed)
    log.debug("hgs kernels ready in %.2f s", elapsed)
    if announce is not None and elapsed >= 1.0:
        announce(f"search kernels ready in {elapsed:.1f} s")
    return elapsed


def _exercise(inst: SearchInstance, cost: CostEvaluator) -> None:
    """Call every kernel a run calls once (with the argument types of a real run).

    ``eval_move`` and ``route_penalised_cost`` serve the tests only, and compile on their first call.
    """
    st, ws = route_state(inst), workspace(inst)
    tour = np.arange(1, inst.num_customers + 1, dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    if inst.tours is not None:
        routes = np.zeros(inst.num_customers + inst.num_slots * inst.markers, dtype=np.int64)
        kernels.split_tours(inst, tour, cost, 1.5, routes, rlen)
        kernels.plan_totals(inst, routes, rlen, cost)
        kernels.local_search(inst, st, ws, routes, rlen, tour.copy(), cost, 8, -1)
        return
    kernels.split(inst, tour, cost, 1.5, rlen)
    kernels.plan_totals(inst, tour, rlen, cost)
    kernels.local_search(inst, st, ws, tour, rlen, tour.copy(), cost, 8, -1)
    kernels.ox_crossover(tour, tour[::-1].copy(), 1, 2, np.zeros_like(tour))
    nearest_feasible_routes(inst, np.zeros(inst.num_customers + 1), 0.1, inst.num_slots, tour, rlen)


# ---------------------------------------------------------------------- the run


def run(data: ProblemData, params: HgsParams, ctx: Context) -> Result:
    """Run the hybrid genetic search on ``data`` (the registry's runner for ``"hgs"``).

    The time limit (``ctx.time_limit``/``ctx.deadline``) starts after the kernels are
    compiled; it, ``ctx.stop`` and ``params.max_iterations``/``max_no_improvement``
    combine (the first met stops the search).
    """
    table = _display_table(data) if ctx.display else None
    compile_s = compile_kernels(
        announce=None if table is None else table.say, weighted=not data.latency_only, tours=not data.is_single_wave
    )
    deadline = _deadline(ctx, compile_s)
    stop = _stopping(params, ctx, deadline)
    components = params.components
    rng = np.random.default_rng(int(params.seed))
    inst = search_instance(data, components.neighbourhood)
    penalties = PenaltyManager.for_instance(inst, components.penalty)
    hood = components.neighbourhood
    search = LocalSearch(inst, rng, hood.swap_star, partners=hood.swap_star_routes, deadline=deadline)
    initial = [] if ctx.initial_solution is None else [_from_solution(data, inst, ctx.initial_solution, penalties)]
    ga = GeneticAlgorithm(inst, components, rng, Population(components.population), penalties, search, initial)
    if table is not None:
        pop = components.population
        table.say(
            f"building the initial population ({len(initial) + pop.initial_size_factor * pop.min_pop_size} plans)"
        )
    outcome = ga.run(stop, deadline=deadline, callback=_callback(params.callback, table))
    info = HgsInfo(
        compile_s=compile_s,
        iterations=outcome.iterations,
        time_to_best_s=outcome.time_to_best_s,
        time_to_feasible_s=outcome.improvements[0][0] if outcome.improvements else math.nan,
        improvements=outcome.improvements,
        local_searches=search.calls,
        local_search_time_s=search.time_s,
        move_evaluations=search.move_evaluations,
        move_evaluations_per_s=search.move_evaluations / search.time_s if search.time_s > 0 else math.nan,
        seed=int(params.seed),
    )
    outcome.statistics.move_evaluations = info.move_evaluations
    outcome.statistics.local_search_time_s = info.local_search_time_s
    result = _result(data, inst, outcome, info)
    if table is not None:
        _report_end(table, outcome, result)
    return result


def _deadline(ctx: Context, compile_s: float) -> float:
    """When the search must stop: the context's deadline moved past the compilation."""
    deadline = ctx.deadline + compile_s
    if ctx.time_limit is not None:
        deadline = min(deadline, time.perf_counter() + ctx.time_limit)
    return deadline


def _stopping(params: HgsParams, ctx: Context, deadline: float) -> StoppingCriterion:
    criteria: list[StoppingCriterion] = []
    if math.isfinite(deadline):
        criteria.append(MaxRuntime.until(deadline))
    if ctx.stop is not None:
        criteria.append(ctx.stop)
    if params.max_iterations is not None:
        criteria.append(MaxIterations(params.max_iterations))
    if params.max_no_improvement is not None:
        criteria.append(NoImprovement(params.max_no_improvement))
    if not criteria:
        criteria.append(NoImprovement(DEFAULT_NO_IMPROVEMENT))
    return MultipleCriteria(criteria)


#: The columns of the progress table printed with ``display``.
_COLUMNS = (
    Column("Iters", 7, "d"),
    Column("Time", 7, "s"),
    Column("Feas", 5, "d"),
    Column("Avg feas", 11, ".1f"),
    Column("Infeas", 6, "d"),
    Column("Avg infeas", 11, ".1f"),
    Column("Best", 11, ".2f"),
    Column("Pen tw", 7, ".3g"),
    Column("Pen cap", 7, ".3g"),
)


def _display_table(data: ProblemData) -> ProgressTable:
    """The progress table of a run on ``data``, its title printed."""
    table = ProgressTable(_COLUMNS, every=_DISPLAY_EVERY)
    table.say(f"hgs: {data!r}")
    return table


def _callback(
    user: Callable[[IterationRecord], None] | None, table: ProgressTable | None
) -> Callable[[IterationRecord], None] | None:
    """The user's callback, plus a row of ``table`` about twice a second (when displaying)."""
    if table is None:
        return user
    table.header()

    def progress(rec: IterationRecord) -> None:
        if user is not None:
            user(rec)
        if table.due():
            table.row(_row(rec))

    return progress


def _row(rec: IterationRecord) -> tuple[object, ...]:
    return (
        rec.iteration,
        rec.runtime_s,
        rec.num_feasible,
        rec.feasible_avg_cost,
        rec.num_infeasible,
        rec.infeasible_avg_cost,
        rec.best_cost,
        rec.penalty_time_warp,
        rec.penalty_capacity,
    )


def _report_end(table: ProgressTable, outcome: RunResult, result: Result) -> None:
    """The last row and one closing line."""
    if outcome.statistics.records:
        table.row(_row(outcome.statistics.records[-1]), force=True)
    best = "no feasible plan" if result.objective is None else f"best {result.objective:.4f}"
    table.say(f"hgs: {outcome.iterations} iterations in {outcome.runtime_s:.2f} s; {best}")


def _from_solution(
    data: ProblemData, inst: SearchInstance, solution: Solution, penalties: PenaltyManager
) -> Individual:
    """The individual of a given plan (routes matched to vehicle slots by load; with tours, by its vehicles)."""
    routes = [list(r) for r in solution.routes]
    if sorted(c for r in routes for c in r) != list(data.customers):
        raise InputError("initial_solution: must visit every customer exactly once (internal indices 1..n)")
    if inst.tours is not None:
        return _tours_from_solution(data, inst, solution, penalties)
    if len(routes) > inst.num_slots:
        raise InputError(f"initial_solution: {len(routes)} routes but only {inst.num_slots} usable vehicles")
    vehicles = assign_vehicles(data, [float(data.demand[r].sum()) for r in routes])
    slot_of = {int(v): k for k, v in enumerate(inst.vehicle.tolist())}
    by_slot: dict[int, list[int]] = {}
    free = list(range(inst.num_slots))
    for r, v in zip(routes, vehicles):
        k = slot_of.get(v, free[0])
        by_slot[k] = r
        free.remove(k)
    tour = np.array([c for k in range(inst.num_slots) for c in by_slot.get(k, [])], dtype=np.int64)
    rlen = np.array([len(by_slot.get(k, [])) for k in range(inst.num_slots)], dtype=np.int64)
    return individual(inst, tour, rlen, penalties.cost_evaluator())


def _tours_from_solution(
    data: ProblemData, inst: SearchInstance, solution: Solution, penalties: PenaltyManager
) -> Individual:
    """The individual of a given plan with tours: each vehicle's trips on its slot, separated by markers.

    A plan without ``vehicles`` is accepted when the fleet is interchangeable (every route is
    then one vehicle's only trip, matched by load). Rules of trips and parcels on board are the
    search's to restore: a plan breaking them starts as an infeasible individual.
    """
    if solution.vehicles is None:
        if not data.interchangeable:
            raise InputError(
                "initial_solution: the vehicles differ (starts, parcels on board, reload times or shift ends); "
                "say which vehicle drives each route (Solution(routes, vehicles=...))"
            )
        if solution.num_routes > data.num_vehicles:
            raise InputError(
                f"initial_solution: {solution.num_routes} routes but only {data.num_vehicles} vehicles "
                "(give vehicles=... for several trips per vehicle)"
            )
        owners = assign_vehicles(data, [float(data.demand[list(r)].sum()) for r in solution.routes])
        solution = Solution(solution.routes, owners)
    tours = solution.tours(data.num_vehicles)
    for v, trips in enumerate(tours):
        if len(trips) > data.max_trips:
            raise InputError(
                f"initial_solution: vehicle {v} drives {len(trips)} trips, more than max_trips={data.max_trips}"
            )
    markers = inst.markers
    tour: list[int] = []
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    for k, v in enumerate(inst.vehicle.tolist()):
        route: list[int] = []
        for t, trip in enumerate(tours[v]):
            route += ([0] if t else []) + list(trip)
        route += [0] * (markers - max(0, len(tours[v]) - 1))
        tour += route
        rlen[k] = len(route)
    return individual(inst, np.array(tour, dtype=np.int64), rlen, penalties.cost_evaluator())


def _plan(inst: SearchInstance, ind: Individual) -> Solution:
    """The plan of an individual: its routes, and with tours which vehicle drives each trip."""
    if inst.tours is None:
        return Solution(ind.routes())
    trips = ind.trips()
    return Solution([trip for _, trip in trips], [int(inst.vehicle[slot]) for slot, _ in trips])


def _result(data: ProblemData, inst: SearchInstance, outcome: RunResult, info: HgsInfo) -> Result:
    """The best plan the evaluator accepts (re-checked through :func:`rccvrptw.evaluate.verified`)."""
    none_found = Result(
        data=data,
        status="no_solution",
        method="hgs",
        runtime_s=outcome.runtime_s,
        message=f"no feasible solution found in {info.iterations} iterations",
        statistics=outcome.statistics,
        info=info,
    )
    best = outcome.best
    for cand in ([best] if best is not None else []) + [m for m in outcome.feasible if m is not best]:
        ev = verified(data, _plan(inst, cand), cand.objective, "hgs", feasible=False)
        if ev.feasible:
            return dataclasses.replace(
                none_found,
                status="feasible",
                objective=ev.objective,
                solution=ev.solution,
                evaluation=ev,
                message=f"stopping criterion met after {info.iterations} iterations",
            )
    return none_found
