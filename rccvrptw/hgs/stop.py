"""Stopping criteria: small callables ``criterion(best_cost) -> bool``, combinable with ``|``.

Any :class:`rccvrptw.methods.StoppingCriterion` (the protocol ``solve(stop=...)`` takes) can
be combined with these.
"""

from __future__ import annotations

import math
import time

from rccvrptw.errors import InputError
from rccvrptw.methods import StoppingCriterion

__all__ = ["MaxIterations", "MaxRuntime", "MultipleCriteria", "NoImprovement", "StoppingCriterion"]


class MaxRuntime:
    """Stop once ``max_runtime`` seconds have passed since the criterion was created."""

    def __init__(self, max_runtime: float) -> None:
        if not (max_runtime > 0 and math.isfinite(max_runtime)):
            raise InputError(f"time_limit: must be a positive number of seconds, got {max_runtime!r}")
        self.max_runtime = float(max_runtime)
        self._start = time.perf_counter()

    @classmethod
    def until(cls, deadline: float) -> MaxRuntime:
        """Stop at ``deadline`` (a ``time.perf_counter()`` value; already passed: stop at once)."""
        criterion = cls.__new__(cls)
        criterion._start = time.perf_counter()
        criterion.max_runtime = max(0.0, deadline - criterion._start)
        return criterion

    @property
    def elapsed(self) -> float:
        """Seconds since creation."""
        return time.perf_counter() - self._start

    def __call__(self, best_cost: float) -> bool:
        return time.perf_counter() - self._start >= self.max_runtime

    def __or__(self, other: StoppingCriterion) -> MultipleCriteria:
        return MultipleCriteria([self, other])


class MaxIterations:
    """Stop after ``max_iterations`` iterations (calls)."""

    def __init__(self, max_iterations: int) -> None:
        if isinstance(max_iterations, bool) or int(max_iterations) != max_iterations or max_iterations < 0:
            raise InputError(f"max_iterations: must be a non-negative integer, got {max_iterations!r}")
        self.max_iterations = int(max_iterations)
        self._count = 0

    def __call__(self, best_cost: float) -> bool:
        self._count += 1
        return self._count > self.max_iterations

    def __or__(self, other: StoppingCriterion) -> MultipleCriteria:
        return MultipleCriteria([self, other])


class NoImprovement:
    """Stop after ``max_iterations`` consecutive iterations without a better best cost."""

    def __init__(self, max_iterations: int) -> None:
        if isinstance(max_iterations, bool) or int(max_iterations) != max_iterations or max_iterations < 1:
            raise InputError(f"max_no_improvement: must be a positive integer, got {max_iterations!r}")
        self.max_iterations = int(max_iterations)
        self._best = math.inf
        self._since = 0

    def __call__(self, best_cost: float) -> bool:
        if best_cost < self._best:
            self._best = best_cost
            self._since = 0
        else:
            self._since += 1
        return self._since >= self.max_iterations

    def __or__(self, other: StoppingCriterion) -> MultipleCriteria:
        return MultipleCriteria([self, other])


class MultipleCriteria:
    """Stop as soon as any of the criteria says so (every criterion is called each time)."""

    def __init__(self, criteria: list[StoppingCriterion]) -> None:
        if not criteria:
            raise InputError("MultipleCriteria: give at least one stopping criterion")
        self.criteria = list(criteria)

    def __call__(self, best_cost: float) -> bool:
        return any([c(best_cost) for c in self.criteria])

    def __or__(self, other: StoppingCriterion) -> MultipleCriteria:
        return MultipleCriteria([*self.criteria, other])
