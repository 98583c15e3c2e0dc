"""The route-schedule algebra: the one definition of how a vehicle's schedule grows.

Everything the library decides about time, windows and load is written here once, as a
plain-Python *reference*; :mod:`rccvrptw.schedule_jit` is its one compiled (numba) twin, and
property tests pin the two to each other bit for bit and to brute force. The evaluator, the
construction heuristic, enumeration, branch-and-price (route costs and label extension), the
hybrid genetic search, Monte Carlo simulation and the constants of the MILP models all go
through one of the two (``docs/architecture.md``).

**The recursion.** A route ``0 → v1 → … → vm`` is scheduled on ``G + 1`` *layers*; layer ``g``
holds the latest departure possible when at most ``g`` arcs so far took their deviation::

    arrival(j, g) = max(leave(i, g) + base[i, j], leave(i, g − 1) + deviated[i, j])
    start(j, g)   = max(ready[j], arrival(j, g))        # waiting never helps the objective
    leave(j, g)   = start(j, g) + service[j]

with ``leave(0, g) = service[0]``, ``base = d̄`` and ``deviated = d̄ + ε̂`` (summed once, when
the instance is built, so that every caller adds the same two floats). The top layer ``G``
is the worst case: its service starts are the *promised* times whose sum is the objective.

* **Nominal**: ``G = 0`` on ``d̄``.
* **Box**: the top layer deviates on every arc (``absorbing``): ``G = 1`` with layer 0 nominal,
  or, when only the worst case matters (search, pricing), ``G = 0`` on ``d̄ + ε``.
* **Budget Γ** (Bertsimas & Sim): ``G = min(Γ, n + 1)``, layer 0 nominal.

**Feasibility.** A stop is late when its worst-case start is after ``due`` by more than
:data:`TOLERANCE`; a route carries at most its vehicle's capacity; with ``return_to_depot``
the worst-case return must be back by the depot's due time (otherwise the return is free).
In *time-warp* mode (the penalised relaxation of the search, as in Vidal's HGS) a late
vehicle is sent back to the due time and the lateness is counted as warp; a route without
warp has exactly the plain schedule.

**Trips and starts.** A vehicle's *tour* is a sequence of trips (:class:`Fleet`,
:func:`schedule_tour`). Its first trip leaves at the vehicle's start time — from the depot, or
from a free position (its own rows of travel times) when parcels are already on board; a
vehicle away from the depot with nothing on board first drives back and reloads. Trip ``t+1``
leaves the depot at the worst-case return of trip ``t`` plus the reload time, on every layer:
the promised departure is a fixed time, so each trip is scheduled by the recursion above on its
own (a budget ``Γ`` bounds the deviating arcs of each trip). Every return followed by another
trip must be back by ``min(due[0], shift_end)``; the last one only with ``return_to_depot``.

**Concatenation.** Latency with waiting is not a sum of arc costs, so a route is extended arc
by arc (:class:`Prefix`). Where the problem allows it — one layer, no waiting in the suffix —
a stored suffix shifts in O(1) (:class:`Segment`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from rccvrptw.problem import ProblemData

__all__ = [
    "IMPROVEMENT",
    "TOLERANCE",
    "Fleet",
    "Prefix",
    "RouteTimes",
    "Segment",
    "Tables",
    "TripTimes",
    "View",
    "arrivals",
    "departure_breakpoints",
    "extend",
    "fleet",
    "infeasibility_reasons",
    "leg",
    "route_latency",
    "schedule_route",
    "schedule_tour",
    "tables",
    "tour_latency",
]

#: The one absolute tolerance on time windows, capacities and the return time.
TOLERANCE = 1e-6

#: The smallest drop in cost that heuristics count as an improvement (guards against cycling
#: on rounding noise; it decides nothing about feasibility).
IMPROVEMENT = 1e-9

FloatArray = NDArray[np.float64]

#: ``"evaluate"``: layer 0 is the nominal schedule (reports); ``"worst"``: only the worst case
#: is kept (a box is one layer on ``d̄ + ε``), for search and pricing.
View = Literal["evaluate", "worst"]


class Tables(NamedTuple):
    """What the recursion reads: one structure for the reference and the compiled twin.

    Attributes
    ----------
    base, deviated
        Travel time of an arc that keeps / takes its deviation, ``(n+1, n+1)``.
    ready, due, service, demand
        Per node, index 0 the depot.
    layers
        ``G``: deviation layers above layer 0.
    absorbing
        The top layer deviates on every arc (box).
    return_to_depot, horizon
        Whether the return is constrained, and by which time.
    """

    base: FloatArray
    deviated: FloatArray
    ready: FloatArray
    due: FloatArray
    service: FloatArray
    demand: FloatArray
    layers: int
    absorbing: bool
    return_to_depot: bool
    horizon: float

    @property
    def top(self) -> int:
        """Index of the worst-case layer."""
        return self.layers


_CACHE_ATTR = "_schedule_tables"


def tables(data: ProblemData, view: View = "evaluate") -> Tables:
    """The schedule tables of ``data`` (built once per instance and view, then cached).

    Parameters
    ----------
    data
        The instance; its uncertainty set decides the layers.
    view
        ``"evaluate"`` keeps the nominal schedule as layer 0; ``"worst"`` keeps only what
        decides cost and feasibility (one layer for a box).
    """
    if view not in ("evaluate", "worst"):
        raise ValueError(f"view {view!r}: expected 'evaluate' or 'worst'")
    cache: dict[str, Tables] | None = getattr(data, _CACHE_ATTR, None)
    if cache is None:
        cache = {}
        object.__setattr__(data, _CACHE_ATTR, cache)
    if view not in cache:
        cache[view] = _build(data, view)
    return cache[view]


def _build(data: ProblemData, view: View) -> Tables:
    nominal = np.array(data.travel_time, dtype=np.float64)
    worst = np.array(data.worst_travel_time, dtype=np.float64)
    n = data.num_customers
    if data.is_nominal:
        base, deviated, layers, absorbing = nominal, nominal, 0, False
    elif data.budget is None:
        if view == "worst":
            base, deviated, layers, absorbing = worst, worst, 0, False
        else:
            base, deviated, layers, absorbing = nominal, worst, 1, True
    else:
        # Layers beyond the longest route (n + 1 arcs) repeat the top one exactly.
        base, deviated, layers, absorbing = nominal, worst, min(int(data.budget), n + 1), False

    def frozen(a: FloatArray) -> FloatArray:
        out = np.ascontiguousarray(a, dtype=np.float64)
        out.setflags(write=False)
        return out

    return Tables(
        base=frozen(base),
        deviated=frozen(deviated),
        ready=frozen(data.ready),
        due=frozen(data.due),
        service=frozen(data.service_time),
        demand=frozen(data.demand),
        layers=layers,
        absorbing=absorbing,
        return_to_depot=bool(data.return_to_depot),
        horizon=float(data.due[0]),
    )


# ---------------------------------------------------------------------- one arc


def leg(leave: float, travel: float, ready: float) -> tuple[float, float]:
    """One leg on one layer: ``(arrival, service start)``; many at once: ``leg_many``."""
    arrival = leave + travel
    return arrival, (arrival if arrival > ready else ready)


def leg_many(
    leave: FloatArray,
    travel: FloatArray,
    ready: float | FloatArray,
    start: FloatArray | None = None,
    waiting: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """:func:`leg` on many layers or sampled travel times at once: ``(service start, waiting)``.

    ``start`` and ``waiting`` may be given to be written in place (Monte Carlo simulation).
    """
    start = np.add(leave, travel, out=start)  # the arrival, for now
    waiting = np.negative(start, out=waiting)
    np.maximum(start, ready, out=start)
    waiting += start
    return start, waiting


#: A free position's travel times to every node: ``(base row, deviated row)``.
Origin = tuple[FloatArray, FloatArray]


def arrivals(tab: Tables, leave: Sequence[float], i: int, j: int, origin: Origin | None = None) -> list[float]:
    """Arrival at ``j`` per layer after leaving ``i`` at ``leave`` (``j = 0``: the return).

    With ``origin`` the vehicle leaves a free position instead of node ``i``.
    """
    if origin is None:
        b = float(tab.base[i, j])
        e = float(tab.deviated[i, j])
    else:
        b = float(origin[0][j])
        e = float(origin[1][j])
    top = tab.layers
    out = []
    for g in range(top + 1):
        if g == top and tab.absorbing:
            a = leave[g] + e
        else:
            a = leave[g] + b
            if g > 0:
                a2 = leave[g - 1] + e
                if a2 > a:
                    a = a2
        out.append(a)
    return out


def extend(
    tab: Tables, leave: Sequence[float], i: int, j: int, *, warp: bool = False, origin: Origin | None = None
) -> tuple[list[float], list[float], list[float], float]:
    """Serve ``j`` after ``i`` (or after a free position ``origin``): ``(arrival, start, leave, lateness)`` per layer.

    ``lateness`` is the worst case's ``max(0, start − due[j])``. With ``warp`` a late
    layer is sent back to ``due[j]`` (time warp) before the service time is added.
    """
    r = float(tab.ready[j])
    u = float(tab.due[j])
    s_j = float(tab.service[j])
    arr = arrivals(tab, leave, i, j, origin)
    start = []
    nxt = []
    for a in arr:
        s = a if a > r else r
        if warp and s > u:
            s = u
        start.append(s)
        nxt.append(s + s_j)
    top = arr[-1]
    late = top - u if top > u else 0.0
    return arr, start, nxt, late


def depart(tab: Tables, at: float = 0.0) -> list[float]:
    """Departure layers from the depot at the start of a route that leaves at time ``at``."""
    return [at + float(tab.service[0])] * (tab.layers + 1)


def return_lateness(tab: Tables, leave: Sequence[float], i: int) -> tuple[float, float]:
    """``(worst-case return time, lateness past the horizon)`` after leaving ``i``.

    The lateness is 0 unless ``return_to_depot`` is set (the return is free otherwise).
    """
    back = arrivals(tab, leave, i, 0)[-1]
    if not tab.return_to_depot:
        return back, 0.0
    return back, (back - tab.horizon if back > tab.horizon else 0.0)


# ---------------------------------------------------------------------- a route


@dataclass(frozen=True)
class Prefix:
    """A partial route from the depot: its last node, departure layers, latency, warp, load.

    The analogue of a PyVRP segment for this objective: extended arc by arc by
    :meth:`extend` (one call of the recursion), closed by :meth:`close`.
    """

    last: int
    leave: tuple[float, ...]
    latency: float = 0.0
    lateness: float = 0.0
    load: float = 0.0
    size: int = 0

    @classmethod
    def start(cls, tab: Tables) -> Prefix:
        """The empty route at the depot."""
        return cls(0, tuple(depart(tab)))

    def extend(self, tab: Tables, j: int, *, warp: bool = False) -> Prefix:
        """This prefix followed by customer ``j``."""
        _, start, leave, late = extend(tab, self.leave, self.last, j, warp=warp)
        return Prefix(
            j,
            tuple(leave),
            self.latency + start[-1],
            self.lateness + late,
            self.load + float(tab.demand[j]),
            self.size + 1,
        )

    def close(self, tab: Tables) -> float:
        """Lateness of the return (0 for an empty route or a free return)."""
        if self.size == 0:
            return 0.0
        return return_lateness(tab, self.leave, self.last)[1]


@dataclass(frozen=True, eq=False)
class RouteTimes:
    """The full schedule of a route on every layer (rows = stops, columns = layers)."""

    arrival: FloatArray
    start: FloatArray
    lateness: FloatArray
    back: FloatArray
    return_lateness: float
    load: float

    @property
    def latency(self) -> float:
        """Sum of worst-case service starts."""
        return float(self.start[:, -1].sum()) if self.start.size else 0.0


def schedule_route(
    tab: Tables, route: Sequence[int], *, warp: bool = False, departure: float = 0.0, origin: Origin | None = None
) -> RouteTimes:
    """Schedule ``route`` (customer indices) on every layer of ``tab``, leaving the depot at ``departure``.

    With ``origin`` the route leaves a free position at ``departure`` instead (no depot service).
    """
    m = len(route)
    width = tab.layers + 1
    arrival = np.empty((m, width))
    start = np.empty((m, width))
    lateness = np.empty(m)
    leave = depart(tab, departure) if origin is None else [float(departure)] * width
    prev = 0
    load = 0.0
    for k, v in enumerate(route):
        arr, st, leave, late = extend(tab, leave, prev, v, warp=warp, origin=origin if k == 0 else None)
        arrival[k] = arr
        start[k] = st
        lateness[k] = late
        load += float(tab.demand[v])
        prev = v
    back = np.array(arrivals(tab, leave, prev, 0))
    ret_late = 0.0
    if tab.return_to_depot and m:
        ret_late = float(back[-1] - tab.horizon) if back[-1] > tab.horizon else 0.0
    return RouteTimes(arrival, start, lateness, back, ret_late, load)


def departure_breakpoints(tab: Tables, route: Sequence[int]) -> tuple[list[float], float]:
    """Where a route's schedule changes slope as its departure ``t`` grows, and the latest feasible ``t``.

    Every start (every layer) and the return are ``max(t + D, C)``: ``D`` the time from the
    depot without waiting, ``C`` the start forced by the windows alone (``t = −inf``). A
    start's slope in ``t`` turns from 0 to 1 at ``C − D``; every cost built from these times is
    linear between consecutive breakpoints, so its least value over ``[0, latest]`` is at 0,
    at a breakpoint or at ``latest``. ``latest`` is the largest ``t`` keeping every worst-case
    start by its due time (and the return by the horizon with ``return_to_depot``); it is
    ``-inf`` when even ``t = 0`` misses a window, ``inf`` when nothing ever binds.
    """
    free = schedule_route(tab._replace(ready=np.full_like(tab.ready, -math.inf)), route)
    forced = schedule_route(tab, route, departure=-math.inf)
    points = {0.0}
    for d_row, c_row in ((free.start, forced.start), (free.back[None, :], forced.back[None, :])):
        breaks = c_row - d_row
        points.update(float(b) for b in breaks[np.isfinite(breaks)].ravel() if b > 0)
    latest = math.inf
    if route:
        due = tab.due[list(route)]
        if np.any(forced.start[:, -1] > due + TOLERANCE):
            return sorted(points), -math.inf
        latest = float(np.min(due - free.start[:, -1]))
        if tab.return_to_depot:
            if forced.back[-1] > tab.horizon + TOLERANCE:
                return sorted(points), -math.inf
            latest = min(latest, float(tab.horizon - free.back[-1]))
    return sorted(points), latest


def route_latency(tab: Tables, route: Sequence[int], capacity: float = math.inf) -> float:
    """Worst-case latency of a route, ``inf`` when it misses a window, the return or ``capacity``.

    The cost and feasibility of one route as every exact method sees them.
    """
    if tab.layers == 0:
        return _one_layer_latency(tab, route, capacity)
    leave = depart(tab)
    prev = 0
    total = 0.0
    load = 0.0
    due = tab.due
    for v in route:
        _, start, leave, _late = extend(tab, leave, prev, v)
        if start[-1] > due[v] + TOLERANCE:
            return math.inf
        total += start[-1]
        load += float(tab.demand[v])
        prev = v
    if load > capacity + TOLERANCE:
        return math.inf
    if route and return_lateness(tab, leave, prev)[1] > TOLERANCE:
        return math.inf
    return total


def _one_layer_latency(tab: Tables, route: Sequence[int], capacity: float) -> float:
    """:func:`route_latency` on one layer (nominal, or a box's worst view): :func:`leg` per arc.

    The same floats as :func:`extend` (one layer, never absorbing), without its per-layer lists:
    the construction heuristic calls this in its inner loop.
    """
    base, ready, due, service, demand = tab.base, tab.ready, tab.due, tab.service, tab.demand
    leave = float(service[0])
    prev = 0
    total = 0.0
    load = 0.0
    for v in route:
        _, start = leg(leave, float(base[prev, v]), float(ready[v]))
        if start > due[v] + TOLERANCE:
            return math.inf
        total += start
        load += float(demand[v])
        leave = start + float(service[v])
        prev = v
    if load > capacity + TOLERANCE:
        return math.inf
    if route and tab.return_to_depot and leave + float(base[prev, 0]) > tab.horizon + TOLERANCE:
        return math.inf
    return total


def within(value: float, limit: float) -> bool:
    """``value ≤ limit`` up to :data:`TOLERANCE` (windows, capacities, the return)."""
    return value <= limit + TOLERANCE


@dataclass(frozen=True)
class Segment:
    """A stored one-layer suffix of a route, for O(1) re-use when its entry time shifts.

    ``count`` stops, ``latency`` of its service starts, ``leave`` from its last stop,
    ``earliest_slack``: how much earlier it may be entered before a window's ready time binds,
    ``latest_slack``: how much later before a due time is missed, ``waits``: some stop waits
    for its window. Without waiting, entering ``delta`` later (``−earliest_slack ≤ delta ≤
    latest_slack``) shifts every start by ``delta``: latency ``+ count·delta``, departure
    ``+ delta``. With waiting no O(1) rule holds (a later entry may be absorbed by the wait).
    """

    count: int
    latency: float
    leave: float
    earliest_slack: float
    latest_slack: float
    waits: bool

    @classmethod
    def of(cls, tab: Tables, entry_leave: float, before: int, route: Sequence[int]) -> Segment:
        """The segment of ``route`` entered by leaving ``before`` at ``entry_leave`` (one layer)."""
        if tab.layers != 0:
            raise ValueError("Segment: concatenation holds on one layer only (nominal, or a box's worst view)")
        leave = entry_leave
        prev = before
        lat = 0.0
        early = math.inf
        late = math.inf
        for v in route:
            arr, start = leg(leave, float(tab.base[prev, v]), float(tab.ready[v]))
            early = min(early, arr - float(tab.ready[v]))
            late = min(late, float(tab.due[v]) - start)
            lat += start
            leave = start + float(tab.service[v])
            prev = v
        return cls(len(route), lat, leave, max(0.0, early), late, early < 0.0)

    def shifted(self, delta: float) -> tuple[float, float] | None:
        """``(latency, leave)`` when entered ``delta`` later, ``None`` where no O(1) rule holds."""
        if delta == 0.0:
            return self.latency, self.leave
        if self.waits or not -self.earliest_slack <= delta <= self.latest_slack:
            return None
        return self.latency + self.count * delta, self.leave + delta


# ---------------------------------------------------------------------- tours


class Fleet(NamedTuple):
    """Per-vehicle data of tours: trips, reloads, shift ends and starts (``K`` vehicles).

    Attributes
    ----------
    max_trips
        Trips per vehicle.
    reload, horizon
        Reload time and latest return to the depot (``min(due[0], shift_end)``), per vehicle.
    start_time
        When each vehicle may leave its start.
    away, loaded
        Whether each vehicle starts away from the depot, and with parcels on board.
    start_base, start_deviated
        ``(K, n+1)``: travel time from each vehicle's start to every node, keeping / taking
        its deviation (the depot's rows of ``base``/``deviated`` for a vehicle at the depot).
    onboard
        Per node, the vehicle whose parcel for it is on board (``-1``: none).
    """

    max_trips: int
    reload: FloatArray
    horizon: FloatArray
    start_time: FloatArray
    away: NDArray[np.bool_]
    loaded: NDArray[np.bool_]
    start_base: FloatArray
    start_deviated: FloatArray
    onboard: NDArray[np.int64]

    def origin(self, vehicle: int, trip: int) -> Origin | None:
        """The free position trip ``trip`` of ``vehicle`` leaves from (``None``: the depot)."""
        if trip == 0 and self.away[vehicle] and self.loaded[vehicle]:
            return self.start_base[vehicle], self.start_deviated[vehicle]
        return None

    def first_departure(self, vehicle: int) -> float:
        """When the first trip of ``vehicle`` leaves (after driving back and reloading if it must)."""
        t = float(self.start_time[vehicle])
        if self.away[vehicle] and not self.loaded[vehicle]:
            t += float(self.start_deviated[vehicle, 0]) + float(self.reload[vehicle])
        return t


_FLEET_ATTR = "_fleet_tables"


def fleet(data: ProblemData, view: View = "evaluate") -> Fleet:
    """The per-vehicle tables of ``data`` for ``view`` (as :func:`tables`; built once, cached)."""
    cache: dict[str, Fleet] | None = getattr(data, _FLEET_ATTR, None)
    if cache is None:
        cache = {}
        object.__setattr__(data, _FLEET_ATTR, cache)
    if view not in cache:
        worst_only = view == "worst" and data.budget is None and not data.is_nominal
        cache[view] = _build_fleet(data, tables(data, view), worst_only)
    return cache[view]


def _build_fleet(data: ProblemData, tab: Tables, worst_only: bool) -> Fleet:
    k = data.num_vehicles
    size = data.num_customers + 1
    base = np.empty((k, size))
    deviated = np.empty((k, size))
    onboard = np.full(size, -1, dtype=np.int64)
    for v, st in enumerate(data.starts):
        if st.travel_time is None:
            base[v] = tab.base[0]
            deviated[v] = tab.deviated[0]
        else:
            assert st.deviation is not None
            worst = st.travel_time + st.deviation
            base[v] = worst if worst_only else st.travel_time
            deviated[v] = worst
        onboard[list(st.onboard)] = v

    def frozen(a: NDArray[Any]) -> NDArray[Any]:
        out = np.ascontiguousarray(a)
        out.setflags(write=False)
        return out

    return Fleet(
        max_trips=int(data.max_trips),
        reload=frozen(np.array(data.reload_time, dtype=np.float64)),
        horizon=frozen(np.minimum(float(data.due[0]), np.array(data.shift_end, dtype=np.float64))),
        start_time=frozen(np.array([st.time for st in data.starts])),
        away=frozen(np.array([not st.at_depot for st in data.starts])),
        loaded=frozen(np.array([bool(st.onboard) for st in data.starts])),
        start_base=frozen(base),
        start_deviated=frozen(deviated),
        onboard=frozen(onboard),
    )


class TripTimes(NamedTuple):
    """One trip of a tour: when it leaves, its schedule, and how late its return is."""

    departure: float
    times: RouteTimes
    return_lateness: float
    returns: bool


def schedule_tour(
    tab: Tables,
    fl: Fleet,
    vehicle: int,
    trips: Sequence[Sequence[int]],
    *,
    warp: bool = False,
    first_departure: float | None = None,
) -> list[TripTimes]:
    """Schedule the trips of one vehicle in turn on every layer.

    Trip ``t+1`` leaves the depot at the worst-case return of trip ``t`` plus the reload
    time. ``returns`` is whether a trip's return is constrained (another trip follows, or
    ``return_to_depot``); its lateness is past the vehicle's horizon. ``first_departure``
    overrides when the first trip leaves (a delayed departure).
    """
    out: list[TripTimes] = []
    t = fl.first_departure(vehicle) if first_departure is None else first_departure
    limit = float(fl.horizon[vehicle])
    last = len(trips) - 1
    for index, trip in enumerate(trips):
        times = schedule_route(tab, trip, warp=warp, departure=t, origin=fl.origin(vehicle, index))
        back = float(times.back[-1])
        returns = index < last or tab.return_to_depot
        late = back - limit if returns and trip and back > limit else 0.0
        out.append(TripTimes(t, times, late, returns))
        t = back + float(fl.reload[vehicle])
    return out


def tour_latency(tab: Tables, fl: Fleet, vehicle: int, trips: Sequence[Sequence[int]], capacity: float) -> float:
    """Worst-case latency of a vehicle's trips, ``inf`` when a window, a return or ``capacity`` is missed.

    The cost and feasibility of a tour as exact methods see them (trip counts and parcels on
    board are the evaluator's to check).
    """
    total = 0.0
    for trip in schedule_tour(tab, fl, vehicle, trips):
        tt = trip.times
        if tt.load > capacity + TOLERANCE or trip.return_lateness > TOLERANCE or np.any(tt.lateness > TOLERANCE):
            return math.inf
        total += tt.latency
    return total


# ---------------------------------------------------------------------- screening


def infeasibility_reasons(data: ProblemData) -> list[str]:
    """Quick necessary conditions for feasibility; an empty list proves nothing.

    Reports customers that cannot be served in time even directly from where a vehicle
    starts (under the worst case of the uncertainty set), customers that cannot get back to
    the depot in time when ``return_to_depot`` is set, and total demand above what the fleet
    carries in all its trips.
    """
    tab = tables(data, "worst")
    fl = fleet(data, "worst")
    reasons: list[str] = []
    starts = _distinct_starts(fl)
    for i in data.customers:
        direct = _earliest_direct(tab, fl, starts, i)
        if direct is None:
            continue
        arr, leave, late = direct
        if late > TOLERANCE:
            where = "the depot" if data.is_single_wave else "where any vehicle starts"
            reasons.append(
                f"customer {data.label(i)}: cannot be reached before its due time {data.due[i]:g} "
                f"even directly from {where} (earliest worst-case arrival {arr:g})"
            )
            continue
        back, ret_late = return_lateness(tab, leave, i)
        if ret_late > TOLERANCE:
            reasons.append(
                f"customer {data.label(i)}: a vehicle serving it cannot be back at the depot by "
                f"{data.due[0]:g} (earliest worst-case return {back:g})"
            )
    total = float(data.demand[1:].sum())
    fleet_capacity = float(data.capacity.sum()) * data.max_trips
    if not within(total, fleet_capacity):
        trips = "" if data.max_trips == 1 else f" in {data.max_trips} trips per vehicle"
        reasons.append(f"total demand {total:g} exceeds the fleet's total capacity {fleet_capacity:g}{trips}")
    return reasons


def _distinct_starts(fl: Fleet) -> list[int]:
    """The vehicles whose starts differ: every vehicle away, one per first departure from the depot.

    Vehicles leaving the depot at the same time reach every customer alike, so the screening
    tries one of them (a fleet of identical vehicles is then one start, not ``K``).
    """
    seen: set[float] = set()
    vehicles: list[int] = []
    for v in range(len(fl.start_time)):
        if fl.origin(v, 0) is None:
            departure = float(fl.first_departure(v))
            if departure in seen:
                continue
            seen.add(departure)
        vehicles.append(v)
    return vehicles


def _earliest_direct(tab: Tables, fl: Fleet, starts: list[int], i: int) -> tuple[float, list[float], float] | None:
    """Over the vehicles ``starts``, the earliest worst-case direct service of ``i``: (arrival, leave layers, lateness).

    From the depot at a vehicle's first departure, or from its free start when the parcel
    for ``i`` is on board; the least lateness wins. ``None`` when no vehicle bounds it simply.
    """
    best: tuple[float, list[float], float] | None = None
    for v in starts:
        origin = fl.origin(v, 0)
        if origin is not None and fl.onboard[i] != v:
            continue  # away with other parcels on board: it reaches i only after a reload, later
        leave = (
            [float(fl.start_time[v])] * (tab.layers + 1) if origin is not None else depart(tab, fl.first_departure(v))
        )
        arr, _start, out, late = extend(tab, leave, 0, i, origin=origin)
        if best is None or late < best[2] or (late == best[2] and arr[-1] < best[0]):
            best = (arr[-1], out, late)
    return best
