"""Tests of the closed-loop simulator: determinism, logs, pedestrians, failures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from rccvrptw import ProblemData, Solution, evaluate
from rccvrptw.problem import VehicleStart
from robot_stack.errors import MapError, SimulationError, UnloaderError
from robot_stack.map import Path, SiteMap
from robot_stack.mission import build_missions
from robot_stack.pedestrians import ScriptedWalker
from robot_stack.simulator import Disturbances, SimulationConfig, drive, drive_rng, execute_missions
from robot_stack.unloader import Parcel

LOT_NODES = ["depot", "D1", "D2", "D3", "D4", "D5"]


def _plan(site: SiteMap, routes: list[list[int]]) -> tuple[ProblemData, Solution]:
    times = site.travel_time_matrix(LOT_NODES)
    data = ProblemData(
        travel_time=times,
        epsilon=5.0,
        ready=[0, 0, 0, 0, 0, 400],
        due=np.full(6, 3000.0),
        service_time=[0, 20, 20, 20, 20, 20],
        demand=[0, 120, 120, 120, 120, 120],
        capacity=600.0,
        vehicles=len(routes),
        node_ids=[site.label(n) for n in LOT_NODES],
    )
    return data, Solution(routes)


def _execute(site: SiteMap, routes: list[list[int]], seed: int, **kwargs: object):
    data, solution = _plan(site, routes)
    missions = build_missions(site, data, solution)
    parcels = {c: Parcel(c, 120.0, 1.5) for c in range(1, 6)}
    return execute_missions(site, data, solution, missions, parcels, seed=seed, **kwargs)  # type: ignore[arg-type]


def test_same_seed_same_run_other_seed_other_run(site: SiteMap) -> None:
    """Executing the same plan with the same seed gives identical logs; another seed differs."""
    a = _execute(site, [[3, 2, 1], [5, 4]], seed=11)
    b = _execute(site, [[3, 2, 1], [5, 4]], seed=11)
    c = _execute(site, [[3, 2, 1], [5, 4]], seed=12)
    for name in ("stops", "legs", "trace", "events", "labels"):
        pd.testing.assert_frame_equal(getattr(a, name), getattr(b, name))
    assert not a.trace["x"].equals(c.trace["x"])


def test_execution_logs_service_idle_time_and_legs(site: SiteMap) -> None:
    """Stops, legs, trace and events are consistent: waits for windows, drops under 20 s, legs chain."""
    ex = _execute(site, [[1, 2, 3, 4, 5]], seed=3)
    stops = ex.stops
    assert stops["customer"].tolist() == [1, 2, 3, 4, 5]
    assert (stops["service_start"] >= stops["ready"]).all()
    assert (stops["service_start"] >= stops["arrival"]).all()
    np.testing.assert_allclose(stops["waiting"], stops["service_start"] - stops["arrival"])
    assert (stops["drop_s"] < 20.0).all()
    last = stops.iloc[-1]
    assert last["customer"] == 5 and last["waiting"] > 0  # customer 5 opens at 400 s
    assert ex.idle_time == pytest.approx(float(stops["waiting"].sum()))
    legs = ex.legs
    assert legs["origin"].tolist() == [0, 1, 2, 3, 4, 5] and legs["destination"].tolist() == [1, 2, 3, 4, 5, 0]
    np.testing.assert_allclose(legs["deviation"], legs["travel_time"] - legs["nominal"])
    assert ex.window_violations == 0
    assert ex.trace["t"].is_monotonic_increasing
    assert {"depart", "arrive", "wait", "unload", "finish"} <= set(ex.events["kind"])
    assert ex.vibration_rms() > 0


def test_overloaded_robot_is_a_clear_error(site: SiteMap) -> None:
    """Six parcels of 120 mm on one robot overflow the conveyor before the robot leaves."""
    data, solution = _plan(site, [[1, 2, 3, 4, 5]])
    missions = build_missions(site, data, solution)
    parcels = {c: Parcel(c, 150.0, 1.0) for c in range(1, 6)}
    with pytest.raises(UnloaderError, match="conveyor overload"):
        execute_missions(site, data, solution, missions, parcels)


def test_vmm_slows_the_robot_on_the_gravel_patch(site: SiteMap) -> None:
    """On the D3-D4 lane the VMM lowers β to 0.75 on the gravel patch only, and the drive takes longer."""
    path = site.path(["D3", "D4"])
    on = drive(path, drive_rng(0, 9), SimulationConfig(pedestrians=False, speed_efficiency=(1.0, 1.0)))
    off = drive(path, drive_rng(0, 9), SimulationConfig(vmm=False, pedestrians=False, speed_efficiency=(1.0, 1.0)))
    slow = on.trace[on.trace["beta"] < 1.0]
    assert set(slow["beta"]) == {0.75}
    s = np.hypot(slow["x"] - 75.0, slow["y"] - 45.0)
    assert s.min() >= 19.0 and s.max() <= 31.0
    assert on.duration > off.duration + 2.0


def test_a_walker_that_never_leaves_the_path_times_out() -> None:
    """A pedestrian standing on the path forever blocks the robot; the drive fails with a clear error."""
    blocker = ScriptedWalker([(0.0, 5.0, 0.0)])
    cfg = SimulationConfig(vmm=False, timeout_factor=1.0)
    with pytest.raises(SimulationError, match="not at the goal"):
        drive(Path.straight((0, 0), (10, 0)), drive_rng(0, 9), cfg, walkers=[blocker])


def test_simulation_config_is_validated() -> None:
    """Impossible simulation settings raise errors naming the field."""
    with pytest.raises(Exception, match="dt"):
        SimulationConfig(dt=0.0)
    with pytest.raises(Exception, match="speed_efficiency"):
        SimulationConfig(speed_efficiency=(0.9, 1.1))


def _trips_plan(site: SiteMap, tours: list[list[list[int]]], reload: float = 45.0) -> tuple[ProblemData, Solution]:
    times = site.travel_time_matrix(LOT_NODES)
    data = ProblemData(
        travel_time=times,
        epsilon=5.0,
        ready=[0, 0, 0, 0, 0, 400],
        due=np.full(6, 3000.0),
        service_time=[0, 20, 20, 20, 20, 20],
        demand=1.0,
        capacity=3.0,
        vehicles=len(tours),
        node_ids=[site.label(n) for n in LOT_NODES],
        max_trips=2,
        reload_time=reload,
    )
    return data, Solution.from_tours(tours)


def test_multi_trip_missions_build_and_execute(site: SiteMap) -> None:
    """One mission per vehicle with trips: a reload at the depot between them, each trip loaded on its own.

    The conveyor (three 200 mm parcels) is never overloaded, every customer is served once,
    the reloads are logged, and each later trip leaves the depot at its planned departure.
    """
    data, solution = _trips_plan(site, [[[3, 2, 1], [4]], [[5]]])
    missions = build_missions(site, data, solution)
    assert [m.robot for m in missions] == [0, 1]
    first = missions[0]
    assert first.trips == [[3, 2, 1], [4]]
    assert [w.action for w in first.waypoints].count("reload") == 1
    assert first.waypoints[-1].action == "finish" and first.waypoints[-1].node == "depot"
    assert [leg.action for leg in first.legs()] == ["unload", "unload", "unload", "reload", "unload", "finish"]
    plan = evaluate(data, solution)
    assert first.departures == tuple(r.departure for r in plan.routes if r.vehicle == 0)
    parcels = {c: Parcel(c, 200.0, 1.5) for c in range(1, 6)}
    ex = execute_missions(site, data, solution, missions, parcels, seed=5)
    assert sorted(ex.stops["customer"]) == [1, 2, 3, 4, 5]
    trips = ex.trips
    assert sorted(tuple(c) for c in trips["customers"]) == [(3, 2, 1), (4,), (5,)]
    assert trips["customers"].map(len).max() <= 3
    second = trips[(trips["robot"] == 0) & (trips["trip"] == 1)].iloc[0]
    back = trips[(trips["robot"] == 0) & (trips["trip"] == 0)].iloc[0]["return"]
    planned = plan.routes[1].departure
    assert second["planned_departure"] == pytest.approx(planned)
    assert second["departure"] == pytest.approx(max(planned, back + 45.0))
    reloads = ex.events[ex.events["kind"] == "reload"]
    assert len(reloads) == 1 and reloads.iloc[0]["robot"] == 0
    assert reloads.iloc[0]["t"] == pytest.approx(back + 45.0)
    served_4 = ex.stops.set_index("customer").loc[4]
    assert served_4["arrival"] > second["departure"]
    assert ex.window_violations == 0
    assert ex.replans.empty


def test_a_trip_that_overflows_the_conveyor_is_refused(site: SiteMap) -> None:
    """Four 200 mm parcels on one trip do not fit the 600 mm belt: a clear error before the robot leaves."""
    data, solution = _trips_plan(site, [[[1, 2, 3, 4], [5]]])
    missions = build_missions(site, data, solution)
    parcels = {c: Parcel(c, 200.0, 1.0) for c in range(1, 6)}
    with pytest.raises(UnloaderError, match="conveyor overload"):
        execute_missions(site, data, solution, missions, parcels)


def test_disturbances_delay_the_leg_they_hit(site: SiteMap) -> None:
    """A blocked sidewalk adds its wait to the leg; a crowd stops the robot (a simulated red pedestrian)."""
    base = SimulationConfig(pedestrians=False)
    calm = _execute(site, [[1]], seed=2, config=base)
    blocked = _execute(
        site, [[1]], seed=2, config=replace(base, disturbances=Disturbances(blocked_probability=1.0, blocked_s=30.0))
    )
    np.testing.assert_allclose(blocked.legs["travel_time"], calm.legs["travel_time"] + 30.0)
    assert (blocked.events["kind"] == "blocked").sum() == 2
    crowd = _execute(
        site, [[1]], seed=2, config=replace(base, disturbances=Disturbances(crowd_probability=1.0, crowd_s=15.0))
    )
    assert (crowd.legs["stop_s"] > 10.0).all()
    assert (crowd.legs["travel_time"] > calm.legs["travel_time"] + 10.0).all()
    assert (crowd.events["kind"] == "pedestrian_stop").any()


def test_a_robot_starting_away_serves_its_parcels_on_board_first(site: SiteMap) -> None:
    """A mission from a free position: the parcels on board are dropped first, then the robot reloads."""
    times = site.travel_time_matrix(LOT_NODES)
    starts = [
        VehicleStart(time=50.0, travel_time=times[3], deviation=np.full(6, 2.0), onboard=(2, 1)),
        VehicleStart(time=10.0),
    ]
    data = ProblemData(
        travel_time=times,
        epsilon=2.0,
        ready=np.zeros(6),
        due=np.full(6, 3000.0),
        service_time=[0, 20, 20, 20, 20, 20],
        capacity=3.0,
        vehicles=2,
        node_ids=[site.label(n) for n in LOT_NODES],
        max_trips=2,
        reload_time=30.0,
        starts=starts,
    )
    solution = Solution.from_tours([[[2, 1], [3, 4]], [[5]]])
    missions = build_missions(site, data, solution, origins=["D3", None])
    assert missions[0].start == "D3" and missions[0].trips == [[2, 1], [3, 4]]
    ex = execute_missions(site, data, solution, missions, {c: Parcel(c) for c in range(1, 6)}, seed=0)
    mine = ex.stops[ex.stops["robot"] == 0]
    assert mine["customer"].tolist() == [2, 1, 3, 4]
    assert mine["arrival"].iloc[0] > 50.0
    trips = ex.trips[ex.trips["robot"] == 0]
    assert [list(c) for c in trips["customers"]] == [[2, 1], [3, 4]]
    assert trips["departure"].iloc[1] >= trips["return"].iloc[0] + 30.0
    assert ex.trips[ex.trips["robot"] == 1]["departure"].tolist() == [10.0]
    with pytest.raises(MapError, match="origins"):
        build_missions(site, data, solution)
