"""``method="milp"``: MILP formulations of the RCCVRPTW, built with Pyomo and solved by HiGHS by default.

``FORMULATIONS`` maps a formulation name to its builder ``ProblemData -> BuiltModel``:
``"strong"`` (the default for single-wave data; any uncertainty set and fleet), ``"seed"``
(the seed paper's model, box uncertainty only), the ablations of the strong model and
``"trips"`` (the default for several trips per vehicle or vehicles starting mid-shift). The method is
registered as :data:`METHOD`; :func:`solve_milp` is the direct entry point (tests, studies).
Branch-and-price is a method of its own (``method="bp"``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution
from rccvrptw.methods import Context, Method
from rccvrptw.milp.base import (
    AUTO_FORMULATION,
    FORMULATION_NAMES,
    BuiltModel,
    MilpInfo,
    MilpParams,
    ModelSize,
    choose_formulation,
    solve_built,
)
from rccvrptw.milp.seed import build_seed_model, seed_supports
from rccvrptw.milp.strong import (
    build_strong_bigm_model,
    build_strong_model,
    build_strong_plain_model,
    build_strong_position_model,
)
from rccvrptw.milp.trips import build_trips_model, trips_supports
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result

__all__ = [
    "FORMULATIONS",
    "METHOD",
    "BuiltModel",
    "MilpInfo",
    "MilpParams",
    "ModelSize",
    "build_model",
    "solve_milp",
    "supports",
]

FORMULATIONS: dict[str, Callable[[ProblemData], BuiltModel]] = {
    "strong": build_strong_model,
    "seed": build_seed_model,
    "strong-bigm": build_strong_bigm_model,
    "strong-pos": build_strong_position_model,
    "strong-plain": build_strong_plain_model,
    "trips": build_trips_model,
}
assert tuple(FORMULATIONS) == FORMULATION_NAMES, "MilpParams validates against FORMULATION_NAMES"

#: The least time handed to the solver once the model is built (it must return the MIP start).
_MIN_SOLVER_SECONDS = 0.01


def build_model(data: ProblemData, formulation: str = AUTO_FORMULATION) -> BuiltModel:
    """Build the Pyomo model of ``data`` in the named formulation (``"auto"``: strong or trips).

    Raises
    ------
    InputError
        For an unknown formulation, or one that cannot represent ``data`` (the seed model
        and a budget, or an objective other than the seed's; any but ``"trips"`` and several
        trips or mid-shift starts; ``"trips"`` and delayed departures).
    """
    MilpParams(formulation=formulation)  # the one check of the name
    name = choose_formulation(data, formulation)
    _check_formulation(data, name)
    return FORMULATIONS[name](data)


def _check_formulation(data: ProblemData, name: str) -> None:
    """Raise the reason why formulation ``name`` cannot represent ``data``, if any."""
    reason = seed_supports(data) if name == "seed" else trips_supports(data) if name == "trips" else None
    if reason is not None:
        raise InputError(reason)


def supports(data: ProblemData) -> str | None:
    """Every instance has a MILP: the strong formulation (single waves) or the trips formulation (the rest).

    The strong model and its ablations honour every uncertainty set, fleet and term of the
    objective (priority-weighted latency, idle time, distance, duration) and delayed
    departures, for one trip per vehicle from the depot at time 0; the trips model
    (:mod:`rccvrptw.milp.trips`) every term and limit for several trips and mid-shift starts
    (delayed departures need single-wave data). The formulations' own limits depend on the
    parameters and are checked by the runner (:func:`rccvrptw.milp.base.choose_formulation`,
    :func:`rccvrptw.milp.seed.seed_supports`, :func:`rccvrptw.milp.trips.trips_supports`).
    """
    return None


def run(data: ProblemData, params: MilpParams, ctx: Context) -> Result:
    """The runner of ``method="milp"``: build the model, solve it with the context's limits and start.

    Raises
    ------
    InputError
        When the formulation cannot represent ``data`` (the seed model and a budget, or an
        objective other than the seed's; any but ``"trips"`` and several trips or mid-shift
        starts; ``"trips"`` and delayed departures).
    """
    name = choose_formulation(data, params.formulation)
    _check_formulation(data, name)
    if ctx.display and not params.log:  # progress is the solver's own log, on stdout
        params = dataclasses.replace(params, log=True)
    if (data.objective.limits or name == "trips") and params.solver == "highs":
        # the trips model chains departures through big-M rows: a leak would move later trips
        params = _tight_integrality(params)
    t0 = time.perf_counter()
    built = FORMULATIONS[name](data)
    build_time = time.perf_counter() - t0
    return solve_built(
        data,
        built,
        params,
        time_limit=_solver_time_limit(ctx, build_time),
        initial_solution=ctx.initial_solution,
        warm_start=ctx.warm_start,
        build_time=build_time,
    )


#: HiGHS's integrality tolerance under term limits: a binary within 1e-6 of 1 lets a big-M row
#: (``z_j ≥ sn_j − u_j (1 − x_j0)``) slip by ``u_j · 1e-6``, enough to break a limit's row.
_LIMIT_INTEGRALITY_TOLERANCE = 1e-10


def _tight_integrality(params: MilpParams) -> MilpParams:
    """``params`` with HiGHS's ``mip_feasibility_tolerance`` at :data:`_LIMIT_INTEGRALITY_TOLERANCE` unless set."""
    options = dict(params.solver_options or {})
    options.setdefault("mip_feasibility_tolerance", _LIMIT_INTEGRALITY_TOLERANCE)
    return dataclasses.replace(params, solver_options=options)


def _solver_time_limit(ctx: Context, build_time: float) -> float | None:
    """Seconds left for the solver once the model is built (``None``: no limit)."""
    left = math.inf
    if ctx.time_limit is not None:
        left = ctx.time_limit - build_time
    if math.isfinite(ctx.deadline):
        left = min(left, ctx.deadline - time.perf_counter())
    return None if math.isinf(left) else max(left, _MIN_SOLVER_SECONDS)


def solve_milp(
    data: ProblemData,
    params: MilpParams | None = None,
    *,
    time_limit: float | None = None,
    initial_solution: Solution | None = None,
) -> Result:
    """Build and solve the MILP of ``data``; the incumbent is re-checked by the evaluator.

    Parameters
    ----------
    data
        The instance.
    params
        Formulation, solver, gap, threads, log (default ``MilpParams()``: the strong
        model on HiGHS).
    time_limit
        Seconds for building and solving (``None``: no limit).
    initial_solution
        A feasible plan handed to the solver as a MIP start (``Result.info.warm_start`` is
        then ``"given"``); the result is never worse than it.
    """
    if time_limit is not None and (
        isinstance(time_limit, bool) or not isinstance(time_limit, int | float) or not 0 < time_limit < math.inf
    ):
        raise InputError(f"time_limit: must be a positive number of seconds or None, got {time_limit!r}")
    ctx = Context.starting_now(
        time_limit,
        initial_solution=initial_solution,
        warm_start="none" if initial_solution is None else "given",
    )
    return run(data, params if params is not None else MilpParams(), ctx)


#: The method as registered in :data:`rccvrptw.methods.METHODS`.
METHOD = Method(
    name="milp",
    params=MilpParams,
    run=run,
    supports=supports,
    exact=True,
    accepts_stop=False,
    accepts_initial_solution=True,
    description="Pyomo MILP (the strong formulation, the trips formulation for several trips or mid-shift "
    "starts, or the seed paper's), solved by HiGHS or any Pyomo solver",
)
