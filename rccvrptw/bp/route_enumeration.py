"""Route enumeration for branch-and-price: every elementary route below a reduced-cost gap.

Once the root's column generation has converged with duals ``(π, μ, cut duals)`` and LP value
``z_LP``, every route has a reduced cost ``≥ 0``, and a plan ``x`` of cost ``z`` satisfies
``z ≥ z_LP + Σ_r rc_r x_r`` (the master's rows hold for ``x`` and the duals' signs match
them). So a plan cheaper than the incumbent ``z*`` uses only routes with ``rc_r < z* − z_LP``.
When that gap is small, the routes below it are few; :func:`enumerate_routes` lists them and
the set-partitioning MIP over that list (``Master.solve_pool`` in ``rccvrptw.bp.master``) either
finds the optimum or shows that the incumbent is optimal (Baldacci, Christofides & Mingozzi
2008).

The reduced costs leave out the subset-row cuts' duals (:mod:`rccvrptw.bp.subset_row`): they
are ``≤ 0`` on ``≤ 1`` rows, so a route's reduced cost without them is no larger, and the list
(and the sum of its reduced costs in a plan) is only longer for it.

The labelling is the exact one of :mod:`rccvrptw.bp.pricing` restricted to elementary routes,
for the seed's objective, with its completion bounds, and with a weaker dominance: a label
``A`` at node ``v`` dominates ``B`` only when both visited **the same customers** and ``A``
leaves no later on every layer, with no larger reduced cost and no larger route cost so far.
Every completion of ``B`` is then a completion of ``A`` (the same customers are left), with
no larger reduced cost (so it is listed when ``B``'s is below the gap) and no larger cost
(the latency a completion adds is non-decreasing in the departure layers, the pricing's
proof). The route replaced covers the same customers with the same load, so in a plan it
leaves every row of the MIP as it was, and the plan costs no more. The reduced cost alone
would not do: two orders of the same customers may enter a cut's set a different number of
times, so their reduced costs and costs may differ by different amounts.

Labels of the same node and customer set are found through a hash table on the set
(Zobrist keys), so one dominance test costs the labels of that set, not of the node.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rccvrptw.bp.pricing import (
    STATUS_COMPLETE,
    STATUS_LABEL_LIMIT,
    STATUS_TIME_LIMIT,
    _add_candidate,
    _best_routes,
    _closing_cost,
    _completion,
    _completion_table,
    _earlier_row,
    _grow,
    _grow_labels,
    _label_state,
    _new_labels,
    _now,
    _row_earlier,
    _store_label,
)
from rccvrptw.schedule import TOLERANCE
from rccvrptw.schedule_jit import advance, depart, return_lateness

__all__ = ["STATUS_ROUTE_LIMIT", "enumerate_routes"]

#: More routes below the gap than ``max_routes``: the list is incomplete.
STATUS_ROUTE_LIMIT = 3

_TIME_CHECK = 2048


@njit(cache=True)
def enumerate_routes(  # type: ignore[no-untyped-def]
    tab, capacity, prices, thresholds, penalties, allowed, threshold, max_routes, max_labels, deadline, longest, unit
):
    """Every elementary route of reduced cost below ``threshold``, up to the dominance of the
    module docstring (a route left out has a listed one of the same customers that is no dearer).

    The arguments are those of ``price_routes`` of :mod:`rccvrptw.bp.pricing` (``longest > 0``:
    with the completion bounds, and the window bounds), for the seed's objective; ``max_routes`` and ``max_labels``
    bound the work. Returns ``(status, routes, lengths, reduced_costs, route_costs, labels)``
    by increasing reduced cost; the list is complete only with status ``STATUS_COMPLETE``
    (otherwise :data:`STATUS_ROUTE_LIMIT`, ``STATUS_LABEL_LIMIT`` or ``STATUS_TIME_LIMIT``).
    """
    n = tab.base.shape[0] - 1
    words = n // 64 + 1
    width = tab.layers + 1
    node, parent, leaves, noms, loads, cs, lats, alive, mem, srcs = _new_labels(1024, width, words, 0)
    keys = np.empty(1024, dtype=np.uint64)  # per label: the Zobrist key of its customer set
    chain = np.empty(1024, dtype=np.int64)  # per label: the next label in its hash bucket
    heads = np.full(1 << 12, -1, dtype=np.int64)
    zobrist = _zobrist(n)
    count = 0
    cand = np.empty(64, dtype=np.int32)
    cand_rc = np.empty(64, dtype=np.float64)
    cand_cost = np.empty(64, dtype=np.float64)
    ncand = 0
    status = STATUS_COMPLETE
    new_mem = np.zeros(words, dtype=np.uint64)
    leave_in = np.empty(width, dtype=np.float64)
    leave_out = np.empty(width, dtype=np.float64)
    depot_leave = np.empty(width, dtype=np.float64)
    depart(tab, depot_leave)
    bound = _completion_table(tab, prices, penalties, allowed, capacity, unit, longest, True)
    one = np.uint64(1)
    k = -1
    while k < count and status == STATUS_COMPLETE:
        if k >= 0 and not alive[k]:
            k += 1
            continue
        if k >= 0 and k % _TIME_CHECK == 0 and _now() > deadline:
            status = STATUS_TIME_LIMIT
            break
        i, _nom, load0, cost0, lat0 = _label_state(node, leaves, noms, loads, cs, lats, k, depot_leave, leave_in)
        key0 = keys[k] if k >= 0 else np.uint64(0)
        for j in range(1, n + 1):
            bit = one << np.uint64(j % 64)
            if j == i or not allowed[i, j] or (k >= 0 and mem[k, j // 64] & bit):
                continue
            q = load0 + tab.demand[j]
            if q > capacity + TOLERANCE:
                continue
            start, _late = advance(tab, i, j, leave_in, leave_out, False)
            if start > tab.due[j] + TOLERANCE:
                continue
            c = cost0 + start - prices[i, j]
            lat = lat0 + start
            if longest > 0 and c + _completion(bound, j, (capacity - q) / unit, leave_out[width - 1]) >= threshold:
                continue
            for w in range(words):
                new_mem[w] = mem[k, w] if k >= 0 else np.uint64(0)
            new_mem[j // 64] |= bit
            key = key0 ^ zobrist[j]
            if _same_set_dominated(
                node, leaves, cs, lats, alive, mem, chain, heads, keys, key, j, leave_out, c, lat, new_mem
            ):
                continue
            if count >= max_labels:
                status = STATUS_LABEL_LIMIT
                break
            if count >= node.shape[0]:
                node, parent, leaves, noms, loads, cs, lats, alive, mem, srcs = _grow_labels(
                    node, parent, leaves, noms, loads, cs, lats, alive, mem, srcs, count
                )
                keys, chain = _grow(keys, node.shape[0]), _grow(chain, node.shape[0])
            lab = count
            count += 1
            _store_label(
                node, parent, leaves, noms, loads, cs, lats, alive, mem, lab, j, k, leave_out, 0.0, q, c, lat, new_mem
            )
            keys[lab] = key
            if count > heads.shape[0]:
                heads = _rehash(keys, node, chain, count, 4 * heads.shape[0])
            else:
                _link(heads, chain, keys, node, lab)
            if not allowed[j, 0] or return_lateness(tab, leave_out, j) > TOLERANCE:
                continue
            rc = _closing_cost(c, q, thresholds, penalties)
            if rc < threshold:
                if ncand >= max_routes:
                    status = STATUS_ROUTE_LIMIT
                    break
                cand, cand_rc, cand_cost, ncand = _add_candidate(cand, cand_rc, cand_cost, ncand, lab, rc, lat)
        k += 1
    out = _best_routes(node, parent, cand[:ncand], cand_rc[:ncand], cand_cost[:ncand], ncand, status, 0.0, count)
    return out[0], out[1], out[2], out[3], out[4], out[6]


@njit(cache=True)
def _zobrist(n):  # type: ignore[no-untyped-def]
    """A fixed pseudo-random 64-bit key per node (splitmix64), XORed into a set's key."""
    out = np.empty(n + 1, dtype=np.uint64)
    x = np.uint64(0x9E3779B97F4A7C15)
    for v in range(n + 1):
        x += np.uint64(0x9E3779B97F4A7C15)
        z = x
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        out[v] = z ^ (z >> np.uint64(31))
    return out


@njit(cache=True, inline="always")
def _bucket(heads, key, j):  # type: ignore[no-untyped-def]
    """The hash bucket of customer set ``key`` ending at node ``j``."""
    mixed = key ^ (np.uint64(j) * np.uint64(0xD6E8FEB86659FD93))
    return int(mixed & np.uint64(heads.shape[0] - 1))


@njit(cache=True)
def _link(heads, chain, keys, node, lab):  # type: ignore[no-untyped-def]
    """Put label ``lab`` at the head of its bucket."""
    b = _bucket(heads, keys[lab], node[lab])
    chain[lab] = heads[b]
    heads[b] = lab


@njit(cache=True)
def _rehash(keys, node, chain, count, size):  # type: ignore[no-untyped-def]
    """A table of ``size`` buckets holding labels ``0 … count − 1``."""
    heads = np.full(size, -1, dtype=np.int64)
    for lab in range(count):
        _link(heads, chain, keys, node, lab)
    return heads


@njit(cache=True)
def _same_set_dominated(node, leaves, cs, lats, alive, mem, chain, heads, keys, key, j, leave, c, lat, new_mem):  # type: ignore[no-untyped-def]
    """Whether a live label at ``j`` with the customers ``new_mem`` dominates the new one; the
    live labels the new one dominates are marked dead."""
    b = heads[_bucket(heads, key, j)]
    while b >= 0:
        if alive[b] and keys[b] == key and node[b] == j and _same_words(mem, b, new_mem):
            if cs[b] <= c and lats[b] <= lat and _row_earlier(leaves, b, leave):
                return True
            if c <= cs[b] and lat <= lats[b] and _earlier_row(leave, leaves, b):
                alive[b] = False
        b = chain[b]
    return False


@njit(cache=True, inline="always")
def _same_words(mem, b, other):  # type: ignore[no-untyped-def]
    for w in range(other.shape[0]):  # noqa: SIM110 -- a plain loop compiles to the early exit
        if mem[b, w] != other[w]:
            return False
    return True
