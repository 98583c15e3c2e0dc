"""What the compiled search reads and writes: one instance structure, route state, workspace.

Each is a ``NamedTuple`` of arrays (numba passes them to ``@njit`` functions as they are).
:class:`SearchInstance` is built once per run from the instance and handed to every kernel;
:class:`RouteState` and :class:`Workspace` are the mutable arrays of the local search.

With tours (data that is not ``is_single_wave``) every vehicle is a slot, ``Tours`` holds
its trips, reloads, shift end and start, a route holds ``T − 1`` reload markers (node ``0``)
and each row of ``RouteState.leave`` is a whole cursor of the tour walk (the departure layers,
then :data:`TOUR_FIELDS` scalars; ``rccvrptw.hgs.kernels``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from rccvrptw.errors import InputError
from rccvrptw.hgs.params import NeighbourhoodParams
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import TOLERANCE, Tables, View, fleet, tables

__all__ = [
    "RouteState",
    "SearchInstance",
    "Terms",
    "Tours",
    "Workspace",
    "neighbours",
    "route_state",
    "search_instance",
    "workspace",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class Terms(NamedTuple):
    """The objective's weights as the compiled search reads them (``rccvrptw.hgs.kernels``).

    Attributes
    ----------
    latency
        Per node, the latency weight times the customer's priority (depot 0).
    idle, distance, duration
        The weights of the other terms (measured on layer 0 of the tables, on ``tab.base``).
    """

    latency: FloatArray
    idle: float
    distance: float
    duration: float


class Tours(NamedTuple):
    """Trips, reloads, shift ends and starts per vehicle slot, as the compiled search reads them.

    Built from :func:`rccvrptw.schedule.fleet` (same view as the tables) and re-indexed by slot.

    Attributes
    ----------
    max_trips
        ``T``: trips per vehicle; a slot's route holds ``T − 1`` reload markers (node ``0``).
    reload, horizon
        Per slot: reload time, latest return (``min(due[0], shift_end)``).
    departure
        Per slot: when the first trip leaves (:meth:`rccvrptw.schedule.Fleet.first_departure`).
    free_start
        Per slot: the first trip leaves a free position (away with parcels on board).
    start_base, start_deviated
        ``(K, n+1)``: travel times from each slot's start (the depot's rows at the depot).
    onboard
        Per node, the slot whose parcel for it is on board (``-1``: none).
    """

    max_trips: int
    reload: FloatArray
    horizon: FloatArray
    departure: FloatArray
    free_start: NDArray[np.bool_]
    start_base: FloatArray
    start_deviated: FloatArray
    onboard: IntArray


#: Scalars of a tour's walk kept after the departure layers in a cursor (``rccvrptw.hgs.kernels``).
TOUR_FIELDS = 12


class SearchInstance(NamedTuple):
    """The instance as the compiled search sees it.

    Attributes
    ----------
    tab
        The schedule tables in the ``"worst"`` view (a box is one layer on ``d̄ + ε``, a
        budget ``Γ`` is ``Γ + 1`` layers), :func:`rccvrptw.schedule.tables`.
    capacity
        Capacity of the ``K`` vehicle slots, largest first (route ``k`` runs on slot ``k``).
    vehicle
        The vehicle index of each slot.
    neighbours, neighbour_count
        Granular neighbour lists per customer (row 0 unused) and their lengths.
    composite
        ``True`` when the objective is not the seed's (``not data.latency_only``): the kernels
        then add every weighted term of ``terms``. ``None`` (not ``False``) for the seed's, whose
        route objective is the plain worst-case latency, summed exactly as before the other
        terms existed: numba types the field by its value, so ``inst.composite is not None`` is
        decided when the kernels are compiled, and the seed's search runs the plain loops with
        no trace of the other terms (a branch tested at run time made it 1.3-2x slower). The
        kernels are compiled a second time, and cached, the first time another objective is
        solved.
    terms
        The objective's weights (:class:`Terms`).
    monotone
        Inserting a customer into a route never lowers its objective (no idle weight, and no
        distance weight unless ``d̄`` keeps the triangle inequality; with tours, no duration
        weight either): the local search may then skip a relocation whose removal does not pay
        for itself.
    tours
        ``None`` for single-wave data (``data.is_single_wave``: the seed's problem and its
        weighted variant); otherwise the ``Tours`` of the fleet. Like ``composite``, numba
        types the field by its value, so the tour kernels are compiled (a third variant) only
        for such data and the other variants carry no trace of them.
    """

    tab: Tables
    capacity: FloatArray
    vehicle: IntArray
    neighbours: IntArray
    neighbour_count: IntArray
    composite: bool | None
    terms: Terms
    monotone: bool
    tours: Tours | None = None

    @property
    def num_customers(self) -> int:
        """``n``."""
        return int(self.tab.demand.shape[0] - 1)

    @property
    def num_slots(self) -> int:
        """``K``: vehicles the search may use (at most one per customer; every vehicle with tours)."""
        return int(self.capacity.shape[0])

    @property
    def markers(self) -> int:
        """Reload markers per route: ``T − 1`` with tours, else 0."""
        return 0 if self.tours is None else self.tours.max_trips - 1

    @property
    def positions(self) -> int:
        """Room for one route's nodes: customers, plus twice the markers (a rewrite may join two routes')."""
        return self.num_customers + 2 + 2 * self.markers

    @property
    def cursor_width(self) -> int:
        """Length of a departure-layer row: the layers, plus the walk's scalars with tours."""
        return self.tab.layers + 1 + (0 if self.tours is None else TOUR_FIELDS)


class RouteState(NamedTuple):
    """Routes of one plan with prefix data per position (position 0 is the depot).

    ``leave[r, p]`` are the departure layers after position ``p`` of route ``r``;
    ``objective`` (the weighted terms of the stops: latency, idle, distance driven to them),
    ``warp`` and ``load`` are cumulative up to position ``p``; ``closing[r]`` is the objective
    of ending the route (its duration, the distance of the return) and ``return_warp[r]`` the
    lateness of the return.
    """

    routes: IntArray
    length: IntArray
    route_of: IntArray
    position: IntArray
    leave: FloatArray
    objective: FloatArray
    warp: FloatArray
    load: FloatArray
    closing: FloatArray
    return_warp: FloatArray


class Workspace(NamedTuple):
    """Scratch arrays of the local search and its counters.

    ``counters[0]`` counts applied moves (it is also the move timestamp), ``counters[1]``
    move evaluations; ``modified[r]`` is the timestamp of route ``r``'s last change and
    ``last_tested[u]`` the timestamp at which customer ``u`` was last tested. SWAP* keeps
    its per-route tables in ``removal`` (cost change of removing each customer),
    ``insertion``/``insertion_at`` (the three best insertion costs and positions of each
    customer into the other route) and ``guess``/``shortlist`` (positions ranked by estimate),
    so that the kernels allocate nothing per route pair.
    """

    leave: FloatArray
    scratch: IntArray
    modified: IntArray
    first: IntArray
    second: IntArray
    sequence: IntArray
    other_sequence: IntArray
    last_tested: IntArray
    counters: IntArray
    removal: FloatArray
    insertion: FloatArray
    insertion_at: IntArray
    guess: FloatArray
    shortlist: IntArray


def neighbours(tab: Tables, params: NeighbourhoodParams | None = None) -> tuple[IntArray, IntArray]:
    """Granular neighbour lists: closest customers by the time-window-aware proximity, symmetrised.

    Proximity on the worst-case travel time ``d̄ + ε`` (:class:`NeighbourhoodParams`).
    """
    params = params or NeighbourhoodParams()
    n = tab.demand.shape[0] - 1
    w = np.asarray(tab.deviated, dtype=np.float64)
    r, u, s = tab.ready, tab.due, tab.service
    wait = np.maximum(r[None, :] - s[:, None] - w - u[:, None], 0.0)
    late = np.maximum(r[:, None] + s[:, None] + w - u[None, :], 0.0)
    prox = w + params.weight_wait_time * wait + params.weight_time_warp * late
    prox = np.minimum(prox, prox.T)[1:, 1:]
    np.fill_diagonal(prox, np.inf)
    k = min(params.num_neighbours, n - 1)
    sets: list[set[int]] = [set() for _ in range(n + 1)]
    if k > 0:
        closest = np.argsort(prox, axis=1, kind="stable")[:, :k] + 1
        for i in range(1, n + 1):
            for j in closest[i - 1].tolist():
                sets[i].add(j)
                sets[j].add(i)
    width = max(1, max(len(x) for x in sets))
    neigh = np.zeros((n + 1, width), dtype=np.int64)
    count = np.zeros(n + 1, dtype=np.int64)
    for i in range(1, n + 1):
        lst = sorted(sets[i], key=lambda j: (prox[i - 1, j - 1], j))
        neigh[i, : len(lst)] = lst
        count[i] = len(lst)
    return neigh, count


def search_instance(data: ProblemData, params: NeighbourhoodParams | None = None) -> SearchInstance:
    """The :class:`SearchInstance` of ``data``: tables, vehicle slots, neighbours, objective weights.

    The tables are the ``"worst"`` view, except for a box whose objective weighs idle time,
    distance or duration: those are measured on the nominal schedule, so the ``"evaluate"``
    view keeps it as layer 0 and ``d̄`` as ``base`` (two layers instead of one). Under every
    other set layer 0 and ``base`` are nominal already.
    """
    obj = data.objective
    if obj.delayed_departure:
        raise InputError(DELAYED_DEPARTURE)
    nominal_layer = obj.idle > 0 or obj.distance > 0 or obj.duration > 0
    view: View = "evaluate" if nominal_layer else "worst"
    tab = tables(data, view)
    single = data.is_single_wave
    by_capacity = np.array(data.vehicles_by_capacity, dtype=np.int64)
    slots = by_capacity[: max(1, min(data.num_vehicles, data.num_customers))] if single else by_capacity
    capacity = np.ascontiguousarray(np.asarray(data.capacity, dtype=np.float64)[slots])
    neigh, count = neighbours(tab, params)
    terms = Terms(obj.latency * np.array(data.priority, dtype=np.float64), obj.idle, obj.distance, obj.duration)
    monotone = obj.idle == 0 and (obj.distance == 0 or _triangle_inequality(np.asarray(data.travel_time)))
    if single:
        composite = None if data.latency_only else True
        return SearchInstance(tab, capacity, slots, neigh, count, composite, terms, bool(monotone))
    # Tours run in the weighted variant (every term through the tour walk), whatever the weights.
    return SearchInstance(
        tab, capacity, slots, neigh, count, True, terms, bool(monotone and obj.duration == 0), _tours(data, view, slots)
    )


def _tours(data: ProblemData, view: View, slots: IntArray) -> Tours:
    """The ``Tours`` of ``data`` on vehicle slots ``slots`` (schedule tables of ``view``)."""
    fl = fleet(data, view)
    slot_of = np.full(data.num_vehicles, -1, dtype=np.int64)
    slot_of[slots] = np.arange(slots.shape[0])
    onboard = np.where(fl.onboard >= 0, slot_of[np.maximum(fl.onboard, 0)], -1).astype(np.int64)

    def per_slot(a: FloatArray) -> FloatArray:
        return np.ascontiguousarray(np.asarray(a, dtype=np.float64)[slots])

    return Tours(
        max_trips=int(fl.max_trips),
        reload=per_slot(fl.reload),
        horizon=per_slot(fl.horizon),
        departure=np.array([fl.first_departure(int(v)) for v in slots], dtype=np.float64),
        free_start=np.ascontiguousarray((fl.away & fl.loaded)[slots]),
        start_base=per_slot(fl.start_base),
        start_deviated=per_slot(fl.start_deviated),
        onboard=np.ascontiguousarray(onboard),
    )


#: Why the search refuses delayed departures (:func:`rccvrptw.hgs.solver.supports`).
DELAYED_DEPARTURE = (
    "method 'hgs' evaluates routes that leave the depot at time 0, not delayed departures "
    "(objective.delayed_departure=True): a route's best departure is not part of its move evaluation; "
    "use method='milp' (strong formulation) or 'enumerate' (tiny instances), or drop the delayed departure"
)


def _triangle_inequality(d: FloatArray) -> bool:
    """``d[i, k] <= d[i, j] + d[j, k]`` for all nodes (up to the schedule's tolerance)."""
    floor = d - TOLERANCE
    return all(not np.any(d[:, j, None] + d[None, j, :] < floor) for j in range(d.shape[0]))


def route_state(inst: SearchInstance) -> RouteState:
    """Empty route state for ``inst`` (with tours, rows hold the walk's scalars and room for markers)."""
    n, k, width, size = inst.num_customers, inst.num_slots, inst.cursor_width, inst.positions
    return RouteState(
        np.zeros((k, size), dtype=np.int64),
        np.zeros(k, dtype=np.int64),
        np.zeros(n + 1, dtype=np.int64),
        np.zeros(n + 1, dtype=np.int64),
        np.zeros((k, size - 1, width)),
        np.zeros((k, size - 1)),
        np.zeros((k, size - 1)),
        np.zeros((k, size - 1)),
        np.zeros(k),
        np.zeros(k),
    )


def workspace(inst: SearchInstance) -> Workspace:
    """Fresh scratch arrays and counters for ``inst``."""
    n, k, width, size = inst.num_customers, inst.num_slots, inst.cursor_width, inst.positions

    def ints(size: int) -> IntArray:
        return np.zeros(size, dtype=np.int64)

    return Workspace(
        np.zeros(width),
        ints(size),
        ints(k),
        ints(size),
        ints(size),
        ints(size),
        ints(size),
        ints(n + 1),
        ints(2),
        np.zeros((2, size)),
        np.zeros((2, size, 3)),
        np.zeros((2, size, 3), dtype=np.int64),
        np.zeros(size),
        ints(size),
    )
