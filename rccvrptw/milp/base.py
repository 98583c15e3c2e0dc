"""What every formulation provides, the method's parameters and information, and the one solve path.

A formulation is a builder ``ProblemData -> BuiltModel``: a Pyomo model plus how to read
routes from its variables and how to write a plan into them (a MIP start). Every
formulation is solved by :func:`solve_built`, which re-checks the incumbent with the one
verification policy of the library (:func:`rccvrptw.evaluate.verified`).
"""

from __future__ import annotations

import logging
import time
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import pyomo.environ as pyo

from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.evaluate import Solution, evaluate, verified
from rccvrptw.milp.solver import RawSolve, run_model
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result, Status

__all__ = [
    "AUTO_FORMULATION",
    "FORMULATION_NAMES",
    "MODEL_OBJECTIVE_RTOL",
    "BuiltModel",
    "MilpInfo",
    "MilpParams",
    "ModelSize",
    "choose_formulation",
    "follow_successors",
    "solve_built",
]

log = logging.getLogger(__name__)

#: Every formulation of ``method="milp"``: the single-wave default, the seed paper's model, the
#: ablations, and the multi-trip model (trips, vehicles starting mid-shift).
FORMULATION_NAMES: tuple[str, ...] = ("strong", "seed", "strong-bigm", "strong-pos", "strong-plain", "trips")

#: ``formulation="auto"`` (the default): ``"strong"`` for single-wave data, ``"trips"`` otherwise.
AUTO_FORMULATION = "auto"

#: Relative slack allowed between a model's objective and the evaluator's objective of the same
#: routes: the solver's primal feasibility tolerance accumulates along a route's schedule chain.
MODEL_OBJECTIVE_RTOL = 1e-5


@dataclass(frozen=True)
class MilpParams:
    """Options of ``method="milp"`` (a Pyomo model solved by HiGHS or any Pyomo solver).

    Parameters
    ----------
    formulation
        ``"auto"`` (default: ``"strong"`` for single-wave data, ``"trips"`` for several trips
        or vehicles starting mid-shift, :func:`choose_formulation`), ``"strong"`` (vehicle
        types, flows, per-arc big-M, layered latencies for a budget), ``"seed"`` (the seed
        paper's three-index model, box uncertainty only), ``"trips"`` (trip slots per
        vehicle: multi-trip tours and mid-shift starts) or an ablation of the strong model:
        ``"strong-bigm"`` (no time flow), ``"strong-pos"`` (position flows added),
        ``"strong-plain"`` (no latency flow, tightening or time flow).
    solver
        Pyomo solver name; ``"highs"`` (default) uses highspy and accepts a MIP start.
    gap
        Relative optimality gap; the default 1e-6 is tighter than HiGHS's own so that
        ``optimal`` means optimal.
    threads
        Solver threads (``None``: the solver's default).
    log
        Stream the solver's log to the console.
    solver_options
        Extra solver-specific options, passed through unchanged.
    """

    formulation: str = AUTO_FORMULATION
    solver: str = "highs"
    gap: float = 1e-6
    threads: int | None = None
    log: bool = False
    solver_options: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.formulation == "setpart":
            raise InputError(
                "formulation 'setpart': branch-and-price is its own method now; use method='bp' "
                f"(formulations of method 'milp': {', '.join(FORMULATION_NAMES)})"
            )
        if self.formulation != AUTO_FORMULATION and self.formulation not in FORMULATION_NAMES:
            raise InputError(
                f"formulation {self.formulation!r}: unknown; choose one of {', '.join(FORMULATION_NAMES)} "
                f"(or {AUTO_FORMULATION!r})"
            )
        if not self.solver or not isinstance(self.solver, str):
            raise InputError(f"solver: expected a Pyomo solver name such as 'highs', got {self.solver!r}")
        if isinstance(self.gap, bool) or not isinstance(self.gap, int | float) or not (0 <= self.gap < 1):
            raise InputError(f"gap: relative gap must be a number in [0, 1), got {self.gap!r}")
        if self.threads is not None and (
            isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1
        ):
            raise InputError(
                f"threads: must be a positive integer or None (the solver's default), got {self.threads!r}"
            )
        if not isinstance(self.log, bool):
            raise InputError(f"log: expected True or False, got {self.log!r}")
        if self.solver_options is not None:
            if not isinstance(self.solver_options, Mapping) or not all(isinstance(k, str) for k in self.solver_options):
                raise InputError(
                    f"solver_options: expected a mapping from option names to values, got {self.solver_options!r}"
                )
            object.__setattr__(self, "solver_options", types.MappingProxyType(dict(self.solver_options)))


def choose_formulation(data: ProblemData, formulation: str) -> str:
    """The formulation ``formulation`` stands for on ``data`` (``"auto"``: strong or trips), or why it cannot.

    Every formulation but ``"trips"`` plans one trip per vehicle, from the depot at time 0.

    Raises
    ------
    InputError
        For a formulation other than ``"trips"`` on data with several trips or mid-shift starts.
    """
    if formulation == AUTO_FORMULATION:
        return "strong" if data.is_single_wave else "trips"
    if formulation != "trips" and not data.is_single_wave:
        what = []
        if data.max_trips > 1:
            what.append(f"max_trips={data.max_trips}")
        if not all(st.is_default for st in data.starts):
            what.append("vehicles starting mid-shift")
        raise InputError(
            f"formulation {formulation!r} plans one trip per vehicle from the depot at time 0, and "
            f"{data.name!r} has {' and '.join(what)}; use formulation='trips' (the default for such data)"
        )
    return formulation


@dataclass(frozen=True)
class ModelSize:
    """Size of a built model.

    Attributes
    ----------
    variables, constraints, binaries
        Counts in the Pyomo model.
    arcs
        Arcs ``(i, j)`` kept after elimination (``None`` for the seed model, which keeps all).
    arcs_removed
        Customer-to-customer arcs eliminated by preprocessing.
    vehicle_types
        Distinct capacities the arcs are indexed by (the seed model indexes by vehicle).
    latency_layers
        Latency variables per customer (``1`` nominal / box, ``Γ + 1`` capped for a budget).
    """

    variables: int
    constraints: int
    binaries: int
    arcs: int | None = None
    arcs_removed: int = 0
    vehicle_types: int | None = None
    latency_layers: int = 1


@dataclass(frozen=True)
class MilpInfo:
    """What ``method="milp"`` reports besides the common fields of the result (``Result.info``).

    Attributes
    ----------
    formulation, solver
        What was solved, and by which solver.
    build_time_s, solve_time_s
        Seconds spent building the Pyomo model and in the solver.
    solver_message
        The solver's termination condition.
    warm_start
        Where the MIP start came from (``"none"``, ``"given"``, ``"construct"``, ``"hgs"``).
    warm_start_objective
        Objective of the MIP start, as the evaluator scores it (``None`` without a feasible one).
    start_accepted
        Whether the solver accepted the MIP start (``None``: no start given to it).
    size
        Model statistics.
    """

    formulation: str
    solver: str
    build_time_s: float
    solve_time_s: float
    solver_message: str
    warm_start: str
    warm_start_objective: float | None
    start_accepted: bool | None
    size: ModelSize


@dataclass(frozen=True)
class BuiltModel:
    """A Pyomo model plus how to read routes from it and how to encode a MIP start.

    Attributes
    ----------
    model
        The Pyomo model (minimisation of the instance's objective: total worst-case latency
        by default).
    routes
        Reads the routes from the loaded variable values.
    start
        Maps a feasible plan to variable values (a MIP start; empty: not usable).
    name
        Formulation name.
    size
        Model statistics.
    """

    model: pyo.ConcreteModel
    routes: Callable[[], Solution]
    start: Callable[[Solution], Mapping[Any, float]]
    name: str
    size: ModelSize


def model_size(model: pyo.ConcreteModel, **stats: Any) -> ModelSize:
    """Count the variables, constraints and binaries of ``model``; ``stats`` fill the rest."""
    variables = list(model.component_data_objects(pyo.Var, descend_into=True))
    constraints = sum(1 for _ in model.component_data_objects(pyo.Constraint, active=True, descend_into=True))
    binaries = sum(1 for v in variables if v.is_binary())
    return ModelSize(variables=len(variables), constraints=constraints, binaries=binaries, **stats)


def follow_successors(succ: Mapping[int, int], source: int, sink: int) -> list[int]:
    """Walk ``source → … → sink`` through a successor map, returning the inner nodes."""
    route: list[int] = []
    node = succ.get(source)
    guard = len(succ) + 1
    while node is not None and node != sink and guard > 0:
        route.append(node)
        node = succ.get(node)
        guard -= 1
    if guard <= 0:
        raise EvaluationMismatchError(f"MILP solution has a cycle through {route}")
    return route


def objective_tolerance(value: float) -> float:
    """Slack for comparing a model's objective with the evaluator's (:data:`MODEL_OBJECTIVE_RTOL`)."""
    return MODEL_OBJECTIVE_RTOL * max(1.0, abs(value))


def solve_built(
    data: ProblemData,
    built: BuiltModel,
    params: MilpParams,
    *,
    time_limit: float | None = None,
    initial_solution: Solution | None = None,
    warm_start: str = "none",
    build_time: float = 0.0,
) -> Result:
    """Solve a built model, re-check its incumbent with the evaluator, return a Result.

    Parameters
    ----------
    data
        The instance the model was built from.
    built
        The model.
    params
        Solver, gap, threads, log and solver options.
    time_limit
        Seconds for the solver (``None``: no limit).
    initial_solution
        A plan handed to the solver as a MIP start (ignored, with a warning, when infeasible).
        A feasible start is never lost: when the solver stops without an incumbent, the start
        is returned.
    warm_start
        Where ``initial_solution`` came from, for the report.
    build_time
        Seconds spent building ``built``, counted in ``runtime_s``.
    """
    start, start_objective = _usable_start(data, initial_solution)
    start_values = built.start(start) if start is not None else None
    t0 = time.perf_counter()
    raw = run_model(built.model, params, time_limit, start_values or None)
    solve_time = time.perf_counter() - t0
    info = MilpInfo(
        formulation=built.name,
        solver=params.solver,
        build_time_s=build_time,
        solve_time_s=solve_time,
        solver_message=raw.message,
        warm_start=warm_start,
        warm_start_objective=start_objective,
        start_accepted=raw.start_accepted,
        size=built.size,
    )
    common: dict[str, Any] = dict(
        data=data,
        method="milp",
        formulation=built.name,
        solver=params.solver,
        runtime_s=solve_time + build_time,
        info=info,
    )
    if raw.has_solution:
        return _incumbent_result(data, built, raw, common)
    if start is not None and raw.status != "error":
        return _start_result(data, built, raw, start, common)
    return _no_plan_result(raw, time_limit, common)


def _no_plan_result(raw: RawSolve, time_limit: float | None, common: dict[str, Any]) -> Result:
    """The solver stopped without a plan and no MIP start stands in: infeasible, no solution or an error."""
    status: Status = raw.status if raw.status in ("infeasible", "no_solution", "error") else "no_solution"
    data = common["data"]
    rules = "every window and capacity" if data.is_single_wave else "every window, capacity, trip limit and shift"
    msg = {
        "infeasible": f"the solver proved that no plan meets {rules}" + data.objective.limits_note(),
        "no_solution": "stopped without finding a feasible plan"
        + (f" (time limit {time_limit:g} s)" if time_limit is not None else ""),
        "error": f"solver error: {raw.message}",
    }[status]
    return Result(status=status, bound=raw.bound, message=msg, **common)


def _usable_start(data: ProblemData, initial_solution: Solution | None) -> tuple[Solution | None, float | None]:
    """The initial plan and its objective when it is feasible, else ``(None, None)``."""
    if initial_solution is None:
        return None, None
    ev = evaluate(data, initial_solution)
    if not ev.feasible:
        log.warning("initial solution is infeasible and is not used as a MIP start: %s", "; ".join(ev.reasons))
        return None, None
    return initial_solution, ev.objective


def _checked_bound(bound: float | None, objective: float, source: str) -> float | None:
    """The solver's bound, which may not exceed the evaluated objective (beyond the model's slack)."""
    if bound is None:
        return None
    if bound > objective + objective_tolerance(objective):
        raise EvaluationMismatchError(f"{source}: solver bound {bound} exceeds the evaluated objective {objective}")
    return min(bound, objective)


def _incumbent_result(data: ProblemData, built: BuiltModel, raw: RawSolve, common: dict[str, Any]) -> Result:
    """The solver's incumbent, verified: feasible for the evaluator and not cheaper than its routes."""
    source = f"{built.name} MILP"
    solution = built.routes()
    ev = verified(data, solution, None, source)
    objective = ev.objective
    model_objective = raw.objective if raw.objective is not None else objective
    # The model's schedule variables bound the schedule from below and are tight only at an
    # optimum of those variables, so the one-sided check: the model may never be cheaper.
    if objective > model_objective + objective_tolerance(model_objective):
        raise EvaluationMismatchError(
            f"{source} objective {model_objective:.6f} is below the evaluator's {objective:.6f} "
            "for the same routes (a formulation bug)"
        )
    bound = _checked_bound(raw.bound, objective, source)
    status = raw.status
    if status == "optimal" and bound is None:
        bound = objective
    return Result(
        status=status,
        objective=objective,
        bound=bound,
        solution=solution,
        evaluation=ev,
        message="" if status == "optimal" else raw.message,
        **common,
    )


def _start_result(
    data: ProblemData, built: BuiltModel, raw: RawSolve, start: Solution, common: dict[str, Any]
) -> Result:
    """The MIP start, when the solver stopped without an incumbent of its own."""
    source = f"{built.name} MILP"
    if raw.status == "infeasible":
        raise EvaluationMismatchError(f"{source}: the solver claims infeasibility but the MIP start is feasible")
    ev = verified(data, start, None, f"{source} (MIP start)")
    bound = _checked_bound(raw.bound, ev.objective, source)
    return Result(
        status="feasible",
        objective=ev.objective,
        bound=bound,
        solution=start,
        evaluation=ev,
        message=f"{raw.message}: the solver stopped without a plan better than the MIP start",
        **common,
    )
