"""Solutions and the evaluator: the single source of truth for cost and feasibility.

Every solver's output goes through :func:`evaluate` (by way of :func:`verified`); compiled
kernels and MILP models are tested against it. Schedules come from the one recursion of
:mod:`rccvrptw.schedule`: service at a stop starts as soon as the vehicle has arrived and
the window has opened, which is optimal for a fixed sequence because waiting never helps
the objective. Under uncertainty the evaluator reports the *worst-case* (promised) service
starts — the objective is their sum — next to the nominal ones.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rccvrptw.errors import EvaluationMismatchError, InputError
from rccvrptw.objective import TERMS
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import IMPROVEMENT, TOLERANCE, departure_breakpoints, schedule_route, tables, within

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "FEASIBILITY_TOL",
    "Evaluation",
    "RouteSchedule",
    "Solution",
    "assign_vehicles",
    "best_departure",
    "evaluate",
    "evaluate_route",
    "route_objective",
    "verified",
]

#: Relative tolerance between a solver's claimed objective and the evaluator's.
OBJECTIVE_RTOL = 1e-6

#: The schedule algebra's tolerance (:data:`rccvrptw.schedule.TOLERANCE`), under its old name.
FEASIBILITY_TOL = TOLERANCE

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Solution:
    """A plan: one sequence of customers per used vehicle (internal indices ``1..n``).

    Empty routes are dropped. Routes are matched to vehicles by the evaluator (vehicles
    differ only in capacity, so the heaviest route goes to the largest vehicle).
    """

    routes: tuple[tuple[int, ...], ...]

    def __init__(self, routes: Iterable[Iterable[int]]) -> None:
        clean: list[tuple[int, ...]] = []
        for r in routes:
            seq = tuple(int(c) for c in r)
            if seq:
                clean.append(seq)
        object.__setattr__(self, "routes", tuple(clean))

    @classmethod
    def from_labels(cls, data: ProblemData, routes: Iterable[Iterable[int]]) -> Solution:
        """Build a solution from customer ids as numbered in the instance file."""
        return cls([[data.index_of(c) for c in r] for r in routes])

    def to_labels(self, data: ProblemData) -> list[list[int]]:
        """Routes with customer ids as numbered in the instance file."""
        return [[data.label(c) for c in r] for r in self.routes]

    @property
    def num_routes(self) -> int:
        """Number of non-empty routes."""
        return len(self.routes)

    def customers(self) -> list[int]:
        """All visited customers, in route order."""
        return [c for r in self.routes for c in r]


@dataclass(frozen=True, eq=False)
class RouteSchedule:
    """The schedule of one route, worst case and nominal.

    Arrays are per stop, in visiting order. ``arrival``/``service_start``/``waiting`` are
    the worst case under the instance's uncertainty set (equal to nominal when there is none).
    """

    customers: tuple[int, ...]
    vehicle: int
    capacity: float
    load: float
    arrival: FloatArray
    service_start: FloatArray
    waiting: FloatArray
    violation: FloatArray
    nominal_arrival: FloatArray
    nominal_service_start: FloatArray
    nominal_waiting: FloatArray
    return_time: float
    nominal_return_time: float
    return_violation: float
    departure: float = 0.0
    weighted_latency: float = 0.0
    distance: float = 0.0
    duration: float = 0.0

    @property
    def terms(self) -> dict[str, float]:
        """This route's objective terms (:data:`rccvrptw.objective.TERMS`): priority-weighted
        worst-case latency, nominal idle time, nominal distance driven and nominal duration."""
        return {
            "latency": self.weighted_latency,
            "idle": self.nominal_idle_time,
            "distance": self.distance,
            "duration": self.duration,
        }

    @property
    def latency(self) -> float:
        """Sum of worst-case service starts on this route."""
        return float(self.service_start.sum())

    @property
    def nominal_latency(self) -> float:
        """Sum of nominal service starts on this route."""
        return float(self.nominal_service_start.sum())

    @property
    def idle_time(self) -> float:
        """Worst-case waiting for windows to open, summed over the route."""
        return float(self.waiting.sum())

    @property
    def nominal_idle_time(self) -> float:
        """Nominal waiting for windows to open, summed over the route."""
        return float(self.nominal_waiting.sum())

    @property
    def capacity_excess(self) -> float:
        """Load above the vehicle's capacity (0 when within)."""
        return max(0.0, self.load - self.capacity)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Cost and feasibility of a solution, as decided by :func:`evaluate`."""

    data: ProblemData
    solution: Solution
    routes: tuple[RouteSchedule, ...]
    reasons: tuple[str, ...]
    service_start: FloatArray = field(repr=False)
    nominal_service_start: FloatArray = field(repr=False)

    @property
    def feasible(self) -> bool:
        """True when every customer is served once, in its window, within capacity."""
        return not self.reasons

    @property
    def total_latency(self) -> float:
        """Sum over customers of the worst-case (promised) service start (the seed paper's objective)."""
        return float(sum(r.latency for r in self.routes))

    @property
    def terms(self) -> dict[str, float]:
        """Every objective term of the plan, whatever the weights (sums of the routes' :attr:`RouteSchedule.terms`)."""
        per_route = [r.terms for r in self.routes]
        out = {name: float(sum(t[name] for t in per_route)) for name in TERMS}
        if self.data.latency_only:  # the seed's objective, summed exactly as ``total_latency``
            out["latency"] = self.total_latency
        return out

    @property
    def objective(self) -> float:
        """The instance's objective (``data.objective``) of this plan: the weighted sum of :attr:`terms`."""
        if self.data.latency_only:
            return self.total_latency
        return self.data.objective.combine(self.terms)

    @property
    def nominal_total_latency(self) -> float:
        """Sum of service starts under nominal travel times."""
        return float(sum(r.nominal_latency for r in self.routes))

    @property
    def idle_time(self) -> float:
        """Total worst-case waiting time over all routes."""
        return float(sum(r.idle_time for r in self.routes))

    @property
    def nominal_idle_time(self) -> float:
        """Total nominal waiting time over all routes."""
        return float(sum(r.nominal_idle_time for r in self.routes))

    @property
    def time_window_violation(self) -> float:
        """Sum over stops of worst-case lateness past the due time (plus late returns)."""
        return float(sum(r.violation.sum() + r.return_violation for r in self.routes))

    @property
    def capacity_excess(self) -> float:
        """Sum over routes of load above capacity."""
        return float(sum(r.capacity_excess for r in self.routes))

    def latency(self) -> dict[int, float]:
        """Worst-case service start per customer, keyed by the instance file's ids."""
        return {self.data.label(c): float(s) for r in self.routes for c, s in zip(r.customers, r.service_start)}

    def schedule(self) -> pd.DataFrame:
        """Per-stop schedule as a DataFrame (one row per visited customer)."""
        import pandas as pd

        rows = []
        d = self.data
        for k, r in enumerate(self.routes):
            load = 0.0
            for pos, c in enumerate(r.customers):
                load += float(d.demand[c])
                rows.append(
                    {
                        "route": k,
                        "vehicle": r.vehicle,
                        "position": pos + 1,
                        "customer": d.label(c),
                        "ready": float(d.ready[c]),
                        "due": float(d.due[c]),
                        "arrival": float(r.arrival[pos]),
                        "waiting": float(r.waiting[pos]),
                        "service_start": float(r.service_start[pos]),
                        "violation": float(r.violation[pos]),
                        "nominal_arrival": float(r.nominal_arrival[pos]),
                        "nominal_service_start": float(r.nominal_service_start[pos]),
                        "load": load,
                        "capacity": r.capacity,
                    }
                )
        return pd.DataFrame(rows)


def evaluate_route(
    data: ProblemData,
    route: Sequence[int],
    *,
    vehicle: int = -1,
    capacity: float | None = None,
    departure: float | None = None,
) -> RouteSchedule:
    """Schedule one route (internal customer indices) on the instance's uncertainty set.

    ``capacity`` defaults to the largest vehicle's; ``vehicle`` is only a label. The route
    leaves the depot at ``departure``; by default at 0, or, when the objective allows
    delayed departures, at the best time for the objective (:func:`best_departure`).
    """
    n = data.num_customers
    for c in route:
        if not 1 <= c <= n:
            raise InputError(f"route {list(route)}: node index {c} is not a customer (valid: 1..{n})")
    if departure is None:
        departure = best_departure(data, route)
    elif not (math.isfinite(departure) and departure >= 0):
        raise InputError(f"departure: must be a finite time >= 0, got {departure!r}")
    times = schedule_route(tables(data, "evaluate"), route, departure=departure)
    arrival = np.ascontiguousarray(times.arrival[:, -1])
    start = np.ascontiguousarray(times.start[:, -1])
    nom_arrival = np.ascontiguousarray(times.arrival[:, 0])
    nom_start = np.ascontiguousarray(times.start[:, 0])
    violation = np.maximum(0.0, start - data.due[list(route)]) if route else np.empty(0)
    cap = float(data.capacity.max()) if capacity is None else float(capacity)
    waiting = start - arrival
    nom_waiting = nom_start - nom_arrival
    for arr in (arrival, start, nom_arrival, nom_start, violation, waiting, nom_waiting):
        arr.setflags(write=False)
    return RouteSchedule(
        customers=tuple(route),
        vehicle=vehicle,
        capacity=cap,
        load=times.load,
        arrival=arrival,
        service_start=start,
        waiting=waiting,
        violation=violation,
        nominal_arrival=nom_arrival,
        nominal_service_start=nom_start,
        nominal_waiting=nom_waiting,
        return_time=float(times.back[-1]),
        nominal_return_time=float(times.back[0]),
        return_violation=times.return_lateness,
        departure=float(departure),
        weighted_latency=float((data.priority[list(route)] * start).sum()) if route else 0.0,
        distance=_distance(data, route),
        duration=_end_time(data, route, nom_start, float(times.back[0])) - departure if route else 0.0,
    )


def _distance(data: ProblemData, route: Sequence[int]) -> float:
    """Nominal travel time driven by ``route``, the return included when ``return_to_depot``."""
    if not route:
        return 0.0
    path = [0, *route, 0] if data.return_to_depot else [0, *route]
    d = data.travel_time
    return float(sum(d[i, j] for i, j in itertools.pairwise(path)))


def _end_time(data: ProblemData, route: Sequence[int], nominal_start: FloatArray, nominal_back: float) -> float:
    """When the route ends on the nominal schedule: back at the depot, or after its last service."""
    if data.return_to_depot:
        return nominal_back
    return float(nominal_start[-1] + data.service_time[route[-1]])


def route_objective(data: ProblemData, route: Sequence[int], departure: float | None = None) -> float:
    """The weighted cost (``data.objective``) of one route, leaving at ``departure`` (default: its best).

    Feasibility is not checked here: :func:`evaluate` judges it.
    """
    return data.objective.combine(evaluate_route(data, route, departure=departure).terms)


def best_departure(data: ProblemData, route: Sequence[int]) -> float:
    """The departure time of ``route`` that minimises its weighted cost, exactly (0 unless delays are allowed).

    Only with ``data.objective.delayed_departure``. Every term is linear in the departure
    between the breakpoints of :func:`rccvrptw.schedule.departure_breakpoints`, so the least
    cost over the feasible departures is at one of them (or at the latest feasible one); ties
    go to the earliest. A route that misses a window even when leaving at 0 leaves at 0.
    """
    if not data.objective.delayed_departure or not route:
        return 0.0
    points, latest = departure_breakpoints(tables(data, "evaluate"), route)
    if latest < 0:
        return 0.0
    candidates = [t for t in points if t <= latest] + ([latest] if math.isfinite(latest) else [])
    costs = [(route_objective(data, route, t), t) for t in sorted(set(candidates))]
    best_cost = min(c for c, _ in costs)
    return min(t for c, t in costs if c <= best_cost + IMPROVEMENT * max(1.0, abs(best_cost)))


def assign_vehicles(data: ProblemData, loads: Sequence[float]) -> list[int]:
    """Match routes to vehicles: heaviest route to the largest vehicle, and so on.

    Vehicles differ only in capacity, so this matching is feasible whenever any is.
    Returns the vehicle index of each route (``-1`` for routes beyond the fleet size).
    """
    order_routes = sorted(range(len(loads)), key=lambda i: (-loads[i], i))
    order_vehicles = data.vehicles_by_capacity
    out = [-1] * len(loads)
    for i, k in zip(order_routes, order_vehicles):
        out[i] = k
    return out


def evaluate(data: ProblemData, solution: Solution | Iterable[Iterable[int]]) -> Evaluation:
    """Evaluate a solution: worst-case and nominal schedules, cost and feasibility.

    Parameters
    ----------
    data
        The instance, including its uncertainty set (``epsilon``, ``budget``).
    solution
        A :class:`Solution` or a list of routes of internal customer indices ``1..n``.

    Returns
    -------
    Evaluation
        ``total_latency`` is the objective; ``reasons`` lists every feasibility problem
        (empty when feasible).

    Raises
    ------
    InputError
        If a route holds something that is not a customer index of ``data``.
    """
    sol = solution if isinstance(solution, Solution) else Solution(solution)
    reasons: list[str] = []
    loads = [float(data.demand[list(r)].sum()) for r in sol.routes if all(1 <= c <= data.num_customers for c in r)]
    if len(loads) != sol.num_routes:
        bad = next(c for r in sol.routes for c in r if not 1 <= c <= data.num_customers)
        raise InputError(
            f"solution: node index {bad} is not a customer of {data.name!r} (valid: 1..{data.num_customers})"
        )
    vehicles = assign_vehicles(data, loads)
    schedules: list[RouteSchedule] = []
    for k, (route, veh) in enumerate(zip(sol.routes, vehicles)):
        cap = float(data.capacity[veh]) if veh >= 0 else 0.0
        sched = evaluate_route(data, route, vehicle=veh, capacity=cap)
        schedules.append(sched)
        if not within(sched.load, cap) and veh >= 0:
            reasons.append(f"route {k}: load {sched.load:g} exceeds the capacity {cap:g} of vehicle {veh}")
        for pos, c in enumerate(route):
            if sched.violation[pos] > TOLERANCE:
                reasons.append(
                    f"customer {data.label(c)}: service starts at {sched.service_start[pos]:g}, "
                    f"after its due time {data.due[c]:g}"
                )
        if sched.return_violation > TOLERANCE:
            reasons.append(
                f"route {k}: returns to the depot at {sched.return_time:g}, after its due time {data.due[0]:g}"
            )
    if sol.num_routes > data.num_vehicles:
        reasons.append(f"{sol.num_routes} routes but only {data.num_vehicles} vehicles")
    seen: dict[int, int] = {}
    for c in sol.customers():
        seen[c] = seen.get(c, 0) + 1
    for c, times in sorted(seen.items()):
        if times > 1:
            reasons.append(f"customer {data.label(c)}: visited {times} times")
    missing = [data.label(c) for c in data.customers if c not in seen]
    if missing:
        shown = ", ".join(str(c) for c in missing[:10]) + (" ..." if len(missing) > 10 else "")
        reasons.append(f"{len(missing)} customer(s) not visited: {shown}")
    if data.objective.limits:
        per_route = [sched.terms for sched in schedules]
        reasons += data.objective.within_limits({name: sum(t[name] for t in per_route) for name in TERMS})

    size = data.num_customers + 1
    start = np.full(size, np.nan)
    nominal = np.full(size, np.nan)
    for sched in schedules:
        idx = list(sched.customers)
        start[idx] = sched.service_start
        nominal[idx] = sched.nominal_service_start
    start.setflags(write=False)
    nominal.setflags(write=False)
    return Evaluation(
        data=data,
        solution=sol,
        routes=tuple(schedules),
        reasons=tuple(reasons),
        service_start=start,
        nominal_service_start=nominal,
    )


def verified(
    data: ProblemData,
    solution: Solution | Iterable[Iterable[int]],
    claimed: float | None,
    source: str,
    *,
    feasible: bool = True,
) -> Evaluation:
    """Evaluate a solver's plan and check the solver's own claim about it.

    The one policy for every method: the plan must be feasible (unless ``feasible=False``,
    for heuristics that may return their best infeasible plan) and the solver's claimed
    objective must match the evaluator's to a relative ``OBJECTIVE_RTOL``; otherwise it is a bug and
    :class:`~rccvrptw.errors.EvaluationMismatchError` is raised.
    """
    ev = evaluate(data, solution)
    if feasible and not ev.feasible:
        raise EvaluationMismatchError(f"{source} returned a plan the evaluator rejects: {'; '.join(ev.reasons)}")
    if claimed is not None and ev.feasible:
        obj = ev.objective
        if not abs(claimed - obj) <= OBJECTIVE_RTOL * max(1.0, abs(obj)):
            raise EvaluationMismatchError(f"{source} claims objective {claimed!r}, the evaluator says {obj!r}")
    return ev
