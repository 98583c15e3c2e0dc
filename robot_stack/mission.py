"""Missions: a plan's routes as per-robot lists of navigation goals with unload actions.

Each route ``depot → c1 → … → cm`` becomes the waypoints of the shortest drivable paths
between consecutive stops: intermediate map nodes are ``navigate`` goals, every customer is an
``unload`` goal, and the robot ends with a ``finish`` goal back at the depot (the return is
not part of the plan's objective, but the robot has to come home). Missions export to JSON
and to a ROS-style YAML list of poses (``geometry_msgs/PoseStamped`` fields) without any ROS
dependency; the YAML is written and read back (:func:`mission_from_ros_yaml`) with PyYAML,
part of the ``robot`` extra.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import Field, StrictInt, StrictStr, ValidationError

from rccvrptw import ProblemData, Solution
from robot_stack.errors import MapError, RobotStackError
from robot_stack.map import SiteMap
from robot_stack.validation import Number, StrictModel, join_problems, validation_problems

__all__ = [
    "PLANAR_TOLERANCE",
    "Leg",
    "Mission",
    "Waypoint",
    "build_missions",
    "mission_from_ros_yaml",
    "mission_to_ros_yaml",
    "missions_to_json",
]

Action = Literal["navigate", "unload", "finish"]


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
    """The drive between two stops of a mission."""

    origin: str
    destination: str
    nodes: tuple[str, ...]
    customer: int | None


@dataclass(frozen=True)
class Mission:
    """One robot's mission: its start node and its ordered waypoints."""

    robot: int
    start: str
    waypoints: tuple[Waypoint, ...]

    @property
    def customers(self) -> list[int]:
        """Customers served, in order (planner labels)."""
        return [w.customer for w in self.waypoints if w.action == "unload" and w.customer is not None]

    def legs(self) -> list[Leg]:
        """The drives between stops (depot, customers, and home)."""
        out: list[Leg] = []
        nodes = [self.start]
        origin = self.start
        for w in self.waypoints:
            nodes.append(w.node)
            if w.action in ("unload", "finish"):
                out.append(Leg(origin, w.node, tuple(nodes), w.customer))
                origin = w.node
                nodes = [w.node]
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "robot": self.robot,
            "start": self.start,
            "customers": self.customers,
            "waypoints": [w.to_dict() for w in self.waypoints],
        }


def build_missions(
    site: SiteMap, data: ProblemData, solution: Solution, *, nodes: Sequence[str] | None = None
) -> list[Mission]:
    """Turn a plan into one mission per used robot.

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
        Optional map node name of every instance node (index 0 = depot).

    Returns
    -------
    list of Mission
        In route order; waypoint customers carry the instance's labels.
    """
    assert data.node_ids is not None
    if nodes is None:
        names = [site.node_of_label(int(label)) for label in data.node_ids]
    else:
        names = list(nodes)
        if len(names) != data.num_customers + 1:
            raise MapError(f"nodes: expected {data.num_customers + 1} map nodes (depot + customers), got {len(names)}")
    depot = names[0]
    missions: list[Mission] = []
    for k, route in enumerate(solution.routes):
        waypoints: list[Waypoint] = []
        prev = depot
        stops = [(names[c], data.label(c)) for c in route] + [(depot, None)]
        for stop, label in stops:
            walk = site.shortest_path(prev, stop)
            for a, b in itertools.pairwise(walk):
                ax, ay = site.position(a)
                bx, by = site.position(b)
                yaw = math.atan2(by - ay, bx - ax)
                if b != stop:
                    action: Action = "navigate"
                else:
                    action = "finish" if label is None else "unload"
                waypoints.append(Waypoint(b, bx, by, yaw, action, label if b == stop else None))
            prev = stop
        missions.append(Mission(robot=k, start=depot, waypoints=tuple(waypoints)))
    return missions


def missions_to_json(missions: Sequence[Mission], *, indent: int | None = 2) -> str:
    """All missions as JSON text."""
    return json.dumps({"missions": [m.to_dict() for m in missions]}, indent=indent) + "\n"


#: Tolerance of the planar checks: ``position.z`` and the quaternion's ``x`` and ``y`` (over its norm).
PLANAR_TOLERANCE = 1e-9

_INSTALL_HINT = 'robot_stack needs PyYAML for ROS-style YAML missions: pip install "rccvrptw[robot]"'


def _yaml() -> Any:
    """The PyYAML module, imported when a YAML function is called (the ``robot`` extra)."""
    try:
        import yaml
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(_INSTALL_HINT, name=exc.name) from exc
    return yaml


#: Unicode line breaks that PyYAML's single-quoted style does not read back (NEL becomes a space).
_LINE_BREAKS = frozenset("\x85\u2028\u2029")


@functools.cache
def _dumper() -> Any:
    """PyYAML's safe dumper, writing strings with a Unicode line break double-quoted (escaped)."""
    yaml = _yaml()
    dumper: Any = type("MissionDumper", (yaml.SafeDumper,), {})

    def represent_str(representer: Any, data: str) -> Any:
        style = '"' if _LINE_BREAKS.intersection(data) else None
        return representer.represent_scalar("tag:yaml.org,2002:str", data, style=style)

    dumper.add_representer(str, represent_str)
    return dumper


def _ros_document(mission: Mission, frame_id: str) -> dict[str, Any]:
    poses = []
    for k, w in enumerate(mission.waypoints):
        poses.append(
            {
                "seq": k,
                "header": {"frame_id": frame_id},
                "pose": {
                    "position": {"x": float(w.x), "y": float(w.y), "z": 0.0},
                    "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(w.yaw / 2.0), "w": math.cos(w.yaw / 2.0)},
                },
                "node": str(w.node),
                "action": str(w.action),
                "customer": None if w.customer is None else int(w.customer),
            }
        )
    return {"robot": int(mission.robot), "start": str(mission.start), "frame_id": frame_id, "poses": poses}


def mission_to_ros_yaml(mission: Mission, *, frame_id: str = "map") -> str:
    """A ROS-style YAML list of poses (``geometry_msgs/PoseStamped`` layout) for one mission.

    The document has the keys ``robot``, ``start`` (the node the robot leaves from),
    ``frame_id`` and ``poses``; each pose has ``seq``, ``header.frame_id``,
    ``pose.position`` ``{x, y, z}`` and ``pose.orientation`` ``{x, y, z, w}`` (the yaw as a
    quaternion about ``z``), and the extra keys ``node``, ``action`` and ``customer`` a
    mission executor can read. It is written by PyYAML's safe dumper (block style, keys in that
    order, Unicode as is), so any node name is quoted as needed and reads back as the same
    string; numbers are written in full (shortest round-trip form), so positions and yaws come
    back to rounding. :func:`mission_from_ros_yaml` reads it back.

    Raises
    ------
    ModuleNotFoundError
        Without PyYAML (``pip install "rccvrptw[robot]"``).
    """
    text: str = _yaml().dump(
        _ros_document(mission, frame_id),
        Dumper=_dumper(),
        default_flow_style=False,
        sort_keys=False,
        allow_unicode=True,
        width=2**31 - 1,  # never fold a long node name across lines
    )
    return text


class _Position(StrictModel):
    x: Number
    y: Number
    z: Number


class _Orientation(StrictModel):
    x: Number
    y: Number
    z: Number
    w: Number


class _Pose(StrictModel):
    position: _Position
    orientation: _Orientation


class _Header(StrictModel):
    frame_id: StrictStr


class _PoseStamped(StrictModel):
    seq: StrictInt
    header: _Header
    pose: _Pose
    node: StrictStr
    action: Action
    customer: StrictInt | None


class _MissionDocument(StrictModel):
    robot: StrictInt = Field(ge=0)
    start: StrictStr | None = None
    frame_id: StrictStr
    poses: list[_PoseStamped]


def _pose_problems(k: int, pose: _PoseStamped, frame_id: str) -> list[str]:
    where = f"poses[{k}]"
    out = []
    if pose.seq != k:
        out.append(f"{where}.seq: expected {k} (poses in order), got {pose.seq}")
    if pose.header.frame_id != frame_id:
        frame = pose.header.frame_id
        out.append(f"{where}.header.frame_id: {frame!r} differs from the mission's frame_id {frame_id!r}")
    if abs(pose.pose.position.z) > PLANAR_TOLERANCE:
        out.append(f"{where}.pose.position.z: missions are planar; expected 0, got {pose.pose.position.z!r}")
    q = pose.pose.orientation
    norm = math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2)
    if norm == 0:
        out.append(f"{where}.pose.orientation: the quaternion is zero; a yaw θ is (0, 0, sin θ/2, cos θ/2)")
    elif max(abs(q.x), abs(q.y)) > PLANAR_TOLERANCE * norm:
        out.append(f"{where}.pose.orientation: missions are planar (a rotation about z); x and y must be 0")
    if (pose.action == "unload") != (pose.customer is not None):
        need = "an integer customer" if pose.action == "unload" else "customer: null"
        out.append(f"{where}.customer: an {pose.action!r} goal needs {need}, got {pose.customer!r}")
    return out


def mission_from_ros_yaml(text: str, *, source: str = "<text>") -> Mission:
    """Read a mission written by :func:`mission_to_ros_yaml`.

    The yaw is reconstructed from the quaternion, in ``[-π, π]`` (the written yaw up to rounding
    and multiples of 2π). A document without ``start`` (written before that key existed)
    starts where its final ``finish`` goal ends.

    Parameters
    ----------
    text
        The YAML document.
    source
        Its name, for messages.

    Raises
    ------
    RobotStackError
        When the text is not YAML or does not have the layout above; the one-line message names
        ``source``, the pose index and the field, e.g. ``poses[2].pose.position.x: ...``.
    ModuleNotFoundError
        Without PyYAML (``pip install "rccvrptw[robot]"``).
    """
    yaml = _yaml()
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = "" if mark is None else f", line {mark.line + 1}"
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise RobotStackError(f"{source}{line}: invalid YAML ({problem})") from None
    if not isinstance(raw, dict):
        raise RobotStackError(f"{source}: expected a YAML mapping with robot, frame_id and poses")
    try:
        doc = _MissionDocument.model_validate(raw)
    except ValidationError as exc:
        raise RobotStackError(f"{source}: {join_problems(validation_problems(exc, root='mission'))}") from None
    problems = [p for k, pose in enumerate(doc.poses) for p in _pose_problems(k, pose, doc.frame_id)]
    start = doc.start
    if start is None:
        if doc.poses and doc.poses[-1].action == "finish":
            start = doc.poses[-1].node
        else:
            problems.append("start: missing, and the last pose is no 'finish' goal to tell it; add 'start: <node>'")
    if problems:
        raise RobotStackError(f"{source}: {join_problems(problems)}")
    assert start is not None
    waypoints = []
    for pose in doc.poses:
        q = pose.pose.orientation
        yaw = math.atan2(2.0 * q.w * q.z, q.w * q.w - q.z * q.z)
        p = pose.pose.position
        waypoints.append(Waypoint(pose.node, p.x, p.y, yaw, pose.action, pose.customer))
    return Mission(robot=doc.robot, start=start, waypoints=tuple(waypoints))
