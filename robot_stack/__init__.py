"""robot_stack: routes to missions and a closed-loop simulation of the delivery robot.

A deterministic simulation of the seed paper's field system, a Segway RMP 440 delivering
parcels: a site map whose shortest paths give the planner's travel times, missions built
from rccvrptw plans, a kinematic vehicle with pure pursuit, the vibration monitoring module
(RANSAC ground plane, roughness, speed factor β), pedestrian prediction and classification
with a vocalizer, the conveyor unloader, the calibration loop of the seed's field protocol,
and the two field trials. ``robot_stack`` imports ``rccvrptw``, never the reverse.
"""

from robot_stack.calibration import calibrate_site, drive_every_edge
from robot_stack.errors import MapError, RobotStackError, SimulationError, UnloaderError
from robot_stack.map import Path, SiteMap, load_site_map, load_site_model
from robot_stack.mission import (
    Mission,
    Waypoint,
    build_missions,
    mission_from_ros_yaml,
    mission_to_ros_yaml,
    missions_to_json,
)
from robot_stack.pedestrians import (
    SCENARIOS,
    ConstantVelocityPredictor,
    GoalSeekingWalker,
    PedestrianClassifier,
    PedestrianModule,
    PedestrianScenario,
    Predictor,
    ScriptedWalker,
)
from robot_stack.simulator import (
    DriveLog,
    Execution,
    ScenarioResult,
    SimulationConfig,
    drive,
    drive_rng,
    execute_missions,
    run_pedestrian_scenario,
)
from robot_stack.trials import FieldTrialResult, VMMTrialResult, run_field_trial, run_vmm_trial
from robot_stack.unloader import SERVICE_TIME_S, Conveyor, ConveyorParams, Parcel
from robot_stack.vehicle import VehicleParams, VehicleState
from robot_stack.vmm import VibrationModel, VibrationMonitor, VMMParams, beta_for_roughness, fit_plane_ransac

__all__ = [
    "SCENARIOS",
    "SERVICE_TIME_S",
    "ConstantVelocityPredictor",
    "Conveyor",
    "ConveyorParams",
    "DriveLog",
    "Execution",
    "FieldTrialResult",
    "GoalSeekingWalker",
    "MapError",
    "Mission",
    "Parcel",
    "Path",
    "PedestrianClassifier",
    "PedestrianModule",
    "PedestrianScenario",
    "Predictor",
    "RobotStackError",
    "ScenarioResult",
    "ScriptedWalker",
    "SimulationConfig",
    "SimulationError",
    "SiteMap",
    "UnloaderError",
    "VMMParams",
    "VMMTrialResult",
    "VehicleParams",
    "VehicleState",
    "VibrationModel",
    "VibrationMonitor",
    "Waypoint",
    "beta_for_roughness",
    "build_missions",
    "calibrate_site",
    "drive",
    "drive_every_edge",
    "drive_rng",
    "execute_missions",
    "fit_plane_ransac",
    "load_site_map",
    "load_site_model",
    "mission_from_ros_yaml",
    "mission_to_ros_yaml",
    "missions_to_json",
    "run_field_trial",
    "run_pedestrian_scenario",
    "run_vmm_trial",
]
