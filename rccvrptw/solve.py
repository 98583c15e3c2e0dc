"""``solve``: the one place that wires an instance, a method and its options together.

Methods are registered in :mod:`rccvrptw.methods` (``enumerate``, ``milp``, ``bp``, ``hgs``);
``method="auto"`` picks one for the instance (:func:`choose_method`). Options are checked
against the chosen method's parameters: one that does not apply is an error, never ignored.
Warm starts are resolved here, so that no solver imports another.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Iterable
from typing import Any

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.methods import Context, Method, PlanSearch, StoppingCriterion, get_method, method_names
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result
from rccvrptw.schedule import infeasibility_reasons

__all__ = [
    "AUTO_EXACT_LIMIT",
    "AUTO_HEURISTIC_TIME_LIMIT",
    "AUTO_TRIPS_EXACT_LIMIT",
    "HGS_WARM_START_FROM",
    "HGS_WARM_START_LONGEST",
    "HGS_WARM_START_PATIENCE",
    "HGS_WARM_START_SECONDS",
    "WARM_STARTS",
    "choose_method",
    "hgs_start_seconds",
    "solve",
]

log = logging.getLogger(__name__)

#: ``auto`` tries to prove instances up to this many customers; beyond, it runs HGS.
AUTO_EXACT_LIMIT = 150

#: With several trips or mid-shift starts, ``auto`` proves instances up to this many customers
#: (the trips MILP proves 8 in seconds, 10 in minutes: docs/formulations.md) and runs the
#: genetic search beyond.
AUTO_TRIPS_EXACT_LIMIT = 10
#: Seconds ``auto`` gives HGS when it is chosen and no time limit is set.
AUTO_HEURISTIC_TIME_LIMIT = 60.0
#: From this many customers on, ``warm_start="auto"`` starts exact methods from HGS, not from
#: the insertion heuristic (which is then often several percent above the optimum, e.g. 10 %
#: on a 50-customer instance without windows). Below, HGS costs more than it saves: the
#: seed study's instances (at most 45 customers) are proven fastest from the insertion start.
HGS_WARM_START_FROM = 50

#: Seconds of an HGS warm start on a short time limit: at most this and a tenth of the limit
#: (:func:`hgs_start_seconds`); it also stops after :data:`HGS_WARM_START_PATIENCE` iterations
#: without improvement.
HGS_WARM_START_SECONDS = 2.0
#: Seconds of an HGS warm start on a long time limit: a twentieth of the limit up to this (a
#: 60 s start on a one-hour limit: on CMT3 the search reaches 4127 in 2 s, 4045.42 in 60 s).
HGS_WARM_START_LONGEST = 60.0
#: The HGS warm start also stops after this many iterations without improvement.
HGS_WARM_START_PATIENCE = 1000

#: Named sources of an initial plan (besides ``None`` and a :class:`Solution`).
WARM_STARTS = ("auto", "construct", "hgs", "none")


def choose_method(data: ProblemData) -> tuple[str, str]:
    """The method ``auto`` uses for ``data``, and why.

    Branch-and-price where it applies (nominal, box and budget sets, single waves, departures
    at 0), the MILP where only it does (what ``bp``'s ``supports`` refuses: delayed departures go
    to the strong formulation, several trips or mid-shift starts to the trips formulation), both
    up to :data:`AUTO_EXACT_LIMIT` customers (:data:`AUTO_TRIPS_EXACT_LIMIT` with trips or
    starts); the hybrid genetic search
    beyond, with a time limit. Each method's ``supports`` decides what it honours (an
    objective, an uncertainty set); beyond the exact methods' size an instance the genetic
    search cannot take is an :class:`InputError` saying why.
    """
    n = data.num_customers
    if not data.is_single_wave and n > AUTO_TRIPS_EXACT_LIMIT and get_method("hgs").supports(data) is None:
        return "hgs", (
            f"{n} customers with trips or mid-shift starts, beyond the trips MILP's {AUTO_TRIPS_EXACT_LIMIT}: "
            "hybrid genetic search"
        )
    if n > AUTO_EXACT_LIMIT:
        reason = get_method("hgs").supports(data)
        if reason is not None:
            raise InputError(
                f"{data.name!r}: {n} customers, beyond the exact methods' {AUTO_EXACT_LIMIT}, and {reason}"
            )
        return "hgs", f"{n} customers, beyond the exact methods' {AUTO_EXACT_LIMIT}: hybrid genetic search"
    bp = get_method("bp")
    reason = bp.supports(data)
    if reason is None:
        return "bp", f"branch-and-price ({n} customers, {data.uncertainty.describe()} set)"
    model = "strong MILP" if data.is_single_wave else "trips MILP"
    return "milp", f"{model}, since branch-and-price does not apply: {reason}"


def solve(
    data: ProblemData,
    method: str = "auto",
    params: Any = None,
    stop: StoppingCriterion | None = None,
    *,
    time_limit: float | None = None,
    warm_start: str | Solution | None = "auto",
    initial_solution: Solution | Iterable[Iterable[int]] | None = None,
    display: bool = False,
    **options: Any,
) -> Result:
    """Solve an RCCVRPTW instance.

    Parameters
    ----------
    data
        The instance; its ``uncertainty`` defines the set the plan must be robust to.
    method
        ``"auto"`` (default: see :func:`choose_method`), ``"bp"`` (branch-and-price),
        ``"milp"`` (a Pyomo model, HiGHS by default), ``"hgs"`` (hybrid genetic search) or
        ``"enumerate"`` (tiny instances); any name registered with
        :func:`rccvrptw.methods.register_method`.
    params
        The method's parameters object (e.g. :class:`rccvrptw.milp.MilpParams`); ``options``
        override its fields.
    stop
        A stopping criterion (``rccvrptw.hgs.MaxIterations(...)`` etc.), for methods that
        take one (HGS).
    time_limit
        Seconds for the whole solve (warm start included); ``None`` for no limit.
    warm_start
        Initial plan of a method that takes one: ``"auto"`` (default; the insertion heuristic,
        or HGS from :data:`HGS_WARM_START_FROM` customers on and for several trips or mid-shift
        starts; none for the seed MILP),
        ``"construct"``, ``"hgs"``, ``"none"``/``None``, or a :class:`Solution`.
    initial_solution
        A plan (internal customer indices) to start from; takes precedence over ``warm_start``.
    display
        Report progress.
    **options
        Fields of the method's parameters (``formulation``, ``gap``, ``threads``, ``seed``,
        ``max_iterations``...). An option the method does not have is an error.

    Returns
    -------
    Result
        Status, objective, bound, gap, wall time, the evaluated plan and typed
        method information (``Result.info``).

    Raises
    ------
    InputError
        For an unknown method or option, an option that does not apply, or an instance the
        method cannot solve (the message says which method can).
    """
    if not isinstance(data, ProblemData):
        raise InputError(f"solve: expected ProblemData, got {type(data).__name__}")
    if time_limit is not None and not (isinstance(time_limit, int | float) and time_limit > 0):
        raise InputError(f"time_limit: must be a positive number of seconds, got {time_limit!r}")
    t0 = time.perf_counter()
    note = ""
    if method == "auto":
        if params is not None or options:
            given = sorted(options) + (["params"] if params is not None else [])
            raise InputError(
                f"option(s) {', '.join(given)} need an explicit method: method='auto' chooses its own; "
                f"pass method= one of {', '.join(method_names())}"
            )
        method, note = choose_method(data)
        if method == "hgs" and time_limit is None and stop is None:
            time_limit = AUTO_HEURISTIC_TIME_LIMIT
        log.info("auto: %s (%s)", method, note)
    chosen = get_method(method)
    method_params = chosen.make_params(params, **options)
    _check_applicable(chosen, stop, warm_start, initial_solution)
    reason = chosen.supports(data)
    if reason is not None:
        raise InputError(reason)
    screened = infeasibility_reasons(data)
    if screened:
        return Result(
            data=data,
            status="infeasible",
            method=chosen.name,
            runtime_s=time.perf_counter() - t0,
            message="; ".join(screened),
        )
    # The clock of the time limit starts once the method is loaded (importing a solver is
    # setup, like compiling its kernels): the warm start counts, the import does not.
    t_limit = time.perf_counter()
    start, label = _initial_plan(data, chosen, method_params, warm_start, initial_solution, time_limit)
    remaining = None if time_limit is None else max(1e-3, time_limit - (time.perf_counter() - t_limit))
    # HGS's kernels are compiled once the warm start ran it: the exact method may re-run it
    searcher = _hgs_plan_search(data) if label == "hgs" and chosen.accepts_plan_search else None
    ctx = Context.starting_now(
        remaining, initial_solution=start, warm_start=label, stop=stop, display=display, plan_search=searcher
    )
    result = chosen.run(data, method_params, ctx)
    if result.solution is not None and result.evaluation is None:
        result = dataclasses.replace(result, evaluation=evaluate(data, result.solution))
    total = time.perf_counter() - t0
    message = result.message if not note else (f"{result.message}; " if result.message else "") + f"auto chose {note}"
    return dataclasses.replace(result, runtime_s=max(result.runtime_s, total), message=message)


def _check_applicable(
    method: Method,
    stop: StoppingCriterion | None,
    warm_start: str | Solution | None,
    initial_solution: Solution | Iterable[Iterable[int]] | None,
) -> None:
    if stop is not None and not method.accepts_stop:
        raise InputError(f"stop: method {method.name!r} takes no stopping criterion; use time_limit")
    if not method.accepts_initial_solution:
        if initial_solution is not None:
            raise InputError(f"initial_solution: method {method.name!r} does not start from a plan")
        if warm_start not in ("auto", None, "none"):
            raise InputError(f"warm_start: method {method.name!r} does not start from a plan")
    if isinstance(warm_start, Solution) or warm_start is None:
        return
    if not isinstance(warm_start, str) or warm_start not in WARM_STARTS:
        raise InputError(
            f"warm_start {warm_start!r}: unknown; use one of {', '.join(repr(w) for w in WARM_STARTS)}, "
            "None or a Solution"
        )


def _initial_plan(
    data: ProblemData,
    method: Method,
    params: Any,
    warm_start: str | Solution | None,
    initial_solution: Solution | Iterable[Iterable[int]] | None,
    time_limit: float | None,
) -> tuple[Solution | None, str]:
    """Resolve ``warm_start`` / ``initial_solution`` into a plan and a label for reports."""
    if not method.accepts_initial_solution:
        return None, "none"
    if initial_solution is not None:
        plan = initial_solution if isinstance(initial_solution, Solution) else Solution(initial_solution)
        return plan, "given"
    if isinstance(warm_start, Solution):
        return warm_start, "given"
    if warm_start is None or warm_start == "none":
        return None, "none"
    if warm_start == "auto":
        if method.name == "hgs" or getattr(params, "formulation", None) == "seed":
            return None, "none"  # HGS builds its own population; the seed model is kept as published
        if not data.is_single_wave:
            # the insertion heuristic plans one trip per vehicle from the depot; HGS over tours is
            # worth its compile only where the exact method needs a start
            large = data.num_customers >= HGS_WARM_START_FROM and get_method("hgs").supports(data) is None
            return _hgs_start(data, time_limit) if large else (None, "none")
        warm_start = "hgs" if data.num_customers >= HGS_WARM_START_FROM else "construct"
    if warm_start == "construct":
        if not data.is_single_wave:
            raise InputError(
                "warm_start 'construct': the insertion heuristic plans one trip per vehicle, every vehicle at the "
                "depot at time 0; use warm_start='hgs', 'none' or a Solution for trips and mid-shift starts"
            )
        from rccvrptw.construct import construct

        budget = 2.0 if time_limit is None else max(0.05, min(2.0, 0.1 * time_limit))
        return construct(data, time_limit=budget), "construct"
    reason = get_method("hgs").supports(data)
    if reason is not None and not data.objective.delayed_departure:
        raise InputError(f"warm_start 'hgs': {reason}")
    return _hgs_start(data, time_limit)


def hgs_start_seconds(time_limit: float) -> float:
    """Seconds of an HGS warm start within ``time_limit``: ``max(min(2, T/10), min(60, T/20))``, at least 0.1."""
    short = min(HGS_WARM_START_SECONDS, 0.1 * time_limit)
    long = min(HGS_WARM_START_LONGEST, 0.05 * time_limit)
    return max(0.1, short, long)


def _hgs_problem(data: ProblemData) -> ProblemData | None:
    """The instance HGS plans for an exact method's start (``None``: HGS cannot plan for it).

    HGS honours every objective but delayed departures: for those, its plan with every route
    leaving at 0 serves (feasible with the best departures too).
    """
    reason = get_method("hgs").supports(data)
    if reason is None:
        return data
    if not data.objective.delayed_departure:
        return None  # e.g. term limits: the exact method starts without a plan
    return data.replace(objective=dataclasses.replace(data.objective, delayed_departure=False))


def _hgs_best(problem: ProblemData, params: Any, seconds: float, plan: Solution | None = None) -> Solution | None:
    """The best feasible plan of an HGS run of ``seconds`` (from ``plan`` when given), or ``None``."""
    res = get_method("hgs").run(problem, params, Context.starting_now(seconds, initial_solution=plan))
    return res.solution if res.solution is not None and res.is_feasible() else None


def _hgs_start(data: ProblemData, time_limit: float | None) -> tuple[Solution | None, str]:
    """A short HGS run as the warm start (its best feasible plan, or none)."""
    limit = HGS_WARM_START_SECONDS if time_limit is None else hgs_start_seconds(time_limit)
    params = get_method("hgs").make_params(seed=0, max_no_improvement=HGS_WARM_START_PATIENCE)
    problem = _hgs_problem(data)
    if problem is None:
        return None, "none"
    return _hgs_best(problem, params, limit), "hgs"


def _hgs_plan_search(data: ProblemData) -> PlanSearch | None:
    """HGS from a given plan, for an exact method to re-run from its incumbents (see :class:`PlanSearch`)."""
    problem = _hgs_problem(data)
    if problem is None:
        return None
    hgs = get_method("hgs")

    def search(plan: Solution, seconds: float, seed: int) -> Solution | None:
        return _hgs_best(problem, hgs.make_params(seed=seed), seconds, plan)

    return search
