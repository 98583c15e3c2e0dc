"""Running a Pyomo model on HiGHS (default, through highspy) or any installed Pyomo solver.

HiGHS goes through Pyomo's persistent ``highs`` interface, which exposes the underlying
``highspy.Highs`` object; that is what makes a MIP start possible (``setSolution``), which
Pyomo's interface does not offer itself. Other solvers go through ``SolverFactory``.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import pyomo.environ as pyo

from rccvrptw.errors import InputError
from rccvrptw.highs import match_highs_threads
from rccvrptw.result import Status

if TYPE_CHECKING:
    from rccvrptw.milp.base import MilpParams

__all__ = ["RawSolve", "run_model"]

log = logging.getLogger(__name__)

#: HiGHS's absolute MIP gap: small enough that the relative ``gap`` decides (objectives are ≥ 0).
_HIGHS_ABS_GAP = 1e-9

# Option names of common solvers for time limit, relative gap and threads.
_LEGACY_OPTIONS: dict[str, tuple[str, str, str | None]] = {
    "gurobi": ("TimeLimit", "MIPGap", "Threads"),
    "gurobi_direct": ("TimeLimit", "MIPGap", "Threads"),
    "gurobi_persistent": ("TimeLimit", "MIPGap", "Threads"),
    "cplex": ("timelimit", "mip_tolerances_mipgap", "threads"),
    "cplex_direct": ("timelimit", "mip_tolerances_mipgap", "threads"),
    "cbc": ("sec", "ratio", "threads"),
    "glpk": ("tmlim", "mipgap", None),
    "scip": ("limits/time", "limits/gap", "parallel/maxnthreads"),
    "xpress": ("maxtime", "miprelstop", "threads"),
    "appsi_highs": ("time_limit", "mip_rel_gap", "threads"),
}


@dataclass(frozen=True)
class RawSolve:
    """What the solver said; values are loaded into the model when ``has_solution``."""

    status: Status
    objective: float | None
    bound: float | None
    runtime_s: float
    has_solution: bool
    message: str = ""
    start_accepted: bool | None = None


def run_model(
    model: pyo.ConcreteModel,
    options: MilpParams,
    time_limit: float | None = None,
    start: Mapping[Any, float] | None = None,
) -> RawSolve:
    """Solve ``model`` (minimisation) and load the incumbent into its variables.

    Parameters
    ----------
    model
        A Pyomo model with one active objective.
    options
        Solver, gap, threads, log and solver options.
    time_limit
        Seconds for the solver (``None``: no limit).
    start
        Optional MIP start: a mapping from Pyomo variables to values. Variables not in the
        mapping are left for the solver to complete.
    """
    if options.solver.lower() == "highs":
        return _run_highs(model, options, time_limit, start)
    return _run_legacy(model, options, time_limit, start)


def _run_highs(
    model: pyo.ConcreteModel, options: MilpParams, time_limit: float | None, start: Mapping[Any, float] | None
) -> RawSolve:
    from pyomo.contrib.solver.common.factory import SolverFactory as ContribFactory
    from pyomo.contrib.solver.common.results import SolutionStatus, TerminationCondition

    solver: Any = ContribFactory("highs")
    if not solver.available():
        raise InputError("solver 'highs': highspy is not installed (pip install highspy)")
    config: dict[str, Any] = {
        "tee": options.log,
        "load_solutions": False,
        "raise_exception_on_nonoptimal_result": False,
        "rel_gap": options.gap,
        "abs_gap": _HIGHS_ABS_GAP,
    }
    if time_limit is not None:
        config["time_limit"] = float(time_limit)
    if options.threads is not None:
        config["threads"] = int(options.threads)
    passthrough = dict(options.solver_options or {})
    if not options.log:
        passthrough.setdefault("output_flag", False)
    config["solver_options"] = passthrough
    match_highs_threads(options.threads)
    t0 = time.perf_counter()
    accepted: bool | None = None
    if start:
        solver.config.set_value({k: v for k, v in config.items() if k != "solver_options"})
        solver.set_instance(model)
        accepted = _set_highs_start(solver, start)
    results = solver.solve(model, **config)
    runtime = time.perf_counter() - t0
    tc = results.termination_condition
    has_solution = results.solution_status in (SolutionStatus.optimal, SolutionStatus.feasible)
    if has_solution:
        results.solution_loader.load_vars()
    obj = results.incumbent_objective if has_solution else None
    bound = results.objective_bound
    bound = None if bound is None or not math.isfinite(bound) else float(bound)
    status: Status
    if tc == TerminationCondition.convergenceCriteriaSatisfied and has_solution:
        status = "optimal"
    elif tc in (TerminationCondition.provenInfeasible, TerminationCondition.infeasibleOrUnbounded):
        status = "infeasible"
    elif tc == TerminationCondition.error:
        status = "error"
    else:
        status = "feasible" if has_solution else "no_solution"
    return RawSolve(
        status=status,
        objective=None if obj is None else float(obj),
        bound=bound,
        runtime_s=runtime,
        has_solution=has_solution,
        message=str(tc.name),
        start_accepted=accepted,
    )


def _set_highs_start(solver: Any, start: Mapping[Any, float]) -> bool:
    """Hand a (possibly partial) primal start to highspy; True when HiGHS accepted it."""
    import highspy

    h = solver._solver_model
    var_map = solver._pyomo_var_to_solver_var_map
    sol = highspy.HighsSolution()
    num_col = h.getNumCol()
    values = [0.0] * num_col
    given = [False] * num_col
    for var, value in start.items():
        col = var_map.get(id(var))
        if col is None:
            continue
        idx = col if isinstance(col, int) else int(getattr(col, "index", col))
        values[idx] = float(value)
        given[idx] = True
    if not all(given):
        # A partial start: HiGHS completes it by solving the LP on the fixed integers.
        cols = [i for i in range(num_col) if given[i]]
        status = h.setSolution(len(cols), cols, [values[i] for i in cols])
    else:
        sol.col_value = values
        sol.value_valid = True
        status = h.setSolution(sol)
    ok = status != highspy.HighsStatus.kError
    if not ok:
        log.warning("HiGHS rejected the MIP start")
    return ok


def _run_legacy(
    model: pyo.ConcreteModel, options: MilpParams, time_limit: float | None, start: Mapping[Any, float] | None
) -> RawSolve:
    from pyomo.opt import SolverStatus, TerminationCondition

    name = options.solver
    try:
        solver = pyo.SolverFactory(name)
    except Exception as exc:  # pyomo raises various errors for unknown names
        raise InputError(f"solver {name!r}: not a Pyomo solver ({exc})") from exc
    if solver is None or not solver.available(exception_flag=False):
        raise InputError(f"solver {name!r}: not installed or not found by Pyomo; the default 'highs' always works")
    tl, gp, th = _LEGACY_OPTIONS.get(name, ("time_limit", "mip_rel_gap", "threads"))
    opts: dict[str, Any] = {gp: options.gap}
    if time_limit is not None:
        opts[tl] = time_limit
    if options.threads is not None and th is not None:
        opts[th] = options.threads
    opts.update(options.solver_options or {})
    kwargs: dict[str, Any] = {"tee": options.log, "options": opts, "load_solutions": False}
    if start:
        for var, value in start.items():
            var.set_value(value, skip_validation=True)
        if getattr(solver, "warm_start_capable", lambda: False)():
            kwargs["warmstart"] = True
    t0 = time.perf_counter()
    try:
        results = solver.solve(model, **kwargs)
    except Exception as exc:
        return RawSolve("error", None, None, time.perf_counter() - t0, False, f"{name} failed: {exc}")
    runtime = time.perf_counter() - t0
    tc = results.solver.termination_condition
    has_solution = len(results.solution) > 0
    if has_solution:
        model.solutions.load_from(results)
    obj: float | None = None
    if has_solution:
        obj = float(pyo.value(next(model.component_data_objects(pyo.Objective, active=True))))
    try:
        lb = float(results.problem.lower_bound)
        bound: float | None = lb if math.isfinite(lb) else None
    except (TypeError, ValueError, AttributeError):
        bound = None
    status: Status
    if tc == TerminationCondition.optimal and has_solution:
        status = "optimal"
        bound = obj if bound is None else bound
    elif tc in (TerminationCondition.infeasible, TerminationCondition.infeasibleOrUnbounded):
        status = "infeasible"
    elif results.solver.status == SolverStatus.error:
        status = "error"
    else:
        status = "feasible" if has_solution else "no_solution"
    return RawSolve(status, obj, bound, runtime, has_solution, str(tc))
