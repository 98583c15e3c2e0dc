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
from rccvrptw.schedule import (
    IMPROVEMENT,
    TOLERANCE,
    TripTimes,
    departure_breakpoints,
    fleet,
    schedule_route,
    schedule_tour,
    tables,
    within,
)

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
    "evaluate_tour",
    "route_objective",
    "tour_objective",
    "verified",
]

#: Relative tolerance between a solver's claimed objective and the evaluator's.
OBJECTIVE_RTOL = 1e-6

#: The schedule algebra's tolerance (:data:`rccvrptw.schedule.TOLERANCE`), under its old name.
FEASIBILITY_TOL = TOLERANCE

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Solution:
    """A plan: sequences of customers (internal indices ``1..n``), one per vehicle trip.

    Empty routes are dropped. Without ``vehicles`` every route is one vehicle's only trip,
    and routes are matched to vehicles by the evaluator (vehicles that differ only in capacity:
    the heaviest route goes to the largest vehicle). With ``vehicles`` (one index per route)
    the routes of a vehicle are its trips, in the order given.
    """

    routes: tuple[tuple[int, ...], ...]
    vehicles: tuple[int, ...] | None = None

    def __init__(self, routes: Iterable[Iterable[int]], vehicles: Iterable[int] | None = None) -> None:
        raw = [tuple(int(c) for c in r) for r in routes]
        owners: list[int] | None = None
        if vehicles is not None:
            try:
                owners = [int(v) for v in vehicles]
            except (TypeError, ValueError) as exc:
                raise InputError(f"solution: vehicles must be vehicle indices, got {vehicles!r}") from exc
            if len(owners) != len(raw):
                raise InputError(f"solution: {len(raw)} routes but {len(owners)} vehicle indices")
        keep = [k for k, seq in enumerate(raw) if seq]
        object.__setattr__(self, "routes", tuple(raw[k] for k in keep))
        object.__setattr__(self, "vehicles", None if owners is None else tuple(owners[k] for k in keep))

    @classmethod
    def from_labels(
        cls, data: ProblemData, routes: Iterable[Iterable[int]], vehicles: Iterable[int] | None = None
    ) -> Solution:
        """Build a solution from customer ids as numbered in the instance file."""
        return cls([[data.index_of(c) for c in r] for r in routes], vehicles)

    @classmethod
    def from_tours(cls, tours: Iterable[Iterable[Iterable[int]]]) -> Solution:
        """A plan from one list of trips per vehicle (``tours[k]``: the trips of vehicle ``k``)."""
        routes: list[tuple[int, ...]] = []
        owners: list[int] = []
        for k, trips in enumerate(tours):
            for trip in trips:
                routes.append(tuple(trip))
                owners.append(k)
        return cls(routes, owners)

    def tours(self, num_vehicles: int) -> list[list[tuple[int, ...]]]:
        """The trips of every vehicle, in order (needs explicit ``vehicles``)."""
        if self.vehicles is None:
            raise InputError("solution: its routes are not assigned to vehicles")
        out: list[list[tuple[int, ...]]] = [[] for _ in range(num_vehicles)]
        for route, v in zip(self.routes, self.vehicles):
            out[v].append(route)
        return out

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
    trip: int = 0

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
                        "trip": r.trip,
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

    A single trip from the depot: ``capacity`` defaults to the largest vehicle's; ``vehicle``
    is only a label. The route leaves the depot at ``departure``; by default at 0, or, when
    the objective allows delayed departures, at the best time for the objective
    (:func:`best_departure`). Tours of several trips and vehicles starting mid-shift are
    scheduled by :func:`evaluate`.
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
    cap = float(data.capacity.max()) if capacity is None else float(capacity)
    trip = TripTimes(float(departure), times, times.return_lateness, data.return_to_depot)
    return _route_schedule(data, route, trip, vehicle=vehicle, index=0, capacity=cap, origin=None)


def _route_schedule(
    data: ProblemData,
    route: Sequence[int],
    trip: TripTimes,
    *,
    vehicle: int,
    index: int,
    capacity: float,
    origin: FloatArray | None,
) -> RouteSchedule:
    """The report of one scheduled trip; ``origin``: nominal travel times from a free start."""
    times = trip.times
    arrival = np.ascontiguousarray(times.arrival[:, -1])
    start = np.ascontiguousarray(times.start[:, -1])
    nom_arrival = np.ascontiguousarray(times.arrival[:, 0])
    nom_start = np.ascontiguousarray(times.start[:, 0])
    violation = np.maximum(0.0, start - data.due[list(route)]) if route else np.empty(0)
    waiting = start - arrival
    nom_waiting = nom_start - nom_arrival
    for arr in (arrival, start, nom_arrival, nom_start, violation, waiting, nom_waiting):
        arr.setflags(write=False)
    departure = trip.departure
    return RouteSchedule(
        customers=tuple(route),
        vehicle=vehicle,
        capacity=capacity,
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
        return_violation=trip.return_lateness,
        departure=float(departure),
        weighted_latency=float((data.priority[list(route)] * start).sum()) if route else 0.0,
        distance=_distance(data, route, trip.returns, origin),
        duration=_end_time(data, route, nom_start, float(times.back[0]), trip.returns) - departure if route else 0.0,
        trip=index,
    )


def _distance(data: ProblemData, route: Sequence[int], returns: bool, origin: FloatArray | None) -> float:
    """Nominal travel time driven by ``route``, the return included when it is driven (``returns``)."""
    if not route:
        return 0.0
    path = [0, *route, 0] if returns else [0, *route]
    d = data.travel_time
    legs = [float(d[i, j]) for i, j in itertools.pairwise(path)]
    if origin is not None:
        legs[0] = float(origin[route[0]])
    return float(sum(legs))


def _end_time(
    data: ProblemData, route: Sequence[int], nominal_start: FloatArray, nominal_back: float, returns: bool
) -> float:
    """When the trip ends on the nominal schedule: back at the depot, or after its last service."""
    if returns:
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
        The instance, including its uncertainty set (``epsilon``, ``budget``), trips and starts.
    solution
        A :class:`Solution` or a list of routes of internal customer indices ``1..n``.

    Returns
    -------
    Evaluation
        ``objective`` is the instance's objective; ``reasons`` lists every feasibility problem
        (empty when feasible).

    Raises
    ------
    InputError
        If a route holds something that is not a customer index of ``data``, a vehicle index
        is not one of the fleet, or the plan does not say which vehicle drives each route
        while the vehicles differ by more than their capacity (starts, reload times, shifts).
    """
    sol = solution if isinstance(solution, Solution) else Solution(solution)
    n = data.num_customers
    bad = next((c for r in sol.routes for c in r if not 1 <= c <= n), None)
    if bad is not None:
        raise InputError(f"solution: node index {bad} is not a customer of {data.name!r} (valid: 1..{n})")
    owners = _owners(data, sol)
    schedules = _schedule_plan(data, sol, owners)
    reasons = _route_reasons(data, schedules)
    reasons += _fleet_reasons(data, sol, owners)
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

    size = n + 1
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


def _owners(data: ProblemData, sol: Solution) -> list[int]:
    """The vehicle of every route: the plan's own, or matched by load (``-1``: beyond the fleet)."""
    if sol.vehicles is None:
        if not data.interchangeable:
            raise InputError(
                f"solution: the vehicles of {data.name!r} differ by more than their capacity (starts, parcels on "
                "board, reload times or shift ends); say which vehicle drives each route (Solution(routes, vehicles))"
            )
        return assign_vehicles(data, [float(data.demand[list(r)].sum()) for r in sol.routes])
    k = data.num_vehicles
    for v in sol.vehicles:
        if not 0 <= v < k:
            raise InputError(f"solution: vehicle {v} is not one of the fleet of {data.name!r} (valid: 0..{k - 1})")
    return list(sol.vehicles)


def evaluate_tour(data: ProblemData, vehicle: int, trips: Sequence[Sequence[int]]) -> list[RouteSchedule]:
    """Schedule the trips of ``vehicle`` in turn (internal customer indices), one report per trip.

    Feasibility is not judged here (:func:`evaluate` does); the cost of the tour is
    ``data.objective.combine`` of the sum of the trips' :attr:`RouteSchedule.terms`.
    """
    tab = tables(data, "evaluate")
    fl = fleet(data, "evaluate")
    first = best_departure(data, trips[0]) if data.objective.delayed_departure and trips else None
    cap = float(data.capacity[vehicle])
    out = []
    for index, (trip, tt) in enumerate(zip(trips, schedule_tour(tab, fl, vehicle, trips, first_departure=first))):
        origin = fl.origin(vehicle, index)
        nominal_row = None if origin is None else data.starts[vehicle].travel_time
        out.append(_route_schedule(data, trip, tt, vehicle=vehicle, index=index, capacity=cap, origin=nominal_row))
    return out


def tour_objective(data: ProblemData, vehicle: int, trips: Sequence[Sequence[int]]) -> float:
    """The weighted cost (``data.objective``) of one vehicle's trips; feasibility is :func:`evaluate`'s to judge."""
    per_trip = [r.terms for r in evaluate_tour(data, vehicle, trips)]
    return data.objective.combine({name: sum(t[name] for t in per_trip) for name in TERMS})


def _schedule_plan(data: ProblemData, sol: Solution, owners: Sequence[int]) -> list[RouteSchedule]:
    """Every route's schedule, each vehicle's trips scheduled in turn."""
    out: list[RouteSchedule | None] = [None] * sol.num_routes
    for v in range(data.num_vehicles):
        idx = [k for k, owner in enumerate(owners) if owner == v]
        if idx:
            for k, sched in zip(idx, evaluate_tour(data, v, [sol.routes[k] for k in idx])):
                out[k] = sched
    for k, owner in enumerate(owners):
        if owner < 0:  # more routes than vehicles: reported, scheduled from the depot at 0
            out[k] = evaluate_route(data, sol.routes[k], vehicle=-1, capacity=0.0, departure=0.0)
    return [r for r in out if r is not None]


def _route_reasons(data: ProblemData, schedules: Sequence[RouteSchedule]) -> list[str]:
    """Loads, windows and returns of every route."""
    reasons: list[str] = []
    many = data.max_trips > 1
    for k, sched in enumerate(schedules):
        veh = sched.vehicle
        name = f"route {k}" + (f" (vehicle {veh}, trip {sched.trip})" if many and veh >= 0 else "")
        if not within(sched.load, sched.capacity) and veh >= 0:
            reasons.append(f"{name}: load {sched.load:g} exceeds the capacity {sched.capacity:g} of vehicle {veh}")
        for pos, c in enumerate(sched.customers):
            if sched.violation[pos] > TOLERANCE:
                reasons.append(
                    f"customer {data.label(c)}: service starts at {sched.service_start[pos]:g}, "
                    f"after its due time {data.due[c]:g}"
                )
        if sched.return_violation > TOLERANCE:
            limit = data.vehicle_horizon(veh) if veh >= 0 else data.horizon
            what = f"its due time {data.due[0]:g}" if limit == data.horizon else f"the end of its shift {limit:g}"
            reasons.append(f"{name}: returns to the depot at {sched.return_time:g}, after {what}")
    return reasons


def _fleet_reasons(data: ProblemData, sol: Solution, owners: Sequence[int]) -> list[str]:
    """Routes beyond the fleet, trips per vehicle and parcels already on board."""
    reasons: list[str] = []
    if sol.vehicles is None and sol.num_routes > data.num_vehicles:
        reasons.append(f"{sol.num_routes} routes but only {data.num_vehicles} vehicles")
    for v, st in enumerate(data.starts):
        trips = [sol.routes[k] for k, owner in enumerate(owners) if owner == v]
        if len(trips) > data.max_trips:
            reasons.append(f"vehicle {v}: {len(trips)} trips, more than max_trips={data.max_trips}")
        if not st.onboard:
            continue
        first = set(trips[0]) if trips else set()
        onboard = set(st.onboard)
        if not onboard <= first:
            left = sorted(data.label(c) for c in onboard - first)
            reasons.append(
                f"vehicle {v}: the parcels on board for customer(s) {left} are not delivered on its first trip"
            )
        if not st.at_depot and first - onboard:
            extra = sorted(data.label(c) for c in first - onboard)
            reasons.append(
                f"vehicle {v}: starts away from the depot, so its first trip serves only the customers whose "
                f"parcels are on board, not {extra}"
            )
    return reasons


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
