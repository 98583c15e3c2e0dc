"""The rccvrptw JSON instance format (a pydantic schema) and solution files.

An instance::

    {
      "name": "campus",
      "nodes": [                              # depot first
        {"id": 0, "x": 0, "y": 0, "ready": 0, "due": 960},
        {"id": 7, "x": 3, "y": 4, "ready": 10, "due": 60, "service_time": 20, "demand": 1}
      ],
      "travel_time": [[0, 5], [5, 0]],        # optional if every node has x and y
      "speed": 1.0,                            # for travel times from coordinates
      "fleet": {"vehicles": 2, "capacity": 3}, # or {"capacities": [3, 5]}; optional trips and starts:
               # "max_trips": 3, "reload_time": 60 (or one per vehicle), "shift_end": 900,
               # "starts": [{"time": 120, "at": 7, "onboard": [7]}, {"time": 0}]  (one per vehicle)
      "epsilon": 0,                            # scalar or matrix
      "budget": null,                          # Γ; null = box
      "return_to_depot": false,
      "objective": {"latency": 1, "idle": 0.5, "delayed_departure": false}   # optional
    }

A node may carry a ``priority`` (default 1), its weight in the latency term.

A vehicle's start (``fleet.starts``, one per vehicle) gives its start ``time``, where it
stands — the depot (default), the node of id ``at`` (its row of travel times and ε), or a free
position with its own ``travel_time`` and optional ``epsilon`` rows (one entry per node, in
node order) — and the ids of the customers whose parcels are ``onboard``.

``node ids`` are the labels used in solution files. A solution file is the JSON written by
``rccvrptw solve --output``; only its ``routes`` (customer ids, depot excluded) are needed to
read it back, with ``route_vehicle`` (the vehicle of each route, whose routes are its trips in
order) where the plan names them.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from rccvrptw.errors import InputError, InstanceFormatError
from rccvrptw.evaluate import Solution, assign_vehicles
from rccvrptw.io.atomic import atomic_write_text
from rccvrptw.objective import Objective
from rccvrptw.problem import ProblemData, VehicleStart

__all__ = [
    "InstanceModel",
    "dump_json",
    "parse_json",
    "parse_solution_json",
    "write_json",
]


class NodeModel(BaseModel):
    """One node: the depot (first) or a customer."""

    model_config = ConfigDict(extra="forbid")

    id: int
    x: float | None = None
    y: float | None = None
    ready: float = Field(ge=0)
    due: float = Field(ge=0)
    service_time: float = Field(default=0.0, ge=0)
    demand: float = Field(default=1.0, ge=0)
    priority: float = Field(default=1.0, ge=0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _window(self) -> NodeModel:
        if self.ready > self.due:
            raise ValueError(f"node {self.id}: ready time {self.ready:g} is after due time {self.due:g}")
        return self


class StartModel(BaseModel):
    """Where and when one vehicle starts: the depot, a node (``at``) or a free position (rows)."""

    model_config = ConfigDict(extra="forbid")

    time: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    at: int | None = None
    travel_time: list[float] | None = None
    epsilon: list[float] | None = None
    onboard: list[int] = Field(default_factory=list)

    @model_validator(mode="after")
    def _one_position(self) -> StartModel:
        if self.at is not None and self.travel_time is not None:
            raise ValueError("give either 'at' (a node id) or 'travel_time' (a free position), not both")
        if self.epsilon is not None and self.travel_time is None:
            raise ValueError("'epsilon' is the deviation of a free position's legs: it needs 'travel_time'")
        return self


class FleetModel(BaseModel):
    """The fleet: ``vehicles`` identical vehicles of ``capacity``, or explicit ``capacities``; trips and starts."""

    model_config = ConfigDict(extra="forbid")

    vehicles: int | None = Field(default=None, ge=1)
    capacity: float | None = Field(default=None, gt=0)
    capacities: list[float] | None = None
    max_trips: int = Field(default=1, ge=1)
    reload_time: float | list[float] = 0.0
    shift_end: float | list[float] | None = None
    starts: list[StartModel] | None = None

    @model_validator(mode="after")
    def _either(self) -> FleetModel:
        if self.capacities is None and (self.vehicles is None or self.capacity is None):
            raise ValueError("fleet: give 'vehicles' and 'capacity', or 'capacities'")
        if self.capacities is not None and self.capacity is not None:
            raise ValueError("fleet: give either 'capacity' or 'capacities', not both")
        return self


class ObjectiveModel(BaseModel):
    """The objective's weights (terms not given weigh 0; none given: latency alone), delayed departures, term limits."""

    model_config = ConfigDict(extra="forbid")

    latency: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    idle: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    distance: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    duration: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    delayed_departure: bool = False
    limits: dict[str, float] = Field(default_factory=dict)

    def to_objective(self) -> Objective:
        """The :class:`~rccvrptw.objective.Objective` (latency alone when no weight is given)."""
        weights = self.model_dump(exclude={"delayed_departure", "limits"})
        if not self.model_fields_set - {"delayed_departure", "limits"}:
            weights["latency"] = 1.0
        return Objective(**weights, delayed_departure=self.delayed_departure, limits=self.limits)


class InstanceModel(BaseModel):
    """Schema of a JSON instance file."""

    model_config = ConfigDict(extra="forbid")

    name: str = "instance"
    nodes: list[NodeModel] = Field(min_length=2)
    travel_time: list[list[float]] | None = None
    speed: float = Field(default=1.0, gt=0)
    fleet: FleetModel
    epsilon: float | list[list[float]] = 0.0
    budget: int | None = Field(default=None, ge=0)
    return_to_depot: bool = False
    objective: ObjectiveModel | None = None

    @model_validator(mode="after")
    def _matrix_or_coordinates(self) -> InstanceModel:
        if self.travel_time is None and any(n.x is None or n.y is None for n in self.nodes):
            raise ValueError("give 'travel_time' or coordinates x and y for every node")
        return self

    def to_problem(self) -> ProblemData:
        """Convert to validated :class:`ProblemData`."""
        nodes = self.nodes
        demand = [0.0] + [n.demand for n in nodes[1:]]
        fleet = self.fleet
        cap: Any = fleet.capacities if fleet.capacities is not None else fleet.capacity
        common: dict[str, Any] = dict(
            ready=[n.ready for n in nodes],
            due=[n.due for n in nodes],
            capacity=cap,
            vehicles=fleet.vehicles if fleet.capacities is None else None,
            service_time=[n.service_time for n in nodes],
            demand=demand,
            epsilon=np.asarray(self.epsilon, dtype=float),
            budget=self.budget,
            return_to_depot=self.return_to_depot,
            name=self.name,
            node_ids=np.array([n.id for n in nodes], dtype=np.int64),
            priority=[0.0] + [n.priority for n in nodes[1:]],
            objective=None if self.objective is None else self.objective.to_objective(),
            max_trips=fleet.max_trips,
            reload_time=fleet.reload_time,
            shift_end=math.inf if fleet.shift_end is None else fleet.shift_end,
        )
        has_xy = all(n.x is not None and n.y is not None for n in nodes)
        coords = np.array([[n.x, n.y] for n in nodes], dtype=float) if has_xy else None
        if self.travel_time is not None:
            data = ProblemData(travel_time=np.asarray(self.travel_time, dtype=float), coordinates=coords, **common)
        else:
            data = ProblemData.from_coordinates(coords, speed=self.speed, **common)  # type: ignore[arg-type]
        return data if fleet.starts is None else data.replace(starts=[_start(data, s) for s in fleet.starts])


def _start(data: ProblemData, model: StartModel) -> VehicleStart:
    """The :class:`VehicleStart` of a start in the file (node ids resolved against ``data``)."""
    onboard = tuple(data.index_of(c) for c in model.onboard)
    if model.at is not None and model.at != data.label(0):
        i = data.index_of(model.at)
        return VehicleStart(model.time, data.travel_time[i], data.deviation[i], onboard)
    if model.travel_time is None:
        return VehicleStart(model.time, onboard=onboard)
    rows = [None if r is None else np.asarray(r, dtype=float) for r in (model.travel_time, model.epsilon)]
    return VehicleStart(model.time, rows[0], rows[1], onboard)


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _load(text: str, source: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InstanceFormatError(source, [(exc.lineno, f"invalid JSON: {exc.msg}")]) from None


def parse_json(text: str, *, source: str = "<text>", **overrides: Any) -> ProblemData:
    """Parse a JSON instance; ``overrides`` replace fields of the result (``epsilon=...``)."""
    raw = _load(text, source)
    try:
        model = InstanceModel.model_validate(raw)
    except ValidationError as exc:
        problems: list[tuple[int | None, str]] = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"]) or "instance"
            problems.append((None, f"{loc}: {err['msg']}"))
        raise InstanceFormatError(source, problems) from None
    try:
        data = model.to_problem()
        vehicles = overrides.pop("vehicles", None)
        capacity = overrides.pop("capacity", None)
        if vehicles is not None or capacity is not None:
            k = vehicles if vehicles is not None else data.num_vehicles
            c = capacity if capacity is not None else float(data.capacity.max())
            overrides.update(capacity=c, vehicles=k)
        return data.replace(**overrides) if overrides else data
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from exc


def dump_json(data: ProblemData) -> str:
    """Serialise an instance to the JSON format (travel times written explicitly)."""
    nodes = []
    for i in range(data.num_customers + 1):
        node: dict[str, Any] = {
            "id": data.label(i),
            "ready": float(data.ready[i]),
            "due": float(data.due[i]),
            "service_time": float(data.service_time[i]),
            "demand": float(data.demand[i]),
        }
        if i and data.priority[i] != 1.0:
            node["priority"] = float(data.priority[i])
        if data.coordinates is not None:
            node["x"], node["y"] = (float(v) for v in data.coordinates[i])
        nodes.append(node)
    caps = data.capacity
    fleet: dict[str, Any] = (
        {"vehicles": data.num_vehicles, "capacity": float(caps[0])}
        if np.all(caps == caps[0])
        else {"capacities": [float(c) for c in caps]}
    )
    fleet.update(_dump_trips(data))
    eps = data.epsilon
    off = eps[~np.eye(eps.shape[0], dtype=bool)]
    epsilon: Any = float(off[0]) if off.size and np.all(off == off[0]) else eps.tolist()
    doc = {
        "name": data.name,
        "nodes": nodes,
        "travel_time": data.travel_time.tolist(),
        "fleet": fleet,
        "epsilon": epsilon,
        "budget": data.budget,
        "return_to_depot": data.return_to_depot,
    }
    if not data.objective.is_latency:
        doc["objective"] = data.objective.to_dict()
    return json.dumps(doc, indent=1)


def _dump_trips(data: ProblemData) -> dict[str, Any]:
    """The fleet's trips, reloads, shifts and starts, where they differ from the defaults."""
    out: dict[str, Any] = {}

    def scalar_or_list(values: np.ndarray) -> float | list[float]:
        return float(values[0]) if np.all(values == values[0]) else [float(v) for v in values]

    if data.max_trips != 1:
        out["max_trips"] = data.max_trips
    if np.any(data.reload_time != 0):
        out["reload_time"] = scalar_or_list(data.reload_time)
    if np.any(np.isfinite(data.shift_end)):
        if not np.all(np.isfinite(data.shift_end)):
            raise InputError("dump_json: a shift end is infinite for some vehicles only; JSON has no infinity")
        out["shift_end"] = scalar_or_list(data.shift_end)
    if not all(st.is_default for st in data.starts):
        starts = []
        for st in data.starts:
            entry: dict[str, Any] = {"time": st.time, "onboard": [data.label(c) for c in st.onboard]}
            if st.travel_time is not None:
                entry["travel_time"] = st.travel_time.tolist()
                entry["epsilon"] = None if st.deviation is None else st.deviation.tolist()
            starts.append(entry)
        out["starts"] = starts
    return out


def write_json(data: ProblemData, path: str | os.PathLike[str]) -> Path:
    """Write an instance as JSON, atomically."""
    return atomic_write_text(path, dump_json(data) + "\n")


def parse_solution_json(text: str, data: ProblemData, *, source: str = "<text>") -> Solution:
    """Read the routes of a solution file (customer ids as numbered in the instance file)."""
    raw = _load(text, source)
    routes = raw.get("routes") if isinstance(raw, dict) else raw
    if not isinstance(routes, list) or not all(isinstance(r, list) for r in routes):
        raise InstanceFormatError(source, [(None, "expected 'routes': a list of lists of customer ids")])
    problems: list[tuple[int | None, str]] = []
    for k, r in enumerate(routes):
        for c in r:
            if isinstance(c, bool) or not isinstance(c, int):
                problems.append((None, f"route {k}: customer id {c!r} is not an integer"))
            elif c == data.label(0):
                problems.append((None, f"route {k}: contains the depot {c}; list customers only"))
            elif c not in set(data.node_ids.tolist()):  # type: ignore[union-attr]
                problems.append((None, f"route {k}: customer {c} is not in instance {data.name!r}"))
    owners = raw.get("route_vehicle") if isinstance(raw, dict) else None
    if owners is not None and (
        not isinstance(owners, list)
        or len(owners) != len(routes)
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in owners)
    ):
        problems.append((None, "'route_vehicle' must be a list of vehicle indices, one per route"))
    if problems:
        raise InstanceFormatError(source, problems)
    plain = Solution.from_labels(data, routes)
    if owners is None or (data.interchangeable and owners == _default_owners(data, plain)):
        return plain  # the evaluator's own matching: the plan needs no vehicles
    return Solution.from_labels(data, routes, owners)


def _default_owners(data: ProblemData, plan: Solution) -> list[int]:
    return assign_vehicles(data, [float(data.demand[list(r)].sum()) for r in plan.routes])
