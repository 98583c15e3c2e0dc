"""Closed-loop simulation of the delivery robot executing missions.

One drive follows a :class:`~robot_stack.map.Path` with pure pursuit at the navigation cap,
scaled by the VMM's β for the ground ahead and by a per-drive speed efficiency (tracking and
localisation losses); pedestrians are tracked, classified and vocalized at, and the robot stops
while any is red. :func:`execute_missions` chains the drives of a plan: it waits for windows to
open, drops the parcels with the conveyor, and logs actual service starts, idle time, window
violations, per-leg deviations from the nominal travel times, the trace (pose, speed, β,
roughness, vibration) and the event log, as pandas DataFrames.

Everything random is drawn from generators seeded by ``(seed, stream, …)`` tuples, one per drive,
so a run is a deterministic function of its seed and does not depend on the order of drives.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from rccvrptw import ProblemData, evaluate
from rccvrptw.evaluate import Solution
from robot_stack.errors import RobotStackError, SimulationError
from robot_stack.map import Path, SiteMap
from robot_stack.mission import Leg, Mission
from robot_stack.pedestrians import (
    LABELS,
    GoalSeekingWalker,
    PedestrianClassifier,
    PedestrianModule,
    PedestrianScenario,
    ScriptedWalker,
    Walker,
    most_urgent,
)
from robot_stack.unloader import Conveyor, ConveyorParams, Parcel
from robot_stack.vehicle import VehicleParams, VehicleState, pure_pursuit, step
from robot_stack.vmm import VibrationModel, VibrationMonitor, VMMParams, synthetic_scans

__all__ = [
    "REPLAN_COLUMNS",
    "Controller",
    "Disturbances",
    "DriveLog",
    "Execution",
    "Replan",
    "RobotState",
    "ScenarioResult",
    "SimulationConfig",
    "TravelTimes",
    "crossing_walkers",
    "drive",
    "drive_rng",
    "execute_missions",
    "run_pedestrian_scenario",
]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Stream numbers of the seeded generators (calibration drives, plan execution, scenarios,
#: the VMM trial, disturbances of execution legs, order arrivals).
STREAM_CALIBRATION, STREAM_EXECUTION, STREAM_SCENARIO, STREAM_VMM_TRIAL = 1, 2, 3, 4
STREAM_DISTURBANCE, STREAM_ORDERS = 5, 6


def drive_rng(seed: int, stream: int, *key: int) -> np.random.Generator:
    """The generator of one drive: a function of ``(seed, stream, *key)`` only."""
    return np.random.default_rng([int(seed), int(stream), *(int(k) for k in key)])


@dataclass(frozen=True)
class Disturbances:
    """Disturbances heavier than the calibration saw, drawn independently for every execution leg.

    Attributes
    ----------
    blocked_probability, blocked_s
        With this probability a leg's sidewalk is blocked: the robot waits ``blocked_s`` at the
        leg's start before its path clears (or it has found its way round).
    crowd_probability, crowd_s
        With this probability a crowd stands on the path halfway along the leg and leaves
        about ``crowd_s`` after the robot reaches it; the pedestrian module stops the robot
        meanwhile (a red pedestrian), so the stop is simulated, not added.
    """

    blocked_probability: float = 0.0
    blocked_s: float = 0.0
    crowd_probability: float = 0.0
    crowd_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("blocked_probability", "crowd_probability"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise RobotStackError(f"Disturbances.{name}: must be a probability in [0, 1], got {value!r}")
        for name in ("blocked_s", "crowd_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise RobotStackError(f"Disturbances.{name}: must be a non-negative number of seconds, got {value!r}")

    @property
    def any(self) -> bool:
        """Whether any disturbance can happen."""
        return (self.blocked_probability > 0 and self.blocked_s > 0) or (
            self.crowd_probability > 0 and self.crowd_s > 0
        )

    def draw(self, rng: np.random.Generator) -> tuple[float, float]:
        """``(blocked wait, crowd stop)`` of one leg, s (0 when it does not happen)."""
        u = rng.random(2)
        blocked = self.blocked_s if u[0] < self.blocked_probability else 0.0
        crowd = self.crowd_s if u[1] < self.crowd_probability else 0.0
        return blocked, crowd


@dataclass(frozen=True)
class SimulationConfig:
    """Settings of the closed-loop simulation.

    Attributes
    ----------
    dt
        Time step, s.
    vmm
        Whether the vibration monitoring module modulates the speed.
    pedestrians
        Whether random crossing pedestrians are spawned on mission legs.
    crossing_rate_per_100m
        Mean number of pedestrians crossing a leg, per 100 m of leg.
    speed_efficiency
        Range of the per-drive factor on the commanded speed (tracking and localisation
        losses), drawn uniformly for every drive.
    goal_tolerance
        Distance to the goal (m) within which the robot, once slowed down, has arrived.
    plan_horizon_m
        Length of the planned path ahead that pedestrians' predictions are checked against.
    timeout_factor
        A drive fails when it takes longer than this many times its length at the cap, plus a minute.
    vehicle, vmm_params, vibration, classifier, conveyor
        Component parameters.
    disturbances
        Disturbances of execution legs beyond what calibration saw (default none).
    """

    dt: float = 0.1
    vmm: bool = True
    pedestrians: bool = True
    crossing_rate_per_100m: float = 0.8
    speed_efficiency: tuple[float, float] = (0.94, 1.0)
    goal_tolerance: float = 0.15
    plan_horizon_m: float = 10.0
    timeout_factor: float = 5.0
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    vmm_params: VMMParams = field(default_factory=VMMParams)
    vibration: VibrationModel = field(default_factory=VibrationModel)
    classifier: PedestrianClassifier = field(default_factory=PedestrianClassifier)
    conveyor: ConveyorParams = field(default_factory=ConveyorParams)
    disturbances: Disturbances = field(default_factory=Disturbances)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and 0 < self.dt <= 0.5):
            raise RobotStackError(f"SimulationConfig.dt: must be in (0, 0.5] s, got {self.dt!r}")
        lo, hi = self.speed_efficiency
        if not 0 < lo <= hi <= 1:
            raise RobotStackError(
                f"SimulationConfig.speed_efficiency: need 0 < low <= high <= 1, got {self.speed_efficiency!r}"
            )
        if self.crossing_rate_per_100m < 0:
            raise RobotStackError(
                f"SimulationConfig.crossing_rate_per_100m: must be non-negative, got {self.crossing_rate_per_100m!r}"
            )
        for name in ("goal_tolerance", "plan_horizon_m", "timeout_factor"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise RobotStackError(f"SimulationConfig.{name}: must be a positive number, got {value!r}")


@dataclass(frozen=True, eq=False)
class DriveLog:
    """What happened during one drive (times relative to the drive's start ``t0``)."""

    t0: float
    duration: float
    final_yaw: float
    trace: pd.DataFrame
    events: list[dict[str, Any]]
    labels: list[dict[str, Any]]
    speed_efficiency: float


#: A goal is reached within the goal tolerance once the robot has slowed below this speed (m/s).
_ARRIVAL_SPEED = 0.2

_TRACE_COLUMNS = ("t", "x", "y", "yaw", "v", "beta", "roughness", "sigma", "stopped", "vibration")


def crossing_walkers(path: Path, rng: np.random.Generator, rate_per_100m: float, speed: float) -> list[Walker]:
    """Random pedestrians crossing ``path`` at about the time the robot gets there.

    Each walker starts 6–10 m to one side of a random point of the path, walks across to 8 m
    beyond it at 1.0–1.5 m/s, timed to reach the path within ±3 s of the robot's nominal
    passage; goal-seeking walkers side-step the robot when close.
    """
    length = path.length
    if length < 12.0 or rate_per_100m <= 0:
        return []
    count = int(rng.poisson(rate_per_100m * length / 100.0))
    walkers: list[Walker] = []
    for _ in range(count):
        s = float(rng.uniform(8.0, length - 3.0))
        px, py = path.point_at(s)
        h = path.heading_at(s)
        nx, ny = -math.sin(h), math.cos(h)
        side = 1.0 if rng.random() < 0.5 else -1.0
        offset = float(rng.uniform(6.0, 10.0))
        walk_speed = float(rng.uniform(1.0, 1.5))
        meet = s / speed + float(rng.uniform(-3.0, 3.0))
        start_time = max(0.0, meet - offset / walk_speed)
        start = (px + side * offset * nx, py + side * offset * ny)
        goal = (px - side * 8.0 * nx, py - side * 8.0 * ny)
        walkers.append(GoalSeekingWalker(start, goal, speed=walk_speed, start_time=start_time))
    return walkers


def drive(
    path: Path,
    rng: np.random.Generator,
    config: SimulationConfig | None = None,
    *,
    t0: float = 0.0,
    yaw: float | None = None,
    walkers: Sequence[Walker] = (),
    grade: tuple[float, float] = (0.0, 0.0),
    speed_efficiency: float | None = None,
) -> DriveLog:
    """Drive along ``path`` from rest to rest; the closed loop of one leg.

    Parameters
    ----------
    path
        What to follow (its roughness profile is the ground the VMM scans).
    rng
        The drive's generator (speed efficiency, scans, RANSAC, vibration).
    config
        Simulation settings.
    t0
        Clock time at the start, for the logs.
    yaw
        Initial heading; default: along the path's first segment.
    walkers
        Pedestrians around the path (their scripts use time since the drive's start).
    grade
        Ground slope seen by the LiDAR.
    speed_efficiency
        Fix the per-drive speed factor instead of drawing it.

    Returns
    -------
    DriveLog
        Duration, trace, events and pedestrian labels.

    Raises
    ------
    SimulationError
        When the robot is still not at the goal after the time limit.
    """
    cfg = config or SimulationConfig()
    p = cfg.vehicle
    dt = cfg.dt
    eta = float(rng.uniform(*cfg.speed_efficiency)) if speed_efficiency is None else float(speed_efficiency)
    x0, y0 = path.point_at(0.0)
    state = VehicleState(x0, y0, path.heading_at(0.0) if yaw is None else float(yaw), 0.0)
    length = path.length
    limit = cfg.timeout_factor * length / p.nav_speed + 60.0
    events: list[dict[str, Any]] = []
    ground = _GroundAhead(path, rng, cfg, grade, t0, events)
    peds = _PedestrianWatch(walkers, cfg, path, t0, events) if walkers else None
    cols: dict[str, list[float]] = {c: [] for c in _TRACE_COLUMNS if c != "vibration"}
    tau = 0.0
    s, seg = 0.0, 0
    k = 0
    while True:
        s, seg = path.project(state.x, state.y, seg)
        remaining = length - s
        if remaining <= 1e-3 or (remaining <= cfg.goal_tolerance and state.v <= _ARRIVAL_SPEED):
            break
        if tau > limit:
            raise SimulationError(
                f"drive along {'-'.join(path.nodes) or 'path'}: not at the goal after {tau:.0f} s "
                f"({length - s:.1f} m to go); blocked by a pedestrian?"
            )
        beta, rough = ground.at(s, tau)
        stopped = peds is not None and peds.observe(k, tau, dt, state, s)
        speed_limit = 0.0 if stopped else p.nav_speed * eta * beta
        v_target, yaw_rate = pure_pursuit(state, path, s, speed_limit, p, dt)
        step(state, v_target, yaw_rate, dt, p)
        tau += dt
        k += 1
        _record(cols, t0 + tau, state, beta, rough, path.sigma_at(s), stopped)
    trace = pd.DataFrame(cols)
    trace["stopped"] = trace["stopped"].astype(bool)
    trace["vibration"] = cfg.vibration.sample(trace["v"].to_numpy(), trace["sigma"].to_numpy(), rng)
    return DriveLog(
        t0=t0,
        duration=tau,
        final_yaw=state.yaw,
        trace=trace,
        events=events,
        labels=peds.labels if peds else [],
        speed_efficiency=eta,
    )


class _GroundAhead:
    """The VMM's β and roughness along a drive's path; logs a ``vmm`` event when β changes.

    The robot scans every metre; a scan depends on where on the path it is taken, not on the
    pose error, so all scans of the drive are drawn and assessed in one batch. The scan at s
    covers the cell [s + lookahead, s + lookahead + cell).
    """

    def __init__(
        self,
        path: Path,
        rng: np.random.Generator,
        cfg: SimulationConfig,
        grade: tuple[float, float],
        t0: float,
        events: list[dict[str, Any]],
    ) -> None:
        self.vmm, self.vp, self.t0, self.events = cfg.vmm, cfg.vmm_params, t0, events
        self.beta_prev = 1.0
        self.beta_of: list[float] = []
        self.rough_of: list[float] = []
        if cfg.vmm:
            vp = cfg.vmm_params
            cells_ahead = round(vp.lookahead / vp.cell_size)
            n_cells = math.floor(path.length / vp.cell_size) + 1
            positions = (np.arange(n_cells, dtype=np.float64) - cells_ahead) * vp.cell_size
            clouds = synthetic_scans(path, positions, rng, vp, grade=grade)
            rough_arr, beta_arr = VibrationMonitor(vp).assess_batch(clouds, rng)
            self.beta_of, self.rough_of = beta_arr.tolist(), rough_arr.tolist()

    def at(self, s: float, tau: float) -> tuple[float, float]:
        """``(β, roughness)`` at arc length ``s`` (``(1, nan)`` without the VMM), ``tau`` into the drive."""
        if not self.vmm:
            return 1.0, math.nan
        cell = min(math.floor(s / self.vp.cell_size), len(self.beta_of) - 1)
        beta, rough = self.beta_of[cell], self.rough_of[cell]
        if beta != self.beta_prev:
            self.events.append({"t": self.t0 + tau, "kind": "vmm", "detail": f"beta {self.beta_prev:g} -> {beta:g}"})
            self.beta_prev = beta
        return beta, rough


class _PedestrianWatch:
    """The pedestrian module during a drive: its events, labels and whether the robot must stop."""

    def __init__(
        self, walkers: Sequence[Walker], cfg: SimulationConfig, path: Path, t0: float, events: list[dict[str, Any]]
    ) -> None:
        self.module = PedestrianModule(walkers, classifier=cfg.classifier)
        self.obs_steps = max(1, round(self.module.observation_period / cfg.dt))
        self.path, self.horizon, self.t0, self.events = path, cfg.plan_horizon_m, t0, events
        self.labels: list[dict[str, Any]] = []
        self.planned: FloatArray | None = None
        self.stopped_before = False

    def observe(self, k: int, tau: float, dt: float, state: VehicleState, s: float) -> bool:
        """Step ``k`` (``tau`` into the drive, at arc length ``s``): update, log, and whether to stop."""
        if k % self.obs_steps == 0:
            self.planned = None
        if self.planned is None:

            def plan_ahead(at: float = s) -> FloatArray:
                planned = self.path.ahead(at, self.horizon)
                self.planned = planned
                return planned

            upd = self.module.update(tau, dt, (state.x, state.y), plan_ahead)
        else:
            upd = self.module.update(tau, dt, (state.x, state.y), self.planned)
        for ev in upd.events:
            self.events.append(
                {"t": self.t0 + ev.t, "kind": "vocalizer", "detail": f"walker {ev.walker} {ev.label}: {ev.message}"}
            )
        for walker, lab, clearance in upd.labels:
            wx, wy = self.module.walkers[walker].position()
            self.labels.append(
                {"t": self.t0 + tau + dt, "walker": walker, "label": lab, "clearance": clearance, "x": wx, "y": wy}
            )
        stopped = upd.stop
        if stopped != self.stopped_before:
            kind = "pedestrian_stop" if stopped else "pedestrian_resume"
            self.events.append({"t": self.t0 + tau, "kind": kind, "detail": f"at s = {s:.1f} m"})
            self.stopped_before = stopped
        return stopped


def _record(
    cols: dict[str, list[float]],
    t: float,
    state: VehicleState,
    beta: float,
    rough: float,
    sigma: float,
    stopped: bool,
) -> None:
    """Append one step to the trace columns."""
    cols["t"].append(t)
    cols["x"].append(state.x)
    cols["y"].append(state.y)
    cols["yaw"].append(state.yaw)
    cols["v"].append(state.v)
    cols["beta"].append(beta)
    cols["roughness"].append(rough)
    cols["sigma"].append(sigma)
    cols["stopped"].append(float(stopped))


_TRIP_COLUMNS = ("robot", "trip", "customers", "departure", "planned_departure", "return")

#: Columns of :attr:`Execution.replans`.
REPLAN_COLUMNS = (
    "t",
    "cause",
    "robot",
    "status",
    "customers",
    "accepted",
    "rejected",
    "solve_s",
    "promised_latency",
    "late_promised",
)


@dataclass(frozen=True, eq=False)
class Execution:
    """The outcome of executing missions.

    Attributes
    ----------
    stops
        One row per customer: robot, position, customer, node, ready, due, planned (worst-case)
        and nominal service start, arrival, waiting, service_start, violation, drop_s, departure.
    legs
        One row per drive: robot, origin, destination, length_m, travel_time, nominal,
        epsilon, deviation (actual − nominal), within_epsilon.
    trace
        Time series of every robot (t, x, y, yaw, v, beta, roughness, sigma, stopped,
        vibration, robot, leg).
    events
        Event log (t, robot, kind, detail): departures, arrivals, waits, drops, VMM changes,
        vocalizer, pedestrian stops.
    labels
        Pedestrian labels at every observation (t, robot, leg, walker, label, clearance, x, y).
    trips
        One row per trip driven: robot, trip, customers served, departure (actual),
        planned_departure, return (arrival back at the depot).
    replans
        One row per re-plan (:data:`REPLAN_COLUMNS`): when, why, the solver's status, the
        customers planned, orders accepted and rejected, solve time, promised latency and how
        many customers were already promised late.
    """

    stops: pd.DataFrame
    legs: pd.DataFrame
    trace: pd.DataFrame
    events: pd.DataFrame
    labels: pd.DataFrame
    trips: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=list(_TRIP_COLUMNS)))
    replans: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=list(REPLAN_COLUMNS)))

    @property
    def idle_time(self) -> float:
        """Total time spent waiting for windows to open, s."""
        return float(self.stops["waiting"].sum()) if len(self.stops) else 0.0

    @property
    def window_violations(self) -> int:
        """Number of customers served after their due time."""
        return int((self.stops["violation"] > 1e-9).sum()) if len(self.stops) else 0

    @property
    def total_latency(self) -> float:
        """Sum of the actual service starts, s."""
        return float(self.stops["service_start"].sum()) if len(self.stops) else 0.0

    @property
    def max_deviation_s(self) -> float:
        """Largest ``|actual − nominal|`` travel time over the legs, s."""
        return float(self.legs["deviation"].abs().max()) if len(self.legs) else 0.0

    def vibration_rms(self) -> float:
        """RMS of the vertical acceleration over the whole trace, m/s²."""
        vib = self.trace["vibration"].to_numpy()
        return float(np.sqrt(np.mean(vib**2))) if vib.size else 0.0


@dataclass(frozen=True, eq=False)
class TravelTimes:
    """The planner's calibrated travel times between map nodes: nominal and ``ε`` per arc.

    The closed loop compares every leg with these, and a re-plan takes the rows of the node a
    robot stands at from them.
    """

    nodes: tuple[str, ...]
    nominal: FloatArray
    epsilon: FloatArray

    @classmethod
    def of_instance(cls, site: SiteMap, data: ProblemData) -> TravelTimes:
        """The instance's matrices, its node labels read as the map's planner labels."""
        assert data.node_ids is not None
        nodes = tuple(site.node_of_label(int(label)) for label in data.node_ids)
        return cls(nodes, np.asarray(data.travel_time), np.asarray(data.epsilon))

    def _index(self, node: str) -> int:
        try:
            return self.nodes.index(node)
        except ValueError:
            raise SimulationError(f"travel times: node {node!r} was not calibrated ({', '.join(self.nodes)})") from None

    def arc(self, origin: str, destination: str) -> tuple[float, float]:
        """``(nominal, ε)`` of the drive from ``origin`` to ``destination`` (0 for the same node)."""
        if origin == destination:
            return 0.0, 0.0
        i, j = self._index(origin), self._index(destination)
        return float(self.nominal[i, j]), float(self.epsilon[i, j])

    def rows(self, origin: str, destinations: Sequence[str]) -> tuple[FloatArray, FloatArray]:
        """Nominal and ``ε`` rows from ``origin`` to every node of ``destinations``."""
        arcs = [self.arc(origin, d) for d in destinations]
        return np.array([a for a, _ in arcs]), np.array([e for _, e in arcs])


@dataclass(frozen=True)
class RobotState:
    """What a re-plan knows about one robot (times are the planner's worst-case estimates).

    Attributes
    ----------
    robot
        Vehicle index.
    node
        The map node the robot stands at, or is driving to (a committed stop).
    time
        When the robot is free there: after serving the customer of that node, or after
        reloading at the depot (worst case on the calibrated ``d̄ + ε``, never before now).
    at_depot
        Whether that node is the depot.
    onboard
        Parcels still on the conveyor after that stop, front first (empty at the depot, where
        the conveyor is packed again for the next trip).
    trips
        The trips left in its current mission after that stop (customer labels).
    """

    robot: int
    node: str
    time: float
    at_depot: bool
    onboard: tuple[int, ...]
    trips: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class Replan:
    """A controller's answer to a re-plan: new missions and the promises that come with them.

    Attributes
    ----------
    missions
        The new mission of every robot that has work (a robot without one goes home and stops).
    promised
        The new promised (worst-case) and nominal service start of every planned customer.
    """

    missions: Mapping[int, Mission]
    promised: Mapping[int, tuple[float, float]]


class Controller(Protocol):
    """What :func:`execute_missions` asks when it re-plans (see :mod:`robot_stack.replan`)."""

    def releases(self) -> Sequence[tuple[float, int]]:
        """``(time, customer)`` of every order released during execution, in time order."""
        ...

    def trigger(self, leg: Mapping[str, Any]) -> str | None:
        """Why the observed leg (an :attr:`Execution.legs` row) calls for a re-plan, or ``None``."""
        ...

    def replan(
        self, now: float, cause: str, robots: Sequence[RobotState], done: frozenset[int], log: list[dict[str, Any]]
    ) -> Replan | None:
        """New missions from the robots' states (``done``: customers served or being served)."""
        ...


def execute_missions(
    site: SiteMap,
    data: ProblemData,
    solution: Solution,
    missions: Sequence[Mission],
    parcels: Mapping[int, Parcel],
    *,
    seed: int = 0,
    config: SimulationConfig | None = None,
    travel: TravelTimes | None = None,
    controller: Controller | None = None,
) -> Execution:
    """Execute a plan's missions in closed loop and log what really happened.

    The robots' legs are simulated as events in global time order: a robot's next leg starts
    when it is done at its stop, and every arrival is an event, so a re-plan (asked of the
    ``controller``) sees every robot as it is at that moment. At the depot between two trips
    the robot reloads (``data.reload_time`` of its vehicle) and leaves no earlier than the
    trip's planned departure (:attr:`~robot_stack.mission.Mission.departures`).

    Parameters
    ----------
    site
        The map.
    data
        An instance holding every customer the missions may serve (windows, service and
        reload times); for the default ``travel``, its labels are the map's planner labels.
    solution
        The plan (its evaluation on ``data`` gives the promised service starts).
    missions
        :func:`~robot_stack.mission.build_missions` of the plan, one per robot.
    parcels
        The parcel of every customer (by planner label); loaded per trip, in delivery order.
    seed
        Seed of the execution's random streams.
    config
        Simulation settings (including heavier-than-calibrated disturbances).
    travel
        Calibrated nominal times and ``ε`` between map nodes (default: ``data``'s).
    controller
        Live re-planning (default none: the plan is executed as it is).

    Returns
    -------
    Execution
        Stops, legs, trace, events, pedestrian labels and re-plans.

    Raises
    ------
    UnloaderError
        When a trip's parcels do not fit on the conveyor.
    """
    cfg = config or SimulationConfig()
    plan = evaluate(data, solution)
    promised: dict[int, tuple[float, float]] = {}
    for route in plan.routes:
        for pos, c in enumerate(route.customers):
            promised[data.label(c)] = (float(route.service_start[pos]), float(route.nominal_service_start[pos]))
    loop = _Loop(site, data, travel or TravelTimes.of_instance(site, data), parcels, seed, cfg, controller, promised)
    loop.run(missions)
    out = loop.out
    event_frame = pd.DataFrame(out.events, columns=["t", "robot", "kind", "detail"]).sort_values(
        ["robot", "t"], kind="stable"
    )
    return Execution(
        stops=pd.DataFrame(out.stops),
        legs=pd.DataFrame(out.legs),
        trace=(
            pd.concat(out.traces, ignore_index=True) if out.traces else pd.DataFrame(columns=[*_TRACE_COLUMNS, "robot"])
        ),
        events=event_frame.reset_index(drop=True),
        labels=pd.DataFrame(out.labels, columns=["t", "robot", "leg", "walker", "label", "clearance", "x", "y"]),
        trips=pd.DataFrame(out.trips, columns=list(_TRIP_COLUMNS)),
        replans=pd.DataFrame(out.replans, columns=list(REPLAN_COLUMNS)),
    )


@dataclass
class _ExecutionLog:
    """Rows gathered while executing missions (the frames of :class:`Execution`)."""

    stops: list[dict[str, Any]] = field(default_factory=list)
    legs: list[dict[str, Any]] = field(default_factory=list)
    traces: list[pd.DataFrame] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    labels: list[dict[str, Any]] = field(default_factory=list)
    trips: list[dict[str, Any]] = field(default_factory=list)
    replans: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class _Robot:
    """The loop's view of one robot."""

    robot: int
    node: str
    conveyor: Conveyor
    legs: deque[Leg] = field(default_factory=deque)
    departures: list[float] = field(default_factory=list)
    trip: int = 0
    yaw: float | None = None
    leg_count: int = 0
    version: int = 0
    moving: Leg | None = None
    free_at: float = 0.0
    arrived_at: float = 0.0
    waiting_at_depot: bool = False
    open_trip: dict[str, Any] | None = None
    trip_served: list[int] = field(default_factory=list)
    stops: int = 0
    rng: np.random.Generator | None = None
    last_trace: pd.DataFrame | None = None

    def take(self, mission: Mission, depot: str) -> None:
        """Follow ``mission`` from its start (a trip already under way when it starts away, loaded)."""
        self.legs = deque(mission.legs())
        self.departures = list(mission.departures)
        underway = mission.start != depot and bool(self.legs) and self.legs[0].action == "unload"
        self.trip = 1 if underway else 0


class _Loop:
    """The event loop of :func:`execute_missions` (arrivals and departures in time order)."""

    def __init__(
        self,
        site: SiteMap,
        data: ProblemData,
        travel: TravelTimes,
        parcels: Mapping[int, Parcel],
        seed: int,
        cfg: SimulationConfig,
        controller: Controller | None,
        promised: dict[int, tuple[float, float]],
    ) -> None:
        self.site, self.data, self.travel, self.parcels = site, data, travel, parcels
        self.seed, self.cfg, self.controller, self.promised = seed, cfg, controller, promised
        self.depot = travel.nodes[0]
        self.out = _ExecutionLog()
        self.robots: dict[int, _Robot] = {}
        self.queue: list[tuple[float, int, str, int, int]] = []
        self.counter = itertools.count()
        self.done: set[int] = set()

    # ------------------------------------------------------------------ the loop
    def run(self, missions: Sequence[Mission]) -> None:
        for v in range(self.data.num_vehicles):
            self.robots[v] = _Robot(v, self.depot, Conveyor(self.cfg.conveyor))
        for mission in missions:
            if mission.robot not in self.robots:
                self.robots[mission.robot] = _Robot(mission.robot, self.depot, Conveyor(self.cfg.conveyor))
            missing = [c for c in mission.customers if c not in self.parcels]
            if missing:
                raise RobotStackError(f"robot {mission.robot}: no parcel given for customer(s) {missing}")
            bot = self.robots[mission.robot]
            bot.node = mission.start
            bot.take(mission, self.depot)
            if mission.start == self.depot:
                self._leave_depot(bot, 0.0)
            else:  # a robot starting away: the parcels of its current trip are on board
                bot.conveyor.load([self.parcels[c] for c in self._trip_customers(bot)])
                leave = mission.departures[0] if mission.departures else 0.0
                if bot.legs and bot.legs[0].action == "unload":
                    bot.open_trip = {"robot": bot.robot, "departure": leave, "planned_departure": leave}
                self._push(leave, "go", bot)
        releases = list(self.controller.releases()) if self.controller is not None else []
        for t, customer in releases:
            self._push(float(t), "release", None, customer)
        while self.queue:
            t, _, kind, robot, key = heapq.heappop(self.queue)
            if kind == "release":
                self._replan(t, "order", -1)
                continue
            bot = self.robots[robot]
            if key != bot.version:
                continue  # superseded by a re-plan
            if kind == "go":
                self._go(bot, t)
            else:
                self._arrive(bot, t)

    def _push(self, t: float, kind: str, bot: _Robot | None, key: int | None = None) -> None:
        robot = -1 if bot is None else bot.robot
        version = (key or 0) if bot is None else bot.version
        heapq.heappush(self.queue, (t, next(self.counter), kind, robot, version))

    # ------------------------------------------------------------------ one robot's steps
    def _trip_customers(self, bot: _Robot) -> list[int]:
        out = []
        for leg in bot.legs:
            if leg.action != "unload":
                break
            assert leg.customer is not None
            out.append(leg.customer)
        return out

    def _leave_depot(self, bot: _Robot, ready: float) -> None:
        """At the depot with legs left: load the next trip, leave at its planned departure (or ``ready``)."""
        bot.waiting_at_depot = False
        if not bot.legs:
            return
        customers = self._trip_customers(bot)
        missing = [c for c in customers if c not in self.parcels]
        if missing:
            raise RobotStackError(f"robot {bot.robot}: no parcel given for customer(s) {missing}")
        bot.conveyor = Conveyor(self.cfg.conveyor)  # packed again for this trip
        bot.conveyor.load([self.parcels[c] for c in customers])
        planned = bot.departures[bot.trip] if bot.trip < len(bot.departures) else ready
        leave = max(ready, planned)
        bot.trip += 1
        bot.waiting_at_depot = True
        bot.open_trip = {"robot": bot.robot, "departure": leave, "planned_departure": planned}
        kind = "reload" if ready > 0 else "load"
        detail = f"{len(customers)} parcels loaded, leaves at {leave:.1f} s"
        self.out.events.append({"t": ready, "robot": bot.robot, "kind": kind, "detail": detail})
        self._push(leave, "go", bot)

    def _go(self, bot: _Robot, t: float) -> None:
        """Start the robot's next leg at ``t`` (home, when a re-plan left it nothing to do)."""
        if not bot.legs:
            if bot.node == self.depot:
                return
            bot.legs.append(
                Leg(bot.node, self.depot, tuple(self.site.shortest_path(bot.node, self.depot)), None, "finish")
            )
        bot.waiting_at_depot = False
        leg = bot.legs.popleft()
        k = bot.leg_count
        bot.leg_count += 1
        if leg.customer is not None:
            self.done.add(leg.customer)  # committed: a re-plan from now on leaves it to this robot
        if leg.origin == self.depot and bot.open_trip is not None and bot.open_trip["departure"] <= t + 1e-9:
            self.out.events.append(
                {"t": t, "robot": bot.robot, "kind": "depart", "detail": f"{len(bot.conveyor.parcels)} parcels"}
            )
        duration = self._drive(bot, leg, k, t)
        bot.moving = leg
        bot.node = leg.destination
        nominal, eps = self.travel.arc(leg.origin, leg.destination)
        bot.free_at = self._free_after(bot, leg, t + nominal + eps)
        self._push(t + duration, "arrive", bot)

    def _drive(self, bot: _Robot, leg: Leg, k: int, t: float) -> float:
        """Simulate leg ``k`` of ``bot`` from ``t``: drive, disturbances, logs; returns its duration."""
        cfg = self.cfg
        robot = bot.robot
        rng = drive_rng(self.seed, STREAM_EXECUTION, robot, k)
        bot.rng = rng
        if leg.origin == leg.destination:
            self.out.legs.append(self._leg_row(robot, k, leg, 0.0, 0.0, 0, 1.0, 0.0, 0.0, 0.0))
            return 0.0
        path = self.site.path(leg.nodes)
        walkers: list[Walker] = (
            crossing_walkers(path, rng, cfg.crossing_rate_per_100m, cfg.vehicle.nav_speed) if cfg.pedestrians else []
        )
        blocked, crowd = cfg.disturbances.draw(drive_rng(self.seed, STREAM_DISTURBANCE, robot, k))
        start = t
        if blocked > 0:
            self.out.events.append({"t": t, "robot": robot, "kind": "blocked", "detail": f"waits {blocked:.1f} s"})
            start = t + blocked
        drive_cfg = cfg
        if crowd > 0:
            walkers = [*walkers, _crowd_walker(path, crowd, cfg)]
            drive_cfg = replace(cfg, timeout_factor=cfg.timeout_factor + crowd * cfg.vehicle.nav_speed / path.length)
            self.out.events.append({"t": t, "robot": robot, "kind": "crowd", "detail": f"about {crowd:.1f} s"})
        result = drive(path, rng, drive_cfg, t0=start, yaw=bot.yaw, walkers=walkers, grade=self.site.grade)
        stop_s = float(result.trace["stopped"].sum()) * cfg.dt if len(result.trace) else 0.0
        duration = start - t + result.duration
        row = self._leg_row(
            robot, k, leg, path.length, duration, len(walkers), result.speed_efficiency, blocked, crowd, stop_s
        )
        self.out.legs.append(row)
        if blocked > 0 and len(result.trace):
            self.out.traces.append(_stationary(result.trace.iloc[:1], robot, k, t - 1.0, start, cfg, rng))
        bot.last_trace = result.trace
        self.out.traces.append(result.trace.assign(robot=robot, leg=k))
        for ev in result.events:
            self.out.events.append({**ev, "robot": robot})
        for lab in result.labels:
            self.out.labels.append({**lab, "robot": robot, "leg": k})
        bot.yaw = result.final_yaw
        return duration

    def _free_after(self, bot: _Robot, leg: Leg, arrival: float) -> float:
        """When a robot arriving at ``arrival`` is free again at the leg's stop (planned times)."""
        d = self.data
        if leg.action == "unload":
            assert leg.customer is not None
            c = d.index_of(leg.customer)
            return max(arrival, float(d.ready[c])) + float(d.service_time[c])
        return arrival + float(d.reload_time[bot.robot])

    def _arrive(self, bot: _Robot, t: float) -> None:
        """The robot reaches the end of its leg: serve, reload or finish; re-plan if the leg calls for it."""
        leg = bot.moving
        assert leg is not None
        bot.moving = None
        bot.arrived_at = t
        robot = bot.robot
        self.out.events.append({"t": t, "robot": robot, "kind": "arrive", "detail": leg.destination})
        cause = self.controller.trigger(self._last_leg(robot)) if self.controller is not None else None
        if leg.action == "unload":
            assert leg.customer is not None
            done_at = self._serve(bot, leg, t)
            bot.trip_served.append(leg.customer)
            c = self.data.index_of(leg.customer)
            bot.free_at = max(t, float(self.data.ready[c])) + float(self.data.service_time[c])
            if cause is not None:
                self._replan(t, cause, robot)
            self._push(done_at, "go", bot)
            return
        # back at the depot: the trip ends
        reload = float(self.data.reload_time[robot])
        if bot.open_trip is not None and bot.trip_served:
            trip = len([r for r in self.out.trips if r["robot"] == robot])
            self.out.trips.append({**bot.open_trip, "trip": trip, "customers": list(bot.trip_served), "return": t})
        bot.open_trip = None
        bot.trip_served = []
        bot.free_at = t + reload
        if cause is not None and self._replan(t, cause, robot) and bot.legs:
            return  # the re-plan has loaded its next trip
        if bot.legs:
            self._leave_depot(bot, t + reload)
        else:
            self.out.events.append({"t": t, "robot": robot, "kind": "finish", "detail": leg.destination})

    def _last_leg(self, robot: int) -> dict[str, Any]:
        return next(row for row in reversed(self.out.legs) if row["robot"] == robot)

    def _serve(self, bot: _Robot, leg: Leg, arrival: float) -> float:
        """Wait for the customer's window, drop its parcel, log the stop; returns the departure time."""
        d = self.data
        robot = bot.robot
        customer = leg.customer
        assert customer is not None
        c = d.index_of(customer)
        ready, due = float(d.ready[c]), float(d.due[c])
        start = max(arrival, ready)
        if start > arrival:
            self.out.events.append({"t": arrival, "robot": robot, "kind": "wait", "detail": f"{start - arrival:.1f} s"})
        rng = bot.rng
        assert rng is not None  # the drive to this stop made it
        drop = bot.conveyor.drop(customer, rng)
        self.out.events.append({"t": start, "robot": robot, "kind": "unload", "detail": f"customer {customer}"})
        depart = start + drop
        planned, planned_nominal = self.promised.get(customer, (math.nan, math.nan))
        bot.stops += 1
        self.out.stops.append(
            {
                "robot": robot,
                "position": bot.stops,
                "customer": customer,
                "node": leg.destination,
                "ready": ready,
                "due": due,
                "planned_service_start": planned,
                "nominal_service_start": planned_nominal,
                "arrival": arrival,
                "waiting": start - arrival,
                "service_start": start,
                "violation": max(0.0, start - due),
                "drop_s": drop,
                "departure": depart,
            }
        )
        self.out.traces.append(_stationary(bot.last_trace, robot, bot.leg_count - 1, arrival, depart, self.cfg, rng))
        return depart

    def _leg_row(
        self,
        robot: int,
        k: int,
        leg: Leg,
        length: float,
        duration: float,
        pedestrians: int,
        efficiency: float,
        blocked: float,
        crowd: float,
        stop_s: float,
    ) -> dict[str, Any]:
        """The :attr:`Execution.legs` row of leg ``k``: its travel time against the nominal one and ``ε``."""
        nominal, eps = self.travel.arc(leg.origin, leg.destination)
        deviation = duration - nominal
        label = self._label
        return {
            "robot": robot,
            "leg": k,
            "origin": label(leg.origin),
            "destination": label(leg.destination),
            "length_m": length,
            "travel_time": duration,
            "nominal": nominal,
            "epsilon": eps,
            "deviation": deviation,
            "within_epsilon": abs(deviation) <= eps + 1e-9,
            "pedestrians": pedestrians,
            "speed_efficiency": efficiency,
            "blocked_s": blocked,
            "crowd_s": crowd,
            "stop_s": stop_s,
        }

    def _label(self, node: str) -> int:
        return self.site.label(node)

    # ------------------------------------------------------------------ re-planning
    def _state(self, bot: _Robot, now: float) -> RobotState:
        """The robot as a re-plan at ``now`` sees it."""
        leg = bot.moving
        onboard = [p.customer for p in bot.conveyor.parcels]
        if leg is not None and leg.action == "unload" and onboard and onboard[0] == leg.customer:
            onboard = onboard[1:]
        at_depot = bot.node == self.depot
        if at_depot:
            onboard = []
        trips: list[list[int]] = [[]]
        for other in bot.legs:
            if other.action == "unload":
                assert other.customer is not None
                trips[-1].append(other.customer)
            elif trips[-1]:
                trips.append([])
        return RobotState(
            robot=bot.robot,
            node=bot.node,
            time=max(now, bot.free_at),
            at_depot=at_depot,
            onboard=tuple(onboard),
            trips=tuple(tuple(t) for t in trips if t),
        )

    def _replan(self, now: float, cause: str, robot: int) -> bool:
        """Ask the controller for new missions at ``now``; whether it gave any."""
        assert self.controller is not None
        states = [self._state(self.robots[v], now) for v in sorted(self.robots)]
        log = self.out.replans
        size = len(log)
        answer = self.controller.replan(now, cause, states, frozenset(self.done), log)
        for row in log[size:]:
            row["robot"] = robot
        if answer is None:
            return False
        self.promised.update(answer.promised)
        for v, bot in self.robots.items():
            mission = answer.missions.get(v)
            if mission is None:
                bot.legs, bot.departures, bot.trip = deque(), [], 0
            else:
                bot.take(mission, self.depot)
            if bot.moving is None and bot.node == self.depot:
                bot.version += 1  # a pending departure is superseded
                bot.waiting_at_depot = False
                bot.open_trip = None
                bot.conveyor = Conveyor(self.cfg.conveyor)
                if bot.legs:
                    self._leave_depot(bot, max(now, bot.free_at))
        return True


def _crowd_walker(path: Path, stop_s: float, cfg: SimulationConfig) -> Walker:
    """A crowd standing on ``path`` halfway along it, leaving ``stop_s`` after the robot gets there."""
    s = min(max(path.length / 2.0, 3.0), max(path.length - 1.0, 0.0))
    px, py = path.point_at(s)
    h = path.heading_at(s)
    nx, ny = -math.sin(h), math.cos(h)
    leave = s / cfg.vehicle.nav_speed + 2.0 + stop_s
    return ScriptedWalker([(0.0, px, py), (leave, px, py), (leave + 3.0, px + 3.0 * nx, py + 3.0 * ny)])


def _stationary(
    trace: pd.DataFrame | None,
    robot: int,
    leg: int,
    start: float,
    end: float,
    cfg: SimulationConfig,
    rng: np.random.Generator,
) -> pd.DataFrame:
    """Trace rows (one per second) while the robot stands at a stop waiting or unloading."""
    times = np.arange(start, end, 1.0)[1:]
    last = trace.iloc[-1] if trace is not None and len(trace) else None
    n = times.size
    frame = pd.DataFrame(
        {
            "t": times,
            "x": np.full(n, last["x"] if last is not None else np.nan),
            "y": np.full(n, last["y"] if last is not None else np.nan),
            "yaw": np.full(n, last["yaw"] if last is not None else np.nan),
            "v": np.zeros(n),
            "beta": np.full(n, last["beta"] if last is not None else 1.0),
            "roughness": np.full(n, np.nan),
            "sigma": np.full(n, last["sigma"] if last is not None else 0.0),
            "stopped": np.zeros(n, dtype=bool),
        }
    )
    frame["vibration"] = cfg.vibration.sample(frame["v"].to_numpy(), frame["sigma"].to_numpy(), rng)
    return frame.assign(robot=robot, leg=leg)


@dataclass(frozen=True, eq=False)
class ScenarioResult:
    """A scripted pedestrian interaction, as the robot saw it."""

    scenario: PedestrianScenario
    phase_labels: tuple[str, ...]
    labels: pd.DataFrame
    events: pd.DataFrame
    duration: float
    delay_s: float

    @property
    def sequence(self) -> str:
        """The phase labels as initials, e.g. ``"G-B-R"``."""
        return "-".join(lab[0].upper() for lab in self.phase_labels)


def run_pedestrian_scenario(
    scenario: PedestrianScenario, *, seed: int = 0, config: SimulationConfig | None = None
) -> ScenarioResult:
    """Drive the scenario's straight path with its scripted walker and label each phase.

    The label of a phase is the most urgent label the classifier gave the walker at the
    observations within that phase. The delay is the drive's duration minus that of the same
    drive without the walker.
    """
    cfg = config or SimulationConfig(speed_efficiency=(1.0, 1.0))
    path = Path.straight(scenario.start, scenario.end, sigma=scenario.sigma)
    result = drive(path, drive_rng(seed, STREAM_SCENARIO, 0), cfg, walkers=[scenario.walker()], speed_efficiency=1.0)
    alone = drive(path, drive_rng(seed, STREAM_SCENARIO, 0), cfg, speed_efficiency=1.0)
    frame = pd.DataFrame(result.labels, columns=["t", "walker", "label", "clearance", "x", "y"])
    bounds = [*scenario.phase_starts, math.inf]
    phases = []
    for a, b in itertools.pairwise(bounds):
        seen = frame.loc[(frame["t"] >= a) & (frame["t"] < b), "label"].tolist()
        phases.append(most_urgent(seen))
    assert all(lab in LABELS for lab in phases)
    return ScenarioResult(
        scenario=scenario,
        phase_labels=tuple(phases),
        labels=frame,
        events=pd.DataFrame(result.events, columns=["t", "kind", "detail"]),
        duration=result.duration,
        delay_s=result.duration - alone.duration,
    )
