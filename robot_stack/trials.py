"""The seed's two field experiments, end to end in the simulator.

* :func:`run_field_trial` (seed E1–E3): five customers and one robot on the parking lot —
  calibrate the travel times with the field protocol, plan robustly with the calibrated
  nominal times and ``ε`` (box), turn the plan into a mission and execute it in closed loop.
* :func:`run_vmm_trial` (seed E4/E5): 50 m straight on the sandy strip with the VMM off and
  on, comparing trip time and vibration.

Both return plain data (DataFrames and a JSON-ready ``summary``); the CLI writes them out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path as FilePath
from typing import Any

import numpy as np
import pandas as pd

from rccvrptw import ProblemData, Result, solve
from rccvrptw.calibration import Calibration
from robot_stack.calibration import calibrate_site
from robot_stack.errors import RobotStackError
from robot_stack.map import BUNDLED_SITE, Path, SiteMap, load_site, load_site_map, load_site_model
from robot_stack.mission import Mission, build_missions
from robot_stack.simulator import (
    STREAM_VMM_TRIAL,
    DriveLog,
    Execution,
    SimulationConfig,
    drive,
    drive_rng,
    execute_missions,
)
from robot_stack.unloader import SERVICE_TIME_S, Parcel

__all__ = [
    "WINDOW_SETS",
    "FieldTrialResult",
    "FieldTrialSpec",
    "VMMTrialResult",
    "build_problem",
    "load_field_trial_spec",
    "run_field_trial",
    "run_vmm_trial",
]

#: Names of the time-window sets of the bundled field trial.
WINDOW_SETS = ("relaxed", "strict")


@dataclass(frozen=True)
class FieldTrialSpec:
    """Depot, customers, parcels and window sets of a field trial (from the site file)."""

    depot: str
    customers: tuple[str, ...]
    parcels: Mapping[str, tuple[float, float]]
    windows: Mapping[str, Mapping[str, tuple[float, float]]]


def load_field_trial_spec(path: str | FilePath | None = None) -> FieldTrialSpec:
    """The ``field_trial`` section of a site file (default: the bundled parking lot).

    Raises
    ------
    RobotStackError
        When the file has no ``field_trial`` section, or a :class:`~robot_stack.errors.MapError`
        naming the field path when the file is malformed (see :mod:`robot_stack.site_model`).
    """
    trial = load_site_model(path).field_trial
    if trial is None:
        source = BUNDLED_SITE if path is None else str(path)
        raise RobotStackError(f"{source}: no 'field_trial' section (depot, customers, parcels, windows)")
    return FieldTrialSpec(
        depot=trial.depot,
        customers=tuple(trial.customers),
        parcels={p.customer: (p.length_mm, p.mass_kg) for p in trial.parcels},
        windows={name: dict(ws) for name, ws in trial.windows.items()},
    )


def build_problem(
    site: SiteMap, spec: FieldTrialSpec, calibration: Calibration, windows: str, *, capacity_mm: float
) -> ProblemData:
    """The planner's instance: calibrated nominal times and ``ε``, the windows, 20 s service.

    Demands are parcel lengths (mm) and the capacity is the conveyor's belt length, so the
    plan respects what the unloader can carry.
    """
    if windows not in spec.windows:
        raise RobotStackError(f"windows {windows!r}: unknown; choose one of {', '.join(sorted(spec.windows))}")
    names = [spec.depot, *spec.customers]
    labels = [site.label(n) for n in names]
    nominal, epsilon = calibration.matrices_for(labels)
    ws = spec.windows[windows]
    ready = [0.0] + [ws[c][0] for c in spec.customers]
    due = [max(ws[c][1] for c in spec.customers)] + [ws[c][1] for c in spec.customers]
    service = [0.0] + [SERVICE_TIME_S] * len(spec.customers)
    demand = [0.0] + [spec.parcels[c][0] for c in spec.customers]
    return ProblemData(
        travel_time=nominal,
        epsilon=epsilon,
        ready=ready,
        due=due,
        service_time=service,
        demand=demand,
        capacity=capacity_mm,
        vehicles=1,
        node_ids=labels,
        coordinates=[site.position(n) for n in names],
        name=f"{site.name}-{windows}",
    )


@dataclass(frozen=True, eq=False)
class FieldTrialResult:
    """Everything a field trial produced."""

    site: SiteMap
    calibration: Calibration
    samples: pd.DataFrame
    data: ProblemData
    result: Result
    missions: list[Mission]
    execution: Execution
    summary: dict[str, Any]


def run_field_trial(
    *,
    seed: int = 0,
    windows: str = "relaxed",
    site_path: str | FilePath | None = None,
    config: SimulationConfig | None = None,
    repetitions: int = 10,
) -> FieldTrialResult:
    """Calibrate → plan robust → execute, on the parking lot with five customers and one robot.

    Parameters
    ----------
    seed
        Seed of every random stream (calibration drives and execution use separate streams).
    windows
        Window set of the site file (``"relaxed"`` or ``"strict"`` for the bundled site).
    site_path
        Another site file with a ``field_trial`` section.
    config
        Simulation settings (defaults: VMM on, random crossing pedestrians).
    repetitions
        Calibration drives per edge and direction (10 in the seed's protocol).

    Returns
    -------
    FieldTrialResult
        Calibration, instance, plan, mission, execution and the summary.

    Raises
    ------
    RobotStackError
        Unknown window set, or no plan keeps every window in the worst case.
    """
    cfg = config or SimulationConfig()
    site = load_site_map(site_path)
    spec = load_field_trial_spec(site_path)
    if windows not in spec.windows:
        raise RobotStackError(f"windows {windows!r}: unknown; choose one of {', '.join(sorted(spec.windows))}")
    nodes = [spec.depot, *spec.customers]
    calibration, samples = calibrate_site(site, nodes, repetitions=repetitions, seed=seed, config=cfg)
    data = build_problem(site, spec, calibration, windows, capacity_mm=cfg.conveyor.belt_length_mm)
    result = solve(data, "enumerate")
    if result.solution is None or not result.is_feasible():
        raise RobotStackError(
            f"windows {windows!r}: no plan keeps every window under the calibrated deviations ({result.message}); "
            "widen the windows"
        )
    missions = build_missions(site, data, result.solution)
    parcels = {site.label(c): Parcel(site.label(c), *spec.parcels[c]) for c in spec.customers}
    execution = execute_missions(site, data, result.solution, missions, parcels, seed=seed, config=cfg)
    summary = _field_summary(seed, windows, data, result, calibration, samples, execution)
    return FieldTrialResult(site, calibration, samples, data, result, missions, execution, summary)


def _field_summary(
    seed: int,
    windows: str,
    data: ProblemData,
    result: Result,
    calibration: Calibration,
    samples: pd.DataFrame,
    execution: Execution,
) -> dict[str, Any]:
    ev = result.evaluation
    assert ev is not None
    stops = execution.stops
    legs = execution.legs
    events = execution.events
    served = legs[legs["destination"] != data.label(0)]
    return {
        "seed": seed,
        "windows": windows,
        "customers": len(stops),
        "route": result.routes,
        "window_violations": execution.window_violations,
        "idle_time": execution.idle_time,
        "total_latency": execution.total_latency,
        "max_deviation_s": execution.max_deviation_s,
        "max_deviation_served_legs_s": float(served["deviation"].abs().max()) if len(served) else 0.0,
        "deviations_within_epsilon": bool(legs["within_epsilon"].all()),
        "legs_within_epsilon": int(legs["within_epsilon"].sum()),
        "num_legs": len(legs),
        "max_epsilon_s": float(np.max(data.epsilon)),
        "planned_total_latency": float(ev.total_latency),
        "planned_nominal_total_latency": float(ev.nominal_total_latency),
        "planned_idle_time": float(ev.idle_time),
        "calibration_drives": len(samples),
        "pedestrian_stops": int((events["kind"] == "pedestrian_stop").sum()),
        "vocalizer_events": int((events["kind"] == "vocalizer").sum()),
        "vibration_rms": execution.vibration_rms(),
        "stops": [
            {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}
            for row in stops[
                ["customer", "ready", "due", "planned_service_start", "arrival", "waiting", "service_start"]
            ].to_dict("records")
        ],
        "legs": [
            {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}
            for row in legs[["origin", "destination", "nominal", "epsilon", "travel_time", "deviation"]].to_dict(
                "records"
            )
        ],
    }


@dataclass(frozen=True, eq=False)
class VMMTrialResult:
    """The two drives of the VMM trial and their comparison."""

    path: Path
    off: DriveLog
    on: DriveLog
    summary: dict[str, Any]


def _rms(values: pd.Series | np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.asarray(values) ** 2))) if len(values) else 0.0


def run_vmm_trial(
    *,
    seed: int = 0,
    length_m: float = 50.0,
    site_path: str | FilePath | None = None,
    config: SimulationConfig | None = None,
) -> VMMTrialResult:
    """Drive ``length_m`` straight on the sandy strip with the VMM off, then on.

    Both drives use the same random stream (same speed efficiency, same vibration noise), so
    the difference is the VMM's. No pedestrians.

    Parameters
    ----------
    seed
        Seed of the drives' random stream.
    length_m
        Length of the test drive, at most the strip's length.
    site_path
        Another site file with a ``vmm_trial`` section (``start`` and ``end`` nodes).
    config
        Simulation settings (``vmm`` is set per drive).

    Returns
    -------
    VMMTrialResult
        The two drive logs and the summary (``time_off_s``, ``time_on_s``, ``vibration_off``,
        ``vibration_on`` as RMS vertical acceleration in m/s², and more).
    """
    cfg = config or SimulationConfig()
    site = load_site_map(site_path)
    raw = load_site(site_path)
    try:
        start, end = str(raw["vmm_trial"]["start"]), str(raw["vmm_trial"]["end"])
    except (KeyError, TypeError) as exc:
        raise RobotStackError("site file: missing 'vmm_trial' section with 'start' and 'end' nodes") from exc
    strip = site.route_path(start, end)
    if not (math.isfinite(length_m) and 2.0 < length_m <= strip.length + 1e-9):
        raise RobotStackError(f"length_m: must be in (2, {strip.length:g}] m (the strip's length), got {length_m!r}")
    x0, y0 = strip.point_at(0.0)
    x1, y1 = strip.point_at(length_m)
    path = Path(points=np.array([[x0, y0], [x1, y1]]), nodes=(start, end), breaks=strip.breaks, sigma=strip.sigma)
    logs = {}
    for vmm in (False, True):
        run_cfg = replace(cfg, vmm=vmm, pedestrians=False)
        logs[vmm] = drive(path, drive_rng(seed, STREAM_VMM_TRIAL, 0), run_cfg, grade=site.grade)
    off, on = logs[False], logs[True]
    vib_off, vib_on = _rms(off.trace["vibration"]), _rms(on.trace["vibration"])
    summary = {
        "seed": seed,
        "length_m": float(length_m),
        "surface_sigma_m": float(np.mean(path.sigma_between(np.linspace(0, length_m, 101)))),
        "time_off_s": off.duration,
        "time_on_s": on.duration,
        "slowdown": on.duration / off.duration,
        "vibration_off": vib_off,
        "vibration_on": vib_on,
        "vibration_reduction": 1.0 - vib_on / vib_off if vib_off > 0 else 0.0,
        "mean_roughness_m": float(np.nanmean(on.trace["roughness"])),
        "beta_on": sorted({float(b) for b in on.trace["beta"]}),
        "mean_speed_off": length_m / off.duration,
        "mean_speed_on": length_m / on.duration,
    }
    return VMMTrialResult(path=path, off=off, on=on, summary=summary)
