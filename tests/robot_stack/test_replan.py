"""Tests of live re-planning: the state builder, the three triggers, the study."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import pandas as pd
import pytest

from rccvrptw import evaluate
from rccvrptw.calibration import Calibration
from robot_stack.calibration import calibrate_site
from robot_stack.cli import main
from robot_stack.errors import RobotStackError
from robot_stack.map import SiteMap
from robot_stack.mission import build_missions
from robot_stack.replan import (
    STUDY_COLUMNS,
    OrderArrivals,
    Replanner,
    ReplanPolicy,
    ReplanScenario,
    current_plan,
    replan_instance,
    run_replan_scenario,
)
from robot_stack.simulator import Disturbances, Replan, RobotState, SimulationConfig

LOT_NODES = ["depot", "D1", "D2", "D3", "D4", "D5"]


@pytest.fixture(scope="module")
def calibration(site: SiteMap) -> Calibration:
    """The parking lot calibrated with 3 drives per direction (enough for these tests)."""
    cal, _ = calibrate_site(site, LOT_NODES, repetitions=3, seed=0)
    return cal


def _check_served_once(run: Any) -> None:
    stops = run.execution.stops
    assert stops["customer"].is_unique
    assert set(stops["customer"]) <= {o.label for o in run.orders}


class _Echo(Replanner):
    """Re-plans once, after robot 0's first leg, by sending the robots their current plan back.

    It records the state's instance and plan, so that the test can compare the evaluation with
    what the robots then do.
    """

    records: list[dict[str, Any]]

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.records = []

    def trigger(self, leg: Mapping[str, Any]) -> str | None:
        return "test" if not self.records and leg["robot"] == 0 else None

    def replan(
        self, now: float, cause: str, robots: Sequence[RobotState], done: frozenset[int], log: list[dict[str, Any]]
    ) -> Replan | None:
        remaining = sorted(set(self.orders) - done)
        state = replan_instance(self.universe, self.nodes, self.travel, robots, remaining)
        plan = current_plan(state, robots)
        ev = evaluate(state.data, plan)
        self.records.append({"now": now, "robots": robots, "state": state, "plan": plan, "evaluation": ev})
        missions = build_missions(self.site, state.data, plan, nodes=state.nodes, origins=state.origins)
        promised = {
            state.data.label(c): (float(r.service_start[k]), float(r.nominal_service_start[k]))
            for r in ev.routes
            for k, c in enumerate(r.customers)
        }
        return Replan({m.robot: m for m in missions}, promised)


def test_state_instance_evaluates_the_remaining_plan_as_the_robots_then_drive_it(site, calibration) -> None:
    """The state's instance, evaluated on the robots' remaining plan, promises what the robots then do.

    Every remaining customer is served by the vehicle and in the order of the evaluated plan,
    no later than its promised (worst-case) start plus the excess over ε of that robot's legs
    since the re-plan, and every later trip leaves the depot at its evaluated departure (or
    after the reload, if the robot is back later).
    """
    scenario = ReplanScenario(windows="relaxed")
    cfg = SimulationConfig(pedestrians=False)
    made: list[_Echo] = []

    def make(*args: Any) -> _Echo:
        made.append(_Echo(*args))
        return made[-1]

    run = run_replan_scenario(scenario, seed=4, calibration=calibration, site=site, config=cfg, controller=make)
    (record,) = made[0].records
    state, ev, now = record["state"], record["evaluation"], record["now"]
    data = state.data
    assert ev.feasible, ev.reasons
    # The remaining customers are exactly those of the robots' remaining trips (no new orders here).
    planned = {c for st in record["robots"] for trip in st.trips for c in trip}
    assert planned and {data.label(c) for c in data.customers} == planned
    # Robots away from the depot start at a free position with their node's calibrated rows.
    for st, vs in zip(record["robots"], data.starts):
        assert vs.time >= now - 1e-9
        assert vs.at_depot == st.at_depot
        if not st.at_depot:
            assert vs.travel_time is not None and vs.travel_time[0] > 0
            assert [data.label(c) for c in vs.onboard] == list(st.onboard)
    stops = run.execution.stops.set_index("customer")
    legs = run.execution.legs
    trips = run.execution.trips
    for route in ev.routes:
        labels = [data.label(c) for c in route.customers]
        served = stops.loc[labels]
        assert (served["robot"] == route.vehicle).all()
        assert served["service_start"].is_monotonic_increasing
        mine = legs[(legs["robot"] == route.vehicle)]
        excess = float((mine["deviation"] - mine["epsilon"]).clip(lower=0).sum())
        for label, promise in zip(labels, route.service_start):
            assert stops.loc[label, "service_start"] <= promise + excess + 1e-6
            assert stops.loc[label, "planned_service_start"] == pytest.approx(promise)
        if route.trip > 0 or data.starts[route.vehicle].at_depot:
            row = trips[(trips["robot"] == route.vehicle) & trips["customers"].map(lambda cs, ls=labels: cs == ls)]
            assert len(row) == 1
            assert row.iloc[0]["planned_departure"] == pytest.approx(route.departure)
            assert row.iloc[0]["departure"] >= route.departure - 1e-9
    _check_served_once(run)


def test_replan_instance_refuses_parcels_for_customers_left_out(site, calibration) -> None:
    """A robot carrying a parcel for a customer outside the re-plan is a clear error."""
    run = run_replan_scenario(ReplanScenario(policy=ReplanPolicy(enabled=False)), calibration=calibration, site=site)
    robots = [
        RobotState(0, "D5", 100.0, False, (1,), ((1,),)),
        RobotState(1, "depot", 100.0, True, (), ()),
    ]
    nodes = ["depot", *(o.node for o in run.orders)]
    from robot_stack.simulator import TravelTimes

    travel = TravelTimes(tuple(LOT_NODES), *calibration.matrices_for([site.label(n) for n in LOT_NODES]))
    with pytest.raises(RobotStackError, match="carries parcels"):
        replan_instance(run.universe, nodes, travel, robots, [2, 3])


def _causes(run: Any) -> set[str]:
    replans = run.execution.replans
    return set(replans.loc[replans["status"] == "re-planned", "cause"])


def test_a_leg_beyond_epsilon_triggers_a_replan(site, calibration) -> None:
    """A blocked sidewalk (every leg waits 60 s) makes legs deviate beyond ε: the robots re-plan."""
    scenario = ReplanScenario(disturbances=Disturbances(blocked_probability=1.0, blocked_s=60.0))
    run = run_replan_scenario(scenario, seed=1, calibration=calibration, site=site)
    assert "deviation" in _causes(run)
    assert (run.execution.events["kind"] == "blocked").any()
    assert (run.execution.legs["blocked_s"] == 60.0).all()
    assert len(run.execution.stops) == 5
    _check_served_once(run)
    # The same scenario without re-planning never re-plans.
    off = run_replan_scenario(
        replace(scenario, policy=ReplanPolicy(enabled=False)), seed=1, calibration=calibration, site=site
    )
    assert off.execution.replans.empty and off.summary["replans"] == 0


def test_a_long_pedestrian_stop_triggers_a_replan(site, calibration) -> None:
    """A crowd on the path stops the robot for longer than the threshold: a re-plan, even within a wide ε."""
    scenario = ReplanScenario(
        disturbances=Disturbances(crowd_probability=1.0, crowd_s=20.0),
        policy=ReplanPolicy(deviation_margin_s=1000.0, stop_threshold_s=10.0),
    )
    run = run_replan_scenario(scenario, seed=2, calibration=calibration, site=site)
    assert _causes(run) == {"stop"}
    legs = run.execution.legs
    assert (legs.loc[legs["length_m"] > 5, "stop_s"] > 10.0).any()
    assert (run.execution.events["kind"] == "pedestrian_stop").any()
    _check_served_once(run)


def test_a_new_order_triggers_a_replan_and_is_served(site, calibration) -> None:
    """Orders released during execution are planned in (or refused) and served once; off, never served."""
    scenario = ReplanScenario(arrivals=OrderArrivals(rate_per_hour=30.0, max_orders=2))
    run = run_replan_scenario(scenario, seed=0, calibration=calibration, site=site)
    new = {o.label for o in run.orders if o.release > 0}
    assert len(new) == 2
    replans = run.execution.replans
    assert (replans["cause"] == "order").sum() == 2
    accepted = {c for row in replans["accepted"] for c in row}
    refused = {c for row in replans["rejected"] for c in row}
    assert accepted and accepted | refused == new and not accepted & refused
    served = set(run.execution.stops["customer"])
    assert accepted <= served and not refused & served
    stops = run.execution.stops.set_index("customer")
    release = {o.label: o.release for o in run.orders}
    for c in accepted:
        assert stops.loc[c, "service_start"] >= release[c]
        assert stops.loc[c, "violation"] == 0.0
    _check_served_once(run)
    off = run_replan_scenario(
        replace(scenario, policy=ReplanPolicy(enabled=False)), seed=0, calibration=calibration, site=site
    )
    assert set(off.execution.stops["customer"]) == {1, 2, 3, 4, 5}
    assert off.summary["served"] == 5 and off.summary["orders"] == 7


def test_a_warm_started_milp_replans_like_the_oracle(site, calibration) -> None:
    """With the trips MILP (warm-started from the current plan) the re-plans promise what enumeration's do."""
    scenario = ReplanScenario(arrivals=OrderArrivals(rate_per_hour=30.0, max_orders=1))
    exact = run_replan_scenario(scenario, seed=0, calibration=calibration, site=site)
    milp = run_replan_scenario(
        replace(scenario, policy=ReplanPolicy(method="milp", time_limit_s=60.0)),
        seed=0,
        calibration=calibration,
        site=site,
    )
    assert len(milp.execution.replans) == len(exact.execution.replans) >= 1
    for a, b in zip(milp.execution.replans.to_dict("records"), exact.execution.replans.to_dict("records")):
        assert a["promised_latency"] == pytest.approx(b["promised_latency"], rel=1e-6)
    _check_served_once(milp)


def test_replanning_runs_are_deterministic_by_seed(site, calibration) -> None:
    """The same seed gives the same run, re-plans included."""
    scenario = ReplanScenario(
        disturbances=Disturbances(blocked_probability=0.5, blocked_s=60.0),
        arrivals=OrderArrivals(rate_per_hour=18.0),
    )
    a = run_replan_scenario(scenario, seed=3, calibration=calibration, site=site)
    b = run_replan_scenario(scenario, seed=3, calibration=calibration, site=site)
    pd.testing.assert_frame_equal(a.execution.stops, b.execution.stops)
    pd.testing.assert_frame_equal(
        a.execution.replans.drop(columns="solve_s"), b.execution.replans.drop(columns="solve_s")
    )
    assert {k: v for k, v in a.summary.items() if k != "max_solve_s"} == {
        k: v for k, v in b.summary.items() if k != "max_solve_s"
    }


def test_scenario_options_are_validated() -> None:
    """Impossible scenario settings name the field."""
    with pytest.raises(RobotStackError, match="blocked_probability"):
        Disturbances(blocked_probability=1.5)
    with pytest.raises(RobotStackError, match="crowd_s"):
        Disturbances(crowd_s=-1.0)
    with pytest.raises(RobotStackError, match="max_orders"):
        OrderArrivals(max_orders=-1)
    with pytest.raises(RobotStackError, match="parcels"):
        ReplanScenario(parcels=0)
    with pytest.raises(RobotStackError, match="time_limit_s"):
        ReplanPolicy(time_limit_s=0.0)
    with pytest.raises(RobotStackError, match="windows"):
        run_replan_scenario(ReplanScenario(windows="tight"))


def test_replan_study_writes_its_csv_summary_and_plot(tmp_path, capsys) -> None:
    """``replan-study --seeds 2`` writes one CSV row per setting, policy and seed, the summary and the figure."""
    out = tmp_path / "study"
    assert main(["replan-study", "--seeds", "2", "--repetitions", "2", "--output", str(out)]) == 0
    frame = pd.read_csv(out / "replan_study.csv")
    assert list(frame.columns) == list(STUDY_COLUMNS)
    assert len(frame) == 8
    assert set(zip(frame["setting"], frame["replanning"])) == {
        ("disturbances", "off"),
        ("disturbances", "on"),
        ("new orders", "off"),
        ("new orders", "on"),
    }
    off = frame[frame["replanning"] == "off"]
    assert (off["replans"] == 0).all() and (off["served"] == 5).all()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == [0, 1] and set(summary["settings"]) == {"disturbances", "new orders"}
    assert (out / "replan_study.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))
    assert "re-planning" in capsys.readouterr().out


def test_replan_study_refuses_bad_options(capsys) -> None:
    """``--seeds 0`` is bad input: exit 2 and one line."""
    with pytest.raises(SystemExit) as info:
        main(["replan-study", "--seeds", "0"])
    assert info.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1
