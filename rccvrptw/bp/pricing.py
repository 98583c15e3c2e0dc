"""Pricing for branch-and-price: a forward labelling for the ESPPRC of the route costs.

**The seed's objective** (``costs.weighted`` false). A route's latency is the sum of its
worst-case service starts, and each start depends only on the previous stop's departure
layers (:mod:`rccvrptw.schedule`, the ``"worst"`` view). So a forward label ``(node, leave,
load, cost, memory)`` carries everything an extension needs; ``leave`` is the vector of the
``G + 1`` departure layers (one layer, ``G = 0``, for the nominal schedule or a box's worst
case on ``d̄ + ε``; ``G = min(Γ, n + 1)`` for a budget, layer 0 nominal, layer ``G`` the worst
case) and ``cost`` is the reduced cost so far, ``Σ start_G − Σ π`` over the top layer's
starts and the arc prices collected. A label ``A`` dominates ``B`` at the same node when
``leave_A(g) ≤ leave_B(g)`` on every layer ``g``, ``cost_A ≤ cost_B``, ``load_A ≤ load_B``
and ``memory_A ⊆ memory_B``.

*Proof.* One extension to ``j`` maps the departure vector ``x`` to ``y`` by::

    arrival(g) = max(x(g) + base[i, j], x(g − 1) + deviated[i, j])    (the second term for g ≥ 1)
    y(g)       = max(ready[j], arrival(g)) + service[j]

(for a box's one layer, ``arrival = x + (d̄ + ε)[i, j]``). Every ``y(g)`` is built from
``x(g)`` and ``x(g − 1)`` by ``+ constant`` and ``max``, both non-decreasing in each
argument, so ``x_A ≤ x_B`` componentwise gives ``y_A ≤ y_B`` componentwise, and by
induction along any completion ``S`` of ``B`` (any sequence of customers after ``j``) every
layer of ``A``'s schedule stays no later than ``B``'s. Hence along ``S`` each worst-case start
``start(k, G) = y(G) − service`` of ``A`` is ``≤`` ``B``'s: ``A`` meets every due time ``B``
meets, its worst-case return (the top arrival at the depot, the same ``max`` of layers ``G``
and ``G − 1``) is back whenever ``B``'s is, and the latency it adds, ``Σ_{k ∈ S} start(k,
G)``, is no larger. The memory condition makes ``S`` ng-feasible from ``A`` when it is from
``B`` (``M_A ⊆ M_B`` is kept by ``(M ∩ N(j)) ∪ {j}``), the load condition keeps ``S``
within the capacity, and the closing penalty (the fleet rows' duals, non-decreasing in the
load) is no larger for ``A``. So ``reduced cost_A(S) ≤ reduced cost_B(S)`` for every
completion feasible for ``B``: ``B`` can be dropped. Comparing fewer layers would be wrong:
layer ``g − 1`` feeds layer ``g``, so a lower layer later than ``B``'s may make ``A``'s worst
case later. On one layer the test is the seed's ``leave_A ≤ leave_B``, unchanged.

**Any other objective** (:mod:`rccvrptw.bp.costs`: priority-weighted worst-case latency,
nominal idle time, nominal distance, nominal duration, non-negative weights, departures at
0). A label also carries ``nom``, its departure on the nominal schedule (on ``d̄``; equal to
``leave`` when the instance is nominal, and to the nominal layer ``leave(0)`` under a
budget, whose layer 0 never deviates), and ``cost`` is the route's cost so far less the
duals: ``Σ (w_lat·p_k·W_k + w_idle·waiting_k + w_dist·d̄_k) − Σ π``, every term per stop.
Closing at the last stop adds ``w_dist·b + w_dur·(nom + b)`` (``b`` the nominal return arc
with ``return_to_depot``, else 0). Write ``E_S(x)`` for the nominal end of a completion ``S``
(the stops after the label, then the closing) entered at nominal departure ``x``: a
max-plus function, ``E_S(x) = max(x + D, C)``, non-decreasing with slope 0 or 1. The waiting
along ``S`` telescopes: ``Σ waiting = E_S(x) − x − busy_S`` (``busy_S`` the travel and
service of ``S``, independent of the times), so the cost of ``S`` from a label is::

    add_S(leave) + w_idle·(E_S(nom) − nom) + w_dur·E_S(nom) + const_S

``add_S(leave)`` the weighted worst-case starts of ``S`` (non-decreasing in every layer of
``leave`` by the proof above, weights and priorities being ``≥ 0``), ``const_S`` the distance
and ``−w_idle·busy_S``. Hence ``A`` dominates ``B`` at the same node (every completion of
``B`` is feasible for ``A`` — feasibility is decided on the worst case alone — and costs
``A`` no more) when ``leave_A ≤ leave_B`` on every layer, ``load_A ≤ load_B``, ``memory_A ⊆
memory_B`` and::

    cost_A + slack(nom_A, nom_B) ≤ cost_B,
    slack = w_idle·(nom_B − nom_A)  if nom_A < nom_B   (A may wait that much more later on)
          = w_dur·(nom_A − nom_B)   otherwise           (A may end that much later)

since ``0 ≤ E_S(nom_B) − E_S(nom_A) ≤ nom_B − nom_A`` when ``nom_A ≤ nom_B`` (and the mirror
image otherwise) bounds the difference of the nominal parts by the slack. An earlier nominal
time is thus not simply better: with an idle weight it may buy more waiting. With ``w_idle =
w_dur = 0`` the slack vanishes and the rule is the seed's; on a nominal instance ``nom = leave``,
and under a budget ``nom = leave(0)``, so the layer test gives ``nom_A ≤ nom_B`` and only the
first case arises.

**Arc prices.** The duals are collected per arc (``prices[i, j]``: the customer row of ``j``
and the robust cuts of :mod:`rccvrptw.bp.cuts` that the arc enters), so ``Σ π`` above is over
the route's arcs. Two labels at the same node have the same completions, and a completion
collects the same prices from either, so every dominance rule above holds unchanged.

**Subset-row cuts** (:mod:`rccvrptw.bp.subset_row`; Jepsen, Petersen, Spoorendonk & Pisinger
2008, with the limited node memory of Pecin, Pessoa, Poggi & Uchoa 2017). A cut ``c`` of
customers ``S_c`` and memory ``M_c ⊇ S_c`` has the dual ``σ_c ≤ 0`` (a ``≤ 1`` row of the
minimising master), so a route pays ``p_c = −σ_c ≥ 0`` each time its coefficient grows. Its
coefficient is not a sum over arcs: a label carries one state bit ``s(c)`` per active cut,
0 at the depot; extending to ``j`` resets it when ``j ∉ M_c``, and at ``j ∈ S_c`` turns a 1
into a 0 (the coefficient grows, ``p_c`` is added to ``cost``) and a 0 into a 1. ``A``
dominates ``B`` at the same node when the other conditions above hold and::

    cost_A + Σ_{c: s_A(c) = 1, s_B(c) = 0} p_c  ≤  cost_B      (with the slack for a weighted objective)

*Proof.* Cut a completion ``S`` at its first customer outside ``M_c`` (both states reset
there, and the rest costs both labels the same). Before it, with ``k`` visits of ``S_c``, a
state ``s`` grows the coefficient ``⌊(s + k) / 2⌋`` times. So along ``S`` label ``A`` pays
for cut ``c`` at most ``p_c`` more than ``B`` when ``s_A(c) = 1, s_B(c) = 0``, and no more
otherwise (``⌊(1 + k)/2⌋ − ⌊k/2⌋ ≤ 1``, and the count is non-decreasing in ``s``). Every other
part of the completion's cost is bounded as above, so ``reduced cost_A(S) ≤ reduced
cost_B(S)``. Without active cuts the sum is empty and the rules are the ones above; the
state arrays then have no columns, and the labels are exactly those of the plain labelling.

The completion bounds stay valid with subset-row cuts: they relax the completion further by
dropping its cut payments, which are ``≥ 0``. The ``useful`` recording of arc fixing stays
correct for the same reason as before: a route below the threshold passes the bound at every
prefix (the bound is below its true completion cost, payments included), and when its
prefix label at ``j`` is dominated, the dominating label's completion along the same route
costs no more (the proof above, payments included), so that label's route is below the
threshold too and records the same arcs from ``j`` on.

``memory`` is the ng-route memory (Baldacci, Mingozzi & Roberti 2011): extending to ``j``
keeps the customers of the memory that lie in ``j``'s neighbourhood ``N(j)`` and adds ``j``;
``j`` may not be visited while it is in memory. With ``N(j)`` = every customer this is the
elementary shortest path. Heuristic pricing drops the memory from the dominance test (fewer
labels, still only ng-feasible routes).

Every extension is one call of the compiled schedule algebra
(:func:`rccvrptw.schedule_jit.advance`), so a label's latency is the same float as
:func:`rccvrptw.schedule.route_latency` of its route, and column costs agree with the
evaluator; with a weighted objective the label's cost is the same float as
:func:`rccvrptw.bp.costs.route_cost`.

References
----------
Feillet, Dejax, Gendreau & Gueguen (2004), an exact algorithm for the elementary shortest path
problem with resource constraints. Baldacci, Mingozzi & Roberti (2011), new route relaxation
and pricing strategies for the vehicle routing problem.
Jepsen, Petersen, Spoorendonk & Pisinger (2008), subset-row inequalities applied to the
vehicle-routing problem with time windows. Pecin, Pessoa, Poggi & Uchoa (2017), improved
branch-cut-and-price for capacitated vehicle routing.
"""

from __future__ import annotations

import numpy as np
from numba import njit, objmode

from rccvrptw.schedule import TOLERANCE
from rccvrptw.schedule_jit import advance, depart, return_lateness

__all__ = [
    "NEGATIVE_REDUCED_COST",
    "STATUS_COMPLETE",
    "STATUS_LABEL_LIMIT",
    "STATUS_TIME_LIMIT",
    "completion_bounds",
    "ng_neighbourhoods",
    "price_routes",
    "window_bounds",
    "window_step",
]

#: The labelling ran to completion (exact when the dominance used the memory).
STATUS_COMPLETE = 0
#: Stopped at ``max_labels``: the routes found are valid but the minimum is not proven.
STATUS_LABEL_LIMIT = 1
#: Stopped at the deadline.
STATUS_TIME_LIMIT = 2

#: A closed route is returned as a column candidate when its reduced cost is below ``−`` this.
NEGATIVE_REDUCED_COST = 1e-9

_TIME_CHECK = 2048

#: Time steps of :func:`window_bounds` at most, and its largest table (entries, 8 bytes each).
WINDOW_STEPS, MAX_WINDOW_STATES = 256, 4_000_000


def ng_neighbourhoods(time: np.ndarray, size: int) -> np.ndarray:
    """ng neighbourhoods as bit sets: each customer plus its ``size − 1`` nearest customers.

    ``time`` is the ``(n+1, n+1)`` travel-time matrix; nearness is ``min(t_ij, t_ji)``.
    ``size ≥ n`` gives full memory (elementary routes). Returns a ``(n+1, words)`` uint64 array.
    """
    n = time.shape[0] - 1
    words = n // 64 + 1
    out = np.zeros((n + 1, words), dtype=np.uint64)
    sym = np.minimum(time, time.T)
    for j in range(1, n + 1):
        if size >= n:
            members = list(range(1, n + 1))
        else:
            others = [k for k in range(1, n + 1) if k != j]
            others.sort(key=lambda k: (sym[j, k], k))
            members = [j, *others[: max(0, size - 1)]]
        for k in members:
            out[j, k // 64] |= np.uint64(1) << np.uint64(k % 64)
    return out


@njit(cache=True)
def price_routes(  # type: ignore[no-untyped-def]
    tab,
    costs,
    capacity,
    prices,
    thresholds,
    penalties,
    allowed,
    ng,
    use_sets,
    max_cols,
    max_labels,
    deadline,
    longest,
    unit,
    threshold,
    useful,
    src_visit,
    src_memory,
    src_price,
):
    """Labelling for routes of negative reduced cost.

    Parameters
    ----------
    tab
        The schedule tables of view ``"worst"`` (:func:`rccvrptw.schedule.tables`): one layer
        for a nominal or box instance, ``G + 1`` for a budget.
    costs
        The objective's weights (:func:`rccvrptw.bp.costs.route_costs`); ``costs.weighted``
        false is the seed's latency, accumulated as before.
    capacity
        Largest load a route may carry.
    prices
        ``prices[i, j]``: the duals a route collects on the arc ``i → j`` into a customer
        ``j``: ``π_j`` of its customer row plus the duals of the cuts the arc enters
        (:mod:`rccvrptw.bp.cuts`). Column 0 is not read: the closing arc collects none.
    thresholds, penalties
        The closing penalty of a route with load ``q`` is ``Σ_t penalties[t]·[q > thresholds[t]]``
        (minus the fleet rows' duals); ``penalties`` other than for thresholds below 0 must be
        non-negative for the load dominance to hold.
    allowed
        ``allowed[i, j]``: arc ``i → j`` may be used (``(i, 0)``: route may end at ``i``).
    ng
        ng neighbourhoods (bit sets, see :func:`ng_neighbourhoods`).
    use_sets
        Compare memories in the dominance (exact); ``False`` gives a heuristic.
    max_cols
        Routes to return at most (the best ones).
    max_labels
        Stop with :data:`STATUS_LABEL_LIMIT` beyond this many labels.
    deadline
        ``time.perf_counter()`` value at which to stop with :data:`STATUS_TIME_LIMIT`.
    longest, unit
        Most customers a route can hold, and the load step of the bounds: with ``longest > 0``
        and the seed's objective, labels whose :func:`completion_bounds` show no completion of
        negative reduced cost are not kept; ``0`` keeps every label. A run that records
        ``useful`` (arc fixing) also uses :func:`window_bounds`.
    threshold, useful
        Labels are dropped when no completion can bring them below ``threshold`` (``0``: only
        negative reduced costs matter). ``useful``, an ``(n+1, n+1)`` boolean matrix (a
        ``(1, 1)`` one: not recorded), gets ``True`` on every arc some route below
        ``threshold`` may use: an extension that passes the bound, before the dominance test
        (a dominating label at ``i`` extends over the same arc at least as cheaply), or a
        closing below it. A complete run therefore leaves ``False`` only on arcs that every
        route of reduced cost below ``threshold`` avoids (reduced-cost arc fixing).
    src_visit, src_memory, src_price
        The active subset-row cuts (:mod:`rccvrptw.bp.subset_row`), ``64·words`` of them at most,
        cut ``c`` as bit ``c % 64`` of word ``c // 64``: ``src_visit[j]`` the cuts whose three
        customers hold ``j``, ``src_memory[j]`` those whose memory holds ``j`` (both
        ``(n+1, words)`` uint64), ``src_price[c] = −σ_c ≥ 0`` the price a route pays each time
        its coefficient in cut ``c`` grows. ``words = 0`` (zero-width arrays): no cut, the
        labels are those of the plain labelling.

    Returns
    -------
    tuple
        ``(status, routes, lengths, reduced_costs, route_costs, min_reduced_cost, labels)``;
        ``route_costs[k]`` is the column cost of the k-th route (its objective, the duals
        left out); ``routes[k, :lengths[k]]`` is the k-th route by increasing reduced cost (only routes
        with reduced cost below ``−NEGATIVE_REDUCED_COST``); ``min_reduced_cost`` is over
        every route closed (``inf`` when none), exact only for a complete run with
        ``use_sets``.
    """
    n = tab.base.shape[0] - 1
    words = ng.shape[1]
    weighted = costs.weighted
    width = tab.layers + 1  # departure layers per label (1: nominal or a box's worst view)
    node, parent, leaves, noms, loads, cs, lats, alive, mem, srcs = _new_labels(1024, width, words, src_visit.shape[1])
    count = 0
    buckets = np.empty((n + 1, 64), dtype=np.int32)  # per-node lists of live labels
    bucket_len = np.zeros(n + 1, dtype=np.int64)
    cand = np.empty(64, dtype=np.int32)  # closed routes of negative reduced cost, by their last label
    cand_rc = np.empty(64, dtype=np.float64)
    cand_cost = np.empty(64, dtype=np.float64)
    ncand = 0
    min_rc = np.inf
    status = STATUS_COMPLETE
    new_mem = np.zeros(words, dtype=np.uint64)
    new_src = np.zeros(src_visit.shape[1], dtype=np.uint64)
    one = np.uint64(1)
    # departure layers of the schedule algebra: the label extended, its extension, the depot
    leave_in = np.empty(width, dtype=np.float64)
    leave_out = np.empty(width, dtype=np.float64)
    depot_leave = np.empty(width, dtype=np.float64)
    depart(tab, depot_leave)
    bounded = longest > 0 and not weighted
    recording = useful.shape[0] == n + 1
    # window bounds only for arc fixing (``useful`` recorded), a run of its own: per pricing call
    # their table of time steps costs more than it saves (C101, RC101)
    bound = _completion_table(tab, prices, penalties, allowed, capacity, unit, longest if bounded else 0, recording)
    k = -1  # the label being extended (-1: the depot)
    processed = 0
    while k < count and status == STATUS_COMPLETE:
        if k >= 0 and not alive[k]:
            k += 1
            continue
        if k >= 0:
            processed += 1
            if processed % _TIME_CHECK == 0 and _now() > deadline:
                status = STATUS_TIME_LIMIT
                break
        i, nom0, load0, cost0, lat0 = _label_state(node, leaves, noms, loads, cs, lats, k, depot_leave, leave_in)
        for j in range(1, n + 1):
            if j == i or not allowed[i, j]:
                continue
            if k >= 0 and (mem[k, j // 64] & (one << np.uint64(j % 64))):
                continue  # j is in the label's memory
            q = load0 + tab.demand[j]
            if q > capacity + TOLERANCE:
                continue
            start, _late = advance(tab, i, j, leave_in, leave_out, False)
            if start > tab.due[j] + TOLERANCE:
                continue
            _ng_memory(mem, k, ng, j, new_mem)
            src_cost = _src_step(srcs, k, src_visit, src_memory, src_price, j, new_src)
            if weighted:
                # the nominal schedule (idle, distance, duration), as :func:`rccvrptw.bp.costs.route_cost`
                travel = costs.nominal[i, j]
                arrival = nom0 + travel
                nom_start = arrival if arrival > tab.ready[j] else tab.ready[j]
                nom = nom_start + tab.service[j]
                step = costs.latency[j] * start + costs.idle * (nom_start - arrival) + costs.distance * travel
                c = cost0 + step - prices[i, j] + src_cost
                lat = lat0 + step
                if recording:
                    useful[i, j] = True
                if _dominated_weighted(
                    leaves, noms, cs, loads, mem, alive, buckets, bucket_len, j, leave_out, nom, c, q, new_mem,
                    use_sets, costs.idle, costs.duration, srcs, new_src, src_price,
                ):  # fmt: skip
                    continue
            else:
                nom = leave_out[0]
                c = cost0 + start - prices[i, j] + src_cost
                lat = lat0 + start
                if bounded and c + _completion(bound, j, (capacity - q) / unit, leave_out[width - 1]) >= threshold:
                    continue  # no completion of this label has a reduced cost below the threshold
                if recording:
                    useful[i, j] = True
                if _dominated(
                    leaves, cs, loads, mem, alive, buckets, bucket_len, j, leave_out, c, q, new_mem, use_sets,
                    srcs, new_src, src_price,
                ):  # fmt: skip
                    continue
            if count >= max_labels:
                status = STATUS_LABEL_LIMIT
                break
            if count >= node.shape[0]:
                node, parent, leaves, noms, loads, cs, lats, alive, mem, srcs = _grow_labels(
                    node, parent, leaves, noms, loads, cs, lats, alive, mem, srcs, count
                )
            lab = count
            count += 1
            _store_label(
                node, parent, leaves, noms, loads, cs, lats, alive, mem, lab, j, k, leave_out, nom, q, c, lat, new_mem
            )
            for w in range(new_src.shape[0]):
                srcs[lab, w] = new_src[w]
            buckets = _list_label(buckets, bucket_len, j, lab)
            if not allowed[j, 0] or return_lateness(tab, leave_out, j) > TOLERANCE:
                continue
            if weighted:
                back = costs.nominal[j, 0] if tab.return_to_depot else 0.0
                close = costs.distance * back + costs.duration * (nom + back)
                rc = _closing_cost(c + close, q, thresholds, penalties)
                route_cost = lat + close
            else:
                rc = _closing_cost(c, q, thresholds, penalties)
                route_cost = lat
            if rc < min_rc:
                min_rc = rc
            if recording and rc < threshold:
                useful[j, 0] = True
            if rc < -NEGATIVE_REDUCED_COST:
                cand, cand_rc, cand_cost, ncand = _add_candidate(cand, cand_rc, cand_cost, ncand, lab, rc, route_cost)
        k += 1
    return _best_routes(node, parent, cand[:ncand], cand_rc[:ncand], cand_cost[:ncand], max_cols, status, min_rc, count)


@njit(cache=True)
def _completion_table(tab, prices, penalties, allowed, capacity, unit, longest, windows):  # type: ignore[no-untyped-def]
    """:func:`completion_bounds` and (with ``windows``) :func:`window_bounds` with the least
    closing penalty, and the time step of the latter (empty tables for ``longest = 0``; an empty
    window table when no window binds)."""
    if longest == 0:
        return np.zeros((1, 1, 1)), np.full((1, 1, 1), -np.inf), 1.0
    closing = penalties[-1]  # every route pays the route-count row's; the others are >= 0 or dropped
    for t in range(penalties.shape[0] - 1):
        if penalties[t] < 0.0:
            closing += penalties[t]
    by_load = completion_bounds(tab, prices, allowed, capacity, unit, closing, longest)
    step = window_step(tab, longest) if windows else 0.0
    if step <= 0.0:
        return by_load, np.full((1, 1, 1), -np.inf), 1.0
    return by_load, window_bounds(tab, prices, allowed, closing, longest, step), step


@njit(cache=True)
def window_step(tab, longest):  # type: ignore[no-untyped-def]
    """The time step of :func:`window_bounds`: the latest due time over ``WINDOW_STEPS``,
    coarsened so that the table has at most ``MAX_WINDOW_STATES`` entries; ``0`` (no
    table) when no customer's window binds (every ready time 0 and no due time before the
    latest) or a due time is not finite."""
    n = tab.base.shape[0] - 1
    latest = 0.0
    binds = False
    for v in range(1, n + 1):
        if not np.isfinite(tab.due[v]):
            return 0.0
        latest = max(latest, tab.due[v])
        binds = binds or tab.ready[v] > 0.0
    for v in range(1, n + 1):
        binds = binds or tab.due[v] < latest
    if not binds or latest <= 0.0:
        return 0.0
    steps = min(WINDOW_STEPS, MAX_WINDOW_STATES // ((n + 1) * (longest + 1)) - 1)
    return latest / steps if steps >= 8 else 0.0


@njit(cache=True)
def window_bounds(tab, prices, allowed, closing, longest, step):  # type: ignore[no-untyped-def]
    """``G[v, k, m]``: a lower bound on the reduced cost a route adds after leaving ``v`` at any
    time ``t ≥ k·step``, serving ``m`` more customers, with the windows kept.

    The relaxation of :func:`completion_bounds` with the time windows in place of the capacity:
    a start is ``max(ready[w], t + L[v, w])`` (``L`` the top layer's least travel time) and
    must be by ``due[w]``; a customer may repeat, the capacity and the return are dropped.
    Its least cost ``G*(v, t, m)`` is non-decreasing in ``t`` (a later departure starts
    nothing earlier and meets no more due times), so rounding each departure down to the
    grid of ``step`` gives a lower bound::

        G[v, k, m] = min over w of  s − prices[v, w] + G[w, ⌊(s + service[w]) / step⌋, m − 1],
        s = max(ready[w], k·step + L[v, w]) ≤ due[w],

    ``G[v, k, 0] = closing``, the index capped at the last step (``G*`` beyond it is no
    smaller), ``inf`` where no ``m`` customers fit. Used with :func:`completion_bounds`: the
    larger of the two bounds a completion of ``m`` customers has.
    """
    n = tab.base.shape[0] - 1
    arc = tab.deviated if tab.absorbing else tab.base
    steps = int(np.ceil(np.max(tab.due[1:]) / step - TOLERANCE))
    table = np.full((n + 1, steps + 1, longest + 1), np.inf)
    table[:, :, 0] = closing
    for m in range(1, longest + 1):
        for v in range(n + 1):
            for w in range(1, n + 1):
                if w == v or not allowed[v, w]:
                    continue
                for k in range(steps + 1):
                    s = max(tab.ready[w], k * step + arc[v, w])
                    if s > tab.due[w] + TOLERANCE:
                        break  # later departures miss the due time too
                    after = _step_down((s + tab.service[w]) / step, steps)
                    value = s - prices[v, w] + table[w, after, m - 1]
                    if value < table[v, k, m]:
                        table[v, k, m] = value
    return table


@njit(cache=True, inline="always")
def _step_down(t, steps):  # type: ignore[no-untyped-def]
    """``⌊t⌋`` (rounded down a little further against round-off), within ``[0, steps]``."""
    k = int(np.floor(t - 1e-9))
    if k < 0:
        return 0
    return k if k < steps else steps


@njit(cache=True)
def completion_bounds(tab, prices, allowed, capacity, unit, closing, longest):  # type: ignore[no-untyped-def]
    """``F[v, r, m]``: a lower bound on the reduced cost a route adds after leaving ``v`` at time 0
    with ``r`` steps of ``unit`` capacity left, serving ``m`` more customers.

    A completion left at time ``t`` then adds at least ``m·t + F[v, r, m]``: each of its ``m``
    worst-case starts is ``t`` later than from time 0. The bound relaxes the windows (a start is
    at least the previous departure plus the arc's least top-layer travel time: ``deviated``
    when the top layer is absorbing, else ``base``), the elementarity and the ng memory (a
    customer may repeat) and the return; it keeps the allowed arcs, the arc prices, at most
    ``longest`` customers, and the capacity on a grid of ``unit``: a demand takes
    ``⌊q / unit⌋`` steps and the room left is rounded up, so every completion that fits still
    fits. ``F[v, r, 0] = closing``, and for ``m ≥ 1``::

        F[v, r, m] = min over w of  m·L[v, w] + (m − 1)·service[w] − prices[v, w] + F[w, r − q_w, m − 1]

    (``w``'s start is ``L[v, w]`` after ``v``'s departure, and the ``m − 1`` starts after it are
    ``service[w]`` later still). ``inf`` where no ``m`` customers fit.
    """
    n = tab.base.shape[0] - 1
    arc = tab.deviated if tab.absorbing else tab.base
    rooms = _steps_up(capacity / unit)
    table = np.full((n + 1, rooms + 1, longest + 1), np.inf)
    table[:, :, 0] = closing
    steps = np.empty(n + 1, dtype=np.int64)
    for w in range(n + 1):
        steps[w] = int(np.floor(tab.demand[w] / unit + TOLERANCE))
    for m in range(1, longest + 1):
        for v in range(n + 1):
            for w in range(1, n + 1):
                if w == v or not allowed[v, w] or steps[w] > rooms:
                    continue
                step = m * arc[v, w] + (m - 1) * tab.service[w] - prices[v, w]
                for r in range(steps[w], rooms + 1):
                    value = step + table[w, r - steps[w], m - 1]
                    if value < table[v, r, m]:
                        table[v, r, m] = value
    return table


@njit(cache=True, inline="always")
def _steps_up(room):  # type: ignore[no-untyped-def]
    """``⌈room⌉`` (round-off below an integer ignored), at least 0."""
    r = int(np.ceil(room - TOLERANCE))
    return r if r > 0 else 0


@njit(cache=True, inline="always")
def _completion(bounds, j, room, leave):  # type: ignore[no-untyped-def]
    """The least reduced cost any completion adds to a label at ``j`` leaving at ``leave``
    (``room`` in steps of the load unit): over the customers ``m`` still served, the larger of
    :func:`completion_bounds`'s and :func:`window_bounds`'s bounds."""
    by_load, by_time, step = bounds
    r = _steps_up(room)
    if r >= by_load.shape[1]:
        r = by_load.shape[1] - 1
    timed = by_time.shape[1] > 1
    k = _step_down(leave / step, by_time.shape[1] - 1) if timed else 0
    best = np.inf
    for m in range(by_load.shape[2]):
        value = m * leave + by_load[j, r, m]
        if timed and by_time[j, k, m] > value:
            value = by_time[j, k, m]
        if value < best:
            best = value
    return best


@njit(cache=True)
def _new_labels(size, width, words, src_words):  # type: ignore[no-untyped-def]
    """Storage for ``size`` labels: node, parent label (``-1``: the depot), departure per layer
    (``width`` columns, the last the worst case), nominal departure, load, reduced cost, route
    cost so far (the closing term excluded), whether undominated, ng memory (``words``
    64-bit words) and subset-row states (``src_words`` words, one bit per active cut)."""
    return (
        np.empty(size, dtype=np.int32),
        np.empty(size, dtype=np.int32),
        np.empty((size, width), dtype=np.float64),
        np.empty(size, dtype=np.float64),
        np.empty(size, dtype=np.float64),
        np.empty(size, dtype=np.float64),
        np.empty(size, dtype=np.float64),
        np.empty(size, dtype=np.bool_),
        np.zeros((size, words), dtype=np.uint64),
        np.zeros((size, src_words), dtype=np.uint64),
    )


@njit(cache=True)
def _grow_labels(node, parent, leaves, noms, loads, costs, lats, alive, mem, srcs, count):  # type: ignore[no-untyped-def]
    """The label storage doubled, its first ``count`` labels kept."""
    size = node.shape[0] * 2
    mem2 = np.zeros((size, mem.shape[1]), dtype=np.uint64)
    mem2[:count] = mem[:count]
    leaves2 = np.empty((size, leaves.shape[1]), dtype=np.float64)
    leaves2[:count] = leaves[:count]
    srcs2 = np.zeros((size, srcs.shape[1]), dtype=np.uint64)
    srcs2[:count] = srcs[:count]
    return (
        _grow(node, size),
        _grow(parent, size),
        leaves2,
        _grow(noms, size),
        _grow(loads, size),
        _grow(costs, size),
        _grow(lats, size),
        _grow(alive, size),
        mem2,
        srcs2,
    )


@njit(cache=True)
def _store_label(node, parent, leaves, noms, loads, costs, lats, alive, mem, lab, j, k, leave, nom, q, c, lat, new_mem):  # type: ignore[no-untyped-def]
    """Write label ``lab``: at ``j``, extending label ``k``, with its resources and memory."""
    node[lab] = j
    parent[lab] = k
    for g in range(leave.shape[0]):
        leaves[lab, g] = leave[g]
    noms[lab] = nom
    loads[lab] = q
    costs[lab] = c
    lats[lab] = lat
    alive[lab] = True
    for w in range(new_mem.shape[0]):
        mem[lab, w] = new_mem[w]


@njit(cache=True)
def _list_label(buckets, bucket_len, j, lab):  # type: ignore[no-untyped-def]
    """Append label ``lab`` to the live labels at ``j``; returns the (maybe grown) lists."""
    if bucket_len[j] >= buckets.shape[1]:
        grown = np.empty((buckets.shape[0], buckets.shape[1] * 2), dtype=np.int32)
        for r in range(buckets.shape[0]):
            for p in range(bucket_len[r]):
                grown[r, p] = buckets[r, p]
        buckets = grown
    buckets[j, bucket_len[j]] = lab
    bucket_len[j] += 1
    return buckets


@njit(cache=True)
def _label_state(node, leaves, noms, loads, costs, lats, k, depot_leave, leave):  # type: ignore[no-untyped-def]
    """``(node, nominal leave, load, cost, route cost)`` of label ``k`` (``-1``: the empty route
    at the depot); its departure layers are written into ``leave``."""
    if k < 0:
        for g in range(leave.shape[0]):
            leave[g] = depot_leave[g]
        return 0, depot_leave[0], 0.0, 0.0, 0.0
    for g in range(leave.shape[0]):
        leave[g] = leaves[k, g]
    return node[k], noms[k], loads[k], costs[k], lats[k]


@njit(cache=True)
def _ng_memory(mem, k, ng, j, out):  # type: ignore[no-untyped-def]
    """Write into ``out`` the memory of label ``k`` extended to ``j``: ``(M_k ∩ N(j)) ∪ {j}``."""
    for w in range(out.shape[0]):
        out[w] = (mem[k, w] if k >= 0 else np.uint64(0)) & ng[j, w]
    out[j // 64] |= np.uint64(1) << np.uint64(j % 64)


@njit(cache=True)
def _dominated(  # type: ignore[no-untyped-def]
    leaves, costs, loads, mem, alive, buckets, bucket_len, j, leave, c, q, new_mem, use_sets, srcs, new_src, src_price
):
    """Whether a live label at ``j`` dominates the new one ``(leave, c, q, new_mem, new_src)``.

    ``leave`` holds the new label's departure layers; a label dominates only when it leaves
    no later on every layer. Drops (marks dead and unlists) the labels at ``j`` the new one
    dominates, until it is found dominated; the memories are compared only with ``use_sets``.
    With subset-row cuts, ``A`` dominates ``B`` only when ``c_A`` plus the prices of the cuts
    whose state is 1 in ``A`` and 0 in ``B`` is at most ``c_B`` (see the module docstring).
    """
    dominated = False
    write = 0
    for p in range(bucket_len[j]):
        b = buckets[j, p]
        if not dominated:
            if costs[b] <= c and loads[b] <= q and _row_earlier(leaves, b, leave):
                dominated = (not use_sets or _row_within(mem, b, new_mem)) and costs[b] + _row_extra(
                    srcs, b, new_src, src_price
                ) <= c
            if not dominated and c <= costs[b] and q <= loads[b] and _earlier_row(leave, leaves, b):  # noqa: SIM102
                if (not use_sets or _within_row(new_mem, mem, b)) and c + _extra_row(
                    new_src, srcs, b, src_price
                ) <= costs[b]:
                    alive[b] = False
                    continue
        buckets[j, write] = b
        write += 1
    bucket_len[j] = write
    return dominated


@njit(cache=True)
def _dominated_weighted(  # type: ignore[no-untyped-def]
    leaves, noms, costs, loads, mem, alive, buckets, bucket_len, j, leave, nom, c, q, new_mem, use_sets, idle, duration,
    srcs, new_src, src_price,
):  # fmt: skip
    """:func:`_dominated` for a weighted objective: the nominal departure is a resource too.

    ``A`` dominates ``B`` when ``leave_A ≤ leave_B`` on every layer, ``load_A ≤ load_B``,
    ``memory_A ⊆ memory_B`` and ``c_A + _nominal_slack(nom_A, nom_B) + extra ≤ c_B``, ``extra``
    the prices of the subset-row cuts whose state is 1 in ``A`` and 0 in ``B`` (see the module
    docstring).
    """
    dominated = False
    write = 0
    for p in range(bucket_len[j]):
        b = buckets[j, p]
        if not dominated:
            if (
                loads[b] <= q
                and costs[b] + _nominal_slack(noms[b], nom, idle, duration) <= c
                and _row_earlier(leaves, b, leave)
            ):
                dominated = (not use_sets or _row_within(mem, b, new_mem)) and costs[b] + _nominal_slack(
                    noms[b], nom, idle, duration
                ) + _row_extra(srcs, b, new_src, src_price) <= c
            if (
                not dominated
                and q <= loads[b]
                and c + _nominal_slack(nom, noms[b], idle, duration) <= costs[b]
                and _earlier_row(leave, leaves, b)
                and (not use_sets or _within_row(new_mem, mem, b))
                and c + _nominal_slack(nom, noms[b], idle, duration) + _extra_row(new_src, srcs, b, src_price)
                <= costs[b]
            ):
                alive[b] = False
                continue
        buckets[j, write] = b
        write += 1
    bucket_len[j] = write
    return dominated


@njit(cache=True, inline="always")
def _nominal_slack(nom_a, nom_b, idle, duration):  # type: ignore[no-untyped-def]
    """How much more than ``B`` a completion may cost ``A`` for leaving nominally at ``nom_a``, not ``nom_b``.

    ``idle·(nom_b − nom_a)`` when ``A`` leaves earlier (it may wait that much more later on),
    ``duration·(nom_a − nom_b)`` when later (it may end that much later).
    """
    if nom_a < nom_b:
        return idle * (nom_b - nom_a)
    return duration * (nom_a - nom_b)


@njit(cache=True, inline="always")
def _row_earlier(rows, b, leave):  # type: ignore[no-untyped-def]
    """``rows[b] ≤ leave`` on every layer (the worst case, the last, first: it differs most often)."""
    top = leave.shape[0] - 1
    if rows[b, top] > leave[top]:
        return False
    for g in range(top):  # noqa: SIM110 -- a plain loop compiles to the early exit
        if rows[b, g] > leave[g]:
            return False
    return True


@njit(cache=True, inline="always")
def _earlier_row(leave, rows, b):  # type: ignore[no-untyped-def]
    """``leave ≤ rows[b]`` on every layer."""
    top = leave.shape[0] - 1
    if leave[top] > rows[b, top]:
        return False
    for g in range(top):  # noqa: SIM110 -- a plain loop compiles to the early exit
        if leave[g] > rows[b, g]:
            return False
    return True


@njit(cache=True)
def _row_within(rows, b, other):  # type: ignore[no-untyped-def]
    """Bit set ``rows[b]`` is a subset of ``other``."""
    for w in range(other.shape[0]):  # noqa: SIM110 -- a plain loop compiles to the early exit
        if rows[b, w] & ~other[w]:
            return False
    return True


@njit(cache=True)
def _within_row(other, rows, b):  # type: ignore[no-untyped-def]
    """Bit set ``other`` is a subset of ``rows[b]``."""
    for w in range(other.shape[0]):  # noqa: SIM110 -- a plain loop compiles to the early exit
        if other[w] & ~rows[b, w]:
            return False
    return True


@njit(cache=True, inline="always")
def _src_step(srcs, k, visit, memory, price, j, out):  # type: ignore[no-untyped-def]
    """Write into ``out`` the subset-row states of label ``k`` (``-1``: the depot, all 0) extended
    to ``j``; returns the prices of the cuts whose coefficient grows there.

    Per cut: a state is reset when ``j`` is not in the cut's memory; at one of its customers a
    state 1 becomes 0 and the coefficient grows, a state 0 becomes 1.
    """
    extra = 0.0
    for w in range(out.shape[0]):
        state = (srcs[k, w] if k >= 0 else np.uint64(0)) & memory[j, w]
        hit = state & visit[j, w]
        out[w] = state ^ visit[j, w]
        if hit:
            extra += _bits_price(hit, price, 64 * w)
    return extra


@njit(cache=True, inline="always")
def _row_extra(srcs, b, other, price):  # type: ignore[no-untyped-def]
    """The prices of the cuts whose state is 1 in ``srcs[b]`` and 0 in ``other``."""
    extra = 0.0
    for w in range(other.shape[0]):
        bits = srcs[b, w] & ~other[w]
        if bits:
            extra += _bits_price(bits, price, 64 * w)
    return extra


@njit(cache=True, inline="always")
def _extra_row(other, srcs, b, price):  # type: ignore[no-untyped-def]
    """The prices of the cuts whose state is 1 in ``other`` and 0 in ``srcs[b]``."""
    extra = 0.0
    for w in range(other.shape[0]):
        bits = other[w] & ~srcs[b, w]
        if bits:
            extra += _bits_price(bits, price, 64 * w)
    return extra


@njit(cache=True)
def _bits_price(bits, price, first):  # type: ignore[no-untyped-def]
    """``Σ price[first + c]`` over the set bits ``c`` of the word ``bits``."""
    total = 0.0
    c = first
    one = np.uint64(1)
    while bits:
        if bits & one:
            total += price[c]
        bits >>= one
        c += 1
    return total


@njit(cache=True)
def _closing_cost(c, q, thresholds, penalties):  # type: ignore[no-untyped-def]
    """Reduced cost of closing a route of reduced cost ``c`` so far and load ``q``."""
    rc = c
    for t in range(thresholds.shape[0]):
        if q > thresholds[t] + TOLERANCE:
            rc += penalties[t]
    return rc


@njit(cache=True)
def _add_candidate(cand, cand_rc, cand_cost, ncand, lab, rc, cost):  # type: ignore[no-untyped-def]
    """Append the route ending with label ``lab`` (reduced cost ``rc``, column cost ``cost``) to the
    candidates; returns them and their count."""
    if ncand >= cand.shape[0]:
        cand = _grow(cand, cand.shape[0] * 2)
        cand_rc = _grow(cand_rc, cand_rc.shape[0] * 2)
        cand_cost = _grow(cand_cost, cand_cost.shape[0] * 2)
    cand[ncand] = lab
    cand_rc[ncand] = rc
    cand_cost[ncand] = cost
    return cand, cand_rc, cand_cost, ncand + 1


@njit(cache=True)
def _best_routes(node, parent, cand, cand_rc, cand_cost, max_cols, status, min_rc, count):  # type: ignore[no-untyped-def]
    """The ``max_cols`` candidates of least reduced cost, traced back through their parents."""
    order = np.argsort(cand_rc)
    m = min(max_cols, cand.shape[0])
    lengths = np.zeros(m, dtype=np.int32)
    for r in range(m):
        lengths[r] = _route_length(parent, cand[order[r]])
    width = 1
    for r in range(m):
        width = max(width, lengths[r])
    routes = np.zeros((m, width), dtype=np.int32)
    rcs = np.empty(m, dtype=np.float64)
    route_costs = np.empty(m, dtype=np.float64)
    for r in range(m):
        lab = cand[order[r]]
        rcs[r] = cand_rc[order[r]]
        route_costs[r] = cand_cost[order[r]]
        _trace_route(node, parent, lab, routes[r], lengths[r])
    return status, routes, lengths, rcs, route_costs, min_rc, count


@njit(cache=True)
def _route_length(parent, lab):  # type: ignore[no-untyped-def]
    """Customers on the route ending with label ``lab``."""
    length = 0
    while lab >= 0:
        length += 1
        lab = parent[lab]
    return length


@njit(cache=True)
def _trace_route(node, parent, lab, out, length):  # type: ignore[no-untyped-def]
    """Write into ``out[:length]`` the customers of the route ending with label ``lab``, in order."""
    p = length - 1
    while lab >= 0:
        out[p] = node[lab]
        p -= 1
        lab = parent[lab]


@njit(cache=True)
def _grow(a, size):  # type: ignore[no-untyped-def]
    out = np.empty(size, dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=True)
def _now():  # type: ignore[no-untyped-def]
    """``time.perf_counter()`` from compiled code."""
    with objmode(now="float64"):
        now = _perf_counter()
    return now


def _perf_counter() -> float:
    import time

    return time.perf_counter()
