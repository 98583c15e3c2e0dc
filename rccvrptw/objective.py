"""The objective: a weighted sum of terms every plan is scored on.

Four terms, all computed by the evaluator for every plan whatever the weights
(``docs/problem.md`` defines them):

``latency``
    Σ over customers of ``priority[i]`` × the promised (worst-case) service start; with unit
    priorities, the seed paper's objective (the default, alone).
``idle``
    Σ over customers of the robot's waiting before the window opens, on the nominal schedule
    (the one the robot experiences; the worst case is a promise, not a plan of motion).
``distance``
    Σ of nominal travel times driven, including the return when ``return_to_depot``.
``duration``
    Σ over routes of the nominal end (the return when ``return_to_depot``, else the last
    service start plus its service time) minus the departure.

``delayed_departure`` lets every route leave the depot later than time 0 when that lowers
its weighted cost (idle time traded against latency); the best departure of a fixed sequence
is computed exactly. It is off by default, so that the default problem is the seed paper's.

``limits`` bound terms from above (``{"idle": 120}``: the plan's total idle time at most 120):
constraints, not costs, as the ε-constraint method of :mod:`rccvrptw.pareto` needs. A plan over
a limit is infeasible, and the evaluator says by how much.
"""

from __future__ import annotations

import math
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from rccvrptw.errors import InputError

__all__ = ["LIMIT_RTOL", "TERMS", "Objective", "parse_terms"]

#: The terms of the objective, in the order they are reported.
TERMS = ("latency", "idle", "distance", "duration")

#: Relative tolerance of a term limit: a plan meets ``limit`` when its term is at most
#: ``limit + LIMIT_RTOL · max(1, |limit|)`` (LP and MIP solvers meet rows to about 1e-9).
LIMIT_RTOL = 1e-7


@dataclass(frozen=True)
class Objective:
    """Non-negative weights of the terms (at least one positive), and whether departures may be delayed.

    ``Objective()`` is the seed paper's: latency alone, every route leaving at time 0. The
    latency weight defaults to 1 here, so ``Objective(idle=0.5)`` adds idle time to latency;
    :meth:`parse` gives 0 to every term it is not told about. ``limits`` maps terms to upper
    bounds on the plan's total (``Objective(limits={"idle": 120})``); limits cannot be combined
    with delayed departures (the best departure of each route would then depend on the others).
    """

    latency: float = 1.0
    idle: float = 0.0
    distance: float = 0.0
    duration: float = 0.0
    delayed_departure: bool = False
    limits: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in TERMS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"objective: weight of {name!r} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise InputError(f"objective: weight of {name!r} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not any(getattr(self, name) > 0 for name in TERMS):
            raise InputError("objective: at least one term needs a positive weight")
        if not isinstance(self.delayed_departure, bool):
            raise InputError(f"objective: delayed_departure must be True or False, got {self.delayed_departure!r}")
        object.__setattr__(self, "limits", types.MappingProxyType(_checked_limits(self.limits)))
        if self.limits and self.delayed_departure:
            raise InputError("objective: term limits cannot be combined with delayed departures")

    def __hash__(self) -> int:
        return hash((*self.weights.values(), self.delayed_departure, *self.limits.items()))

    def __reduce__(self) -> tuple[type[Objective], tuple[Any, ...]]:
        # the read-only view of the limits does not pickle; a plain dict does (worker processes)
        return (Objective, (*self.weights.values(), self.delayed_departure, dict(self.limits)))

    @classmethod
    def parse(cls, text: str, *, delayed_departure: bool = False, limits: str | None = None) -> Objective:
        """``"latency=1,idle=0.5"`` (any subset of :data:`TERMS`; those not named weigh 0).

        ``limits`` is written the same way: ``"idle=120"`` bounds the plan's idle time by 120.
        """
        weights = parse_terms(text, "objective")
        bounds = {} if limits is None else parse_terms(limits, "limits")
        return cls(
            **{name: weights.get(name, 0.0) for name in TERMS}, delayed_departure=delayed_departure, limits=bounds
        )

    @property
    def is_latency(self) -> bool:
        """Whether this is the default objective (latency alone, weight 1, departures at 0)."""
        return self == Objective()

    def limit(self, name: str) -> float:
        """The upper bound on term ``name`` (``inf`` when it has none)."""
        return float(self.limits.get(name, math.inf))

    def within_limits(self, terms: Mapping[str, float]) -> list[str]:
        """What of ``terms`` breaks a limit, one sentence each (empty when every limit is met)."""
        return [
            f"{name} {terms[name]:g} exceeds its limit {bound:g}"
            for name, bound in self.limits.items()
            if terms[name] > bound + LIMIT_RTOL * max(1.0, abs(bound))
        ]

    def limits_note(self) -> str:
        """``" and the limits idle <= 120"`` for messages about infeasibility (empty without limits)."""
        if not self.limits:
            return ""
        return " and the limits " + ", ".join(f"{name} <= {bound:g}" for name, bound in self.limits.items())

    def limited(self, **limits: float) -> Objective:
        """This objective with ``limits`` set (replacing any limit of the same terms)."""
        return Objective(**{**self.to_dict(), "limits": {**self.limits, **limits}})

    @property
    def weights(self) -> dict[str, float]:
        """Weight per term, in :data:`TERMS` order."""
        return {name: getattr(self, name) for name in TERMS}

    def combine(self, terms: Mapping[str, float]) -> float:
        """The weighted sum of ``terms`` (terms of weight 0 are skipped, so an ``inf`` there is harmless)."""
        return float(sum(w * terms[name] for name, w in self.weights.items() if w > 0))

    def describe(self) -> str:
        """``latency=1,idle=0.5`` (positive weights only), plus ``, delayed departure``."""
        text = ",".join(f"{name}={w:g}" for name, w in self.weights.items() if w > 0)
        text += "".join(f", {name} <= {bound:g}" for name, bound in self.limits.items())
        return text + (", delayed departure" if self.delayed_departure else "")

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary of every field (``limits`` only when there are some)."""
        out: dict[str, Any] = {**self.weights, "delayed_departure": self.delayed_departure}
        if self.limits:
            out["limits"] = dict(self.limits)
        return out


def parse_terms(text: str, what: str = "objective") -> dict[str, float]:
    """``"latency=1,idle=0.5"`` as ``{"latency": 1.0, "idle": 0.5}`` (known terms, each once, numbers)."""
    values: dict[str, float] = {}
    for item in text.split(","):
        name, sep, value = item.strip().partition("=")
        name = name.strip()
        if not sep or not name:
            example = "'idle=120'" if what == "limits" else "'latency=1,idle=0.5'"
            raise InputError(f"{what} {text!r}: expected term=value items such as {example}")
        if name not in TERMS:
            raise InputError(f"{what} {text!r}: unknown term {name!r}; known: {', '.join(TERMS)}")
        if name in values:
            raise InputError(f"{what} {text!r}: term {name!r} given twice")
        try:
            values[name] = float(value)
        except ValueError:
            raise InputError(f"{what} {text!r}: value of {name!r} is not a number: {value.strip()!r}") from None
    return values


def _checked_limits(limits: object) -> dict[str, float]:
    """``limits`` as a dict in :data:`TERMS` order, each a known term with a finite bound >= 0."""
    if not isinstance(limits, Mapping):
        raise InputError(f"objective: limits must map terms to upper bounds, got {limits!r}")
    for name, bound in limits.items():
        if name not in TERMS:
            raise InputError(f"objective: limit on unknown term {name!r}; known: {', '.join(TERMS)}")
        if isinstance(bound, bool) or not isinstance(bound, int | float) or not math.isfinite(bound) or bound < 0:
            raise InputError(f"objective: limit of {name!r} must be a finite number >= 0, got {bound!r}")
    return {name: float(limits[name]) for name in TERMS if name in limits}
