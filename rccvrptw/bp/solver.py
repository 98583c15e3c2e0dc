"""The runner of ``method="bp"``: what it supports, one run, and :func:`solve_bp`."""

from __future__ import annotations

import math
import time

from rccvrptw.bp.params import BpInfo, BpParams
from rccvrptw.bp.pricing import price_routes
from rccvrptw.bp.search import BranchAndPrice, peak_memory_mb, resident_memory_mb
from rccvrptw.compiled import announce_compile
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, evaluate, verified
from rccvrptw.methods import Context, PlanSearch
from rccvrptw.problem import ProblemData
from rccvrptw.progress import Column, ProgressTable
from rccvrptw.result import Result
from rccvrptw.schedule import infeasibility_reasons

__all__ = ["run_bp", "solve_bp", "supports_bp"]


def supports_bp(data: ProblemData) -> str | None:
    """``None`` when branch-and-price applies to ``data``, else why not (trips or mid-shift starts, delayed
    departures).

    Every uncertainty set (nominal, box, a budget ``Γ``: labels carry the ``G + 1`` departure
    layers of :mod:`rccvrptw.schedule`) and every weighted objective with departures at 0 is
    priced exactly (:mod:`rccvrptw.bp.costs`, :mod:`rccvrptw.bp.pricing`).
    """
    if not data.is_single_wave:
        return (
            "method 'bp' (branch-and-price) prices single trips from the depot at time 0, not tours of several "
            f"trips or vehicles starting mid-shift ({_fleet_plan(data)}); use method='milp' (formulation='trips', "
            "small instances) or method='enumerate' (tiny ones)"
        )
    if data.objective.delayed_departure:
        return (
            "method 'bp' (branch-and-price) prices routes that leave the depot at time 0, not delayed "
            "departures (objective.delayed_departure=True): a route's best departure is not a resource of "
            "its labelling; use method='enumerate' (tiny instances), or drop the delayed departure"
        )
    return None


def _fleet_plan(data: ProblemData) -> str:
    """``max_trips=3, vehicles starting mid-shift``: what makes ``data`` more than a single wave."""
    parts = []
    if data.max_trips > 1:
        parts.append(f"max_trips={data.max_trips}")
    if not all(st.is_default for st in data.starts):
        parts.append("vehicles starting mid-shift")
    return ", ".join(parts)


#: The columns of the progress table printed with ``display`` (or ``log=True``).
_COLUMNS = (
    Column("Nodes", 7, "d"),
    Column("Open", 6, "d"),
    Column("Columns", 8, "d"),
    Column("Bound", 12, ".4f"),
    Column("Incumbent", 12, ".4f"),
    Column("Gap", 8, "%"),
    Column("Time", 7, "s"),
)


def _display_table(data: ProblemData) -> ProgressTable:
    table = ProgressTable(_COLUMNS, every=1.0)
    table.say(f"bp: {data!r}")
    table.header()
    return table


def run_bp(data: ProblemData, params: BpParams, ctx: Context) -> Result:
    """Solve ``data`` by branch-and-price within ``ctx``'s deadline, from ``ctx.initial_solution``.

    The registry's runner: :func:`rccvrptw.solve` has already checked :func:`supports_bp`
    and screened the instance (:func:`solve_bp` does the same for direct calls).

    Returns
    -------
    Result
        ``method="bp"``, the plan re-checked by the evaluator, ``bound`` the least bound of
        the open nodes, :class:`~rccvrptw.bp.BpInfo` in ``info``.
    """
    t0 = time.perf_counter()
    start = ctx.initial_solution
    table = _display_table(data) if params.log or ctx.display else None
    announce_compile([price_routes], "the pricing kernels", "15 s", None if table is None else table.say)
    search = BranchAndPrice(data, params, ctx.deadline, start, table=table, plan_search=ctx.plan_search)
    status, bound = search.run()
    runtime = time.perf_counter() - t0
    if table is not None:
        search.progress(0, force=True)
        table.say(f"bp: {status} after {search.nodes} nodes in {runtime:.2f} s")
    info = _info(search, ctx, None if start is None else evaluate(data, start).objective)
    limit = _stopped(search, params, ctx)
    if search.incumbent is None:
        message = (
            "branch-and-price proved that no plan meets every window and capacity" + data.objective.limits_note()
            if status == "infeasible"
            else "stopped without finding a feasible plan" + limit
        )
        return Result(
            data=data,
            status=status,
            method="bp",
            solver="highs",
            bound=None if status == "infeasible" or not math.isfinite(bound) else bound,
            runtime_s=runtime,
            message=message,
            info=info,
        )
    ev = verified(data, search.incumbent, search.master_cost(search.incumbent), "branch-and-price")
    objective = ev.objective
    message = "" if status == "optimal" else limit.strip(" ()")
    return Result(
        data=data,
        status=status,
        method="bp",
        solver="highs",
        objective=objective,
        bound=min(bound, objective) if math.isfinite(bound) else None,
        runtime_s=runtime,
        solution=ev.solution,
        evaluation=ev,
        message=message,
        info=info,
    )


def _stopped(search: BranchAndPrice, params: BpParams, ctx: Context) -> str:
    """Why an unfinished search stopped, as `` (…)`` after a message (empty when it finished)."""
    reason = search.stop_reason
    if reason == "time limit" and ctx.time_limit is not None:
        return f" (time limit {ctx.time_limit:g} s reached)"
    if reason == "time limit":
        return " (deadline reached)"
    if reason == "master LP not solved":
        return f" (a restricted master LP was not solved to optimality: {search.lp_failure})"
    if reason == "memory limit":
        return f" (memory limit {params.memory_limit:g} MB reached: {resident_memory_mb():.0f} MB resident)"
    if reason == "label limit":
        return (
            f" (label limit: {search.master.label_limit_hits} pricing calls stopped at max_labels="
            f"{params.max_labels}, so their nodes' bounds are not proven)"
        )
    return ""


def _info(search: BranchAndPrice, ctx: Context, start_objective: float | None) -> BpInfo:
    m = search.master
    return BpInfo(
        nodes=search.nodes,
        columns=len(m.routes),
        root_bound=search.root_bound,
        root_time_s=search.root_time,
        bound_history=tuple(search.history),
        lp_solves=m.lp_solves,
        lp_time_s=m.lp_time,
        pricing_calls=m.pricing_calls,
        pricing_time_s=m.pricing_time,
        labels=m.labels,
        label_limit_hits=m.label_limit_hits,
        stop_reason=search.stop_reason,
        peak_memory_mb=peak_memory_mb(),
        cuts=len(m.cuts),
        subset_row_cuts=len(m.subset_rows),
        arcs_fixed=search.arcs_fixed,
        routes_enumerated=search.routes_enumerated,
        arcs=int(m.base_allowed.sum()),
        ng_size=m.ng_size,
        warm_start=ctx.warm_start,
        warm_start_objective=start_objective,
        plan_searches=search.plan_searches,
        plan_search_time_s=search.plan_search_time,
        plan_search_improvements=search.plan_search_improvements,
    )


def solve_bp(
    data: ProblemData,
    params: BpParams | None = None,
    *,
    time_limit: float | None = None,
    initial_solution: Solution | None = None,
    plan_search: PlanSearch | None = None,
) -> Result:
    """Solve ``data`` exactly by branch-and-price on the route-based set-partitioning model.

    The direct entry point (tests, studies); :func:`rccvrptw.solve` with ``method="bp"``
    adds warm starts and option checking.

    Parameters
    ----------
    data
        The instance: nominal, box or budget uncertainty, any fleet, with or without
        ``return_to_depot``, any objective whose routes leave the depot at 0 (weights, customer
        priorities, term limits).
    params
        Branch-and-price options (default :class:`~rccvrptw.bp.BpParams`).
    time_limit
        Seconds (``None``: no limit).
    initial_solution
        A plan used as the first incumbent and as columns.
    plan_search
        A heuristic to re-run from the incumbent (``BpParams.plan_search``; ``None``: none).

    Raises
    ------
    InputError
        For delayed departures (``objective.delayed_departure``; use ``method="enumerate"``)
        or an invalid time limit.

    References
    ----------
    Desrochers, Desrosiers & Solomon (1992); Baldacci, Mingozzi & Roberti (2011).
    """
    if time_limit is not None and not (
        isinstance(time_limit, int | float) and time_limit > 0 and math.isfinite(time_limit)
    ):
        raise InputError(f"time_limit: must be a positive number of seconds or None, got {time_limit!r}")
    if params is not None and not isinstance(params, BpParams):
        raise InputError(f"params: expected BpParams, got {type(params).__name__}")
    # What rccvrptw.solve checks before any runner: the set, then the quick screening.
    reason = supports_bp(data)
    if reason is not None:
        raise InputError(reason)
    reasons = infeasibility_reasons(data)
    if reasons:
        return Result(data=data, status="infeasible", method="bp", solver="highs", message="; ".join(reasons))
    ctx = Context.starting_now(
        time_limit,
        initial_solution=initial_solution,
        warm_start="given" if initial_solution is not None else "none",
        plan_search=plan_search,
    )
    return run_bp(data, params or BpParams(), ctx)
