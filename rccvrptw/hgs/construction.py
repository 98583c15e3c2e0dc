"""Sequential nearest-feasible construction, compiled: seeds for the initial population.

Routes are built one vehicle at a time (largest first, on the first ``vehicles`` slots), each
time appending the customer whose worst-case service could start earliest, nudged towards
urgent customers by ``urgency`` (the key is ``start + urgency · (due − start)``), among those
that keep every window and the capacity; ties and near-ties are broken by ``noise`` so that
several distinct seeds come out. With tight fleets this finds feasible plans that a random
giant tour and split do not, much as a path-cheapest-arc first solution does.

Customers left when those vehicles are used up (their windows passed) are then inserted one
by one, over every route and every empty vehicle, where they add the least capacity excess
and, among those places, the least time warp: spread over the plan and keeping the capacities,
they leave the local search a small lateness to remove rather than one overloaded route, and
excess is what the local search removes worst (docs/hgs.md, "First feasible plan at scale").
"""

from __future__ import annotations

import numpy as np

from rccvrptw.compiled import njit
from rccvrptw.schedule_jit import TOLERANCE, advance, depart, return_lateness

__all__ = ["nearest_feasible_routes"]


@njit(cache=True)
def _nearest(inst, done, leave, trial, prev, load, capacity, noise, urgency):  # type: ignore[no-untyped-def]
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
        key = s + urgency * (tab.due[v] - s) + noise[v]
        if key < best_key:
            best_key = key
            best = v
    return best


@njit(cache=True)
def _warp_with(tab, head, succ, k, after, u, leave):  # type: ignore[no-untyped-def]
    """Time warp of route ``k`` (a linked list) with ``u`` served after ``after`` (0: first; ``u < 0``: as it is)."""
    depart(tab, leave)
    prev = 0
    total = 0.0
    following = head[k]
    pending = u >= 0
    while True:
        # One call site of the inlined ``advance``: each one more costs compile time.
        if pending and prev == after:
            v = u
            pending = False
        elif following != 0:
            v = following
            following = succ[following]
        else:
            break
        _s, w = advance(tab, prev, v, leave, leave, True)
        total += w
        prev = v
    if prev != 0:
        total += return_lateness(tab, leave, prev)
    return total


@njit(cache=True)
def _insert_leftovers(inst, head, succ, load, done):  # type: ignore[no-untyped-def]
    """Insert every customer not ``done`` where it adds the least excess, then the least warp (empty vehicles too)."""
    tab = inst.tab
    K = inst.capacity.shape[0]
    leave = np.empty(tab.layers + 1)
    warp = np.zeros(K)
    for k in range(K):
        warp[k] = _warp_with(tab, head, succ, k, 0, -1, leave)
    for u in range(1, tab.demand.shape[0]):
        if done[u]:
            continue
        best_k, best_after, best_more, best_added = -1, -1, np.inf, np.inf
        for k in range(K):
            over = max(0.0, load[k] - inst.capacity[k])
            more = max(0.0, load[k] + tab.demand[u] - inst.capacity[k]) - over
            after = 0
            while True:
                if more <= best_more:
                    added = _warp_with(tab, head, succ, k, after, u, leave) - warp[k]
                    if more < best_more or added < best_added:
                        best_k, best_after, best_more, best_added = k, after, more, added
                after = head[k] if after == 0 else succ[after]
                if after == 0:
                    break
        k = best_k
        if best_after == 0:
            succ[u] = head[k]
            head[k] = u
        else:
            succ[u] = succ[best_after]
            succ[best_after] = u
        load[k] += tab.demand[u]
        done[u] = True
        warp[k] = _warp_with(tab, head, succ, k, 0, -1, leave)


@njit(cache=True)
def nearest_feasible_routes(inst, noise, urgency, vehicles, tour_out, rlen_out):  # type: ignore[no-untyped-def]
    """Fill ``tour_out``/``rlen_out`` (routes on slots ``0..K−1``); returns the customers left over.

    Routes are built on the first ``vehicles`` slots; the customers left over are inserted
    afterwards by least excess, then least warp, so that a return of 0 means a plan that keeps
    every window and capacity.
    """
    tab = inst.tab
    n = tab.demand.shape[0] - 1
    K = inst.capacity.shape[0]
    done = np.zeros(n + 1, dtype=np.bool_)
    leave = np.empty(tab.layers + 1)
    trial = np.empty(tab.layers + 1)
    head = np.zeros(K, dtype=np.int64)
    succ = np.zeros(n + 1, dtype=np.int64)
    load = np.zeros(K)
    served = 0
    for k in range(min(max(vehicles, 1), K)):
        depart(tab, leave)
        prev = 0
        while served < n:
            best = _nearest(inst, done, leave, trial, prev, load[k], inst.capacity[k], noise, urgency)
            if best < 0:
                break
            advance(tab, prev, best, leave, leave, True)
            done[best] = True
            if prev == 0:
                head[k] = best
            else:
                succ[prev] = best
            load[k] += tab.demand[best]
            prev = best
            served += 1
    left = n - served
    if left > 0:
        _insert_leftovers(inst, head, succ, load, done)
    pos = 0
    for k in range(K):
        rlen_out[k] = 0
        v = head[k]
        while v != 0:
            tour_out[pos] = v
            pos += 1
            rlen_out[k] += 1
            v = succ[v]
    return left
