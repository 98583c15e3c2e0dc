"""Limited-memory subset-row cuts for the master of branch-and-price, and their separation.

For three customers ``S``, every plan has at most one route visiting two or more of them
(each is visited once), so with ``a_r(S) = ⌊|r ∩ S| / 2⌋``::

    Σ_r a_r(S) λ_r ≤ 1

(Jepsen, Petersen, Spoorendonk & Pisinger 2008). The coefficient is not a sum over arcs: the
cut is *non-robust*, and the labelling (:mod:`rccvrptw.bp.pricing`) carries a state per cut.
The limited memory of Pecin, Pessoa, Poggi & Uchoa (2017) weakens the coefficient to keep
that state cheap: with a node memory ``M ⊇ S``, a route is walked with a state ``s = 0``; at
a customer ``v ∉ M`` the state is reset to 0, at ``v ∈ S`` it grows by 1, and when it reaches
2 the coefficient grows by 1 and the state is 0 again. With ``M`` every customer this is
``⌊|r ∩ S| / 2⌋``; a smaller memory only resets more often, so the coefficient is no larger and
the cut stays valid for every plan. Its dual ``σ ≤ 0``; the artificial columns have
coefficient 0 (the artificials alone satisfy the row, so every restricted master stays
feasible). The cut is valid for every objective, window and uncertainty set.

Separation is on the master's LP solution: the triples of customers of the fractional routes
whose pairs are visited together by more than a route in all (``Σ`` over the three pairs of
``Σ_r λ_r [both on r] > 1``, needed for a violation of elementary routes), at most
:data:`MAX_TRIPLES` of them by that sum, are checked with the full memory, vectorised; a
violated one gets the memory of ``S`` and the customers visited between the two visits of
``S`` that grow the coefficient on each fractional route of coefficient at least 1, so that
the same routes keep their coefficients and the cut is violated by the same amount.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MAX_TRIPLES",
    "MIN_VIOLATION",
    "SubsetRowCut",
    "separate_subset_row_cuts",
    "subset_row_coefficient",
]

#: A triple's left-hand side above 1 by more than this is a violated cut.
MIN_VIOLATION = 1e-2
#: Triples whose violation is computed per separation at most (the most promising first).
MAX_TRIPLES = 5000
#: Route values strictly between this and ``1 −`` this are fractional.
_FRACTIONAL = 1e-6


@dataclass(frozen=True)
class SubsetRowCut:
    """``Σ_r coefficient(r) λ_r ≤ 1`` for the three ``customers`` with the node ``memory``."""

    customers: tuple[int, int, int]
    memory: frozenset[int]

    def __post_init__(self) -> None:
        if len(set(self.customers)) != 3 or not self.memory >= set(self.customers):
            raise ValueError(f"a subset-row cut needs three customers within its memory, got {self!r}")

    def coefficient(self, route: Sequence[int]) -> int:
        """The route's coefficient: the limited-memory state machine along its customers."""
        return subset_row_coefficient(route, frozenset(self.customers), self.memory)


def subset_row_coefficient(route: Iterable[int], customers: frozenset[int], memory: frozenset[int]) -> int:
    """Coefficient of ``route`` in the subset-row cut of ``customers`` with node ``memory``.

    Walks the route with a state 0: a customer outside ``memory`` resets it, one of
    ``customers`` adds 1, and each time the state reaches 2 the coefficient grows by 1 and the
    state is 0 again.
    """
    state = coefficient = 0
    for v in route:
        if v not in memory:
            state = 0
        if v in customers:
            state += 1
            if state == 2:
                coefficient += 1
                state = 0
    return coefficient


def separate_subset_row_cuts(
    routes: Sequence[tuple[int, ...]],
    values: np.ndarray,
    num_customers: int,
    *,
    max_cuts: int,
    min_violation: float = MIN_VIOLATION,
    known: frozenset[tuple[int, int, int]] = frozenset(),
    max_triples: int = MAX_TRIPLES,
) -> list[SubsetRowCut]:
    """Violated subset-row cuts of the LP solution ``values`` of the columns ``routes``.

    Returns at most ``max_cuts`` cuts whose customers are not in ``known``, the most violated
    first, each with the memory that keeps its violation (see the module docstring).
    """
    fractional = np.flatnonzero((values > _FRACTIONAL) & (values < 1.0 - _FRACTIONAL))
    if fractional.size < 2 or max_cuts <= 0:
        return []
    frac_routes = [routes[c] for c in fractional.tolist()]
    weight = values[fractional]
    visits = np.zeros((len(frac_routes), num_customers + 1))
    for r, route in enumerate(frac_routes):
        np.add.at(visits[r], list(route), 1.0)
    triples = _candidate_triples(visits, weight, min_violation, max_triples)
    if triples.shape[0] == 0:
        return []
    counts = visits[:, triples[:, 0]] + visits[:, triples[:, 1]] + visits[:, triples[:, 2]]
    violation = weight @ np.floor(counts / 2.0) - 1.0
    order = np.argsort(-violation, kind="stable")
    out: list[SubsetRowCut] = []
    for t in order.tolist():
        if violation[t] <= min_violation or len(out) >= max_cuts:
            break
        customers = (int(triples[t, 0]), int(triples[t, 1]), int(triples[t, 2]))
        if customers in known:
            continue
        members = frozenset(customers)
        on = [route for route, k in zip(frac_routes, counts[:, t].tolist(), strict=True) if k >= 2]
        out.append(SubsetRowCut(customers, members | _memory(on, members)))
    return out


def _candidate_triples(visits: np.ndarray, weight: np.ndarray, min_violation: float, most: int) -> np.ndarray:
    """Triples ``a < b < c`` of customers (rows of a ``(T, 3)`` array) whose pair weights
    ``w_ab + w_ac + w_bc`` exceed ``1 + min_violation``, at most ``most`` of the largest."""
    present = visits > 0
    customers = np.flatnonzero(present.any(axis=0))
    if customers.size < 3:
        return np.zeros((0, 3), dtype=np.int64)
    on = present[:, customers].astype(np.float64)
    pair = (on * weight[:, None]).T @ on  # w between the customers, both on one route
    np.fill_diagonal(pair, 0.0)
    a, b = np.nonzero(np.triu(pair > 0.0, 1))
    if a.size == 0:
        return np.zeros((0, 3), dtype=np.int64)
    score = pair[a, b][:, None] + pair[a] + pair[b]  # (pairs, customers): the triple with each third
    c_index = np.arange(customers.size)
    score[c_index[None, :] <= b[:, None]] = -np.inf  # the third after b: each triple once
    p, c = np.nonzero(score > 1.0 + min_violation)
    if p.size > most:
        keep = np.argsort(-score[p, c], kind="stable")[:most]
        p, c = p[keep], c[keep]
    return np.stack([customers[a[p]], customers[b[p]], customers[c]], axis=1).astype(np.int64)


def _memory(routes: Iterable[tuple[int, ...]], customers: frozenset[int]) -> frozenset[int]:
    """The customers each route visits between the two visits of ``customers`` that grow its
    coefficient (the first and second, the third and fourth, …)."""
    memory: set[int] = set()
    for route in routes:
        hits = [p for p, v in enumerate(route) if v in customers]
        for first, second in zip(hits[0::2], hits[1::2], strict=False):
            memory.update(route[first + 1 : second])
    return frozenset(memory)
