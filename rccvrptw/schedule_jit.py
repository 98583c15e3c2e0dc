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

__all__ = ["TOLERANCE", "advance", "advance_from", "depart", "return_lateness", "route_latency", "route_times"]


@njit(cache=True)
def depart(tab, leave):  # type: ignore[no-untyped-def]
    """Fill ``leave`` with the departure layers from the depot."""
    for g in range(tab.layers + 1):
        leave[g] = tab.service[0]


# The arrival rule of the top layer is written out in ``advance`` and ``return_lateness``
# rather than shared by a helper: numba does not fold a nested call that takes the tables
# into its caller, and the call then costs about ten times the arithmetic (measured).


@njit(cache=True, inline="always")
def advance(tab, i, j, leave_in, leave_out, warp):  # type: ignore[no-untyped-def]
    """Serve ``j`` after ``i``; writes the departures from ``j``; returns (worst start, lateness).

    With ``warp`` a late layer is sent back to ``due[j]`` (time warp). The top layer is done
    first (it alone may be absorbing), then the others from the top down, so that
    ``leave_out`` may alias ``leave_in``. Inlined into its callers.
    """
    r = tab.ready[j]
    u = tab.due[j]
    s_j = tab.service[j]
    b = tab.base[i, j]
    e = tab.deviated[i, j]
    top = tab.layers
    if tab.absorbing:
        top_arr = leave_in[top] + e
    else:
        top_arr = leave_in[top] + b
        if top > 0:
            a2 = leave_in[top - 1] + e
            if a2 > top_arr:
                top_arr = a2
    s = top_arr if top_arr > r else r
    if warp and s > u:
        s = u
    top_start = s
    leave_out[top] = s + s_j
    for g in range(top - 1, -1, -1):
        a = leave_in[g] + b
        if g > 0:
            a2 = leave_in[g - 1] + e
            if a2 > a:
                a = a2
        s = a if a > r else r
        if warp and s > u:
            s = u
        leave_out[g] = s + s_j
    late = top_arr - u if top_arr > u else 0.0
    return top_start, late


@njit(cache=True, inline="always")
def advance_from(tab, b, e, j, leave_in, leave_out, warp):  # type: ignore[no-untyped-def]
    """:func:`advance` on an arc whose travel times are given, ``b`` kept / ``e`` deviated.

    The first arc of a trip that leaves a free position (its own row of travel times,
    :class:`rccvrptw.schedule.Fleet`); the reference is :func:`rccvrptw.schedule.extend` with
    ``origin``. The arithmetic is :func:`advance`'s, written out again rather than shared for
    the reason given above its definition (the seed's hot path keeps its own copy).
    """
    r = tab.ready[j]
    u = tab.due[j]
    s_j = tab.service[j]
    top = tab.layers
    if tab.absorbing:
        top_arr = leave_in[top] + e
    else:
        top_arr = leave_in[top] + b
        if top > 0:
            a2 = leave_in[top - 1] + e
            if a2 > top_arr:
                top_arr = a2
    s = top_arr if top_arr > r else r
    if warp and s > u:
        s = u
    top_start = s
    leave_out[top] = s + s_j
    for g in range(top - 1, -1, -1):
        a = leave_in[g] + b
        if g > 0:
            a2 = leave_in[g - 1] + e
            if a2 > a:
                a = a2
        s = a if a > r else r
        if warp and s > u:
            s = u
        leave_out[g] = s + s_j
    late = top_arr - u if top_arr > u else 0.0
    return top_start, late


@njit(cache=True, inline="always")
def return_lateness(tab, leave, i):  # type: ignore[no-untyped-def]
    """Lateness of the worst-case return after leaving ``i`` (0 for a free return)."""
    if not tab.return_to_depot:
        return 0.0
    top = tab.layers
    if tab.absorbing:
        back = leave[top] + tab.deviated[i, 0]
    else:
        back = leave[top] + tab.base[i, 0]
        if top > 0:
            b2 = leave[top - 1] + tab.deviated[i, 0]
            if b2 > back:
                back = b2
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
