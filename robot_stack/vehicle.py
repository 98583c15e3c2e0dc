"""Kinematic model of the Segway RMP 440 and a pure-pursuit path follower.

The RMP 440 is a skid-steer platform: it can drive forward with a bounded yaw rate and turn
in place. Here it is a unicycle ``(x, y, yaw, v)`` with acceleration, deceleration and
yaw-rate limits. Navigation is capped at 1.2 m/s (the seed's setting), far below the
platform's 29 km/h top speed. Path following is pure pursuit: steer along the arc through a
look-ahead point on the path, turn in place when that point lies far off the heading, and
slow down so as to stop at the goal.

References
----------
R. C. Coulter, "Implementation of the pure pursuit path tracking algorithm",
CMU-RI-TR-92-01, 1992.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot_stack.errors import RobotStackError
from robot_stack.map import Path

__all__ = ["VehicleParams", "VehicleState", "pure_pursuit", "step"]


@dataclass(frozen=True)
class VehicleParams:
    """Limits of the RMP 440 (the seed paper's speeds and payload, `docs/robot_stack.md`; the rest are assumptions).

    Attributes
    ----------
    top_speed
        Platform top speed, m/s (29 km/h).
    nav_speed
        Navigation speed cap, m/s (1.2 m/s in the seed's field trials).
    max_accel, max_decel
        Longitudinal limits, m/s².
    max_yaw_rate
        Yaw-rate limit, rad/s (also the turn-in-place rate).
    lookahead
        Pure-pursuit look-ahead distance, m.
    turn_in_place
        Heading error (rad) above which the robot stops and rotates on the spot.
    radius
        Radius of a disk covering the footprint, m (used for pedestrian clearance).
    payload_kg
        Rated payload, kg.
    """

    top_speed: float = 29.0 / 3.6
    nav_speed: float = 1.2
    max_accel: float = 1.0
    max_decel: float = 1.5
    max_yaw_rate: float = 1.0
    lookahead: float = 1.5
    turn_in_place: float = 0.8
    radius: float = 0.6
    payload_kg: float = 100.0

    def __post_init__(self) -> None:
        for name in ("top_speed", "nav_speed", "max_accel", "max_decel", "max_yaw_rate", "lookahead", "payload_kg"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise RobotStackError(f"VehicleParams.{name}: must be a positive number, got {value!r}")
        if self.nav_speed > self.top_speed:
            raise RobotStackError(
                f"VehicleParams.nav_speed: {self.nav_speed:g} m/s exceeds the top speed {self.top_speed:g} m/s"
            )
        if not 0 < self.turn_in_place <= math.pi:
            raise RobotStackError(f"VehicleParams.turn_in_place: must be in (0, pi] rad, got {self.turn_in_place!r}")
        if self.radius < 0:
            raise RobotStackError(f"VehicleParams.radius: must be non-negative, got {self.radius!r}")


@dataclass
class VehicleState:
    """Pose and forward speed of the robot (mutable: the simulator steps it in place)."""

    x: float
    y: float
    yaw: float
    v: float = 0.0


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def pure_pursuit(
    state: VehicleState, path: Path, s: float, speed_limit: float, params: VehicleParams, dt: float = 0.0
) -> tuple[float, float]:
    """Target speed and yaw rate to follow ``path`` from arc length ``s``.

    Parameters
    ----------
    state
        Current pose and speed.
    path
        The path being followed.
    s
        The robot's progress along ``path`` (arc length of its projection).
    speed_limit
        Speed allowed by the other modules (cap × β, 0 to stop for a pedestrian).
    params
        Vehicle limits.
    dt
        Control period (s): braking plans from where the robot will be after this step.

    Returns
    -------
    tuple of float
        ``(v_target, yaw_rate)``; ``v_target`` already respects the braking distance to the
        goal and the yaw-rate limit on curved arcs.
    """
    remaining = path.length - s
    lx, ly = path.point_at(s + params.lookahead)
    alpha = _wrap(math.atan2(ly - state.y, lx - state.x) - state.yaw)
    # Brake on a profile at 80 % of the deceleration limit, from where the robot will be after
    # this step: the margin lets the discrete controller stop at the goal, not beyond it.
    brake = math.sqrt(1.6 * params.max_decel * max(remaining - state.v * dt, 0.0))
    v_target = min(speed_limit, params.nav_speed, params.top_speed, max(brake, 0.05 if speed_limit > 0 else 0.0))
    if abs(alpha) > params.turn_in_place:
        return 0.0, math.copysign(params.max_yaw_rate, alpha)
    dist = max(math.hypot(lx - state.x, ly - state.y), 1e-6)
    curvature = 2.0 * math.sin(alpha) / dist
    if abs(curvature) > 1e-9:
        v_target = min(v_target, params.max_yaw_rate / abs(curvature))
    yaw_rate = max(-params.max_yaw_rate, min(params.max_yaw_rate, max(state.v, 0.05) * curvature))
    return v_target, yaw_rate


def step(state: VehicleState, v_target: float, yaw_rate: float, dt: float, params: VehicleParams) -> None:
    """Advance the unicycle by ``dt`` seconds under the acceleration and yaw-rate limits."""
    dv = v_target - state.v
    dv = min(max(dv, -params.max_decel * dt), params.max_accel * dt)
    v_new = max(state.v + dv, 0.0)
    v_mean = 0.5 * (state.v + v_new)
    yaw_rate = min(max(yaw_rate, -params.max_yaw_rate), params.max_yaw_rate)
    yaw_mid = state.yaw + 0.5 * yaw_rate * dt
    state.x += v_mean * math.cos(yaw_mid) * dt
    state.y += v_mean * math.sin(yaw_mid) * dt
    state.yaw = _wrap(state.yaw + yaw_rate * dt)
    state.v = v_new
