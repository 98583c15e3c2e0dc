"""The search seam of the genetic algorithm and the operators that make individuals.

A *search method* improves one individual under given penalty weights
(``search(individual, cost_evaluator) -> individual``, :class:`SearchMethod`); the default is
:class:`LocalSearch`, the compiled granular local search. :class:`Split` cuts a giant tour
into routes, :func:`constructed` builds a seed by the nearest-feasible construction.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from rccvrptw.hgs import kernels
from rccvrptw.hgs.construction import nearest_feasible_routes
from rccvrptw.hgs.instance import SearchInstance, route_state, workspace
from rccvrptw.hgs.penalty import CostEvaluator
from rccvrptw.hgs.population import Individual

__all__ = ["LocalSearch", "SearchMethod", "Split", "constructed", "individual"]

IntArray = NDArray[np.int64]


class SearchMethod(Protocol):
    """Improves an individual under the given penalty weights; returns a new individual."""

    def __call__(self, individual: Individual, cost_evaluator: CostEvaluator) -> Individual: ...


def individual(inst: SearchInstance, tour: IntArray, rlen: IntArray, cost_evaluator: CostEvaluator) -> Individual:
    """The individual of ``tour`` cut into routes of lengths ``rlen`` (scheduled from scratch)."""
    obj, warp, exc, _ = kernels.plan_totals(inst, tour, rlen, cost_evaluator)
    return Individual(tour, rlen, float(obj), float(warp), float(exc))


class LocalSearch:
    """The compiled granular local search (``kernels.local_search``) as a :class:`SearchMethod`.

    Customers are visited in a random order drawn from ``rng``. SWAP* (``swap_star``) pairs
    each route with the ``partners`` routes holding the most granular neighbours of its
    customers. Counts its calls, the move evaluations and the time spent.

    With a finite ``deadline`` (a ``time.perf_counter()`` value) a search is cut short when
    it would run past it: it gets a budget of move evaluations, the time left times the rate
    measured on this instance so far (``FIRST_RATE`` before any), so that one search of a
    large instance cannot overrun a time limit.
    """

    def __init__(
        self,
        inst: SearchInstance,
        rng: np.random.Generator,
        swap_star: bool = True,
        *,
        partners: int = 8,
        deadline: float = math.inf,
    ) -> None:
        self.inst = inst
        self.rng = rng
        self.swap_star = bool(swap_star)
        self.partners = int(partners) if swap_star else 0
        self.deadline = float(deadline)
        self._state = route_state(inst)
        self._work = workspace(inst)
        self.calls = 0
        self.move_evaluations = 0
        self.time_s = 0.0

    def __call__(self, individual: Individual, cost_evaluator: CostEvaluator) -> Individual:
        tour = individual.tour.copy()
        rlen = individual.rlen.copy()
        order = self.rng.permutation(np.arange(1, self.inst.num_customers + 1, dtype=np.int64))
        t0 = time.perf_counter()
        obj, warp, exc, _ = kernels.local_search(
            self.inst, self._state, self._work, tour, rlen, order, cost_evaluator, self.partners, self._budget(t0)
        )
        self.time_s += time.perf_counter() - t0
        self.move_evaluations += int(self._work.counters[1])
        self.calls += 1
        return Individual(tour, rlen, float(obj), float(warp), float(exc))

    def _budget(self, now: float) -> int:
        """Move evaluations that fit before the deadline (-1: no limit)."""
        if not math.isfinite(self.deadline):
            return -1
        rate = self.move_evaluations / self.time_s if self.time_s >= _RATE_AFTER_S else FIRST_RATE
        return max(0, int((self.deadline - now) * rate))


#: Move evaluations per second assumed before a search has measured its own (about half the
#: rate measured on a 2-core machine at 100 and 1000 customers, so a first search stops early
#: rather than late).
FIRST_RATE = 1.0e6

#: Seconds of local search after which the measured rate replaces ``FIRST_RATE``.
_RATE_AFTER_S = 0.05


class Split:
    """Optimal cut of a giant tour into at most ``K`` routes for the penalised cost.

    Routes are tried while their load is at most ``load_factor`` times the largest capacity;
    when that leaves no way to cut the tour, the limit is lifted. With tours
    (``inst.tours``) every slot gets a tour of trips (``split_tours`` of ``rccvrptw.hgs.kernels``).
    """

    def __init__(self, inst: SearchInstance, load_factor: float) -> None:
        self.inst = inst
        self.load_factor = float(load_factor)

    def __call__(self, tour: IntArray, cost_evaluator: CostEvaluator) -> Individual:
        inst = self.inst
        rlen = np.zeros(inst.num_slots, dtype=np.int64)
        if inst.tours is not None:
            routes = np.zeros(inst.num_customers + inst.num_slots * inst.markers, dtype=np.int64)
            if not math.isfinite(kernels.split_tours(inst, tour, cost_evaluator, self.load_factor, routes, rlen)):
                kernels.split_tours(inst, tour, cost_evaluator, math.inf, routes, rlen)
            return individual(inst, routes, rlen, cost_evaluator)
        cost = kernels.split(inst, tour, cost_evaluator, self.load_factor, rlen)
        if not math.isfinite(cost):
            kernels.split(inst, tour, cost_evaluator, math.inf, rlen)
        return individual(inst, tour, rlen, cost_evaluator)


#: Urgency of the construction's seeds in turn: the ``k``-th takes ``SEED_URGENCY[k % 4]``.
SEED_URGENCY = (0.1, 0.3, 0.2, 0.5)
#: Share of the vehicles left out of the route building by every second round of seeds.
SEED_FLEET_CUT = 0.1


class SeedSettings(NamedTuple):
    """Settings of one seed of the construction (arguments of ``nearest_feasible_routes``)."""

    noise: NDArray[np.float64]
    urgency: float
    vehicles: int


def seed_settings(inst: SearchInstance, k: int, rng: np.random.Generator) -> SeedSettings:
    """The ``k``-th seed's settings (k = 0, 1, ...).

    Seeds differ by urgency (``SEED_URGENCY`` in turn), by fleet (every second round of four
    builds routes on all but ``SEED_FLEET_CUT`` of the vehicles, the others then taking the
    left-over customers) and, after the first round, by random tie-breaking of up to a tenth
    of the mean travel time (drawn from ``rng``).
    """
    n, slots = inst.num_customers, inst.num_slots
    rounds, turn = divmod(k, len(SEED_URGENCY))
    vehicles = max(1, slots - (math.ceil(SEED_FLEET_CUT * slots) if rounds % 2 else 0))
    scale = 0.1 * float(np.mean(inst.tab.base)) if rounds and n > 0 else 0.0
    noise = rng.uniform(0.0, scale, size=n + 1) if scale > 0 else np.zeros(n + 1)
    return SeedSettings(noise, SEED_URGENCY[turn], vehicles)


def constructed(inst: SearchInstance, k: int, rng: np.random.Generator, cost_evaluator: CostEvaluator) -> Individual:
    """The ``k``-th seed of the nearest-feasible construction (settings by :func:`seed_settings`).

    Single-wave data only (``inst.tours is None``): the construction knows no trips or starts.
    """
    seed = seed_settings(inst, k, rng)
    tour = np.zeros(inst.num_customers, dtype=np.int64)
    rlen = np.zeros(inst.num_slots, dtype=np.int64)
    nearest_feasible_routes(inst, seed.noise, seed.urgency, seed.vehicles, tour, rlen)
    return individual(inst, tour, rlen, cost_evaluator)
