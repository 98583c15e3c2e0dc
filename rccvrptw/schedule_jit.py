"""The compiled twin of :mod:`rccvrptw.schedule` (numba ``@njit(cache=True)``).

Same recursion, same float summation order, same tolerance: ``tests/test_schedule.py`` pins
every function here to its reference bit for bit. Compiled callers (the hybrid genetic
search, the branch-and-price labelling) take one :class:`~rccvrptw.schedule.Tables` value and
call these functions; none of them writes the recursion again.

``leave`` arrays hold one departure time per layer; :func:`advance` may work in place
(``leave_out`` aliasing ``leave_in``) because layers are updated from the top down.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rccvrptw.schedule import TOLERANCE

__all__ = ["TOLERANCE", "advance", "arrive_top", "depart", "return_lateness", "route_latency", "route_times"]


@njit(cache=True)
def depart(tab, leave):  # type: ignore[no-untyped-def]
    """Fill ``leave`` with the departure layers from the depot."""
    for g in range(tab.layers + 1):
        leave[g] = tab.service[0]


@njit(cache=True)
def _arrival(tab, leave, i, j, g):  # type: ignore[no-untyped-def]
    if g == tab.layers and tab.absorbing:
        return leave[g] + tab.deviated[i, j]
    a = leave[g] + tab.base[i, j]
    if g > 0:
        a2 = leave[g - 1] + tab.deviated[i, j]
        if a2 > a:
            a = a2
    return a


@njit(cache=True)
def advance(tab, i, j, leave_in, leave_out, warp):  # type: ignore[no-untyped-def]
    """Serve ``j`` after ``i``; writes the departures from ``j``; returns (worst start, lateness).

    With ``warp`` a late layer is sent back to ``due[j]`` (time warp).
    """
    r = tab.ready[j]
    u = tab.due[j]
    s_j = tab.service[j]
    top_arr = 0.0
    top_start = 0.0
    for g in range(tab.layers, -1, -1):
        a = _arrival(tab, leave_in, i, j, g)
        s = a if a > r else r
        if warp and s > u:
            s = u
        if g == tab.layers:
            top_arr = a
            top_start = s
        leave_out[g] = s + s_j
    late = top_arr - u if top_arr > u else 0.0
    return top_start, late


@njit(cache=True)
def arrive_top(tab, leave, i, j):  # type: ignore[no-untyped-def]
    """Worst-case arrival at ``j`` after leaving ``i`` (``j = 0``: the return)."""
    return _arrival(tab, leave, i, j, tab.layers)


@njit(cache=True)
def return_lateness(tab, leave, i):  # type: ignore[no-untyped-def]
    """Lateness of the worst-case return after leaving ``i`` (0 for a free return)."""
    if not tab.return_to_depot:
        return 0.0
    back = _arrival(tab, leave, i, 0, tab.layers)
    return back - tab.horizon if back > tab.horizon else 0.0


@njit(cache=True)
def route_times(tab, route, warp):  # type: ignore[no-untyped-def]
    """(latency, lateness incl. the return, load) of a whole route from the depot."""
    leave = np.empty(tab.layers + 1)
    depart(tab, leave)
    lat = 0.0
    late = 0.0
    load = 0.0
    prev = 0
    for t in range(route.shape[0]):
        v = route[t]
        s, w = advance(tab, prev, v, leave, leave, warp)
        lat += s
        late += w
        load += tab.demand[v]
        prev = v
    if route.shape[0] > 0:
        late += return_lateness(tab, leave, prev)
    return lat, late, load


@njit(cache=True)
def route_latency(tab, route, capacity):  # type: ignore[no-untyped-def]
    """Worst-case latency of a route, ``inf`` when a window, the return or ``capacity`` is missed."""
    leave = np.empty(tab.layers + 1)
    depart(tab, leave)
    total = 0.0
    load = 0.0
    prev = 0
    for t in range(route.shape[0]):
        v = route[t]
        s, _w = advance(tab, prev, v, leave, leave, False)
        if s > tab.due[v] + TOLERANCE:
            return np.inf
        total += s
        load += tab.demand[v]
        prev = v
    if load > capacity + TOLERANCE:
        return np.inf
    if route.shape[0] > 0 and return_lateness(tab, leave, prev) > TOLERANCE:
        return np.inf
    return total
