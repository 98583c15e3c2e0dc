"""What the compiled search reads and writes: one instance structure, route state, workspace.

Each is a ``NamedTuple`` of arrays (numba passes them to ``@njit`` functions as they are).
:class:`SearchInstance` is built once per run from the instance and handed to every kernel;
:class:`RouteState` and :class:`Workspace` are the mutable arrays of the local search.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from rccvrptw.hgs.params import NeighbourhoodParams
from rccvrptw.problem import ProblemData
from rccvrptw.schedule import Tables, tables

__all__ = ["RouteState", "SearchInstance", "Workspace", "neighbours", "route_state", "search_instance", "workspace"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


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
    """

    tab: Tables
    capacity: FloatArray
    vehicle: IntArray
    neighbours: IntArray
    neighbour_count: IntArray

    @property
    def num_customers(self) -> int:
        """``n``."""
        return int(self.tab.demand.shape[0] - 1)

    @property
    def num_slots(self) -> int:
        """``K``: vehicles the search may use (at most one per customer)."""
        return int(self.capacity.shape[0])


class RouteState(NamedTuple):
    """Routes of one plan with prefix data per position (position 0 is the depot).

    ``leave[r, p]`` are the departure layers after position ``p`` of route ``r``;
    ``latency``, ``warp`` and ``load`` are cumulative up to position ``p``;
    ``return_warp[r]`` is the lateness of the return.
    """

    routes: IntArray
    length: IntArray
    route_of: IntArray
    position: IntArray
    leave: FloatArray
    latency: FloatArray
    warp: FloatArray
    load: FloatArray
    return_warp: FloatArray


class Workspace(NamedTuple):
    """Scratch arrays of the local search and its counters.

    ``counters[0]`` counts applied moves (it is also the move timestamp), ``counters[1]``
    move evaluations; ``modified[r]`` is the timestamp of route ``r``'s last change and
    ``last_tested[u]`` the timestamp at which customer ``u`` was last tested.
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
    """The :class:`SearchInstance` of ``data``: worst-view tables, vehicle slots, neighbours."""
    tab = tables(data, "worst")
    slots = np.array(data.vehicles_by_capacity, dtype=np.int64)[: max(1, min(data.num_vehicles, data.num_customers))]
    capacity = np.ascontiguousarray(np.asarray(data.capacity, dtype=np.float64)[slots])
    neigh, count = neighbours(tab, params)
    return SearchInstance(tab, capacity, slots, neigh, count)


def route_state(inst: SearchInstance) -> RouteState:
    """Empty route state for ``inst``."""
    n, k, width = inst.num_customers, inst.num_slots, inst.tab.layers + 1
    return RouteState(
        np.zeros((k, n + 2), dtype=np.int64),
        np.zeros(k, dtype=np.int64),
        np.zeros(n + 1, dtype=np.int64),
        np.zeros(n + 1, dtype=np.int64),
        np.zeros((k, n + 1, width)),
        np.zeros((k, n + 1)),
        np.zeros((k, n + 1)),
        np.zeros((k, n + 1)),
        np.zeros(k),
    )


def workspace(inst: SearchInstance) -> Workspace:
    """Fresh scratch arrays and counters for ``inst``."""
    n, k, width = inst.num_customers, inst.num_slots, inst.tab.layers + 1

    def ints(size: int) -> IntArray:
        return np.zeros(size, dtype=np.int64)

    return Workspace(
        np.zeros(width), ints(n + 2), ints(k), ints(n + 2), ints(n + 2), ints(n + 2), ints(n + 2), ints(n + 1), ints(2)
    )
