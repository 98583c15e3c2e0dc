"""The contactless unloader: a conveyor that drops parcels at the customers.

The seed's conveyor holds three parcels of 200 mm, at most 8 kg in all, and drops one parcel
in under 20 s; those 20 s are the service time handed to the planner. Here the belt is
600 mm long (three full-size parcels); parcels up to 200 mm long queue on it front to back in
delivery order, so shorter parcels let more fit. The planner sees the belt as the robot's
capacity and each parcel's length as the customer's demand.

A drop moves the belt by the front parcel's length and waits for the hatch to cycle:
``duration = length / belt_speed + overhead + jitter`` with bounded jitter, and the worst case
must stay below the planner's service time — :class:`ConveyorParams` refuses settings that
break the promise.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from robot_stack.errors import UnloaderError

__all__ = ["SERVICE_TIME_S", "Conveyor", "ConveyorParams", "Parcel"]

#: Service time per customer handed to the planner (s): an upper bound on one drop.
SERVICE_TIME_S = 20.0


@dataclass(frozen=True)
class Parcel:
    """A parcel for one customer (the planner's label)."""

    customer: int
    length_mm: float = 200.0
    mass_kg: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.length_mm) and self.length_mm > 0):
            raise UnloaderError(f"parcel for customer {self.customer}: length {self.length_mm!r} mm must be positive")
        if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise UnloaderError(f"parcel for customer {self.customer}: mass {self.mass_kg!r} kg must be positive")


@dataclass(frozen=True)
class ConveyorParams:
    """Limits and timing of the conveyor (the seed paper's values, `docs/robot_stack.md`).

    Attributes
    ----------
    belt_length_mm
        Usable belt length: three 200 mm parcels.
    max_parcel_length_mm
        Longest parcel the hatch passes.
    max_load_kg
        Total mass the conveyor carries.
    belt_speed_mm_s
        Belt speed while dropping.
    overhead_s
        Hatch open / confirm / close time per drop.
    jitter_s
        Largest random extra time of a drop (uniform in ``[0, jitter_s]``).
    service_time_s
        The planner's service time; every drop must finish strictly within it.
    """

    belt_length_mm: float = 600.0
    max_parcel_length_mm: float = 200.0
    max_load_kg: float = 8.0
    belt_speed_mm_s: float = 25.0
    overhead_s: float = 8.0
    jitter_s: float = 2.0
    service_time_s: float = SERVICE_TIME_S

    def __post_init__(self) -> None:
        for name in ("belt_length_mm", "max_parcel_length_mm", "max_load_kg", "belt_speed_mm_s", "service_time_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise UnloaderError(f"ConveyorParams.{name}: must be a positive number, got {value!r}")
        for name in ("overhead_s", "jitter_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise UnloaderError(f"ConveyorParams.{name}: must be a non-negative number, got {value!r}")
        if self.worst_drop_s >= self.service_time_s:
            raise UnloaderError(
                f"ConveyorParams: the slowest drop takes {self.worst_drop_s:.1f} s, not under the planner's service "
                f"time {self.service_time_s:g} s; raise belt_speed_mm_s or lower overhead_s/jitter_s"
            )

    @property
    def worst_drop_s(self) -> float:
        """Duration of the slowest possible drop (a full-length parcel, full jitter)."""
        return self.max_parcel_length_mm / self.belt_speed_mm_s + self.overhead_s + self.jitter_s

    @property
    def slots(self) -> int:
        """How many full-size parcels fit on the belt."""
        return int(self.belt_length_mm // self.max_parcel_length_mm)


class Conveyor:
    """The conveyor's state: parcels queued front (next drop) to back."""

    def __init__(self, params: ConveyorParams | None = None) -> None:
        self.params = params or ConveyorParams()
        self._queue: list[Parcel] = []

    @property
    def parcels(self) -> tuple[Parcel, ...]:
        """Parcels on board, next drop first."""
        return tuple(self._queue)

    @property
    def used_length_mm(self) -> float:
        """Belt length taken."""
        return float(sum(p.length_mm for p in self._queue))

    @property
    def load_kg(self) -> float:
        """Mass on board."""
        return float(sum(p.mass_kg for p in self._queue))

    def load(self, parcels: Iterable[Parcel]) -> None:
        """Queue parcels behind those on board, in delivery order.

        Raises
        ------
        UnloaderError
            A parcel longer than the hatch allows, or the belt length or mass limit exceeded.
            Nothing is loaded when any check fails.
        """
        new = list(parcels)
        p = self.params
        for parcel in new:
            if parcel.length_mm > p.max_parcel_length_mm:
                raise UnloaderError(
                    f"parcel for customer {parcel.customer}: {parcel.length_mm:g} mm is longer than the "
                    f"{p.max_parcel_length_mm:g} mm the conveyor takes; ship it another way"
                )
        length = self.used_length_mm + sum(x.length_mm for x in new)
        if length > p.belt_length_mm + 1e-9:
            raise UnloaderError(
                f"conveyor overload: {len(self._queue) + len(new)} parcels need {length:g} mm of belt, only "
                f"{p.belt_length_mm:g} mm ({p.slots} parcels of {p.max_parcel_length_mm:g} mm) fit; split the route"
            )
        mass = self.load_kg + sum(x.mass_kg for x in new)
        if mass > p.max_load_kg + 1e-9:
            raise UnloaderError(
                f"conveyor overload: {mass:g} kg on board, the conveyor carries at most {p.max_load_kg:g} kg; "
                "split the route"
            )
        self._queue.extend(new)

    def drop(self, customer: int, rng: np.random.Generator) -> float:
        """Drop the front parcel for ``customer``; returns the drop's duration (s).

        Raises
        ------
        UnloaderError
            When the conveyor is empty or the front parcel belongs to another customer.
        """
        if not self._queue:
            raise UnloaderError(f"customer {customer}: the conveyor is empty; load the parcels before the trip")
        front = self._queue[0]
        if front.customer != customer:
            raise UnloaderError(
                f"customer {customer}: the parcel at the front of the conveyor is for customer {front.customer}; "
                "load the parcels in delivery order"
            )
        self._queue.pop(0)
        p = self.params
        return float(front.length_mm / p.belt_speed_mm_s + p.overhead_s + rng.uniform(0.0, p.jitter_s))
