"""Crossover operators of the hybrid genetic search: order crossover and SREX.

*Order crossover* (OX, Vidal 2012) recombines the parents' giant tours and leaves the routes
to :class:`~rccvrptw.hgs.search.Split`; every route of the child is new, so its local search
starts from scratch. *Selective route exchange* (SREX, Nagata & Kobayashi 2010, as PyVRP uses
it) keeps routes whole: a set of neighbouring routes of the first parent replaces the routes
of the second parent that hold most of their customers. The child is then mostly routes
that were already locally optimal, and the local search's move timestamps
(``rccvrptw.hgs.kernels.local_search``) spend little time on them, which matters on
large instances where one search from a fresh plan takes a large share of a second.

SREX here needs no coordinates. Two routes are *neighbours* by the granular neighbour pairs
that join them; the moved set grows from a random route of the first parent by adding the
route with the most pairs into the set. Customers of the replaced routes that the moved
routes do not serve (*orphans*) go right after their closest granular neighbour already in
the child (the local search moves them on), or into an unused vehicle when none is.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rccvrptw.errors import InputError
from rccvrptw.hgs import kernels
from rccvrptw.hgs.instance import SearchInstance
from rccvrptw.hgs.params import CROSSOVERS, check_crossover
from rccvrptw.hgs.population import Individual

__all__ = ["CROSSOVERS", "SREX_FROM", "crossover_for", "order_crossover", "srex"]

IntArray = NDArray[np.int64]

#: With ``crossover="auto"``, SREX from this many customers on (order crossover below, and
#: always with tours, whose routes hold reload markers).
SREX_FROM = 200

#: SREX moves ``m`` routes, ``m`` uniform in ``1..⌈MOVED_SHARE · r⌉`` (``r`` the smaller route
#: count). At 1000 customers with tight windows 0.1 and 0.25 gave the same offspring rate, 0.5
#: about 9 % fewer and 1.0 (every route may move) about 16 % fewer (docs/hgs.md, "SREX at scale").
MOVED_SHARE = 0.25


def crossover_for(inst: SearchInstance, name: str) -> str:
    """The operator ``name`` (one of ``CROSSOVERS``) stands for on ``inst``: ``"ox"`` or ``"srex"``.

    Raises
    ------
    InputError
        For ``"srex"`` on tours (several trips or mid-shift starts), whose routes it cannot exchange.
    """
    check_crossover(name)
    if name == "srex" and inst.tours is not None:
        raise InputError(
            "crossover='srex' does not apply to tours (several trips or mid-shift starts): use 'ox' or 'auto'"
        )
    if name == "auto":
        return "srex" if inst.tours is None and inst.num_customers >= SREX_FROM else "ox"
    return name


def order_crossover(p1: Individual, p2: Individual, rng: np.random.Generator) -> IntArray:
    """The giant tour of the order crossover: a cut segment of ``p1``, the rest in ``p2``'s order."""
    g1, g2 = p1.giant_tour(), p2.giant_tour()
    n = g1.shape[0]
    child = np.zeros(n, dtype=np.int64)
    if n >= 2:
        a, b = (int(x) for x in rng.choice(n, size=2, replace=False))
        kernels.ox_crossover(g1, g2, a, b, child)
    else:
        child[:] = g1
    return child


def _routes(ind: Individual) -> list[IntArray]:
    """The customers of each vehicle slot (empty arrays for unused slots)."""
    ends = np.cumsum(ind.rlen)
    return [ind.tour[end - length : end] for end, length in zip(ends.tolist(), ind.rlen.tolist())]


def _route_links(inst: SearchInstance, route_of: IntArray, slots: int) -> IntArray:
    """``links[r, s]``: granular neighbour pairs with one customer on slot ``r`` and one on ``s``."""
    count = inst.neighbour_count[1:]
    rows = np.repeat(np.arange(1, inst.num_customers + 1), count)
    cols = inst.neighbours[1:][np.arange(inst.neighbours.shape[1]) < count[:, None]]
    links = np.zeros((slots, slots), dtype=np.int64)
    np.add.at(links, (route_of[rows], route_of[cols]), 1)
    return links


def _route_of(routes: list[IntArray], n: int) -> IntArray:
    route_of = np.zeros(n + 1, dtype=np.int64)
    for slot, route in enumerate(routes):
        route_of[route] = slot
    return route_of


def _moved_routes(inst: SearchInstance, p1: list[IntArray], count: int, rng: np.random.Generator) -> list[int]:
    """``count`` neighbouring non-empty slots of ``p1``, grown from a random one."""
    used = [s for s, r in enumerate(p1) if r.size]
    links = _route_links(inst, _route_of(p1, inst.num_customers), len(p1))
    empty = np.array([not r.size for r in p1])
    chosen = [used[int(rng.integers(len(used)))]]
    pull = links[chosen[0]] + links[:, chosen[0]]
    while len(chosen) < count:
        pull[chosen] = -1
        pull[empty] = -1
        nxt = int(np.argmax(pull)) if pull.max() > 0 else int(rng.choice([s for s in used if s not in chosen]))
        chosen.append(nxt)
        pull = pull + links[nxt] + links[:, nxt]
    return chosen


def srex(inst: SearchInstance, p1: Individual, p2: Individual, rng: np.random.Generator) -> tuple[IntArray, IntArray]:
    """The child of a selective route exchange: (tour, route lengths per vehicle slot).

    Moves ``m`` neighbouring routes of ``p1`` (``m`` uniform in ``1..⌈MOVED_SHARE · r⌉``, ``r``
    the smaller route count of the two parents) into ``p2`` in place of the ``m`` routes of ``p2`` that
    hold the most of their customers; the moved customers leave ``p2``'s other routes, which
    otherwise keep their order and vehicle. A moved route keeps its vehicle when that one is
    free, else takes the free vehicle of largest capacity. Single-wave plans only
    (``inst.tours is None``).
    """
    n, slots = inst.num_customers, inst.num_slots
    a, b = _routes(p1), _routes(p2)
    used_b = [s for s, r in enumerate(b) if r.size]
    fewest = min(sum(1 for r in a if r.size), len(used_b))
    if fewest == 0:
        return p2.tour.copy(), p2.rlen.copy()
    count = int(rng.integers(1, max(1, math.ceil(MOVED_SHARE * fewest)) + 1))
    moved = _moved_routes(inst, a, count, rng)
    in_moved = np.zeros(n + 1, dtype=bool)
    for s in moved:
        in_moved[a[s]] = True
    overlap = np.array([int(in_moved[b[s]].sum()) for s in used_b]) + rng.random(len(used_b)) * 0.5
    replaced = {used_b[i] for i in np.argsort(-overlap)[:count].tolist()}
    child: list[list[int]] = [[] for _ in range(slots)]
    placed = in_moved.copy()
    for s in used_b:
        if s not in replaced:
            child[s] = [int(v) for v in b[s] if not in_moved[v]]
            placed[child[s]] = True
    free = [s for s in range(slots) if not child[s]]
    for s in moved:
        slot = s if s in free else free[0]
        free.remove(slot)
        child[slot] = a[s].tolist()
    _place_orphans(inst, child, np.flatnonzero(~placed[1:]) + 1, placed)
    rlen = np.array([len(r) for r in child], dtype=np.int64)
    tour = np.array([v for r in child for v in r], dtype=np.int64)
    return tour, rlen


def _place_orphans(inst: SearchInstance, child: list[list[int]], orphans: IntArray, placed: NDArray[np.bool_]) -> None:
    """Each orphan right after its closest placed granular neighbour, else in an unused vehicle
    (the largest), else at the end of the shortest route."""
    where = {v: s for s, route in enumerate(child) for v in route}
    for v in orphans.tolist():
        neighbours = inst.neighbours[v, : inst.neighbour_count[v]]
        near = [int(w) for w in neighbours if placed[w]]
        if near:
            slot = where[near[0]]
            route = child[slot]
            route.insert(route.index(near[0]) + 1, v)
        else:
            empty = [s for s, route in enumerate(child) if not route]
            slot = empty[0] if empty else min(range(len(child)), key=lambda s: len(child[s]))
            child[slot].append(v)
        where[v] = slot
        placed[v] = True
