"""``rccvrptw bench robustness``: the price of robustness, planned and simulated.

For every instance and deviation level ``ε`` the study plans a nominal plan (``ε = 0``),
budget plans (``Γ = 1, 2, ...``) and the box plan, then simulates every plan on the samples
of every set (the box and each budget set, ``--samples`` executions each): the worst-case
objective a plan promises is set against the on-time rate and the mean latency it
realises. In the box every plan is run on the same realised travel times (common random
numbers), so the nominal plan's violations are counted on exactly the samples on which the
box plan has none.

Planning (:data:`PLANNERS`): exact enumeration for tiny instances, else the MILP's
``strong`` formulation, else HGS — the first method whose ``supports`` accepts the
instance; when none does, the row is skipped with the reasons logged. :func:`run_study`
returns the rows as a pandas DataFrame, :func:`robustness_table` groups them per plan. Each
instance is one case of a sweep (:func:`robustness_sweep`, :mod:`rccvrptw.bench.sweep`).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from rccvrptw.bench.instances import Folder, read_rc2
from rccvrptw.bench.results import ResultsWriter, as_frame, records
from rccvrptw.bench.sweep import Backend, Case, Finished, run_sweep
from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution, evaluate
from rccvrptw.problem import ProblemData
from rccvrptw.uncertainty import Box, Budget, Nominal, UncertaintySet

__all__ = [
    "COLUMNS",
    "DEFAULT_INSTANCES",
    "KEY",
    "PLANNERS",
    "PlanOutcome",
    "format_table",
    "load_study_instance",
    "plan_instance",
    "robustness_case",
    "robustness_sweep",
    "robustness_table",
    "run_study",
    "synthetic_instance",
]

log = logging.getLogger(__name__)

#: Small RC2 instances (Potvin & Bengio TSPTW files, K = 6, c = 10) and synthetic tiny ones.
DEFAULT_INSTANCES = ("rc_207.4", "rc_205.1", "rc_202.2", "synthetic-7", "synthetic-8")

#: Columns of the results CSV.
COLUMNS = (
    "instance",
    "customers",
    "epsilon",
    "relative",
    "plan",
    "gamma",
    "method",
    "status",
    "solve_time_s",
    "objective",
    "nominal_latency",
    "sample_set",
    "samples",
    "distribution",
    "worst_case_in_set",
    "feasible_in_set",
    "on_time_rate",
    "all_on_time_rate",
    "late_visits",
    "late_customers",
    "mean_latency",
    "p95_latency",
    "max_latency",
    "mean_idle_time",
    "max_lateness",
    "reason",
)
#: Columns that identify a row (for ``--resume``).
KEY = ("instance", "epsilon", "relative", "plan", "sample_set")


def synthetic_instance(customers: int, *, seed: int | None = None) -> ProblemData:
    """A tiny random instance with windows built around two nominal routes.

    Customers are points in a 30 x 30 square around the depot; travel times are Euclidean
    (one decimal). Two nominal routes visit the customers in random order; each window opens
    up to 8 time units before the nominal visit and closes 1 to 10 after it (and never less
    than 6 after a direct trip from the depot), so that a few units of deviation decide
    feasibility. Four vehicles of capacity 4 (or enough to carry everyone on three).

    Parameters
    ----------
    customers
        Number of customers (at least 1).
    seed
        Random seed (default: ``customers``), so ``synthetic-7`` is always the same instance.
    """
    if customers < 1:
        raise InputError(f"synthetic instance: need at least one customer, got {customers}")
    rng = np.random.default_rng(customers if seed is None else seed)
    pts = rng.uniform(0, 30, size=(customers + 1, 2))
    pts[0] = (15.0, 15.0)
    d = np.round(np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)), 1)
    order = rng.permutation(np.arange(1, customers + 1))
    ready = np.zeros(customers + 1)
    due = np.zeros(customers + 1)
    for route in (order[::2], order[1::2]):
        t, prev = 0.0, 0
        for c in route:
            t += d[prev, c]
            ready[c] = max(0.0, round(t - rng.uniform(0, 8), 1))
            due[c] = round(max(t + rng.uniform(1, 10), d[0, c] + 6), 1)
            prev = int(c)
    due[0] = float(due.max() + 100)
    capacity = max(4.0, math.ceil(customers / 3))
    return ProblemData(
        travel_time=d,
        ready=ready,
        due=due,
        capacity=capacity,
        vehicles=4,
        coordinates=pts,
        name=f"synthetic-{customers}",
    )


def load_study_instance(spec: str, *, vehicles: int, capacity: float, directory: Folder | None = None) -> ProblemData:
    """An instance by name: ``synthetic-N``, an instance file, or a Potvin–Bengio name (``rc_207.4``).

    Potvin–Bengio names are looked up in ``directory`` (default: the bundled copies).
    """
    from rccvrptw.io import read_instance

    if spec.startswith("synthetic-"):
        try:
            n = int(spec.split("-", 1)[1])
        except ValueError:
            raise InputError(f"instance {spec!r}: write synthetic-N with N the number of customers") from None
        return synthetic_instance(n)
    path = Path(spec)
    if path.is_file():
        data = read_instance(path, vehicles=vehicles, capacity=capacity)
        return data.replace(name=path.stem if data.name in ("", "instance") else data.name)
    try:
        return read_rc2(spec, vehicles=vehicles, capacity=capacity, directory=directory)
    except InputError:
        raise InputError(
            f"instance {spec!r}: no such file, nor a Potvin–Bengio name (e.g. rc_207.4), nor synthetic-N"
        ) from None


@dataclass(frozen=True)
class PlanOutcome:
    """A plan for one uncertainty set, or why there is none."""

    label: str
    gamma: int | None
    method: str
    status: str
    solution: Solution | None
    objective: float | None
    solve_time_s: float
    reason: str = ""


#: Planning methods in order of preference: ``(label, method, options)``; the first whose
#: ``supports`` accepts the instance plans it.
PLANNERS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("enumerate", "enumerate", {}),
    ("milp/strong", "milp", {"formulation": "strong"}),
    ("hgs", "hgs", {}),
)


def _set_label(data: ProblemData) -> str:
    return "nominal" if data.is_nominal else "box" if data.is_box else f"budget-{data.budget}"


def plan_instance(
    data: ProblemData,
    *,
    time_limit: float | None = 60.0,
    planners: Sequence[tuple[str, str, dict[str, Any]]] = PLANNERS,
) -> PlanOutcome:
    """Plan ``data`` (its set included) with the first of ``planners`` that supports it.

    Never raises for a solver that cannot plan: without a supporting method the outcome is
    ``skipped``, and a method that fails gives ``error``; both carry the reason.
    """
    from rccvrptw.methods import get_method
    from rccvrptw.solve import solve

    label = _set_label(data)
    gamma = None if data.is_box else data.budget
    refusals: list[str] = []
    for name, method, options in planners:
        try:
            refusal = get_method(method).supports(data)
        except (InputError, ImportError) as exc:
            refusal = str(exc)
        if refusal is not None:
            refusals.append(f"{name}: {refusal}")
            continue
        t0 = time.perf_counter()
        try:
            result = solve(data, method, time_limit=time_limit, **options)
        except (InputError, ImportError) as exc:
            log.warning("%s %s: %s failed (%s)", data.name, label, name, exc)
            return PlanOutcome(label, gamma, name, "error", None, None, time.perf_counter() - t0, str(exc))
        elapsed = time.perf_counter() - t0
        ok = result.solution is not None and result.is_feasible()
        return PlanOutcome(
            label,
            gamma,
            name,
            str(result.status),
            result.solution if ok else None,
            float(result.objective) if ok and result.objective is not None else None,
            elapsed,
            "" if ok else (result.message or f"no feasible plan ({result.status})"),
        )
    reason = "no method supports this instance: " + "; ".join(refusals)
    log.warning("%s %s: skipped (%s)", data.name, label, reason)
    return PlanOutcome(label, gamma, "-", "skipped", None, None, 0.0, reason)


def _box_bank(
    data: ProblemData, arcs: Sequence[tuple[int, int]], samples: int, distribution: str, seed: int
) -> dict[tuple[int, int], np.ndarray]:
    """Common random numbers: realised travel times in the box for every arc any plan uses."""
    from rccvrptw.simulate import sample_deviations

    rng = np.random.default_rng(seed)
    ordered = sorted(set(arcs))
    z = sample_deviations(rng, distribution, (len(ordered), samples))
    out: dict[tuple[int, int], np.ndarray] = {}
    for row, (i, j) in zip(z, ordered):
        out[(data.label(i), data.label(j))] = np.maximum(0.0, data.travel_time[i, j] + row * data.deviation[i, j])
    return out


def _plan_arcs(solution: Solution, return_to_depot: bool) -> list[tuple[int, int]]:
    arcs: list[tuple[int, int]] = []
    for route in solution.routes:
        prev = 0
        for c in route:
            arcs.append((prev, c))
            prev = c
        if return_to_depot:
            arcs.append((prev, 0))
    return arcs


def _sets(eps: float, gammas: Sequence[int], relative: bool) -> list[tuple[str, UncertaintySet]]:
    """The planning sets at one level: nominal, every budget, the box."""
    deviation: dict[str, Any] = {"rho": eps} if relative else {"epsilon": float(eps)}
    return [
        ("nominal", Nominal()),
        *((f"budget-{g}", Budget(int(g), **deviation)) for g in gammas),
        ("box", Box(**deviation)),
    ]


def _simulated(data: ProblemData, solution: Solution, samples: int, distribution: Any, seed: int) -> dict[str, Any]:
    """Columns of one plan on one sample set: its worst case in the set and the simulation summary."""
    from rccvrptw.simulate import simulate

    ev = evaluate(data, solution)
    summary = simulate(data, solution, samples, distribution=distribution, seed=seed).summary
    names = (
        "on_time_rate",
        "all_on_time_rate",
        "late_visits",
        "late_customers",
        "mean_latency",
        "max_latency",
        "mean_idle_time",
        "max_lateness",
    )
    return {
        "nominal_latency": ev.nominal_total_latency,
        "worst_case_in_set": ev.total_latency,
        "feasible_in_set": ev.feasible,
        **{name: summary[name] for name in names},
        "p95_latency": summary.get("p95_latency"),
    }


def _check_study(samples: int, epsilons: Sequence[float], gammas: Sequence[int]) -> None:
    if samples < 1:
        raise InputError(f"samples: need at least 1, got {samples}")
    if any(int(g) != g or g < 1 for g in gammas):
        raise InputError(f"gammas: budgets must be positive integers, got {list(gammas)}")
    bad = [eps for eps in epsilons if not (math.isfinite(eps) and eps > 0)]
    if bad:
        raise InputError(f"epsilon levels must be positive numbers, got {bad[0]!r}")


def _keys(name: str, eps: float, gammas: Sequence[int], relative: bool) -> list[dict[str, Any]]:
    """Row keys of one instance at one level, plan by plan, sample set by sample set."""
    sets = [label for label, _ in _sets(eps, gammas, relative)]
    return [
        dict(instance=name, epsilon=eps, relative=relative, plan=plan, sample_set=sset)
        for plan in sets
        for sset in sets[1:]
    ]


def robustness_sweep(
    instances: Sequence[ProblemData],
    epsilons: Sequence[float],
    gammas: Sequence[int],
    *,
    relative: bool = False,
    samples: int = 10_000,
    distribution: str = "uniform",
    seed: int = 0,
    time_limit: float | None = 60.0,
) -> list[Case]:
    """The sweep of :func:`run_study`: one case per instance (its nominal plan serves every ε)."""
    _check_study(samples, epsilons, gammas)
    out: list[Case] = []
    for base in instances:
        keys = tuple(k for eps in epsilons for k in _keys(base.name, eps, gammas, relative))
        args = (base, tuple(epsilons), tuple(gammas), relative, samples, distribution, seed, time_limit)
        out.append(Case(base.name, robustness_case, args, keys))
    return out


def robustness_case(
    base: ProblemData,
    epsilons: Sequence[float],
    gammas: Sequence[int],
    relative: bool,
    samples: int,
    distribution: str,
    seed: int,
    time_limit: float | None,
    *,
    done: frozenset[int] = frozenset(),
) -> list[dict[str, Any]]:
    """The rows of one instance: plan every set at every level, simulate every plan on every set.

    ``done`` indexes the rows (in the order of :func:`robustness_sweep`'s keys) already
    written: a level whose rows are all written is not planned again.
    """
    rows: list[dict[str, Any]] = []
    nominal_plan: PlanOutcome | None = None  # it does not depend on ε: solved once
    index = 0
    for eps in epsilons:
        sets = _sets(eps, gammas, relative)
        keys = _keys(base.name, eps, gammas, relative)
        todo = [index + i not in done for i in range(len(keys))]
        index += len(keys)
        if not any(todo):
            continue
        outcomes = []
        for label, uset in sets:
            if label == "nominal" and nominal_plan is not None:
                outcome = nominal_plan
            else:
                outcome = plan_instance(uset.apply(base), time_limit=time_limit)
                nominal_plan = outcome if label == "nominal" else nominal_plan
            outcomes.append(outcome)
        arcs = [a for o in outcomes if o.solution is not None for a in _plan_arcs(o.solution, base.return_to_depot)]
        box_data = sets[-1][1].apply(base)
        bank = _box_bank(box_data, arcs, samples, distribution, seed) if arcs else {}
        pairs = [(outcome, sset, uset) for outcome in outcomes for sset, uset in sets[1:]]
        for (outcome, sset, uset), key, wanted in zip(pairs, keys, todo):
            if not wanted:
                continue
            row: dict[str, Any] = {
                **key,
                "customers": base.num_customers,
                "gamma": outcome.gamma if outcome.label.startswith("budget") else None,
                "method": outcome.method,
                "status": outcome.status,
                "solve_time_s": round(outcome.solve_time_s, 4),
                "objective": outcome.objective,
                "samples": samples,
                "distribution": distribution,
                "reason": outcome.reason,
            }
            if outcome.solution is not None:
                law: Any = bank if sset == "box" else distribution
                row.update(_simulated(uset.apply(base), outcome.solution, samples, law, seed))
            rows.append(row)
    return rows


def run_study(
    instances: Sequence[ProblemData],
    epsilons: Sequence[float],
    gammas: Sequence[int],
    *,
    relative: bool = False,
    samples: int = 10_000,
    distribution: str = "uniform",
    seed: int = 0,
    time_limit: float | None = 60.0,
    writer: ResultsWriter | None = None,
    backend: Backend | None = None,
    progress: Callable[[Finished], None] | None = None,
) -> pd.DataFrame:
    """Plan and simulate: one row per (instance, ε, plan, sample set).

    Parameters
    ----------
    instances
        The instances (their own uncertainty set is replaced).
    epsilons
        Deviation levels: absolute ``ε`` on every arc, or ``ρ`` with ``ε = ρ·d̄`` when
        ``relative``.
    gammas
        Budgets ``Γ`` of the budget plans and sample sets (positive integers).
    samples, distribution, seed
        Monte Carlo executions per plan and set, their law and seed.
    time_limit
        Seconds per solve.
    writer
        Rows already in it are skipped (plans are solved only when one of their rows is
        missing); new rows are appended as soon as their instance is done.
    backend
        Where the instances run (:mod:`rccvrptw.bench.sweep`; default this process).
    progress
        Called with every finished instance.

    Returns
    -------
    pandas.DataFrame
        The rows computed now, columns :data:`COLUMNS`.
    """
    sweep = robustness_sweep(
        instances,
        epsilons,
        gammas,
        relative=relative,
        samples=samples,
        distribution=distribution,
        seed=seed,
        time_limit=time_limit,
    )
    rows = run_sweep(sweep, writer=writer, backend=backend, progress=progress)
    return pd.DataFrame(rows, columns=list(COLUMNS))


#: Columns of :func:`robustness_table` taken from the box sample set (prefixed ``box_``).
_BOX_COLUMNS = ("worst_case_in_set", "feasible_in_set", "on_time_rate", "late_visits", "mean_latency", "p95_latency")


def robustness_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> pd.DataFrame:
    """One row per instance, ε and plan: status, objective and late visits in the plan's own set
    (``own_late_visits``; the box for the nominal plan, left empty), and its figures in the box (``box_*``)."""
    frame = as_frame(rows, numeric=("epsilon", "objective", "late_visits", *_BOX_COLUMNS[2:]))
    frame["relative"] = frame["relative"].map(_truthy)
    frame["feasible_in_set"] = frame["feasible_in_set"].map(_truthy)
    key = ["instance", "epsilon", "relative", "plan"]
    nominal = frame["plan"] == "nominal"
    own_rows = frame[(frame["sample_set"] == frame["plan"]) | (nominal & (frame["sample_set"] == "box"))]
    own = own_rows.groupby(key, sort=False)[["status", "objective", "late_visits"]].first()
    own = own.rename(columns={"late_visits": "own_late_visits"})
    own.loc[own.index.get_level_values("plan") == "nominal", "own_late_visits"] = np.nan
    box = frame[frame["sample_set"] == "box"].groupby(key, sort=False)[list(_BOX_COLUMNS)].first()
    return own.join(box.add_prefix("box_"), how="left")


def format_table(rows: pd.DataFrame | Sequence[dict[str, Any]]) -> str:
    """:func:`robustness_table` as text: per instance and ε, one line per plan."""

    def num(v: Any, spec: str) -> str:
        width = int("".join(ch for ch in spec.split(".")[0] if ch.isdigit()) or 0)
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        return format(x, spec) if math.isfinite(x) else "-".rjust(width)

    header = (
        f"{'instance':<12} {'eps':>6} {'plan':<10} {'status':<10} {'worst-case':>11} "
        f"{'own late':>8} | {'box worst':>10} {'on-time':>9} {'late visits':>11} {'mean lat.':>10} {'p95 lat.':>10}"
    )
    lines = [header, "-" * len(header)]
    last = None
    for r in records(robustness_table(rows)):
        group = (r["instance"], r["epsilon"], r["relative"])
        if last is not None and last != group:
            lines.append("")
        last = group
        eps_label = f"{r['epsilon']:g}" + ("ρ" if r["relative"] else "")
        lines.append(
            f"{r['instance']:<12} {eps_label:>6} {r['plan']:<10} {r['status']!s:<10} "
            f"{num(r['objective'], '11.2f')} {num(r['own_late_visits'], '8.0f')} |"
            f"{num(r['box_worst_case_in_set'], '10.2f')}{' ' if _truthy(r['box_feasible_in_set']) else '*'}"
            f"{num(r['box_on_time_rate'], '9.3%')} {num(r['box_late_visits'], '11.0f')} "
            f"{num(r['box_mean_latency'], '10.2f')} {num(r['box_p95_latency'], '10.2f')}"
        )
    lines += ["", "box worst: the plan's worst case in the box (* = some window can be missed in the box)"]
    return "\n".join(lines)


def _truthy(value: Any) -> bool:
    return value is True or str(value).lower() in ("true", "1")
