"""Penalty weights of the relaxed search: the cost evaluator and the manager that adapts it.

Infeasible plans are searched too, at a penalised cost ``objective + time_warp · warp +
capacity · excess`` (Vidal et al. 2013), the objective being the instance's weighted terms.
The :class:`PenaltyManager` owns the two weights: it hands out a :class:`CostEvaluator` and
moves the weights towards a target share of feasible local-search outputs (as PyVRP's
``PenaltyManager``).
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from rccvrptw.hgs.params import PenaltyParams

if TYPE_CHECKING:
    from rccvrptw.hgs.instance import SearchInstance
    from rccvrptw.hgs.population import Individual

__all__ = ["MAX_PENALTY", "MIN_PENALTY", "CostEvaluator", "PenaltyManager"]

#: Bounds of the adapted penalty weights.
MIN_PENALTY = 0.1
MAX_PENALTY = 1e9

#: Largest derived starting weight of the capacity excess.
_MAX_INITIAL_CAPACITY = 1e6

#: Feasibility of the last this many local-search outputs decides the next update.
_WINDOW = 100

#: The share may deviate this much from the target before a weight moves.
_DEAD_BAND = 0.05


class CostEvaluator(NamedTuple):
    """Weights per unit of time warp and of capacity excess.

    A ``NamedTuple`` of two floats, passed as it is to the compiled kernels.
    """

    time_warp: float
    capacity: float

    def penalised_cost(self, objective: float, warp: float, excess: float) -> float:
        """``objective + time_warp · warp + capacity · excess``."""
        return objective + self.time_warp * warp + self.capacity * excess

    def cost(self, individual: Individual) -> float:
        """Penalised cost of ``individual`` (its objective when feasible)."""
        return self.penalised_cost(individual.objective, individual.warp, individual.excess)

    def boosted(self, factor: float) -> CostEvaluator:
        """Both weights multiplied by ``factor`` (the repair of an infeasible offspring)."""
        return CostEvaluator(self.time_warp * factor, self.capacity * factor)


def initial_penalties(inst: SearchInstance, params: PenaltyParams) -> CostEvaluator:
    """Starting weights: given ones, else derived from the instance.

    One unit of time warp can save up to one unit of time per later customer, each weighed by
    at most the largest per-unit time weight of the objective (a customer's latency weight,
    idle; 1 for the seed's), so its weight starts at ``n`` times that (at least 1); a unit of
    excess is priced like a route's worth of travel per unit of the largest demand. When the
    objective weighs idle time, distance or duration, a little warp or excess may save a whole
    route's worth of them (two routes merged into one), so both weights are at least that
    worth: travel times the distance weight, plus a route's time span (the latest ready time
    plus its travel and service) times the idle and duration weights.
    """
    n, k = inst.num_customers, inst.num_slots
    tab = inst.tab
    scale = float(tab.deviated.max()) if tab.deviated.size else 1.0
    per_route = max(1.0, n / k)
    travel = per_route * max(scale, 1.0)
    terms = inst.terms
    span = float(tab.ready[1:].max()) + travel + per_route * float(tab.service[1:].max()) if n else 0.0
    route_worth = terms.distance * travel + (terms.idle + terms.duration) * span
    per_unit = max(float(terms.latency.max()), terms.idle)
    auto_warp = max(1.0, n * per_unit, route_worth)
    time_warp = params.initial_time_warp if params.initial_time_warp is not None else auto_warp
    largest_demand = float(tab.demand[1:].max())
    auto = max(travel, route_worth) / largest_demand if largest_demand > 0 else _MAX_INITIAL_CAPACITY
    auto = max(MIN_PENALTY, min(_MAX_INITIAL_CAPACITY, auto))
    capacity = params.initial_capacity if params.initial_capacity is not None else auto
    return CostEvaluator(float(time_warp), float(capacity))


class PenaltyManager:
    """Adapts the penalty weights towards ``target_feasible`` feasible local-search outputs.

    Every ``update_frequency`` registrations, each weight is multiplied by
    ``penalty_increase`` when the feasible share of its constraint (over the last 100
    outputs) is below the target by more than 5 points, by ``penalty_decrease`` when above.
    """

    def __init__(self, params: PenaltyParams, initial: CostEvaluator) -> None:
        self.params = params
        self._weights = CostEvaluator(float(initial.time_warp), float(initial.capacity))
        self._time_ok: deque[bool] = deque(maxlen=_WINDOW)
        self._capacity_ok: deque[bool] = deque(maxlen=_WINDOW)
        self._registered = 0

    @classmethod
    def for_instance(cls, inst: SearchInstance, params: PenaltyParams) -> PenaltyManager:
        """A manager starting from ``initial_penalties``."""
        return cls(params, initial_penalties(inst, params))

    def cost_evaluator(self) -> CostEvaluator:
        """The current weights."""
        return self._weights

    def booster_cost_evaluator(self) -> CostEvaluator:
        """The current weights times ``repair_booster``."""
        return self._weights.boosted(self.params.repair_booster)

    @property
    def feasible_share(self) -> float:
        """Share of the recent local-search outputs that were feasible (nan before any)."""
        if not self._time_ok:
            return float("nan")
        return float(np.mean([a and b for a, b in zip(self._time_ok, self._capacity_ok)]))

    def register(self, individual: Individual) -> bool:
        """Record one local-search output; True when the weights were just updated."""
        self._time_ok.append(individual.time_feasible)
        self._capacity_ok.append(individual.capacity_feasible)
        self._registered += 1
        if self._registered % self.params.update_frequency:
            return False
        self._weights = CostEvaluator(
            self._adapted(self._weights.time_warp, self._time_ok),
            self._adapted(self._weights.capacity, self._capacity_ok),
        )
        return True

    def _adapted(self, weight: float, recent: deque[bool]) -> float:
        share = float(np.mean(recent))
        target = self.params.target_feasible
        if share < target - _DEAD_BAND:
            return min(MAX_PENALTY, weight * self.params.penalty_increase)
        if share > target + _DEAD_BAND:
            return max(MIN_PENALTY, weight * self.params.penalty_decrease)
        return weight
