"""Compiled inner loops of the hybrid genetic search (numba, ``cache=True``).

Every kernel takes one :class:`~rccvrptw.hgs.instance.SearchInstance` (``inst``); route
schedules are extended by :func:`rccvrptw.schedule_jit.advance` in *time-warp* mode on the
``"worst"`` view of the schedule tables (``docs/architecture.md``): a vehicle late at a
customer is sent back to the due time and the worst case's lateness is the warp, so a
route without warp has exactly the evaluator's schedule. Penalised cost = objective
``+ time_warp ·`` warp ``+ capacity ·`` capacity excess, with the weights of a
:class:`~rccvrptw.hgs.penalty.CostEvaluator` (``pen``).

The objective is the instance's (:class:`rccvrptw.objective.Objective`), as the evaluator
defines it: priority-weighted latency on the worst case (the top layer), idle time and
distance on the nominal schedule (layer 0, travel ``d̄``) per stop, and when a route ends,
the distance of the return and its nominal duration. With the seed's objective
(``inst.composite`` is ``None``) a stop costs its worst-case start alone, summed exactly as
before. The three hot kernels (``_eval_mod``, ``_update_route``, ``_split_from``) test
``inst.composite is not None`` once per call: for the seed's they run the plain
:func:`~rccvrptw.schedule_jit.advance` loops, otherwise they hand the call to a ``*_weighted``
twin whose steps are :func:`_serve` and :func:`_close`. numba decides that test when it
compiles (the field is ``None`` or ``True``, two types), and the twins are called through
stubs that compile to nothing for the seed's type, so the seed's kernels neither run nor
compile the other terms' loops; every variant tried with a flag tested at run time — in the
loops, or once per call — made the seed's search 1.3-2x slower (measured on R101), which is
why the loops are written twice and the kernels compiled twice (the second variant only once
another objective is solved, then cached).

The local search keeps, for every route, prefix data per position (:class:`~rccvrptw.hgs.instance.RouteState`
``st``): the departure layers, cumulative objective, warp and load. A move rewrites a route as
``r[1..i] + inserted + r[j..L]``; its cost is evaluated from the prefix at ``i`` through the
inserted nodes and the original tail, stopping as soon as the departure layers agree with
the stored ones: the rest of the route is then unchanged and its stored data are added.
This is the schedule algebra's concatenation where the problem allows it; latency with
waiting is not a sum of arc costs, so no cheaper decomposition exists in general.

**Tours** (several trips, reloads, shift ends, mid-shift starts; ``inst.tours`` not ``None``):
a route is one vehicle's whole tour, its trips separated by ``T − 1`` reload markers (node
``0``) that the moves carry like customers, plus a marker pass (:func:`_marker_pass`); its cost
is a walk of a cursor over customers and markers (:func:`_tour_step`, see the section "tours"
below), and the split cuts a giant tour into the slots' tours (:func:`split_tours`). The tour
kernels are a third variant, decided by the numba type of ``inst.tours`` and reached through
stubs as the weighted twins are (the tour variant runs inside the weighted one), so the
single-wave variants neither run nor compile them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import types
from numba.extending import overload

from rccvrptw.compiled import njit
from rccvrptw.hgs.instance import TOUR_FIELDS
from rccvrptw.schedule import IMPROVEMENT, TOLERANCE
from rccvrptw.schedule_jit import advance, advance_from, depart, return_lateness

__all__ = [
    "eval_move",
    "load_state",
    "local_search",
    "ox_crossover",
    "plan_totals",
    "route_penalised_cost",
    "split",
    "split_tours",
    "state_totals",
    "store_state",
]

#: Options of the kernels that allocate nothing: compiled without numba's reference counting
#: (``_nrt=False``), they borrow the arrays of their tuple arguments instead of counting a
#: reference to each on entry and releasing it on every exit. numba emits those counts as
#: atomic operations per array of ``inst``, ``st`` and ``ws`` per call, and its pruning pass
#: leaves them in functions with several exits: they took over half the local search's time
#: (profiled with ``perf``; 0.072 s → 0.023 s per search from a random plan at n = 100). The
#: callers, which allocate, keep them alive for the call.
_BORROWED: dict[str, Any] = {"_nrt": False}

# A move is applied when it lowers the penalised cost by more than
# ``IMPROVEMENT · (1 + |cost|)`` (the library's one improvement threshold, made relative).


@njit(cache=True)
def _penalised(objective, warp, load, capacity, pen):  # type: ignore[no-untyped-def]
    excess = load - capacity
    return objective + pen.time_warp * warp + (pen.capacity * excess if excess > 0.0 else 0.0)


@njit(cache=True, inline="always")
def _serve(tab, terms, prev, v, leave_in, leave_out):  # type: ignore[no-untyped-def]
    """Serve ``v`` after ``prev`` (departure layers ``leave_in`` to ``leave_out``, which may alias):
    (the stop's weighted objective, its warp), for an objective other than the seed's.

    ``latency[v]`` × the worst-case start + the idle weight × the nominal wait (layer 0) + the
    distance weight × ``d̄[prev, v]`` (``tab.base``: nominal whenever those terms weigh, see
    :func:`~rccvrptw.hgs.instance.search_instance`); the wait is ``ready − arrival`` when
    positive, the evaluator's ``start − arrival`` to the bit.
    """
    arrival = leave_in[0] + tab.base[prev, v]
    s, w = advance(tab, prev, v, leave_in, leave_out, True)
    cost = terms.latency[v] * s + terms.distance * tab.base[prev, v]
    ready = tab.ready[v]
    if ready > arrival:
        cost += terms.idle * (ready - arrival)
    return cost, w


@njit(cache=True, inline="always")
def _close(tab, terms, leave, last):  # type: ignore[no-untyped-def]
    """End a route after ``last`` (``leave`` its departure layers): (the closing objective, return warp).

    The duration weight × the nominal end (the return with ``return_to_depot``, else the
    departure from ``last``; routes leave at 0) + the distance weight × the return arc when
    it is driven. The seed's objective has no closing terms.
    """
    warp = return_lateness(tab, leave, last)
    end = leave[0]
    cost = 0.0
    if tab.return_to_depot:
        end += tab.base[last, 0]
        cost = terms.distance * tab.base[last, 0]
    return cost + terms.duration * end, warp


@njit(cache=True)
def _route_times(inst, route):  # type: ignore[no-untyped-def]
    """(objective, warp incl. the return, load) of a whole route from the depot."""
    tab, composite = inst.tab, inst.composite is not None
    leave = np.empty(tab.layers + 1)
    depart(tab, leave)
    obj = 0.0
    warp = 0.0
    load = 0.0
    prev = 0
    for t in range(route.shape[0]):
        v = route[t]
        if composite:
            c, w = _serve(tab, inst.terms, prev, v, leave, leave)
        else:
            c, w = advance(tab, prev, v, leave, leave, True)
        obj += c
        warp += w
        load += tab.demand[v]
        prev = v
    if route.shape[0] > 0:
        if composite:
            c, w = _close(tab, inst.terms, leave, prev)
            obj += c
        else:
            w = return_lateness(tab, leave, prev)
        warp += w
    return obj, warp, load


@njit(cache=True)
def _threshold(base):  # type: ignore[no-untyped-def]
    return IMPROVEMENT * (1.0 + abs(base))


@njit(cache=True)
def route_penalised_cost(inst, route, slot, pen):  # type: ignore[no-untyped-def]
    """Schedule one route on vehicle ``slot`` from scratch: (objective, warp, load, penalised cost).

    With tours the route holds reload markers (``0``) and the third value is its capacity
    excess over all trips (plus the count of broken trip and on-board rules).
    """
    if inst.tours is not None:
        return _route_penalised_cost_tours_call(inst, route, slot, pen)
    obj, warp, load = _route_times(inst, route)
    return obj, warp, load, _penalised(obj, warp, load, inst.capacity[slot], pen)


@njit(cache=True)
def plan_totals(inst, tour, rlen, pen):  # type: ignore[no-untyped-def]
    """(objective, warp, capacity excess, penalised cost) of a tour cut into routes of lengths ``rlen``."""
    if inst.tours is not None:
        return _plan_totals_tours_call(inst, tour, rlen, pen)
    lat = 0.0
    warp = 0.0
    exc = 0.0
    m = 0
    for k in range(rlen.shape[0]):
        r_lat, r_warp, r_load = _route_times(inst, tour[m : m + rlen[k]])
        m += rlen[k]
        lat += r_lat
        warp += r_warp
        e = r_load - inst.capacity[k]
        if e > 0.0:
            exc += e
    return lat, warp, exc, lat + pen.time_warp * warp + pen.capacity * exc


@njit(cache=True)
def _any_finite(f, i, kmax):  # type: ignore[no-untyped-def]
    for k in range(kmax + 1):  # noqa: SIM110 -- a plain loop compiles to the early exit
        if f[k, i] < np.inf:
            return True
    return False


@njit(cache=True, **_BORROWED)
def _split_from(inst, tour, pen, max_load, f, pred, buf, i, kmax):  # type: ignore[no-untyped-def]
    """Relax every route ``tour[i..j]`` out of label column ``i`` of the split."""
    if inst.composite is not None:
        _split_from_weighted_call(inst, tour, pen, max_load, f, pred, buf, i, kmax)
        return
    tab = inst.tab
    cap = inst.capacity
    depart(tab, buf)
    lat = 0.0
    warp = 0.0
    load = 0.0
    prev = 0
    for j in range(i, tour.shape[0]):
        v = tour[j]
        s, w = advance(tab, prev, v, buf, buf, True)
        lat += s
        warp += w
        load += tab.demand[v]
        prev = v
        base = lat + pen.time_warp * (warp + return_lateness(tab, buf, prev))
        for k in range(kmax + 1):
            fk = f[k, i]
            if fk == np.inf:
                continue
            excess = load - cap[k]
            c = fk + base + (pen.capacity * excess if excess > 0.0 else 0.0)
            if c < f[k + 1, j + 1]:
                f[k + 1, j + 1] = c
                pred[k + 1, j + 1] = i
        if load > max_load and j > i:
            break


@njit(cache=True, **_BORROWED)
def _split_from_weighted(inst, tour, pen, max_load, f, pred, buf, i, kmax):  # type: ignore[no-untyped-def]
    """:func:`_split_from` for an objective other than the seed's (:func:`_serve`, :func:`_close`)."""
    tab, terms = inst.tab, inst.terms
    cap = inst.capacity
    depart(tab, buf)
    obj = 0.0
    warp = 0.0
    load = 0.0
    prev = 0
    for j in range(i, tour.shape[0]):
        v = tour[j]
        s, w = _serve(tab, terms, prev, v, buf, buf)
        obj += s
        warp += w
        load += tab.demand[v]
        prev = v
        closing, back = _close(tab, terms, buf, prev)
        base = obj + closing + pen.time_warp * (warp + back)
        for k in range(kmax + 1):
            fk = f[k, i]
            if fk == np.inf:
                continue
            excess = load - cap[k]
            c = fk + base + (pen.capacity * excess if excess > 0.0 else 0.0)
            if c < f[k + 1, j + 1]:
                f[k + 1, j + 1] = c
                pred[k + 1, j + 1] = i
        if load > max_load and j > i:
            break


@njit(cache=True)
def split(inst, tour, pen, load_factor, rlen_out):  # type: ignore[no-untyped-def]
    """Bellman split of a giant tour into at most ``K`` routes (route ``k`` on vehicle slot ``k``).

    Slots are sorted by decreasing capacity; segments are tried while their load stays
    within ``load_factor`` times the largest capacity. Writes the route lengths into
    ``rlen_out`` and returns the penalised cost (``inf``, routes left empty, when the load
    limit leaves no way to cut the tour). Exact for this cost (no dominance rule is
    used: the linear split's rules do not hold for latency with waiting).
    """
    n = tour.shape[0]
    K = inst.capacity.shape[0]
    f = np.full((K + 1, n + 1), np.inf)
    pred = np.full((K + 1, n + 1), -1, dtype=np.int64)
    f[0, 0] = 0.0
    buf = np.empty(inst.tab.layers + 1)
    max_load = load_factor * inst.capacity.max()
    for i in range(n):
        kmax = min(i, K - 1)
        if _any_finite(f, i, kmax):
            _split_from(inst, tour, pen, max_load, f, pred, buf, i, kmax)
    best_k = 1
    for k in range(1, K + 1):
        if f[k, n] < f[best_k, n]:
            best_k = k
    for k in range(K):
        rlen_out[k] = 0
    if f[best_k, n] == np.inf:
        return np.inf
    j = n
    k = best_k
    while k > 0:
        i = pred[k, j]
        rlen_out[k - 1] = j - i
        j = i
        k -= 1
    return f[best_k, n]


@njit(cache=True)
def ox_crossover(p1, p2, a, b, out):  # type: ignore[no-untyped-def]
    """Order crossover: ``p1[a..b]`` (circular) kept, the rest in ``p2``'s order after ``b``."""
    n = p1.shape[0]
    used = np.zeros(n + 1, dtype=np.bool_)
    j = a
    while True:
        out[j] = p1[j]
        used[p1[j]] = True
        if j == b:
            break
        j = (j + 1) % n
    pos = (b + 1) % n
    for t in range(n):
        c = p2[(b + 1 + t) % n]
        if not used[c]:
            out[pos] = c
            pos = (pos + 1) % n
    return out


# ---------------------------------------------------------------------- route state


# The state's arrays are taken out of the tuples once at the top of each function below and
# indexed directly: a nested call taking a tuple (or an array view) costs more than the
# arithmetic of a step (``rccvrptw.schedule_jit``).


@njit(cache=True, **_BORROWED)
def _update_route(inst, st, r):  # type: ignore[no-untyped-def]
    """Recompute the prefix data of route ``r``."""
    if inst.composite is not None:
        _update_route_weighted_call(inst, st, r)
        return
    tab = inst.tab
    routes, leave, latency, warp, load = st.routes, st.leave, st.objective, st.warp, st.load
    route_of, position, return_warp = st.route_of, st.position, st.return_warp
    demand = tab.demand
    L = st.length[r]
    depart(tab, leave[r, 0])
    routes[r, 0] = 0
    latency[r, 0] = 0.0
    warp[r, 0] = 0.0
    load[r, 0] = 0.0
    prev = 0
    for p in range(1, L + 1):
        v = routes[r, p]
        s, w = advance(tab, prev, v, leave[r, p - 1], leave[r, p], True)
        latency[r, p] = latency[r, p - 1] + s
        warp[r, p] = warp[r, p - 1] + w
        load[r, p] = load[r, p - 1] + demand[v]
        route_of[v] = r
        position[v] = p
        prev = v
    return_warp[r] = return_lateness(tab, leave[r, L], prev) if L > 0 else 0.0
    st.closing[r] = 0.0


@njit(cache=True, **_BORROWED)
def _update_route_weighted(inst, st, r):  # type: ignore[no-untyped-def]
    """:func:`_update_route` for an objective other than the seed's (and for tours)."""
    if inst.tours is not None:
        _update_route_tours_call(inst, st, r)
        return
    tab, terms = inst.tab, inst.terms
    routes, leave, objective, warp, load = st.routes, st.leave, st.objective, st.warp, st.load
    route_of, position, closing, return_warp = st.route_of, st.position, st.closing, st.return_warp
    demand = tab.demand
    L = st.length[r]
    depart(tab, leave[r, 0])
    routes[r, 0] = 0
    objective[r, 0] = 0.0
    warp[r, 0] = 0.0
    load[r, 0] = 0.0
    prev = 0
    for p in range(1, L + 1):
        v = routes[r, p]
        s, w = _serve(tab, terms, prev, v, leave[r, p - 1], leave[r, p])
        objective[r, p] = objective[r, p - 1] + s
        warp[r, p] = warp[r, p - 1] + w
        load[r, p] = load[r, p - 1] + demand[v]
        route_of[v] = r
        position[v] = p
        prev = v
    closing[r] = 0.0
    return_warp[r] = 0.0
    if L > 0:
        closing[r], return_warp[r] = _close(tab, terms, leave[r, L], prev)


@njit(cache=True, inline="always")
def _route_cost(inst, st, r, pen):  # type: ignore[no-untyped-def]
    if inst.tours is not None:
        return _route_cost_tours_call(inst, st, r, pen)
    L = st.length[r]
    obj = st.objective[r, L]
    if inst.composite is not None:
        obj += st.closing[r]
    return _penalised(obj, st.warp[r, L] + st.return_warp[r], st.load[r, L], inst.capacity[r], pen)


@njit(cache=True, **_BORROWED)
def _eval_mod(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    """Penalised cost of route ``r`` rewritten as ``r[1..i] + ins[:nins] + r[j..L]``."""
    if inst.tours is not None:
        return _eval_mod_tours_call(inst, st, r, i, ins, nins, j, buf, pen)
    if inst.composite is not None:
        return _eval_mod_weighted_call(inst, st, r, i, ins, nins, j, buf, pen)
    tab = inst.tab
    demand = tab.demand
    routes, leave, latency, warp_at, load_at = st.routes, st.leave, st.objective, st.warp, st.load
    width = buf.shape[0]
    L = st.length[r]
    capacity = inst.capacity[r]
    return_warp = st.return_warp[r]
    for g in range(width):
        buf[g] = leave[r, i, g]
    lat = latency[r, i]
    warp = warp_at[r, i]
    load = load_at[r, i]
    prev = routes[r, i]
    for t in range(nins):
        v = ins[t]
        s, w = advance(tab, prev, v, buf, buf, True)
        lat += s
        warp += w
        load += demand[v]
        prev = v
    if j <= L:
        load += load_at[r, L] - load_at[r, j - 1]
    for p in range(j, L + 1):
        v = routes[r, p]
        s, w = advance(tab, prev, v, buf, buf, True)
        lat += s
        warp += w
        prev = v
        same = True
        for g in range(width):
            if buf[g] != leave[r, p, g]:
                same = False
                break
        if same:
            # Departures re-synchronised: the stored rest of the route is unchanged.
            lat += latency[r, L] - latency[r, p]
            warp += warp_at[r, L] - warp_at[r, p] + return_warp
            return _penalised(lat, warp, load, capacity, pen)
    if prev != 0:
        warp += return_lateness(tab, buf, prev)
    return _penalised(lat, warp, load, capacity, pen)


@njit(cache=True, **_BORROWED)
def _eval_mod_weighted(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    """:func:`_eval_mod` for an objective other than the seed's: the stops' terms by :func:`_serve`,
    the route's end by :func:`_close` (or the stored closing terms once re-synchronised)."""
    tab, terms = inst.tab, inst.terms
    demand = tab.demand
    routes, leave, objective, warp_at, load_at = st.routes, st.leave, st.objective, st.warp, st.load
    width = buf.shape[0]
    L = st.length[r]
    capacity = inst.capacity[r]
    closing = st.closing[r]
    return_warp = st.return_warp[r]
    for g in range(width):
        buf[g] = leave[r, i, g]
    obj = objective[r, i]
    warp = warp_at[r, i]
    load = load_at[r, i]
    prev = routes[r, i]
    for t in range(nins):
        v = ins[t]
        s, w = _serve(tab, terms, prev, v, buf, buf)
        obj += s
        warp += w
        load += demand[v]
        prev = v
    if j <= L:
        load += load_at[r, L] - load_at[r, j - 1]
    for p in range(j, L + 1):
        v = routes[r, p]
        s, w = _serve(tab, terms, prev, v, buf, buf)
        obj += s
        warp += w
        prev = v
        same = True
        for g in range(width):
            if buf[g] != leave[r, p, g]:
                same = False
                break
        if same:
            obj += objective[r, L] - objective[r, p] + closing
            warp += warp_at[r, L] - warp_at[r, p] + return_warp
            return _penalised(obj, warp, load, capacity, pen)
    if prev != 0:
        c, w = _close(tab, terms, buf, prev)
        obj += c
        warp += w
    return _penalised(obj, warp, load, capacity, pen)


# The calls of the ``*_weighted`` twins are typed only for the weighted variant: for the seed's
# (``inst.composite`` typed ``None``) the stub below compiles to nothing, so the seed's kernels
# neither run nor compile the weighted loops (which would cost half as much compile time again).


def _seed_variant(inst) -> bool:  # type: ignore[no-untyped-def]
    """Whether the numba type ``inst`` is a :class:`SearchInstance` of the seed's objective."""
    if not isinstance(inst, types.BaseNamedTuple):
        return False
    fields, members = getattr(inst, "fields", ()), getattr(inst, "types", ())
    return "composite" in fields and isinstance(members[fields.index("composite")], types.NoneType)


def _split_from_weighted_call(inst, tour, pen, max_load, f, pred, buf, i, kmax):  # type: ignore[no-untyped-def]
    """:func:`_split_from_weighted` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_split_from_weighted_call)
def _split_from_weighted_call_impl(inst, tour, pen, max_load, f, pred, buf, i, kmax):  # type: ignore[no-untyped-def]
    if _seed_variant(inst):
        return lambda inst, tour, pen, max_load, f, pred, buf, i, kmax: None
    return lambda inst, tour, pen, max_load, f, pred, buf, i, kmax: _split_from_weighted(
        inst, tour, pen, max_load, f, pred, buf, i, kmax
    )


def _update_route_weighted_call(inst, st, r):  # type: ignore[no-untyped-def]
    """:func:`_update_route_weighted` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_update_route_weighted_call)
def _update_route_weighted_call_impl(inst, st, r):  # type: ignore[no-untyped-def]
    if _seed_variant(inst):
        return lambda inst, st, r: None
    return lambda inst, st, r: _update_route_weighted(inst, st, r)


def _eval_mod_weighted_call(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    """:func:`_eval_mod_weighted` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_eval_mod_weighted_call)
def _eval_mod_weighted_call_impl(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    if _seed_variant(inst):
        return lambda inst, st, r, i, ins, nins, j, buf, pen: 0.0
    return lambda inst, st, r, i, ins, nins, j, buf, pen: _eval_mod_weighted(inst, st, r, i, ins, nins, j, buf, pen)


@njit(cache=True, **_BORROWED)
def _apply_mod(inst, st, ws, r, i, ins, nins, j):  # type: ignore[no-untyped-def]
    """Rewrite route ``r`` as ``r[1..i] + ins[:nins] + r[j..L]`` and refresh its prefix data."""
    tmp = ws.scratch
    routes = st.routes
    ws.modified[r] = ws.counters[0]
    L = st.length[r]
    m = 0
    for p in range(1, i + 1):
        tmp[m] = routes[r, p]
        m += 1
    for t in range(nins):
        tmp[m] = ins[t]
        m += 1
    for p in range(j, L + 1):
        tmp[m] = routes[r, p]
        m += 1
    if inst.tours is not None:
        m = _canonical_call(inst, tmp, m)
    for t in range(m):
        routes[r, t + 1] = tmp[t]
    st.length[r] = m
    _update_route(inst, st, r)


@njit(cache=True)
def eval_move(inst, st, r, i, ins, j, pen):  # type: ignore[no-untyped-def]
    """Penalised cost of one rewritten route (exposed for tests of the move evaluation)."""
    buf = np.empty(st.leave.shape[2])
    return _eval_mod(inst, st, r, i, ins, ins.shape[0], j, buf, pen)


@njit(cache=True, **_BORROWED)
def load_state(inst, st, tour, rlen):  # type: ignore[no-untyped-def]
    """Fill the route state from a tour cut into consecutive routes of lengths ``rlen``."""
    routes, length = st.routes, st.length
    m = 0
    for r in range(rlen.shape[0]):
        length[r] = rlen[r]
        for p in range(1, rlen[r] + 1):
            routes[r, p] = tour[m]
            m += 1
        _update_route(inst, st, r)


@njit(cache=True, **_BORROWED)
def store_state(st, tour, rlen_out):  # type: ignore[no-untyped-def]
    """Write the routes back as a tour and route lengths."""
    routes, length = st.routes, st.length
    m = 0
    for r in range(length.shape[0]):
        rlen_out[r] = length[r]
        for p in range(1, length[r] + 1):
            tour[m] = routes[r, p]
            m += 1


@njit(cache=True, **_BORROWED)
def state_totals(inst, st, pen):  # type: ignore[no-untyped-def]
    """(objective, warp, capacity excess, penalised cost) of the whole state."""
    if inst.tours is not None:
        return _state_totals_tours_call(inst, st, pen)
    length, latency, warp_at, load, return_warp = st.length, st.objective, st.warp, st.load, st.return_warp
    capacity, closing = inst.capacity, st.closing
    lat = 0.0
    warp = 0.0
    exc = 0.0
    for r in range(length.shape[0]):
        L = length[r]
        lat += latency[r, L] + closing[r]
        warp += warp_at[r, L] + return_warp[r]
        e = load[r, L] - capacity[r]
        if e > 0.0:
            exc += e
    return lat, warp, exc, lat + pen.time_warp * warp + pen.capacity * exc


# ---------------------------------------------------------------------- moves


@njit(cache=True, inline="always")
def _try_two(inst, st, ws, pen, ru, iu, insu, nu, ju, rv, iv, insv, nv, jv):  # type: ignore[no-untyped-def]
    """Evaluate a two-route rewrite and apply it when it improves the penalised cost."""
    cnt = ws.counters
    cu = _route_cost(inst, st, ru, pen)
    cv = _route_cost(inst, st, rv, pen)
    nu_cost = _eval_mod(inst, st, ru, iu, insu, nu, ju, ws.leave, pen)
    cnt[1] += 1
    # The kept prefix of rv bounds its new cost from below (every stop's objective, warp and
    # excess are >= 0).
    if nu_cost - cu + st.objective[rv, iv] + pen.time_warp * st.warp[rv, iv] - cv >= -_threshold(cu + cv):
        return False
    nv_cost = _eval_mod(inst, st, rv, iv, insv, nv, jv, ws.leave, pen)
    cnt[1] += 1
    if nu_cost + nv_cost - cu - cv < -_threshold(cu + cv):
        cnt[0] += 1
        _apply_mod(inst, st, ws, ru, iu, insu, nu, ju)
        _apply_mod(inst, st, ws, rv, iv, insv, nv, jv)
        return True
    return False


@njit(cache=True, **_BORROWED)
def _try_seq(inst, st, ws, pen, r, seq, L):  # type: ignore[no-untyped-def]
    """Evaluate route ``r`` replaced by ``seq[1..L]`` (same length) and apply if improving."""
    routes = st.routes
    lo = 1
    while lo <= L and seq[lo] == routes[r, lo]:
        lo += 1
    if lo > L:
        return False
    hi = L
    while seq[hi] == routes[r, hi]:
        hi -= 1
    c = _route_cost(inst, st, r, pen)
    ins = seq[lo : hi + 1]
    new = _eval_mod(inst, st, r, lo - 1, ins, hi - lo + 1, hi + 1, ws.leave, pen)
    ws.counters[1] += 1
    if new - c < -_threshold(c):
        ws.counters[0] += 1
        _apply_mod(inst, st, ws, r, lo - 1, ins, hi - lo + 1, hi + 1)
        return True
    return False


@njit(cache=True, inline="always")
def _relocations(inst, st, ws, pen, ru, pu, rv, pv):  # type: ignore[no-untyped-def]
    """Move ``u = ru[pu]``, ``(u, x)`` or ``(x, u)`` after position ``pv`` of route ``rv``."""
    insa, insb = ws.first, ws.second
    u = st.routes[ru, pu]
    x = st.routes[ru, pu + 1] if pu < st.length[ru] else 0
    cu = _route_cost(inst, st, ru, pen)
    # Removing from ru must pay for itself when inserting into rv never lowers its cost
    # (``inst.monotone``, always so for the seed's objective; idle time may drop when a
    # customer fills a wait).
    monotone = inst.composite is None or inst.monotone
    rem = _eval_mod(inst, st, ru, pu - 1, insa, 0, pu + 1, ws.leave, pen) - cu
    ws.counters[1] += 1
    if rem < -_threshold(cu) or not monotone:
        insa[0] = u
        if _try_two(inst, st, ws, pen, ru, pu - 1, insb, 0, pu + 1, rv, pv, insa, 1, pv + 1):
            return True
    if x == 0:
        return False
    rem2 = _eval_mod(inst, st, ru, pu - 1, insa, 0, pu + 2, ws.leave, pen) - cu
    ws.counters[1] += 1
    if rem2 < -_threshold(cu) or not monotone:
        insa[0] = u
        insa[1] = x
        if _try_two(inst, st, ws, pen, ru, pu - 1, insb, 0, pu + 2, rv, pv, insa, 2, pv + 1):
            return True
        insa[0] = x
        insa[1] = u
        if _try_two(inst, st, ws, pen, ru, pu - 1, insb, 0, pu + 2, rv, pv, insa, 2, pv + 1):
            return True
    return False


@njit(cache=True, inline="always")
def _swaps(inst, st, ws, pen, ru, pu, rv, pv):  # type: ignore[no-untyped-def]
    """Swap ``u ↔ v``, ``(u, x) ↔ v`` and ``(u, x) ↔ (v, y)`` between routes (``pv ≥ 1``)."""
    insa, insb = ws.first, ws.second
    u = st.routes[ru, pu]
    x = st.routes[ru, pu + 1] if pu < st.length[ru] else 0
    v = st.routes[rv, pv]
    y = st.routes[rv, pv + 1] if pv < st.length[rv] else 0
    insa[0] = v
    insb[0] = u
    if _try_two(inst, st, ws, pen, ru, pu - 1, insa, 1, pu + 1, rv, pv - 1, insb, 1, pv + 1):
        return True
    if x == 0:
        return False
    insa[0] = v
    insb[0] = u
    insb[1] = x
    if _try_two(inst, st, ws, pen, ru, pu - 1, insa, 1, pu + 2, rv, pv - 1, insb, 2, pv + 1):
        return True
    if y == 0:
        return False
    insa[0] = v
    insa[1] = y
    return _try_two(inst, st, ws, pen, ru, pu - 1, insa, 2, pu + 2, rv, pv - 1, insb, 2, pv + 2)


@njit(cache=True, inline="always")
def _two_opt_star(inst, st, ws, pen, ru, pu, rv, pv):  # type: ignore[no-untyped-def]
    """Exchange the tails after ``u`` and after position ``pv``, in both orientations."""
    insa, insb = ws.first, ws.second
    routes = st.routes
    Lu = st.length[ru]
    Lv = st.length[rv]
    # ru[..u] + rv[v+1..], rv[..v] + ru[u+1..].
    na = Lv - pv
    for t in range(na):
        insa[t] = routes[rv, pv + 1 + t]
    nb = Lu - pu
    for t in range(nb):
        insb[t] = routes[ru, pu + 1 + t]
    if (na > 0 or nb > 0) and _try_two(inst, st, ws, pen, ru, pu, insa, na, Lu + 1, rv, pv, insb, nb, Lv + 1):
        return True
    if pv < 1:
        return False
    # ru[..u] + reversed(rv[1..v]), reversed(ru[u+1..]) + rv[v+1..].
    for t in range(pv):
        insa[t] = routes[rv, pv - t]
    for t in range(nb):
        insb[t] = routes[ru, Lu - t]
    return _try_two(inst, st, ws, pen, ru, pu, insa, pv, Lu + 1, rv, 0, insb, nb, pv + 1)


@njit(cache=True, **_BORROWED)
def _inter(inst, st, ws, pen, ru, pu, rv, pv):  # type: ignore[no-untyped-def]
    """Inter-route moves of ``u = ru[pu]`` around position ``pv`` of route ``rv`` (0 = depot)."""
    if _relocations(inst, st, ws, pen, ru, pu, rv, pv):
        return True
    if pv >= 1 and _swaps(inst, st, ws, pen, ru, pu, rv, pv):
        return True
    return _two_opt_star(inst, st, ws, pen, ru, pu, rv, pv)


@njit(cache=True, **_BORROWED)
def _relocated(routes, L, r, pu, pv, variant, seq):  # type: ignore[no-untyped-def]
    """Route ``r`` with block (u), (u, x) or (x, u) (``variant`` 0, 1, 2) moved after position ``pv``."""
    blen = 1 if variant == 0 else 2
    u = routes[r, pu]
    m = 1
    for p in range(0, L + 1):
        if p >= 1:
            if pu <= p < pu + blen:
                continue
            seq[m] = routes[r, p]
            m += 1
        if p == pv:
            if variant == 2:
                seq[m] = routes[r, pu + 1]
                seq[m + 1] = u
                m += 2
            else:
                for t in range(blen):
                    seq[m] = routes[r, pu + t]
                    m += 1


@njit(cache=True, **_BORROWED)
def _intra(inst, st, ws, pen, r, pu, pv):  # type: ignore[no-untyped-def]
    """Intra-route moves of ``u = r[pu]`` and ``v = r[pv]``: relocate, swap, 2-opt."""
    seq = ws.sequence
    routes = st.routes
    L = st.length[r]
    u = routes[r, pu]
    x = routes[r, pu + 1] if pu < L else 0
    for variant in range(3):
        if variant > 0 and (x == 0 or pv == pu + 1):
            continue
        if pv == pu - 1 and variant < 2:
            continue
        _relocated(routes, L, r, pu, pv, variant, seq)
        if _try_seq(inst, st, ws, pen, r, seq, L):
            return True
    if pv < 1:
        return False
    # Swap u and v.
    for p in range(1, L + 1):
        seq[p] = routes[r, p]
    seq[pu] = routes[r, pv]
    seq[pv] = u
    if _try_seq(inst, st, ws, pen, r, seq, L):
        return True
    if pu < pv:
        # 2-opt: reverse x..v.
        for p in range(1, L + 1):
            seq[p] = routes[r, p]
        for t in range(pv - pu):
            seq[pu + 1 + t] = routes[r, pv - t]
        if _try_seq(inst, st, ws, pen, r, seq, L):
            return True
    return False


# ---------------------------------------------------------------------- SWAP*


@njit(cache=True, **_BORROWED)
def _removal_deltas(inst, st, ws, pen, r, c, rem):  # type: ignore[no-untyped-def]
    """``rem[p]``: the change of route ``r``'s cost ``c`` when its ``p``-th customer leaves."""
    first, buf = ws.first, ws.leave
    L = st.length[r]
    for p in range(1, L + 1):
        rem[p] = _eval_mod(inst, st, r, p - 1, first, 0, p + 1, buf, pen) - c


@njit(cache=True, inline="always")
def _keep_three(best, pos, pa, val, q):  # type: ignore[no-untyped-def]
    """Insert ``(val, q)`` into the sorted three best of row ``pa``."""
    if val < best[pa, 2]:
        if val < best[pa, 1]:
            best[pa, 2] = best[pa, 1]
            pos[pa, 2] = pos[pa, 1]
            if val < best[pa, 0]:
                best[pa, 1] = best[pa, 0]
                pos[pa, 1] = pos[pa, 0]
                best[pa, 0] = val
                pos[pa, 0] = q
            else:
                best[pa, 1] = val
                pos[pa, 1] = q
        else:
            best[pa, 2] = val
            pos[pa, 2] = q


#: Insertion positions per customer and route that SWAP* evaluates exactly, the best by
#: :func:`_insertion_estimate`.
_SHORTLIST = 6


@njit(cache=True, inline="always")
def _insertion_estimate(inst, st, pen, r, q, c):  # type: ignore[no-untyped-def]
    """A cheap guess of the cost of inserting ``c`` after position ``q`` of route ``r``, in ``O(1)``.

    ``c``'s worst-case start (late starts sent back to the due time, the lateness priced as
    warp), plus the delay it causes at the next stop times the stops after ``q``, as if no
    waiting absorbed it. Only ranks positions: SWAP* evaluates its shortlist exactly.
    """
    tab = inst.tab
    top = tab.layers
    L = st.length[r]
    prev = st.routes[r, q]
    b = tab.base[prev, c]
    e = tab.deviated[prev, c]
    t = e if tab.absorbing or (top > 0 and e > b) else b
    s = st.leave[r, q, top] + t
    if s < tab.ready[c]:
        s = tab.ready[c]
    late = s - tab.due[c]
    est = 0.0
    if late > 0.0:
        s = tab.due[c]
        est = pen.time_warp * late
    est += s
    if q < L:
        nxt = st.routes[r, q + 1]
        b = tab.base[c, nxt]
        e = tab.deviated[c, nxt]
        t = e if tab.absorbing or (top > 0 and e > b) else b
        a = s + tab.service[c] + t
        if a < tab.ready[nxt]:
            a = tab.ready[nxt]
        delay = a - (st.leave[r, q + 1, top] - tab.service[nxt])
        if delay > 0.0:
            est += delay * (L - q)
    return est


@njit(cache=True, **_BORROWED)
def _best_insertions(inst, st, ws, pen, ra, rb, cb, best, pos):  # type: ignore[no-untyped-def]
    """The three best insertion positions (after position ``q``) of every customer of ``ra`` into ``rb``.

    Row ``pa`` of ``best``/``pos`` gets the costs and positions for the ``pa``-th customer.

    Positions are shortlisted by :func:`_insertion_estimate` (the :data:`_SHORTLIST` best)
    and the shortlist evaluated exactly, so a pair of long routes costs ``O(La · Lb)``
    estimates and ``O(La)`` exact evaluations instead of ``O(La · Lb)`` of them.
    """
    first, buf, counters = ws.first, ws.leave, ws.counters
    routes = st.routes
    La = st.length[ra]
    Lb = st.length[rb]
    guess, short = ws.guess, ws.shortlist
    for pa in range(1, La + 1):
        for t in range(3):
            best[pa, t] = np.inf
            pos[pa, t] = -1
        c = routes[ra, pa]
        first[0] = c
        if Lb + 1 <= _SHORTLIST:
            for q in range(Lb + 1):
                _keep_three(best, pos, pa, _eval_mod(inst, st, rb, q, first, 1, q + 1, buf, pen) - cb, q)
            counters[1] += Lb + 1
            continue
        m = 0
        for q in range(Lb + 1):
            g = _insertion_estimate(inst, st, pen, rb, q, c)
            if m == _SHORTLIST and g >= guess[m - 1]:
                continue
            t = m if m < _SHORTLIST else m - 1
            while t > 0 and guess[t - 1] > g:  # insertion into the sorted shortlist
                guess[t] = guess[t - 1]
                short[t] = short[t - 1]
                t -= 1
            guess[t] = g
            short[t] = q
            if m < _SHORTLIST:
                m += 1
        for t in range(m):
            q = short[t]
            _keep_three(best, pos, pa, _eval_mod(inst, st, rb, q, first, 1, q + 1, buf, pen) - cb, q)
        counters[1] += m


@njit(cache=True, inline="always")
def _insertion_into(best, pos, pv, pu):  # type: ignore[no-untyped-def]
    """Best kept position of customer ``pv`` in the other route without its ``pu``-th customer."""
    for t in range(3):
        q = pos[pv, t]
        if q >= 0 and q != pu - 1 and q != pu:
            return q, best[pv, t]
    return pu - 1, 0.0


@njit(cache=True, **_BORROWED)
def _build_exchange(routes, r, L, pu, q, v, out):  # type: ignore[no-untyped-def]
    """Route ``r`` without its ``pu``-th customer and with ``v`` after original position ``q``."""
    m = 0
    if q == 0:
        out[m] = v
        m += 1
    for p in range(1, L + 1):
        if p != pu:
            out[m] = routes[r, p]
            m += 1
        if p == q and q != 0:
            out[m] = v
            m += 1
    return m


@njit(cache=True, **_BORROWED)
def _swap_star(inst, st, ws, pen, r1, r2):  # type: ignore[no-untyped-def]
    """SWAP*: exchange ``u ∈ r1`` and ``v ∈ r2``, each inserted at its best position in the other route.

    Insertion positions are ranked by the exact cost of inserting into the route as it is
    (the partner still present); the three best per customer and route are kept, plus the
    partner's own position. The pair with the best additive estimate (removal + insertion)
    is then evaluated exactly.
    """
    L1 = st.length[r1]
    L2 = st.length[r2]
    if L1 == 0 or L2 == 0:
        return False
    c1 = _route_cost(inst, st, r1, pen)
    c2 = _route_cost(inst, st, r2, pen)
    rem1, rem2 = ws.removal[0], ws.removal[1]
    best1, best2, pos1, pos2 = ws.insertion[0], ws.insertion[1], ws.insertion_at[0], ws.insertion_at[1]
    _removal_deltas(inst, st, ws, pen, r1, c1, rem1)
    _removal_deltas(inst, st, ws, pen, r2, c2, rem2)
    ws.counters[1] += L1 + L2
    _best_insertions(inst, st, ws, pen, r2, r1, c1, best1, pos1)
    _best_insertions(inst, st, ws, pen, r1, r2, c2, best2, pos2)
    best_est = -_threshold(c1 + c2)
    bu = -1
    bv = -1
    bq1 = -1
    bq2 = -1
    for pu in range(1, L1 + 1):
        for pv in range(1, L2 + 1):
            q1, e1 = _insertion_into(best1, pos1, pv, pu)
            q2, e2 = _insertion_into(best2, pos2, pu, pv)
            est = rem1[pu] + rem2[pv] + e1 + e2
            if est < best_est:
                best_est = est
                bu, bv, bq1, bq2 = pu, pv, q1, q2
    if bu < 0:
        return False
    routes, first, second, seq1, seq2 = st.routes, ws.first, ws.second, ws.sequence, ws.other_sequence
    u = routes[r1, bu]
    v = routes[r2, bv]
    m1 = _build_exchange(routes, r1, L1, bu, bq1, v, seq1)
    m2 = _build_exchange(routes, r2, L2, bv, bq2, u, seq2)
    for t in range(m1):
        first[t] = seq1[t]
    for t in range(m2):
        second[t] = seq2[t]
    return _try_two(inst, st, ws, pen, r1, 0, first, m1, L1 + 1, r2, 0, second, m2, L2 + 1)


# ---------------------------------------------------------------------- the search


@njit(cache=True, **_BORROWED)
def _customer_moves(inst, st, ws, pen, u, loop):  # type: ignore[no-untyped-def]
    """Every move of customer ``u`` with its granular neighbours; True when one was applied."""
    neighbours, route_of, position, modified, length = inst.neighbours, st.route_of, st.position, ws.modified, st.length
    last = ws.last_tested[u]
    ws.last_tested[u] = ws.counters[0]
    improved = False
    for t in range(inst.neighbour_count[u]):
        v = neighbours[u, t]
        ru = route_of[u]
        rv = route_of[v]
        if loop > 0 and max(modified[ru], modified[rv]) <= last:
            continue
        pu, pv = position[u], position[v]
        if ru != rv:
            moved = _inter(inst, st, ws, pen, ru, pu, rv, pv)
            if not moved and pv == 1:
                moved = _inter(inst, st, ws, pen, ru, pu, rv, 0)
            elif not moved and _after_marker_call(inst, st, rv, pv):  # the start of v's trip
                moved = _inter(inst, st, ws, pen, ru, pu, rv, pv - 1)
        else:
            moved = _intra(inst, st, ws, pen, ru, pu, pv)
            if not moved and pv == 1 and pu > 1:
                moved = _intra(inst, st, ws, pen, ru, pu, 0)
            elif not moved and _after_marker_call(inst, st, ru, pv):
                moved = _intra(inst, st, ws, pen, ru, pu, pv - 1)
        improved = improved or moved
    # Open an unused vehicle for u (the largest empty one: slots are sorted by capacity; with
    # tours, whose vehicles differ, every unused one in turn).
    ru = route_of[u]
    for re in range(length.shape[0]):
        if length[re] == 0 or _unused_call(inst, st, re):
            fresh = loop == 0 or modified[ru] > last or modified[re] > last
            if re != ru and fresh and _inter(inst, st, ws, pen, ru, position[u], re, 0):
                improved = True
                break
            if inst.tours is None:
                break
    return improved


@njit(cache=True)
def _neighbouring_routes(inst, st, most, near):  # type: ignore[no-untyped-def]
    """Mark in ``near`` the pairs of routes (``r1 < r2``) that SWAP* tries: each route with the
    ``most`` routes holding the most granular neighbours of its customers.

    SWAP* exchanges two customers between routes, each inserted at its best position in the
    other, so it pays only between close routes. Vidal (2022) keeps the pairs whose polar
    sectors overlap, which still leaves ``O(K²)`` pairs when routes sweep wide sectors (time
    windows make them); a fixed number of partners per route keeps a pass linear in ``K``
    and needs no coordinates. Costs ``O(n · num_neighbours + K² · most)``.
    """
    neighbours, count, route_of = inst.neighbours, inst.neighbour_count, st.route_of
    K = st.length.shape[0]
    links = np.zeros((K, K), dtype=np.int64)
    for u in range(1, neighbours.shape[0]):
        ru = route_of[u]
        for t in range(count[u]):
            rv = route_of[neighbours[u, t]]
            if rv != ru:
                links[ru, rv] += 1
    near[:, :] = False
    for r1 in range(K):
        row = links[r1]
        for _ in range(most):
            r2 = np.argmax(row)
            if row[r2] == 0:
                break
            row[r2] = 0
            if r1 < r2:
                near[r1, r2] = True
            else:
                near[r2, r1] = True


@njit(cache=True, inline="always")
def _spent(ws, budget):  # type: ignore[no-untyped-def]
    """Whether the local search has used its budget of move evaluations (none when negative)."""
    return budget >= 0 and ws.counters[1] >= budget


@njit(cache=True)
def _swap_star_pass(inst, st, ws, pen, pair_tested, near, most, budget):  # type: ignore[no-untyped-def]
    """SWAP* on every pair of neighbouring non-empty routes changed since the pair was last tried."""
    length, modified, counters = st.length, ws.modified, ws.counters
    K = length.shape[0]
    improved = False
    _neighbouring_routes(inst, st, most, near)
    for r1 in range(K):
        if length[r1] == 0:
            continue
        for r2 in range(r1 + 1, K):
            if length[r2] == 0 or not near[r1, r2] or pair_tested[r1, r2] >= max(modified[r1], modified[r2]):
                continue
            if _spent(ws, budget):
                return improved
            pair_tested[r1, r2] = counters[0]
            if _swap_star(inst, st, ws, pen, r1, r2):
                improved = True
    return improved


@njit(cache=True)
def local_search(inst, st, ws, tour, rlen, order, pen, swap_star_routes, budget):  # type: ignore[no-untyped-def]
    """Granular local search to a local optimum of the penalised cost (first improvement).

    Moves: relocate (1 or 2 customers, also reversed), swap (1-1, 2-1, 2-2), 2-opt,
    2-opt* (both orientations), insertion into an empty route, SWAP*. Route pairs untouched
    since a customer was last tested are skipped (move timestamps). ``tour``/``rlen`` are
    read and overwritten with the result; ``ws.counters`` hold the applied moves and move
    evaluations. SWAP* pairs each route with its ``swap_star_routes`` closest routes
    (:func:`_neighbouring_routes`; 0: no SWAP*). With ``budget ≥ 0`` the search stops once it
    has evaluated that many moves (the caller's time limit, :class:`~rccvrptw.hgs.search.LocalSearch`),
    leaving a plan that is improved but maybe not locally optimal. Returns (objective, warp,
    capacity excess, penalised cost).
    """
    K = rlen.shape[0]
    load_state(inst, st, tour, rlen)
    ws.modified[:] = 0
    ws.last_tested[:] = -1
    ws.counters[:] = 0
    pair_tested = np.full((K, K), -1, dtype=np.int64)
    near = np.zeros((K, K), dtype=np.bool_)
    loop = 0
    improved = True
    while improved and loop < 1000 and not _spent(ws, budget):
        improved = False
        for idx in range(order.shape[0]):
            if _spent(ws, budget):
                break
            if _customer_moves(inst, st, ws, pen, order[idx], loop):
                improved = True
        if inst.tours is not None and _marker_pass_call(inst, st, ws, pen):
            improved = True
        loop += 1
        # SWAP* once the customer moves are at a local optimum (as PyVRP orders its node and
        # route operators): its passes are the costly ones, and most pairs it would try in
        # the first loops change again before they converge.
        if improved or swap_star_routes == 0 or _spent(ws, budget):
            continue
        if _swap_star_pass(inst, st, ws, pen, pair_tested, near, swap_star_routes, budget):
            improved = True
    store_state(st, tour, rlen)
    return state_totals(inst, st, pen)


# ---------------------------------------------------------------------- tours
#
# With trips or mid-shift starts (``inst.tours`` a ``Tours`` (:mod:`rccvrptw.hgs.instance`)) a
# route is one vehicle's whole tour: its customers with ``T − 1`` reload markers (node ``0``)
# between trips. A *cursor* (a float row: the departure layers, then the scalars below) walks
# it: a customer is served as usual (from the free start on the first trip of a vehicle away
# with parcels on board); a marker after a non-empty trip sends the vehicle back, commits the
# trip's capacity excess, and lets the next trip leave at the worst-case return plus the
# reload time on every layer; the return's own terms (its warp past the vehicle's horizon, the
# distance driven, the trip's duration) are kept pending and committed when a later trip
# starts, or at the end of the route only with ``return_to_depot`` (otherwise the last trip
# ends at its last service). Markers of empty trips do nothing, as empty routes are dropped by
# the evaluator. Breaking a rule of the fleet (more than ``T`` trips, a parcel on board not
# delivered on its vehicle's first trip, another customer on the first trip of a vehicle away
# from the depot) costs :data:`_FORBIDDEN` per break and counts as capacity excess.

#: Positions of the walk's scalars in a cursor, after the ``layers + 1`` departure layers.
_OBJ, _WARP, _TLOAD, _EXC, _TDEP, _TRIPS, _STATE, _PRET, _PWARP, _PNORET, _PREV, _VIOL = range(TOUR_FIELDS)

#: Cost of one broken trip or on-board rule (moves into such a state are never improving).
_FORBIDDEN = 1e12


@njit(cache=True, inline="always")
def _back(tab, leave, i):  # type: ignore[no-untyped-def]
    """Worst-case return to the depot after leaving ``i`` (the schedule's top-layer arrival at 0)."""
    top = tab.layers
    if tab.absorbing:
        return leave[top] + tab.deviated[i, 0]
    back = leave[top] + tab.base[i, 0]
    if top > 0:
        b2 = leave[top - 1] + tab.deviated[i, 0]
        if b2 > back:
            back = b2
    return back


@njit(cache=True)
def _tour_start(inst, k, cur):  # type: ignore[no-untyped-def]
    """Set ``cur`` to slot ``k`` before its first trip."""
    tab, tours = inst.tab, inst.tours
    width = tab.layers + 1
    t = tours.departure[k]
    at = t if tours.free_start[k] else t + tab.service[0]
    for g in range(width):
        cur[g] = at
    for f in range(TOUR_FIELDS):
        cur[width + f] = 0.0
    cur[width + _TDEP] = t


@njit(cache=True, inline="always")
def _tour_step(inst, k, v, cur):  # type: ignore[no-untyped-def]
    """Advance slot ``k``'s cursor over node ``v`` (a customer, or ``0``: a reload marker)."""
    tab, tours, terms = inst.tab, inst.tours, inst.terms
    w0 = tab.layers + 1
    state = cur[w0 + _STATE]
    if v == 0:
        if state == 1.0:
            prev = int(cur[w0 + _PREV])
            back = _back(tab, cur, prev)
            d_back = tab.base[prev, 0]
            cur[w0 + _PRET] = terms.distance * d_back + terms.duration * (cur[0] + d_back - cur[w0 + _TDEP])
            cur[w0 + _PNORET] = terms.duration * (cur[0] - cur[w0 + _TDEP])
            limit = tours.horizon[k]
            cur[w0 + _PWARP] = back - limit if back > limit else 0.0
            excess = cur[w0 + _TLOAD] - inst.capacity[k]
            if excess > 0.0:
                cur[w0 + _EXC] += excess
            cur[w0 + _TLOAD] = 0.0
            dep = back + tours.reload[k]
            cur[w0 + _TDEP] = dep
            at = dep + tab.service[0]
            for g in range(w0):
                cur[g] = at
            cur[w0 + _STATE] = 2.0
        return
    if state == 1.0:
        prev = int(cur[w0 + _PREV])
        b = tab.base[prev, v]
        e = tab.deviated[prev, v]
    else:
        if state == 2.0:  # the previous trip's return is driven: commit its terms
            cur[w0 + _OBJ] += cur[w0 + _PRET]
            cur[w0 + _WARP] += cur[w0 + _PWARP]
        trips = cur[w0 + _TRIPS] + 1.0
        cur[w0 + _TRIPS] = trips
        if trips > tours.max_trips:
            cur[w0 + _VIOL] += 1.0
        if trips == 1.0 and tours.free_start[k]:
            b = tours.start_base[k, v]
            e = tours.start_deviated[k, v]
        else:
            b = tab.base[0, v]
            e = tab.deviated[0, v]
        cur[w0 + _STATE] = 1.0
    owner = tours.onboard[v]
    if owner >= 0:
        if owner != k or cur[w0 + _TRIPS] != 1.0:
            cur[w0 + _VIOL] += 1.0
    elif tours.free_start[k] and cur[w0 + _TRIPS] == 1.0:
        cur[w0 + _VIOL] += 1.0
    arrival = cur[0] + b
    s, w = advance_from(tab, b, e, v, cur, cur, True)
    cost = terms.latency[v] * s + terms.distance * b
    ready = tab.ready[v]
    if ready > arrival:
        cost += terms.idle * (ready - arrival)
    cur[w0 + _OBJ] += cost
    cur[w0 + _WARP] += w
    cur[w0 + _TLOAD] += tab.demand[v]
    cur[w0 + _PREV] = v


@njit(cache=True, inline="always")
def _tour_end(inst, k, cur):  # type: ignore[no-untyped-def]
    """(closing objective, return warp, capacity excess) of slot ``k``'s walk ended at ``cur``.

    Reads ``cur`` only. Broken rules add :data:`_FORBIDDEN` each to the objective and one unit
    each to the excess.
    """
    tab, tours, terms = inst.tab, inst.tours, inst.terms
    w0 = tab.layers + 1
    state = cur[w0 + _STATE]
    exc = cur[w0 + _EXC]
    closing = 0.0
    rwarp = 0.0
    if state == 1.0:
        prev = int(cur[w0 + _PREV])
        excess = cur[w0 + _TLOAD] - inst.capacity[k]
        if excess > 0.0:
            exc += excess
        if tab.return_to_depot:
            back = _back(tab, cur, prev)
            d_back = tab.base[prev, 0]
            closing = terms.distance * d_back + terms.duration * (cur[0] + d_back - cur[w0 + _TDEP])
            limit = tours.horizon[k]
            rwarp = back - limit if back > limit else 0.0
        else:
            closing = terms.duration * (cur[0] - cur[w0 + _TDEP])
    elif state == 2.0:
        if tab.return_to_depot:
            closing = cur[w0 + _PRET]
            rwarp = cur[w0 + _PWARP]
        else:
            closing = cur[w0 + _PNORET]
    viol = cur[w0 + _VIOL]
    if viol > 0.0:
        closing += _FORBIDDEN * viol
        exc += viol
    return closing, rwarp, exc


@njit(cache=True, inline="always")
def _tour_cost(inst, k, cur, pen):  # type: ignore[no-untyped-def]
    """Penalised cost of slot ``k``'s walk ended at ``cur``."""
    w0 = inst.tab.layers + 1
    closing, rwarp, exc = _tour_end(inst, k, cur)
    return cur[w0 + _OBJ] + closing + pen.time_warp * (cur[w0 + _WARP] + rwarp) + pen.capacity * exc


@njit(cache=True, **_BORROWED)
def _tour_totals(inst, k, route, cur):  # type: ignore[no-untyped-def]
    """(objective, warp, capacity excess) of ``route`` (customers and markers) on slot ``k``, from scratch."""
    _tour_start(inst, k, cur)
    for t in range(route.shape[0]):
        _tour_step(inst, k, route[t], cur)
    w0 = inst.tab.layers + 1
    closing, rwarp, exc = _tour_end(inst, k, cur)
    return cur[w0 + _OBJ] + closing, cur[w0 + _WARP] + rwarp, exc


@njit(cache=True)
def _route_penalised_cost_tours(inst, route, slot, pen):  # type: ignore[no-untyped-def]
    cur = np.empty(inst.tab.layers + 1 + TOUR_FIELDS)
    obj, warp, exc = _tour_totals(inst, slot, route, cur)
    return obj, warp, exc, obj + pen.time_warp * warp + pen.capacity * exc


@njit(cache=True)
def _plan_totals_tours(inst, tour, rlen, pen):  # type: ignore[no-untyped-def]
    cur = np.empty(inst.tab.layers + 1 + TOUR_FIELDS)
    obj = 0.0
    warp = 0.0
    exc = 0.0
    m = 0
    for k in range(rlen.shape[0]):
        o, w, e = _tour_totals(inst, k, tour[m : m + rlen[k]], cur)
        m += rlen[k]
        obj += o
        warp += w
        exc += e
    return obj, warp, exc, obj + pen.time_warp * warp + pen.capacity * exc


@njit(cache=True, **_BORROWED)
def _update_route_tours(inst, st, r):  # type: ignore[no-untyped-def]
    """:func:`_update_route` for tours: every position keeps the whole cursor."""
    routes, leave, objective, warp, load = st.routes, st.leave, st.objective, st.warp, st.load
    route_of, position = st.route_of, st.position
    w0 = inst.tab.layers + 1
    width = leave.shape[2]
    L = st.length[r]
    routes[r, 0] = 0
    _tour_start(inst, r, leave[r, 0])
    objective[r, 0] = 0.0
    warp[r, 0] = 0.0
    load[r, 0] = 0.0
    for p in range(1, L + 1):
        cur = leave[r, p]
        for g in range(width):
            cur[g] = leave[r, p - 1, g]
        v = routes[r, p]
        _tour_step(inst, r, v, cur)
        objective[r, p] = cur[w0 + _OBJ]
        warp[r, p] = cur[w0 + _WARP]
        load[r, p] = cur[w0 + _TLOAD]
        if v > 0:
            route_of[v] = r
            position[v] = p
    closing, rwarp, _exc = _tour_end(inst, r, leave[r, L])
    st.closing[r] = closing
    st.return_warp[r] = rwarp


@njit(cache=True, inline="always")
def _route_cost_tours(inst, st, r, pen):  # type: ignore[no-untyped-def]
    return _tour_cost(inst, r, st.leave[r, st.length[r]], pen)


@njit(cache=True, inline="always")
def _eval_mod_tours(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    """:func:`_eval_mod` for tours: the cursor at ``i``, walked through ``ins`` and ``r[j..L]``.

    The walk stops early after a customer of the original tail where the cursor agrees with
    the stored one on what the schedule of the rest of the tour depends on — the departure
    layers, the trip's departure and index — as the single-wave kernels stop on equal layers:
    the rest then adds what it added before (objective, warp, excess and broken rules), so the
    stored end of the route is taken with those four shifted; the trip's load may differ, and
    the trip's own excess is recomputed from its stored final load.
    """
    routes, leave = st.routes, st.leave
    width = buf.shape[0]
    w0 = inst.tab.layers + 1
    L = st.length[r]
    for g in range(width):
        buf[g] = leave[r, i, g]
    for t in range(nins):
        _tour_step(inst, r, ins[t], buf)
    for p in range(j, L + 1):
        v = routes[r, p]
        _tour_step(inst, r, v, buf)
        if v == 0 or p == L:
            continue
        same = buf[w0 + _TDEP] == leave[r, p, w0 + _TDEP] and buf[w0 + _TRIPS] == leave[r, p, w0 + _TRIPS]
        if same:
            for g in range(w0):
                if buf[g] != leave[r, p, g]:
                    same = False
                    break
        if same:
            d_obj = buf[w0 + _OBJ] - leave[r, p, w0 + _OBJ]
            d_warp = buf[w0 + _WARP] - leave[r, p, w0 + _WARP]
            d_exc = buf[w0 + _EXC] - leave[r, p, w0 + _EXC]
            d_viol = buf[w0 + _VIOL] - leave[r, p, w0 + _VIOL]
            d_load = buf[w0 + _TLOAD] - leave[r, p, w0 + _TLOAD]
            q = p  # the trip's last stop in the stored route
            while q < L and routes[r, q + 1] != 0:
                q += 1
            for g in range(width):
                buf[g] = leave[r, L, g]
            if q == L:  # the trip is the route's last: its excess is the end's, from its load
                buf[w0 + _TLOAD] += d_load
            elif d_load != 0.0:  # closed by the marker after q: its excess changes there
                cap = inst.capacity[r]
                old = leave[r, q, w0 + _TLOAD] - cap
                new = old + d_load
                d_exc += (new if new > 0.0 else 0.0) - (old if old > 0.0 else 0.0)
            buf[w0 + _OBJ] += d_obj
            buf[w0 + _WARP] += d_warp
            buf[w0 + _EXC] += d_exc
            buf[w0 + _VIOL] += d_viol
            break
    return _tour_cost(inst, r, buf, pen)


@njit(cache=True, **_BORROWED)
def _state_totals_tours(inst, st, pen):  # type: ignore[no-untyped-def]
    length, leave = st.length, st.leave
    w0 = inst.tab.layers + 1
    obj = 0.0
    warp = 0.0
    exc = 0.0
    for r in range(length.shape[0]):
        cur = leave[r, length[r]]
        closing, rwarp, e = _tour_end(inst, r, cur)
        obj += cur[w0 + _OBJ] + closing
        warp += cur[w0 + _WARP] + rwarp
        exc += e
    return obj, warp, exc, obj + pen.time_warp * warp + pen.capacity * exc


@njit(cache=True, **_BORROWED)
def _canonical(inst, seq, m):  # type: ignore[no-untyped-def]
    """Rewrite ``seq[:m]`` without the markers of empty trips, padded with markers to ``T − 1``; its length.

    The same tour (an empty trip is no trip), so the same cost; every stored route has
    ``T − 1`` markers, and a plan's tour keeps its length ``n + K·(T − 1)``. A route of more
    than ``T`` trips (a broken rule, never an improving move from a route that keeps them) has
    its last trips merged.
    """
    out = 0
    markers = 0
    in_trip = False
    for t in range(m):
        v = seq[t]
        if v == 0:
            if in_trip:
                seq[out] = 0
                out += 1
                markers += 1
                in_trip = False
        else:
            seq[out] = v
            out += 1
            in_trip = True
    while markers < inst.tours.max_trips - 1:
        seq[out] = 0
        out += 1
        markers += 1
    if markers > inst.tours.max_trips - 1:  # too many trips (only after breaking a rule): merge the last ones
        seen = 0
        m = out
        out = 0
        for t in range(m):
            if seq[t] == 0:
                seen += 1
                if seen >= inst.tours.max_trips:
                    continue
            seq[out] = seq[t]
            out += 1
    return out


@njit(cache=True, **_BORROWED)
def _marker_pass(inst, st, ws, pen):  # type: ignore[no-untyped-def]
    """Move each reload marker of each route to every other position (split, merge, shift trips)."""
    routes, length, seq = st.routes, st.length, ws.sequence
    improved = False
    for r in range(length.shape[0]):
        L = length[r]
        moved = False
        for m in range(1, L + 1):
            if moved:
                break
            if routes[r, m] != 0:
                continue
            for q in range(L + 1):
                if q == m or q == m - 1:
                    continue
                _relocated(routes, L, r, m, q, 0, seq)
                if _try_seq(inst, st, ws, pen, r, seq, L):
                    moved = True
                    improved = True
                    break
    return improved


@njit(cache=True, inline="always")
def _breaks_trip(inst, k, v, cur):  # type: ignore[no-untyped-def]
    """Whether the split starts a new trip of slot ``k`` before ``v`` (full, or the first trip is the parcels')."""
    tours = inst.tours
    w0 = inst.tab.layers + 1
    if cur[w0 + _STATE] != 1.0 or cur[w0 + _TRIPS] >= tours.max_trips:
        return False
    if tours.free_start[k] and cur[w0 + _TRIPS] == 1.0:
        return True
    return cur[w0 + _TLOAD] + inst.tab.demand[v] > inst.capacity[k] + TOLERANCE


@njit(cache=True)
def split_tours(inst, giant, pen, load_factor, tour_out, rlen_out):  # type: ignore[no-untyped-def]
    """Split of a giant tour into the tours of the ``K`` slots (tours variant of :func:`split`).

    Parcels on board go first on their vehicle's route (in the giant tour's order); the other
    customers are cut, in order, into one (possibly empty) segment per slot by a Bellman
    recursion over slots, exact for the penalised cost of these cuts. Within a segment a new
    trip starts when the next customer would overload the vehicle (or after the parcels on board
    of a vehicle away from the depot), while trips remain; the search then moves the markers.
    Writes the routes (markers included, ``T − 1`` per route) into ``tour_out`` and their
    lengths into ``rlen_out``; returns the penalised cost (``inf`` when the load limit leaves no
    cut).
    """
    tab, tours = inst.tab, inst.tours
    K = inst.capacity.shape[0]
    n = giant.shape[0]
    T = tours.max_trips
    width = tab.layers + 1 + TOUR_FIELDS
    free = np.empty(n, dtype=np.int64)
    nf = 0
    for t in range(n):
        if tours.onboard[giant[t]] < 0:
            free[nf] = giant[t]
            nf += 1
    pre = np.empty((K, width))
    for k in range(K):
        _tour_start(inst, k, pre[k])
        for t in range(n):
            if tours.onboard[giant[t]] == k:
                _tour_step(inst, k, giant[t], pre[k])
    f = np.full((K + 1, nf + 1), np.inf)
    pred = np.full((K + 1, nf + 1), -1, dtype=np.int64)
    f[0, 0] = 0.0
    cur = np.empty(width)
    max_load = load_factor * inst.capacity.max() * T
    for k in range(K):
        for i in range(nf + 1):
            fk = f[k, i]
            if fk == np.inf:
                continue
            for g in range(width):
                cur[g] = pre[k, g]
            c = fk + _tour_cost(inst, k, cur, pen)
            if c < f[k + 1, i]:
                f[k + 1, i] = c
                pred[k + 1, i] = i
            load = 0.0
            for j in range(i, nf):
                v = free[j]
                if _breaks_trip(inst, k, v, cur):
                    _tour_step(inst, k, 0, cur)
                _tour_step(inst, k, v, cur)
                load += tab.demand[v]
                c = fk + _tour_cost(inst, k, cur, pen)
                if c < f[k + 1, j + 1]:
                    f[k + 1, j + 1] = c
                    pred[k + 1, j + 1] = i
                if load > max_load and j > i:
                    break
    for k in range(K):
        rlen_out[k] = 0
    total = f[K, nf]
    if total == np.inf:
        return np.inf
    start = np.empty(K + 1, dtype=np.int64)
    start[K] = nf
    for k in range(K, 0, -1):
        start[k - 1] = pred[k, start[k]]
    m = 0
    for k in range(K):
        first = m
        for g in range(width):
            cur[g] = pre[k, g]
        for t in range(n):
            if tours.onboard[giant[t]] == k:
                tour_out[m] = giant[t]
                m += 1
        for j in range(start[k], start[k + 1]):
            v = free[j]
            if _breaks_trip(inst, k, v, cur):
                _tour_step(inst, k, 0, cur)
                tour_out[m] = 0
                m += 1
            _tour_step(inst, k, v, cur)
            tour_out[m] = v
            m += 1
        m = first + _canonical(inst, tour_out[first:], m - first)
        rlen_out[k] = m - first
    return total


# The tour kernels are reached through stubs, as the weighted twins are: for an instance whose
# ``tours`` is typed ``None`` they compile to a constant, so the other variants neither run nor
# compile the tour walk. The two hot ones (move evaluation, route cost) are inlined into their
# callers: a call passing the instance and the route state costs more than a step of the walk.


def _no_tours(inst) -> bool:  # type: ignore[no-untyped-def]
    """Whether the numba type ``inst`` is a :class:`SearchInstance` without tours."""
    if not isinstance(inst, types.BaseNamedTuple):
        return True
    fields, members = getattr(inst, "fields", ()), getattr(inst, "types", ())
    return "tours" not in fields or isinstance(members[fields.index("tours")], types.NoneType)


def _eval_mod_tours_call(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    """:func:`_eval_mod_tours` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_eval_mod_tours_call, inline="always")
def _eval_mod_tours_call_impl(inst, st, r, i, ins, nins, j, buf, pen):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, r, i, ins, nins, j, buf, pen: 0.0
    return lambda inst, st, r, i, ins, nins, j, buf, pen: _eval_mod_tours(inst, st, r, i, ins, nins, j, buf, pen)


def _update_route_tours_call(inst, st, r):  # type: ignore[no-untyped-def]
    """:func:`_update_route_tours` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_update_route_tours_call)
def _update_route_tours_call_impl(inst, st, r):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, r: None
    return lambda inst, st, r: _update_route_tours(inst, st, r)


def _route_cost_tours_call(inst, st, r, pen):  # type: ignore[no-untyped-def]
    """:func:`_route_cost_tours` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_route_cost_tours_call, inline="always")
def _route_cost_tours_call_impl(inst, st, r, pen):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, r, pen: 0.0
    return lambda inst, st, r, pen: _route_cost_tours(inst, st, r, pen)


def _state_totals_tours_call(inst, st, pen):  # type: ignore[no-untyped-def]
    """:func:`_state_totals_tours` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_state_totals_tours_call)
def _state_totals_tours_call_impl(inst, st, pen):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, pen: (0.0, 0.0, 0.0, 0.0)
    return lambda inst, st, pen: _state_totals_tours(inst, st, pen)


def _plan_totals_tours_call(inst, tour, rlen, pen):  # type: ignore[no-untyped-def]
    """:func:`_plan_totals_tours` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_plan_totals_tours_call)
def _plan_totals_tours_call_impl(inst, tour, rlen, pen):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, tour, rlen, pen: (0.0, 0.0, 0.0, 0.0)
    return lambda inst, tour, rlen, pen: _plan_totals_tours(inst, tour, rlen, pen)


def _route_penalised_cost_tours_call(inst, route, slot, pen):  # type: ignore[no-untyped-def]
    """:func:`_route_penalised_cost_tours` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_route_penalised_cost_tours_call)
def _route_penalised_cost_tours_call_impl(inst, route, slot, pen):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, route, slot, pen: (0.0, 0.0, 0.0, 0.0)
    return lambda inst, route, slot, pen: _route_penalised_cost_tours(inst, route, slot, pen)


def _canonical_call(inst, seq, m):  # type: ignore[no-untyped-def]
    """:func:`_canonical` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_canonical_call)
def _canonical_call_impl(inst, seq, m):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, seq, m: m
    return lambda inst, seq, m: _canonical(inst, seq, m)


def _marker_pass_call(inst, st, ws, pen):  # type: ignore[no-untyped-def]
    """:func:`_marker_pass` where the variant has it (compiled code only)."""
    raise NotImplementedError


@overload(_marker_pass_call)
def _marker_pass_call_impl(inst, st, ws, pen):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, ws, pen: False
    return lambda inst, st, ws, pen: _marker_pass(inst, st, ws, pen)


def _after_marker_call(inst, st, r, p):  # type: ignore[no-untyped-def]
    """Whether position ``p > 1`` of route ``r`` follows a reload marker (never without tours)."""
    raise NotImplementedError


@overload(_after_marker_call)
def _after_marker_call_impl(inst, st, r, p):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, r, p: False
    return lambda inst, st, r, p: p > 1 and st.routes[r, p - 1] == 0


def _unused_call(inst, st, r):  # type: ignore[no-untyped-def]
    """Whether route ``r`` serves nobody (only markers); a length test suffices without tours."""
    raise NotImplementedError


@overload(_unused_call)
def _unused_call_impl(inst, st, r):  # type: ignore[no-untyped-def]
    if _no_tours(inst):
        return lambda inst, st, r: False
    return lambda inst, st, r: st.routes[r, 1] == 0
