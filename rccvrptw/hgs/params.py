"""Parameters of the hybrid genetic search: one frozen, validated dataclass per component.

:class:`HgsParams` is what ``solve(data, method="hgs", ...)`` takes: the stopping options,
the seed, and every component's fields by their own names.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rccvrptw.errors import InputError
from rccvrptw.hgs.statistics import IterationRecord

__all__ = [
    "CROSSOVERS",
    "HgsParams",
    "NeighbourhoodParams",
    "PenaltyParams",
    "PopulationParams",
    "SearchParams",
    "SolveParams",
    "check_crossover",
]

_SECTIONS = ("population", "penalty", "neighbourhood", "search")

#: Names of the ``crossover`` option (the operators are in :mod:`rccvrptw.hgs.crossover`).
CROSSOVERS = ("auto", "ox", "srex")


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise InputError(message)


def check_crossover(name: str) -> None:
    """Raise :class:`~rccvrptw.errors.InputError` unless ``name`` is one of :data:`CROSSOVERS`."""
    _check(name in CROSSOVERS, f"crossover: must be one of {', '.join(map(repr, CROSSOVERS))}, got {name!r}")


@dataclass(frozen=True)
class PopulationParams:
    """Population management (Vidal 2022, §3): sizes, elite count, diversity neighbours.

    Parameters
    ----------
    min_pop_size
        ``μ``: individuals kept per sub-population after survivor selection.
    generation_size
        ``λ``: offspring added before a survivor selection.
    num_elite
        Individuals protected by the biased fitness.
    num_close
        Closest individuals averaged in the broken-pairs diversity contribution.
    initial_size_factor
        Random individuals generated first, as a multiple of ``min_pop_size``.
    initial_time_share
        Under a time limit, the initial population stops growing once it has taken this
        share of the time (after the constructed seeds and two individuals at least).
    """

    min_pop_size: int = 25
    generation_size: int = 40
    num_elite: int = 4
    num_close: int = 5
    initial_size_factor: int = 4
    initial_time_share: float = 0.05

    def __post_init__(self) -> None:
        _check(self.min_pop_size >= 1, f"min_pop_size: must be at least 1, got {self.min_pop_size}")
        _check(self.generation_size >= 1, f"generation_size: must be at least 1, got {self.generation_size}")
        _check(self.num_elite >= 0, f"num_elite: must be non-negative, got {self.num_elite}")
        _check(self.num_close >= 1, f"num_close: must be at least 1, got {self.num_close}")
        _check(
            self.initial_size_factor >= 1, f"initial_size_factor: must be at least 1, got {self.initial_size_factor}"
        )
        _check(
            0 < self.initial_time_share <= 1,
            f"initial_time_share: must be in (0, 1], got {self.initial_time_share}",
        )


@dataclass(frozen=True)
class PenaltyParams:
    """Penalties for capacity excess and time warp, adapted towards a feasible share.

    Parameters
    ----------
    target_feasible
        Wanted share of feasible local-search outputs.
    penalty_increase, penalty_decrease
        Factors applied when the share is below / above the target (±5 %).
    update_frequency
        Local searches between penalty updates (the share is taken over the last 100).
    repair_probability
        Chance that an infeasible offspring is repaired (local search with boosted penalties).
    repair_booster
        Penalty multiplier of the repair.
    initial_time_warp, initial_capacity
        Starting penalties per unit of time warp / capacity excess; ``None`` (default) derives
        them from the instance (time warp: the largest route length ``n`` times the largest
        per-unit time weight of the objective, since one unit of warp can save up to one unit
        of time per later customer).
    """

    target_feasible: float = 0.2
    penalty_increase: float = 1.2
    penalty_decrease: float = 0.85
    update_frequency: int = 25
    repair_probability: float = 0.5
    repair_booster: float = 10.0
    initial_time_warp: float | None = None
    initial_capacity: float | None = None

    def __post_init__(self) -> None:
        for name in ("initial_time_warp", "initial_capacity"):
            value = getattr(self, name)
            _check(
                value is None or (value > 0 and math.isfinite(value)),
                f"{name}: must be a positive number or None, got {value!r}",
            )
        _check(0 <= self.target_feasible <= 1, f"target_feasible: must be in [0, 1], got {self.target_feasible}")
        _check(self.penalty_increase > 1, f"penalty_increase: must exceed 1, got {self.penalty_increase}")
        _check(0 < self.penalty_decrease < 1, f"penalty_decrease: must be in (0, 1), got {self.penalty_decrease}")
        _check(self.update_frequency >= 1, f"update_frequency: must be at least 1, got {self.update_frequency}")
        _check(
            0 <= self.repair_probability <= 1,
            f"repair_probability: must be in [0, 1], got {self.repair_probability}",
        )
        _check(self.repair_booster >= 1, f"repair_booster: must be at least 1, got {self.repair_booster}")


@dataclass(frozen=True)
class NeighbourhoodParams:
    """Granular neighbourhood: each customer's closest customers by a time-window-aware proximity.

    Proximity of ``j`` to ``i`` (Vidal et al. 2013): ``d_ij + weight_wait_time · max(r_j − srv_i
    − d_ij − u_i, 0) + weight_time_warp · max(r_i + srv_i + d_ij − u_j, 0)`` on ``d̄ + ε``.
    """

    num_neighbours: int = 20
    weight_wait_time: float = 0.2
    weight_time_warp: float = 1.0
    swap_star: bool = True
    swap_star_routes: int = 8

    def __post_init__(self) -> None:
        _check(self.num_neighbours >= 1, f"num_neighbours: must be at least 1, got {self.num_neighbours}")
        _check(self.weight_wait_time >= 0, f"weight_wait_time: must be non-negative, got {self.weight_wait_time}")
        _check(self.weight_time_warp >= 0, f"weight_time_warp: must be non-negative, got {self.weight_time_warp}")
        _check(
            _is_integer(self.swap_star_routes) and self.swap_star_routes >= 1,
            f"swap_star_routes: must be a positive integer, got {self.swap_star_routes!r}",
        )


@dataclass(frozen=True)
class SearchParams:
    """Split and crossover settings.

    Parameters
    ----------
    split_load_factor
        Split tries routes whose load is at most this multiple of the largest capacity.
    constructed
        Individuals of the initial population built by the sequential nearest-feasible
        construction instead of a random giant tour (seeds differing by urgency, fleet and
        random tie-breaking: ``rccvrptw.hgs.search.constructed``).
    crossover
        ``"ox"`` (order crossover of the giant tours, then split), ``"srex"`` (selective route
        exchange: whole routes of one parent into the other) or ``"auto"`` (SREX from
        ``SREX_FROM`` = 200 customers on, order crossover below and with tours), see
        :mod:`rccvrptw.hgs.crossover`.
    """

    split_load_factor: float = 1.5
    constructed: int = 8
    crossover: str = "auto"

    def __post_init__(self) -> None:
        _check(
            self.split_load_factor >= 1 and math.isfinite(self.split_load_factor),
            f"split_load_factor: must be a finite number >= 1, got {self.split_load_factor}",
        )
        _check(self.constructed >= 0, f"constructed: must be non-negative, got {self.constructed}")
        check_crossover(self.crossover)


@dataclass(frozen=True)
class SolveParams:
    """All HGS parameters; :meth:`from_kwargs` maps flat keyword names to components."""

    population: PopulationParams = field(default_factory=PopulationParams)
    penalty: PenaltyParams = field(default_factory=PenaltyParams)
    neighbourhood: NeighbourhoodParams = field(default_factory=NeighbourhoodParams)
    search: SearchParams = field(default_factory=SearchParams)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> SolveParams:
        """Build from flat names (``min_pop_size=10, num_neighbours=30...``); unknown names are errors."""
        parts: dict[str, dict[str, Any]] = {}
        for name, typ in _COMPONENTS.items():
            names = {f.name for f in dataclasses.fields(typ)}
            parts[name] = {k: kwargs.pop(k) for k in list(kwargs) if k in names}
        if kwargs:
            raise InputError(f"method 'hgs': unknown option(s) {sorted(kwargs)}")
        return cls(**{name: typ(**parts[name]) for name, typ in _COMPONENTS.items()})

    @classmethod
    def from_toml(cls, path: str | Path) -> SolveParams:
        """Read ``[population]``, ``[penalty]``, ``[neighbourhood]``, ``[search]`` tables from a TOML file."""
        return cls.from_kwargs(**_read_toml(path))

    def flat(self) -> dict[str, Any]:
        """Every component field by its own name (the inverse of :meth:`from_kwargs`)."""
        return {k: v for name in _COMPONENTS for k, v in dataclasses.asdict(getattr(self, name)).items()}


_COMPONENTS: dict[str, type] = {
    "population": PopulationParams,
    "penalty": PenaltyParams,
    "neighbourhood": NeighbourhoodParams,
    "search": SearchParams,
}


def _read_toml(path: str | Path) -> dict[str, Any]:
    """The component tables of a TOML file, flattened to field names."""
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    flat: dict[str, Any] = {}
    for section, values in doc.items():
        if section not in _SECTIONS or not isinstance(values, dict):
            raise InputError(f"{path}: unknown section [{section}]; use {', '.join(_SECTIONS)}")
        flat.update(values)
    return flat


def _is_integer(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, numbers.Integral)


def _check_count(name: str, value: int | None, least: int) -> None:
    ok = value is None or (_is_integer(value) and value >= least)
    what = "a non-negative" if least == 0 else "a positive"
    _check(ok, f"{name}: must be {what} integer or None, got {value!r}")


@dataclass(frozen=True)
class HgsParams:
    """Options of ``solve(data, method="hgs")``; every component field is accepted by its name.

    The fields from ``min_pop_size`` to ``crossover`` are those of :class:`PopulationParams`,
    :class:`PenaltyParams`, :class:`NeighbourhoodParams` and :class:`SearchParams`.

    Parameters
    ----------
    seed
        Seed of the search's ``numpy.random.Generator``; same seed and iteration-based
        stopping ⇒ same result.
    max_iterations
        Offspring generated after the initial population (``None``: no limit).
    max_no_improvement
        Consecutive iterations without a better feasible plan (``None``: no limit). With
        neither, no time limit and no ``stop``, the search stops after
        ``DEFAULT_NO_IMPROVEMENT`` iterations without improvement.
    callback
        Called with every iteration's :class:`IterationRecord`.
    solve_params
        All component fields at once, instead of giving them one by one.
    """

    seed: int = 0
    max_iterations: int | None = None
    max_no_improvement: int | None = None
    callback: Callable[[IterationRecord], None] | None = None
    # PopulationParams
    min_pop_size: int = PopulationParams.min_pop_size
    generation_size: int = PopulationParams.generation_size
    num_elite: int = PopulationParams.num_elite
    num_close: int = PopulationParams.num_close
    initial_size_factor: int = PopulationParams.initial_size_factor
    initial_time_share: float = PopulationParams.initial_time_share
    # PenaltyParams
    target_feasible: float = PenaltyParams.target_feasible
    penalty_increase: float = PenaltyParams.penalty_increase
    penalty_decrease: float = PenaltyParams.penalty_decrease
    update_frequency: int = PenaltyParams.update_frequency
    repair_probability: float = PenaltyParams.repair_probability
    repair_booster: float = PenaltyParams.repair_booster
    initial_time_warp: float | None = PenaltyParams.initial_time_warp
    initial_capacity: float | None = PenaltyParams.initial_capacity
    # NeighbourhoodParams
    num_neighbours: int = NeighbourhoodParams.num_neighbours
    weight_wait_time: float = NeighbourhoodParams.weight_wait_time
    weight_time_warp: float = NeighbourhoodParams.weight_time_warp
    swap_star: bool = NeighbourhoodParams.swap_star
    swap_star_routes: int = NeighbourhoodParams.swap_star_routes
    # SearchParams
    split_load_factor: float = SearchParams.split_load_factor
    constructed: int = SearchParams.constructed
    crossover: str = SearchParams.crossover
    solve_params: SolveParams | None = None

    def __post_init__(self) -> None:
        seed = self.seed
        _check(_is_integer(seed) and seed >= 0, f"seed: must be a non-negative integer, got {seed!r}")
        _check_count("max_iterations", self.max_iterations, 0)
        _check_count("max_no_improvement", self.max_no_improvement, 1)
        _check(self.callback is None or callable(self.callback), f"callback: must be callable, got {self.callback!r}")
        if self.solve_params is None:
            SolveParams.from_kwargs(**self._flat())  # validates every component field
            return
        _check(
            isinstance(self.solve_params, SolveParams),
            f"solve_params: expected SolveParams, got {type(self.solve_params).__name__}",
        )
        given = sorted(k for k, v in self._flat().items() if v != HgsParams.__dataclass_fields__[k].default)
        _check(not given, f"method 'hgs': give either solve_params or individual options, not both ({given})")

    def _flat(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in SolveParams().flat()}

    @property
    def components(self) -> SolveParams:
        """The component parameters (``solve_params`` when given)."""
        if self.solve_params is not None:
            return self.solve_params
        return SolveParams.from_kwargs(**self._flat())

    @classmethod
    def from_toml(cls, path: str | Path, **options: Any) -> HgsParams:
        """Component fields from a TOML file (as :meth:`SolveParams.from_toml`), plus ``options``."""
        return cls(**{**_read_toml(path), **options})
