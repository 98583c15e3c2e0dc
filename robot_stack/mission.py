"""Missions: a plan's routes as per-robot lists of navigation goals with unload actions.

Each route ``depot → c1 → … → cm`` becomes the waypoints of the shortest drivable paths
between consecutive stops: intermediate map nodes are ``navigate`` goals, every customer is an
``unload`` goal, and the robot ends with a ``finish`` goal back at the depot (the return is
not part of the plan's objective, but the robot has to come home). A vehicle making several
trips gets one mission: its trips in order, each but the first preceded by a ``reload`` goal
at the depot, where the conveyor is loaded for the next trip and the robot waits for the
trip's planned departure (:attr:`Mission.departures`). A re-planned robot's mission starts
where the robot stands (``origins``). Missions export to JSON and to a ROS-style YAML list of
poses (``geometry_msgs/PoseStamped`` fields) without any ROS dependency.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

from rccvrptw import ProblemData, Solution, evaluate
from robot_stack.errors import MapError
from robot_stack.map import SiteMap

__all__ = ["Leg", "Mission", "Waypoint", "build_missions", "mission_to_ros_yaml", "missions_to_json"]

Action = Literal["navigate", "unload", "reload", "finish"]

#: Actions that end a leg (a stop of the mission).
STOP_ACTIONS = ("unload", "reload", "finish")


@dataclass(frozen=True)
class Waypoint:
    """A navigation goal: map node, pose and what to do there."""

    node: str
    x: float
    y: float
    yaw: float
    action: Action
    customer: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "node": self.node,
            "x": self.x,
            "y": self.y,
            "yaw": self.yaw,
            "action": self.action,
            "customer": self.customer,
        }


@dataclass(frozen=True)
class Leg:
    """The drive between two stops of a mission, and what the robot does at its end."""

    origin: str
    destination: str
    nodes: tuple[str, ...]
    customer: int | None
    action: Action = "unload"


@dataclass(frozen=True)
class Mission:
    """One robot's mission: its start node, its ordered waypoints and when each trip leaves.

    Attributes
    ----------
    robot
        The vehicle index.
    start
        Map node the mission starts from (the depot, or where a re-planned robot stands).
    waypoints
        Navigation goals in order; ``reload`` goals split the trips.
    departures
        The planned (promised) departure of every trip: the robot leaves the depot, or its
        start, no earlier (empty: leave at once).
    """

    robot: int
    start: str
    waypoints: tuple[Waypoint, ...]
    departures: tuple[float, ...] = ()

    @property
    def customers(self) -> list[int]:
        """Customers served, in order (planner labels)."""
        return [w.customer for w in self.waypoints if w.action == "unload" and w.customer is not None]

    @property
    def trips(self) -> list[list[int]]:
        """The customers of every trip, in order (the conveyor's load of each trip)."""
        out: list[list[int]] = [[]]
        for w in self.waypoints:
            if w.action == "reload":
                out.append([])
            elif w.action == "unload" and w.customer is not None:
                out[-1].append(w.customer)
        return [t for t in out if t]

    def legs(self) -> list[Leg]:
        """The drives between stops (depot, customers, reloads and home)."""
        out: list[Leg] = []
        nodes = [self.start]
        origin = self.start
        for w in self.waypoints:
            if w.node != nodes[-1]:
                nodes.append(w.node)
            if w.action in STOP_ACTIONS:
                if len(nodes) == 1:  # two stops at the same node
                    nodes.append(w.node)
                out.append(Leg(origin, w.node, tuple(nodes), w.customer, w.action))
                origin = w.node
                nodes = [w.node]
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "robot": self.robot,
            "start": self.start,
            "customers": self.customers,
            "trips": self.trips,
            "departures": list(self.departures),
            "waypoints": [w.to_dict() for w in self.waypoints],
        }


def build_missions(
    site: SiteMap,
    data: ProblemData,
    solution: Solution,
    *,
    nodes: Sequence[str] | None = None,
    origins: Sequence[str | None] | None = None,
) -> list[Mission]:
    """Turn a plan into one mission per used robot.

    A plan without vehicle indices (one trip per route, today's problem) gives one mission
    per route, robot ``k`` driving route ``k``. A plan that says which vehicle drives each
    route (:class:`~rccvrptw.Solution` with ``vehicles``, e.g. trips) gives one mission per
    vehicle with trips: its trips in order, a ``reload`` goal at the depot between two trips,
    ``finish`` at the end. A vehicle that starts away from the depot with nothing on board
    first drives back and reloads (as the instance's semantics say).

    Parameters
    ----------
    site
        The map.
    data
        The instance the plan solves (its ``node_ids`` are the map's planner labels unless
        ``nodes`` is given).
    solution
        The plan, with internal customer indices as returned by :func:`rccvrptw.solve`.
    nodes
        Optional map node name of every instance node (index 0 = depot), e.g. when several
        orders share a delivery node.
    origins
        Map node each vehicle starts from (``None``: the depot); needed for vehicles that
        start away from the depot (``data.starts``).

    Returns
    -------
    list of Mission
        In route order (by vehicle for plans with vehicles); waypoint customers carry the
        instance's labels; ``departures`` are the plan's promised departures of the trips.
    """
    assert data.node_ids is not None
    if nodes is None:
        names = [site.node_of_label(int(label)) for label in data.node_ids]
    else:
        names = list(nodes)
        if len(names) != data.num_customers + 1:
            raise MapError(f"nodes: expected {data.num_customers + 1} map nodes (depot + customers), got {len(names)}")
    depot = names[0]
    k_max = data.num_vehicles
    starts = list(origins) if origins is not None else [None] * k_max
    if len(starts) != k_max:
        raise MapError(f"origins: expected one start node per vehicle ({k_max}), got {len(starts)}")
    for v, st in enumerate(data.starts):
        if not st.at_depot and starts[v] is None:
            raise MapError(f"origins: vehicle {v} starts away from the depot; give its map node")
    plan = evaluate(data, solution)
    if solution.vehicles is None:
        tours = [[route] for route in solution.routes]
        robots = list(range(len(tours)))
        departures = [[float(r.departure)] for r in plan.routes]
    else:
        by_vehicle = solution.tours(k_max)
        robots = [v for v in range(k_max) if by_vehicle[v]]
        tours = [by_vehicle[v] for v in robots]
        leave: dict[int, list[float]] = {}
        for r in plan.routes:
            leave.setdefault(r.vehicle, []).append(float(r.departure))
        departures = [leave[v] for v in robots]
    missions: list[Mission] = []
    for robot, trips, times in zip(robots, tours, departures):
        origin = depot if solution.vehicles is None else (starts[robot] or depot)
        start = data.starts[robot] if solution.vehicles is not None else None
        stops: list[tuple[str, int | None, Action]] = []
        if start is not None and not start.at_depot and not start.onboard:
            stops.append((depot, None, "reload"))
        for t, trip in enumerate(trips):
            if t > 0:
                stops.append((depot, None, "reload"))
            stops += [(names[c], data.label(c), "unload") for c in trip]
        stops.append((depot, None, "finish"))
        waypoints = _waypoints(site, origin, stops)
        missions.append(Mission(robot=robot, start=origin, waypoints=tuple(waypoints), departures=tuple(times)))
    return missions


def _waypoints(site: SiteMap, origin: str, stops: Sequence[tuple[str, int | None, Action]]) -> list[Waypoint]:
    """The navigation goals along the shortest paths through ``stops`` (node, customer, action)."""
    waypoints: list[Waypoint] = []
    prev = origin
    yaw = 0.0
    for stop, label, act in stops:
        walk = site.shortest_path(prev, stop)
        if len(walk) == 1:  # another stop at the same node
            x, y = site.position(stop)
            waypoints.append(Waypoint(stop, x, y, yaw, act, label))
        for a, b in itertools.pairwise(walk):
            ax, ay = site.position(a)
            bx, by = site.position(b)
            yaw = math.atan2(by - ay, bx - ax)
            action: Action = act if b == stop else "navigate"
            waypoints.append(Waypoint(b, bx, by, yaw, action, label if b == stop else None))
        prev = stop
    return waypoints


def missions_to_json(missions: Sequence[Mission], *, indent: int | None = 2) -> str:
    """All missions as JSON text."""
    return json.dumps({"missions": [m.to_dict() for m in missions]}, indent=indent) + "\n"


def mission_to_ros_yaml(mission: Mission, *, frame_id: str = "map") -> str:
    """A ROS-style YAML list of poses (``geometry_msgs/PoseStamped`` layout) for one mission.

    The yaw becomes a quaternion about ``z``; the action and customer travel as extra keys
    a mission executor can read. Plain text, no YAML library needed.
    """
    lines = [f"robot: {mission.robot}", f"frame_id: {frame_id}", "poses:"]
    for k, w in enumerate(mission.waypoints):
        qz, qw = math.sin(w.yaw / 2.0), math.cos(w.yaw / 2.0)
        customer = "null" if w.customer is None else str(w.customer)
        lines += [
            f"  - seq: {k}",
            "    header:",
            f"      frame_id: {frame_id}",
            "    pose:",
            f"      position: {{x: {w.x:.3f}, y: {w.y:.3f}, z: 0.0}}",
            f"      orientation: {{x: 0.0, y: 0.0, z: {qz:.6f}, w: {qw:.6f}}}",
            f"    node: {w.node}",
            f"    action: {w.action}",
            f"    customer: {customer}",
        ]
    return "\n".join(lines) + "\n"
