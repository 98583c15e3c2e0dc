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
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

from rccvrptw.errors import InputError

__all__ = ["TERMS", "Objective"]

#: The terms of the objective, in the order they are reported.
TERMS = ("latency", "idle", "distance", "duration")


@dataclass(frozen=True)
class Objective:
    """Non-negative weights of the terms (at least one positive), and whether departures may be delayed.

    ``Objective()`` is the seed paper's: latency alone, every route leaving at time 0. The
    latency weight defaults to 1 here, so ``Objective(idle=0.5)`` adds idle time to latency;
    :meth:`parse` gives 0 to every term it is not told about.
    """

    latency: float = 1.0
    idle: float = 0.0
    distance: float = 0.0
    duration: float = 0.0
    delayed_departure: bool = False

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

    @classmethod
    def parse(cls, text: str, *, delayed_departure: bool = False) -> Objective:
        """``"latency=1,idle=0.5"`` (any subset of :data:`TERMS`; those not named weigh 0)."""
        weights: dict[str, float] = {}
        for item in text.split(","):
            name, sep, value = item.strip().partition("=")
            name = name.strip()
            if not sep or not name:
                raise InputError(f"objective {text!r}: expected term=weight items such as 'latency=1,idle=0.5'")
            if name not in TERMS:
                raise InputError(f"objective {text!r}: unknown term {name!r}; known: {', '.join(TERMS)}")
            if name in weights:
                raise InputError(f"objective {text!r}: term {name!r} given twice")
            try:
                weights[name] = float(value)
            except ValueError:
                raise InputError(f"objective {text!r}: weight of {name!r} is not a number: {value.strip()!r}") from None
        return cls(**{name: weights.get(name, 0.0) for name in TERMS}, delayed_departure=delayed_departure)

    @property
    def is_latency(self) -> bool:
        """Whether this is the default objective (latency alone, weight 1, departures at 0)."""
        return self == Objective()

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
        return text + (", delayed departure" if self.delayed_departure else "")

    def to_dict(self) -> dict[str, float | bool]:
        """A JSON-ready dictionary of every field."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
