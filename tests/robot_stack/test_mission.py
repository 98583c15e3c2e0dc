"""Tests of missions: routes to waypoints, JSON and ROS-style YAML export and import."""

from __future__ import annotations

import importlib
import itertools
import json
import math
import re
import sys
from typing import Any

import networkx as nx
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import robot_stack
from rccvrptw import ProblemData, Solution
from robot_stack.errors import RobotStackError
from robot_stack.map import SiteMap, load_site_map
from robot_stack.mission import (
    Mission,
    Waypoint,
    build_missions,
    mission_from_ros_yaml,
    mission_to_ros_yaml,
    missions_to_json,
)

LOT_NODES = ["depot", "D1", "D2", "D3", "D4", "D5"]
SITE = load_site_map()


def _data(site: SiteMap) -> ProblemData:
    times = site.travel_time_matrix(LOT_NODES)
    return ProblemData(
        travel_time=times,
        ready=np.zeros(6),
        due=np.full(6, 5000.0),
        capacity=600.0,
        vehicles=2,
        demand=[0, 120, 120, 120, 120, 120],
        node_ids=[site.label(n) for n in LOT_NODES],
    )


@settings(max_examples=40, deadline=None)
@given(st.permutations([1, 2, 3, 4, 5]), st.integers(0, 5))
def test_missions_visit_exactly_the_route_customers_in_order(order: list[int], cut: int) -> None:
    """Each mission unloads exactly its route's customers, in order, along map edges, and ends at the depot."""
    data = _data(SITE)
    routes = [order[:cut], order[cut:]]
    solution = Solution(routes)
    missions = build_missions(SITE, data, solution)
    assert [m.customers for m in missions] == [[data.label(c) for c in r] for r in solution.routes]
    for mission in missions:
        assert mission.waypoints[-1].action == "finish" and mission.waypoints[-1].node == "depot"
        nodes = [mission.start] + [w.node for w in mission.waypoints]
        for a, b in itertools.pairwise(nodes):
            assert SITE.graph.has_edge(a, b)
        for w in mission.waypoints:
            assert (w.action == "unload") == (w.customer is not None)
        legs = mission.legs()
        assert [leg.customer for leg in legs] == [*mission.customers, None]


def test_missions_json_and_ros_yaml() -> None:
    """Missions export to JSON and to a YAML list of stamped poses with unit quaternions."""
    data = _data(SITE)
    missions = build_missions(SITE, data, Solution([[4, 1]]))
    obj = json.loads(missions_to_json(missions))
    assert obj["missions"][0]["customers"] == [4, 1]
    waypoints = obj["missions"][0]["waypoints"]
    assert [w["node"] for w in waypoints] == ["D4", "D3", "D1", "depot"]
    assert [w["action"] for w in waypoints] == ["unload", "navigate", "unload", "finish"]
    text = mission_to_ros_yaml(missions[0])
    assert text.startswith("robot: 0\nstart: depot\nframe_id: map\nposes:\n")
    doc = yaml.safe_load(text)
    assert list(doc) == ["robot", "start", "frame_id", "poses"]
    assert [p["seq"] for p in doc["poses"]] == list(range(len(waypoints)))
    for pose, w in zip(doc["poses"], waypoints, strict=True):
        assert list(pose) == ["seq", "header", "pose", "node", "action", "customer"]
        assert pose["header"] == {"frame_id": "map"}
        assert pose["pose"]["position"] == {"x": w["x"], "y": w["y"], "z": 0.0}
        q = pose["pose"]["orientation"]
        assert list(q) == ["x", "y", "z", "w"]
        assert math.isclose(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2, 1.0, rel_tol=1e-12)
        assert math.isclose(2 * math.atan2(q["z"], q["w"]), w["yaw"], abs_tol=1e-12)
        assert (pose["node"], pose["action"], pose["customer"]) == (w["node"], w["action"], w["customer"])


def _same_angle(a: float, b: float, tol: float = 1e-6) -> bool:
    return abs(math.remainder(a - b, math.tau)) <= tol


def _assert_round_trip(mission: Mission, back: Mission) -> None:
    assert (back.robot, back.start) == (mission.robot, mission.start)
    assert len(back.waypoints) == len(mission.waypoints)
    for w, r in zip(mission.waypoints, back.waypoints, strict=True):
        assert (r.node, r.action, r.customer) == (w.node, w.action, w.customer)
        assert r.x == pytest.approx(w.x, abs=1e-3) and r.y == pytest.approx(w.y, abs=1e-3)
        assert _same_angle(r.yaw, w.yaw), (r.yaw, w.yaw)
        assert -math.pi <= r.yaw <= math.pi


#: Node names a hand-made YAML writer gets wrong: YAML 1.1 keywords, numbers, indicators, quotes.
AWKWARD = ["null", "on", "007", "a: b", "yes", '"q"', "1e3", "- x", "#tag", "it's", "ünïcode ✓", "~", "", " pad "]


def _awkward_site() -> SiteMap:
    """The depot ``null`` in the middle of a ring of awkwardly named delivery nodes."""
    graph = nx.Graph()
    graph.add_node(AWKWARD[0], x=0.0, y=0.0, kind="depot", label=0)
    ring = AWKWARD[1:]
    for k, name in enumerate(ring, start=1):
        angle = math.tau * k / len(ring)
        graph.add_node(name, x=30.0 * math.cos(angle), y=30.0 * math.sin(angle), kind="delivery", label=k)
        graph.add_edge(AWKWARD[0], name)
    for a, b in itertools.pairwise([*ring, ring[0]]):
        graph.add_edge(a, b)
    return SiteMap(graph, name="awkward")


def test_awkward_node_names_round_trip_through_ros_yaml() -> None:
    """Names YAML would read as null, booleans, numbers, mappings or lists come back as the same strings."""
    site = _awkward_site()
    names = AWKWARD
    data = ProblemData(
        travel_time=site.travel_time_matrix(names),
        ready=np.zeros(len(names)),
        due=np.full(len(names), 1e5),
        capacity=100.0,
        vehicles=2,
        node_ids=[site.label(n) for n in names],
    )
    customers = list(range(1, len(names)))
    missions = build_missions(site, data, Solution([customers[::2], customers[1::2][::-1]]))
    seen = set()
    for mission in missions:
        back = mission_from_ros_yaml(mission_to_ros_yaml(mission, frame_id="yes"))
        _assert_round_trip(mission, back)
        seen |= {w.node for w in back.waypoints}
    assert seen == set(names)


finite = st.floats(-1e6, 1e6, allow_nan=False)


@st.composite
def _missions(draw: st.DrawFn) -> Mission:
    count = draw(st.integers(0, 6))
    waypoints = []
    for k in range(count):
        action = "finish" if k == count - 1 else draw(st.sampled_from(["navigate", "unload"]))
        customer = draw(st.integers(-(2**40), 2**40)) if action == "unload" else None
        yaw = draw(st.floats(-10.0, 10.0, allow_nan=False))
        waypoints.append(Waypoint(draw(st.text()), draw(finite), draw(finite), yaw, action, customer))
    return Mission(robot=draw(st.integers(0, 99)), start=draw(st.text()), waypoints=tuple(waypoints))


@settings(max_examples=200, deadline=None)
@given(_missions(), st.text())
def test_any_text_node_names_round_trip(mission: Mission, frame_id: str) -> None:
    """Any text as node, start or frame name, any position and yaw, survives the YAML round trip."""
    text = mission_to_ros_yaml(mission, frame_id=frame_id)
    _assert_round_trip(mission, mission_from_ros_yaml(text))


def _document() -> dict[str, Any]:
    mission = build_missions(SITE, _data(SITE), Solution([[4, 1]]))[0]
    doc: dict[str, Any] = yaml.safe_load(mission_to_ros_yaml(mission))
    return doc


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["poses"][2].update(node=7), r"poses\[2\]\.node: Input should be a valid string \(got 7\)"),
        (lambda d: d["poses"][1]["pose"]["position"].pop("y"), r"poses\[1\]\.pose\.position\.y: Field required"),
        (lambda d: d["poses"][0]["pose"]["orientation"].update(w="1"), r"poses\[0\]\.pose\.orientation\.w: .*number"),
        (lambda d: d["poses"][3].update(speed=1.0), r"poses\[3\]\.speed: unknown key"),
        (lambda d: d["poses"][1].update(action="dance"), r"poses\[1\]\.action: Input should be 'navigate'"),
        (lambda d: d["poses"][2].update(seq=7), r"poses\[2\]\.seq: expected 2"),
        (lambda d: d["poses"][0].update(customer=None), r"poses\[0\]\.customer: an 'unload' goal needs"),
        (lambda d: d["poses"][1]["header"].update(frame_id="odom"), r"poses\[1\]\.header\.frame_id: 'odom' differs"),
        (lambda d: d["poses"][1]["pose"]["position"].update(z=2.0), r"poses\[1\]\.pose\.position\.z: .*planar"),
        (lambda d: d["poses"][1]["pose"]["orientation"].update(x=0.5), r"poses\[1\]\.pose\.orientation: .*planar"),
        (lambda d: d.update(robot=True), r"robot: Input should be a valid integer"),
        (lambda d: d.pop("frame_id"), r"frame_id: Field required"),
    ],
)
def test_malformed_ros_yaml_names_the_pose_and_field(edit: Any, match: str) -> None:
    """Each malformed pose field is reported with the pose index and the field path."""
    doc = _document()
    edit(doc)
    with pytest.raises(RobotStackError, match=rf"^mission\.yaml: .*{match}"):
        mission_from_ros_yaml(yaml.safe_dump(doc, sort_keys=False), source="mission.yaml")


def test_unquoted_number_like_names_and_bad_yaml_are_errors() -> None:
    """A hand-written ``node: 007`` (YAML reads the number 7) and broken YAML fail with the line or field."""
    text = mission_to_ros_yaml(build_missions(SITE, _data(SITE), Solution([[4]]))[0])
    hand_written = text.replace("node: D4", "node: 007")
    with pytest.raises(RobotStackError, match=r"poses\[0\]\.node: Input should be a valid string \(got 7\)"):
        mission_from_ros_yaml(hand_written)
    with pytest.raises(RobotStackError, match=r"<text>, line 2: invalid YAML"):
        mission_from_ros_yaml("robot: 0\n  frame_id: [map\n")
    with pytest.raises(RobotStackError, match="expected a YAML mapping"):
        mission_from_ros_yaml("- 1\n- 2\n")


def test_start_defaults_to_the_home_of_the_finish_goal() -> None:
    """A document without ``start`` (older files) starts at its finish node; without either it is an error."""
    doc = _document()
    del doc["start"]
    assert mission_from_ros_yaml(yaml.safe_dump(doc)).start == "depot"
    doc["poses"] = doc["poses"][:-1]
    with pytest.raises(RobotStackError, match="start: missing"):
        mission_from_ros_yaml(yaml.safe_dump(doc))


def test_yaml_functions_without_pyyaml_say_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without PyYAML the module still imports, and the YAML functions name the ``robot`` extra."""
    monkeypatch.setitem(sys.modules, "yaml", None)  # makes ``import yaml`` fail
    monkeypatch.delitem(sys.modules, "robot_stack.mission")
    monkeypatch.setattr(robot_stack, "mission", robot_stack.mission)  # the reimport rebinds it
    fresh = importlib.import_module("robot_stack.mission")
    mission = fresh.Mission(robot=0, start="depot", waypoints=())
    with pytest.raises(ModuleNotFoundError, match=re.escape('pip install "rccvrptw[robot]"')):
        fresh.mission_to_ros_yaml(mission)
    with pytest.raises(ModuleNotFoundError, match=re.escape('pip install "rccvrptw[robot]"')):
        fresh.mission_from_ros_yaml("robot: 0\n")
