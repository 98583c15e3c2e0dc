"""Sequential nearest-feasible construction, compiled: seeds for the initial population.

Routes are built one vehicle at a time (largest first), each time appending the customer
whose worst-case service could start earliest among those that keep every window and the
capacity; ties and near-ties are broken by ``noise`` so that several distinct seeds come out.
Customers left when the fleet is used up are appended to the last route (the search's
penalties then deal with them). With tight fleets this finds
feasible plans that a random giant tour and split do not, much as a path-cheapest-arc
first solution does.
"""

from __future__ import annotations

import numpy as np

from rccvrptw.compiled import njit
from rccvrptw.schedule_jit import TOLERANCE, advance, depart, return_lateness

__all__ = ["nearest_feasible_routes"]


@njit(cache=True)
def _nearest(inst, done, leave, trial, prev, load, capacity, noise):  # type: ignore[no-untyped-def]
    """The unserved customer to append after ``prev`` (``-1``: none keeps the windows and capacity)."""
    tab = inst.tab
    best = -1
    best_key = np.inf
    for v in range(1, tab.demand.shape[0]):
        if done[v] or load + tab.demand[v] > capacity + TOLERANCE:
            continue
        s, w = advance(tab, prev, v, leave, trial, True)
        if w > 0.0 or return_lateness(tab, trial, v) > 0.0:
            continue
        # Earliest start, with a nudge towards urgent customers and a random tie-break.
        key = s + 0.1 * (tab.due[v] - s) + noise[v]
        if key < best_key:
            best_key = key
            best = v
    return best


@njit(cache=True)
def nearest_feasible_routes(inst, noise, tour_out, rlen_out):  # type: ignore[no-untyped-def]
    """Fill ``tour_out``/``rlen_out`` (routes on slots ``0..K−1``); returns customers left over."""
    tab = inst.tab
    n = tab.demand.shape[0] - 1
    K = inst.capacity.shape[0]
    done = np.zeros(n + 1, dtype=np.bool_)
    leave = np.empty(tab.layers + 1)
    trial = np.empty(tab.layers + 1)
    m = 0
    served = 0
    rlen_out[:] = 0
    for k in range(K):
        depart(tab, leave)
        prev = 0
        load = 0.0
        while served < n:
            best = _nearest(inst, done, leave, trial, prev, load, inst.capacity[k], noise)
            if best < 0:
                break
            advance(tab, prev, best, leave, leave, True)
            done[best] = True
            tour_out[m] = best
            m += 1
            rlen_out[k] += 1
            load += tab.demand[best]
            prev = best
            served += 1
    left = n - served
    # Leftovers go to the last route; the local search moves them.
    for v in range(1, n + 1):
        if not done[v]:
            tour_out[m] = v
            m += 1
            rlen_out[K - 1] += 1
    return left
