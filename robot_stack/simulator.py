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

import itertools
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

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
    Walker,
    most_urgent,
)
from robot_stack.unloader import Conveyor, ConveyorParams, Parcel
from robot_stack.vehicle import VehicleParams, VehicleState, pure_pursuit, step
from robot_stack.vmm import VibrationModel, VibrationMonitor, VMMParams, synthetic_scans

__all__ = [
    "DriveLog",
    "Execution",
    "ScenarioResult",
    "SimulationConfig",
    "crossing_walkers",
    "drive",
    "drive_rng",
    "execute_missions",
    "run_pedestrian_scenario",
]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Stream numbers of the seeded generators (calibration drives, plan execution, scenarios).
STREAM_CALIBRATION, STREAM_EXECUTION, STREAM_SCENARIO, STREAM_VMM_TRIAL = 1, 2, 3, 4


def drive_rng(seed: int, stream: int, *key: int) -> np.random.Generator:
    """The generator of one drive: a function of ``(seed, stream, *key)`` only."""
    return np.random.default_rng([int(seed), int(stream), *(int(k) for k in key)])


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
    """

    stops: pd.DataFrame
    legs: pd.DataFrame
    trace: pd.DataFrame
    events: pd.DataFrame
    labels: pd.DataFrame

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


def execute_missions(
    site: SiteMap,
    data: ProblemData,
    solution: Solution,
    missions: Sequence[Mission],
    parcels: Mapping[int, Parcel],
    *,
    seed: int = 0,
    config: SimulationConfig | None = None,
) -> Execution:
    """Execute a plan's missions in closed loop and log what really happened.

    Parameters
    ----------
    site
        The map.
    data
        The instance the plan was made for (windows, nominal travel times, ε).
    solution
        The plan (its evaluation gives the promised service starts).
    missions
        :func:`~robot_stack.mission.build_missions` of the plan, one per robot.
    parcels
        The parcel of every customer (by planner label); loaded in delivery order.
    seed
        Seed of the execution's random streams.
    config
        Simulation settings.

    Returns
    -------
    Execution
        Stops, legs, trace, events and pedestrian labels.

    Raises
    ------
    UnloaderError
        When a robot's parcels do not fit on the conveyor.
    """
    cfg = config or SimulationConfig()
    plan = evaluate(data, solution)
    promised: dict[int, tuple[float, float]] = {}
    for route in plan.routes:
        for pos, c in enumerate(route.customers):
            promised[data.label(c)] = (float(route.service_start[pos]), float(route.nominal_service_start[pos]))
    out = _ExecutionLog()
    for mission in missions:
        _execute_mission(site, data, mission, parcels, promised, seed, cfg, out)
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
    )


@dataclass
class _ExecutionLog:
    """Rows gathered while executing missions (the frames of :class:`Execution`)."""

    stops: list[dict[str, Any]] = field(default_factory=list)
    legs: list[dict[str, Any]] = field(default_factory=list)
    traces: list[pd.DataFrame] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    labels: list[dict[str, Any]] = field(default_factory=list)


def _execute_mission(
    site: SiteMap,
    data: ProblemData,
    mission: Mission,
    parcels: Mapping[int, Parcel],
    promised: Mapping[int, tuple[float, float]],
    seed: int,
    cfg: SimulationConfig,
    out: _ExecutionLog,
) -> None:
    """Drive one robot's legs in turn, serving its customers; append what happened to ``out``."""
    robot = mission.robot
    conveyor = Conveyor(cfg.conveyor)
    missing = [c for c in mission.customers if c not in parcels]
    if missing:
        raise RobotStackError(f"robot {robot}: no parcel given for customer(s) {missing}")
    conveyor.load([parcels[c] for c in mission.customers])
    t = 0.0
    yaw: float | None = None
    out.events.append({"t": 0.0, "robot": robot, "kind": "depart", "detail": f"{len(mission.customers)} parcels"})
    for k, leg in enumerate(mission.legs()):
        path = site.path(leg.nodes)
        rng = drive_rng(seed, STREAM_EXECUTION, robot, k)
        walkers = (
            crossing_walkers(path, rng, cfg.crossing_rate_per_100m, cfg.vehicle.nav_speed) if cfg.pedestrians else []
        )
        result = drive(path, rng, cfg, t0=t, yaw=yaw, walkers=walkers, grade=site.grade)
        arrival = t + result.duration
        out.legs.append(_leg_row(site, data, robot, k, leg, path, result, len(walkers)))
        out.traces.append(result.trace.assign(robot=robot, leg=k))
        for ev in result.events:
            out.events.append({**ev, "robot": robot})
        for row in result.labels:
            out.labels.append({**row, "robot": robot, "leg": k})
        out.events.append({"t": arrival, "robot": robot, "kind": "arrive", "detail": leg.destination})
        t = arrival
        yaw = result.final_yaw
        if leg.customer is None:
            continue
        t = _serve(data, robot, leg.customer, leg.destination, arrival, conveyor, promised, rng, out)
        out.traces.append(_stationary(result.trace, robot, k, arrival, t, cfg, rng))
    out.events.append({"t": t, "robot": robot, "kind": "finish", "detail": mission.start})


def _leg_row(
    site: SiteMap, data: ProblemData, robot: int, k: int, leg: Leg, path: Path, result: DriveLog, pedestrians: int
) -> dict[str, Any]:
    """The :attr:`Execution.legs` row of leg ``k``: its travel time against the nominal one and ``ε``."""
    i = data.index_of(site.label(leg.origin))
    j = data.index_of(site.label(leg.destination))
    nominal = float(data.travel_time[i, j])
    eps = float(data.epsilon[i, j])
    deviation = result.duration - nominal
    return {
        "robot": robot,
        "leg": k,
        "origin": site.label(leg.origin),
        "destination": site.label(leg.destination),
        "length_m": path.length,
        "travel_time": result.duration,
        "nominal": nominal,
        "epsilon": eps,
        "deviation": deviation,
        "within_epsilon": abs(deviation) <= eps + 1e-9,
        "pedestrians": pedestrians,
        "speed_efficiency": result.speed_efficiency,
    }


def _serve(
    data: ProblemData,
    robot: int,
    customer: int,
    node: str,
    arrival: float,
    conveyor: Conveyor,
    promised: Mapping[int, tuple[float, float]],
    rng: np.random.Generator,
    out: _ExecutionLog,
) -> float:
    """Wait for ``customer``'s window, drop its parcel, log the stop; returns the departure time."""
    c = data.index_of(customer)
    ready, due = float(data.ready[c]), float(data.due[c])
    start = max(arrival, ready)
    if start > arrival:
        out.events.append({"t": arrival, "robot": robot, "kind": "wait", "detail": f"{start - arrival:.1f} s"})
    drop = conveyor.drop(customer, rng)
    out.events.append({"t": start, "robot": robot, "kind": "unload", "detail": f"customer {customer}"})
    depart = start + drop
    planned, planned_nominal = promised[customer]
    out.stops.append(
        {
            "robot": robot,
            "position": len([s for s in out.stops if s["robot"] == robot]) + 1,
            "customer": customer,
            "node": node,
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
    return depart


def _stationary(
    trace: pd.DataFrame, robot: int, leg: int, start: float, end: float, cfg: SimulationConfig, rng: np.random.Generator
) -> pd.DataFrame:
    """Trace rows (one per second) while the robot stands at a stop waiting or unloading."""
    times = np.arange(start, end, 1.0)[1:]
    last = trace.iloc[-1] if len(trace) else None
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
