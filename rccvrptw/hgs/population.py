"""Individuals and the feasible / infeasible sub-populations with biased fitness (Vidal 2012)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rccvrptw.hgs.params import PopulationParams
from rccvrptw.schedule import TOLERANCE

if TYPE_CHECKING:
    from rccvrptw.hgs.penalty import CostEvaluator

__all__ = ["FEASIBLE_TOL", "Individual", "Population", "broken_pairs_distance"]

#: Time warp and capacity excess at or below this count as feasible (the schedule's tolerance).
FEASIBLE_TOL = TOLERANCE

IntArray = NDArray[np.int64]


@dataclass(eq=False)
class Individual:
    """A solution: ``tour`` (customers in route order) cut into routes of lengths ``rlen``.

    Route ``k`` runs on vehicle slot ``k`` (slots sorted by decreasing capacity). With tours a
    route is the slot's whole tour, its trips separated by reload markers (``0``); a customer
    before a marker has no successor, one after it no predecessor, as at a route's ends.
    """

    tour: IntArray
    rlen: IntArray
    objective: float
    warp: float
    excess: float
    succ: IntArray = field(init=False, repr=False)
    pred: IntArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.tour.shape[0]
        succ = np.zeros(n + 1, dtype=np.int64)
        pred = np.zeros(n + 1, dtype=np.int64)
        m = 0
        for length in self.rlen.tolist():
            if length:
                seg = self.tour[m : m + length]
                succ[seg[:-1]] = seg[1:]
                pred[seg[1:]] = seg[:-1]
                m += length
        self.succ = succ
        self.pred = pred

    @property
    def time_feasible(self) -> bool:
        """No time warp (every window and the return kept in the worst case)."""
        return self.warp <= FEASIBLE_TOL

    @property
    def capacity_feasible(self) -> bool:
        """No capacity excess."""
        return self.excess <= FEASIBLE_TOL

    @property
    def feasible(self) -> bool:
        """No time warp and no capacity excess."""
        return self.time_feasible and self.capacity_feasible

    def routes(self) -> list[list[int]]:
        """Non-empty routes as lists of internal customer indices."""
        out: list[list[int]] = []
        m = 0
        for length in self.rlen.tolist():
            if length:
                out.append(self.tour[m : m + length].tolist())
                m += length
        return out

    def trips(self) -> list[tuple[int, list[int]]]:
        """``(slot, trip)`` for every non-empty trip, in route and trip order (tours)."""
        out: list[tuple[int, list[int]]] = []
        m = 0
        for slot, length in enumerate(self.rlen.tolist()):
            trip: list[int] = []
            for c in self.tour[m : m + length].tolist():
                if c:
                    trip.append(c)
                elif trip:
                    out.append((slot, trip))
                    trip = []
            if trip:
                out.append((slot, trip))
            m += length
        return out

    def giant_tour(self) -> IntArray:
        """The customers in route order (the chromosome), reload markers left out."""
        if np.all(self.tour):
            return self.tour
        return self.tour[self.tour > 0]


def broken_pairs_distance(a: Individual, b: Individual) -> float:
    """Share of customers whose neighbours (predecessor/successor) differ between ``a`` and ``b``."""
    n = int(np.count_nonzero(a.tour))  # the customers (reload markers left out)
    sa, pa, sb, pb = a.succ[1:], a.pred[1:], b.succ[1:], b.pred[1:]
    diff = np.count_nonzero((sa != sb) & (sa != pb)) + np.count_nonzero((pa == 0) & (pb != 0) & (sb != 0))
    return float(diff) / max(n, 1)


class _SubPopulation:
    """Individuals of one kind (feasible or infeasible) with their pairwise distances."""

    def __init__(self, params: PopulationParams) -> None:
        self.params = params
        self.members: list[Individual] = []
        cap = params.min_pop_size + params.generation_size + 1
        self.dist = np.zeros((cap, cap))
        self.fitness = np.zeros(0)

    def __len__(self) -> int:
        return len(self.members)

    def add(self, ind: Individual, cost: CostEvaluator) -> None:
        m = len(self.members)
        if m >= self.dist.shape[0]:
            grown = np.zeros((2 * m, 2 * m))
            grown[:m, :m] = self.dist[:m, :m]
            self.dist = grown
        for i, other in enumerate(self.members):
            d = broken_pairs_distance(ind, other)
            self.dist[i, m] = self.dist[m, i] = d
        self.dist[m, m] = 0.0
        self.members.append(ind)
        if len(self.members) > self.params.min_pop_size + self.params.generation_size:
            self._select_survivors(cost)
        self.update_fitness(cost)

    def _remove(self, i: int) -> None:
        m = len(self.members)
        keep = [k for k in range(m) if k != i]
        self.dist[: m - 1, : m - 1] = self.dist[np.ix_(keep, keep)]
        del self.members[i]

    def _diversity(self) -> NDArray[np.float64]:
        m = len(self.members)
        if m <= 1:
            return np.zeros(m)
        d = self.dist[:m, :m].copy()
        np.fill_diagonal(d, np.inf)
        k = min(self.params.num_close, m - 1)
        return np.sort(d, axis=1)[:, :k].mean(axis=1)

    def update_fitness(self, cost: CostEvaluator) -> None:
        """Biased fitness: cost rank plus diversity rank weighted by ``1 − num_elite / size``."""
        m = len(self.members)
        if m == 0:
            self.fitness = np.zeros(0)
            return
        if m == 1:
            self.fitness = np.zeros(1)
            return
        costs = np.array([cost.cost(ind) for ind in self.members])
        div = self._diversity()
        cost_rank = np.empty(m)
        cost_rank[np.argsort(costs, kind="stable")] = np.arange(m) / (m - 1)
        div_rank = np.empty(m)
        div_rank[np.argsort(-div, kind="stable")] = np.arange(m) / (m - 1)
        weight = max(0.0, 1.0 - self.params.num_elite / m)
        self.fitness = cost_rank + weight * div_rank

    def _select_survivors(self, cost: CostEvaluator) -> None:
        while len(self.members) > self.params.min_pop_size:
            self.update_fitness(cost)
            m = len(self.members)
            d = self.dist[:m, :m].copy()
            np.fill_diagonal(d, np.inf)
            clones = np.flatnonzero(d.min(axis=1) == 0.0)
            pool = clones if clones.size else np.arange(m)
            worst = int(pool[np.argmax(self.fitness[pool])])
            self._remove(worst)


class Population:
    """Feasible and infeasible sub-populations, binary-tournament parent selection.

    References
    ----------
    T. Vidal, T. G. Crainic, M. Gendreau, N. Lahrichi, W. Rei (2012). A hybrid genetic
    algorithm for multidepot and periodic vehicle routing problems. Operations Research 60(3).
    T. Vidal (2022). Hybrid genetic search for the CVRP: open-source implementation and
    SWAP* neighborhood. Computers & Operations Research 140.
    """

    def __init__(self, params: PopulationParams) -> None:
        self.params = params
        self.feasible = _SubPopulation(params)
        self.infeasible = _SubPopulation(params)

    def __len__(self) -> int:
        return len(self.feasible) + len(self.infeasible)

    def add(self, ind: Individual, cost: CostEvaluator) -> None:
        """Insert into the matching sub-population (survivor selection when it is full)."""
        (self.feasible if ind.feasible else self.infeasible).add(ind, cost)

    def update_costs(self, cost: CostEvaluator) -> None:
        """Recompute fitness after the penalties changed (infeasible costs depend on them)."""
        self.infeasible.update_fitness(cost)

    def select(self, rng: np.random.Generator) -> Individual:
        """Binary tournament on biased fitness over both sub-populations."""
        sizes = len(self.feasible), len(self.infeasible)
        total = sizes[0] + sizes[1]

        def pick() -> tuple[float, Individual]:
            i = int(rng.integers(total))
            sub = self.feasible if i < sizes[0] else self.infeasible
            j = i if i < sizes[0] else i - sizes[0]
            return float(sub.fitness[j]), sub.members[j]

        a, b = pick(), pick()
        return a[1] if a[0] <= b[0] else b[1]

    def average_cost(self, cost: CostEvaluator) -> tuple[float, float]:
        """Average penalised cost of the feasible and infeasible sub-populations (nan if empty)."""
        out = []
        for sub in (self.feasible, self.infeasible):
            out.append(float(np.mean([cost.cost(m) for m in sub.members])) if sub.members else math.nan)
        return out[0], out[1]

    def feasible_members(self) -> list[Individual]:
        """Feasible individuals, best first."""
        return sorted(self.feasible.members, key=lambda m: m.objective)
