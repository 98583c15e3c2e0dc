"""Pedestrian safety: trajectory prediction, the seed's three classes, and the vocalizer.

The robot observes each pedestrian within the detection range (20 m) every 0.4 s. From the
last 8 positions a predictor forecasts the next 12 (the usual 3.2 s → 4.8 s protocol of
trajectory prediction). The classifier then labels the pedestrian:

* **red** when closer than 0.5 m to the robot's footprint,
* **blue** when the predicted path meets the robot's planned path (comes within the obstacle
  inflation, 1 m, of it),
* **green** otherwise.

The vocalizer speaks when a pedestrian turns blue or red; the simulator stops the robot while
any pedestrian is red, which is how pedestrians delay deliveries.

Walkers are either scripted (positions interpolated between keyframes) or goal-seeking
(straight to a goal, side-stepping the robot).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from robot_stack.errors import RobotStackError

__all__ = [
    "BLUE",
    "GREEN",
    "LABELS",
    "RED",
    "SCENARIOS",
    "ConstantVelocityPredictor",
    "GoalSeekingWalker",
    "PedestrianClassifier",
    "PedestrianModule",
    "PedestrianScenario",
    "PedestrianUpdate",
    "Predictor",
    "ScriptedWalker",
    "VocalizerEvent",
    "Walker",
    "most_urgent",
    "path_distance",
]

FloatArray = NDArray[np.float64]

GREEN, BLUE, RED = "green", "blue", "red"
#: Labels from least to most urgent.
LABELS: tuple[str, ...] = (GREEN, BLUE, RED)

#: Observed and predicted positions of the prediction protocol.
OBSERVED, PREDICTED = 8, 12


def most_urgent(labels: Sequence[str]) -> str:
    """The most urgent of ``labels`` (red > blue > green); green for an empty sequence."""
    return max(labels, key=LABELS.index, default=GREEN)


@runtime_checkable
class Predictor(Protocol):
    """Forecasts a pedestrian's next positions from the observed ones.

    ``observed`` is ``(8, 2)``, oldest first, sampled every ``dt`` seconds; the result is the
    ``(12, 2)`` positions at ``dt, 2 dt, ..., 12 dt`` after the last observation.
    """

    def __call__(self, observed: FloatArray, dt: float) -> FloatArray: ...


@dataclass(frozen=True)
class ConstantVelocityPredictor:
    """Extrapolates the mean velocity over the last ``window`` observation intervals.

    A surprisingly strong baseline for short horizons (Schöller et al., "What the constant
    velocity model can teach us about pedestrian motion prediction", RA-L 2020).
    """

    window: int = 2
    horizon: int = PREDICTED

    def __post_init__(self) -> None:
        if not 1 <= self.window < OBSERVED:
            raise RobotStackError(f"ConstantVelocityPredictor.window: must be in 1..{OBSERVED - 1}, got {self.window}")
        if self.horizon < 1:
            raise RobotStackError(f"ConstantVelocityPredictor.horizon: must be >= 1, got {self.horizon}")

    def __call__(self, observed: FloatArray, dt: float) -> FloatArray:
        """Predicted ``(horizon, 2)`` positions."""
        obs = np.asarray(observed, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] != 2 or obs.shape[0] < 2:
            raise RobotStackError(f"predictor: expected (k, 2) observed positions with k >= 2, got {obs.shape}")
        w = min(self.window, obs.shape[0] - 1)
        velocity = (obs[-1] - obs[-1 - w]) / (w * dt)
        steps = np.arange(1, self.horizon + 1, dtype=np.float64)[:, None]
        return np.asarray(obs[-1] + steps * dt * velocity)


def path_distance(points: FloatArray, polyline: FloatArray) -> float:
    """Smallest distance from any of ``points`` ``(P, 2)`` to the segments of ``polyline`` ``(M, 2)``."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    line = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    if line.shape[0] == 1:
        return float(np.min(np.hypot(*(pts - line[0]).T)))
    a, b = line[:-1], line[1:]
    ab = b - a
    denom = np.maximum((ab**2).sum(axis=1), 1e-18)
    t = np.clip(((pts[:, None, :] - a[None]) * ab[None]).sum(axis=2) / denom[None], 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return float(np.min(np.hypot(*(pts[:, None, :] - closest).transpose(2, 0, 1))))


@dataclass(frozen=True)
class PedestrianClassifier:
    """The seed's rules (`docs/robot_stack.md`).

    Attributes
    ----------
    red_distance
        Clearance (m) between pedestrian and footprint below which the label is red.
    meet_distance
        A predicted path "meets" the planned path when it comes this close (m): the
        obstacle inflation of the navigation stack.
    robot_radius
        Radius of the robot's footprint disk (m); clearance = centre distance − radius.
    detection_range
        Pedestrians farther than this (m) are not tracked.
    """

    red_distance: float = 0.5
    meet_distance: float = 1.0
    robot_radius: float = 0.6
    detection_range: float = 20.0

    def __post_init__(self) -> None:
        for name in ("red_distance", "meet_distance", "detection_range"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise RobotStackError(f"PedestrianClassifier.{name}: must be a positive number, got {value!r}")
        if self.robot_radius < 0:
            raise RobotStackError(f"PedestrianClassifier.robot_radius: must be non-negative, got {self.robot_radius!r}")

    def clearance(self, robot_xy: Sequence[float], pedestrian_xy: Sequence[float]) -> float:
        """Distance (m) from the pedestrian to the robot's footprint."""
        return math.dist(robot_xy, pedestrian_xy) - self.robot_radius

    def classify(
        self,
        robot_xy: Sequence[float],
        planned_path: FloatArray,
        pedestrian_xy: Sequence[float],
        predicted: FloatArray | None,
    ) -> str:
        """Label a pedestrian red, blue or green.

        Parameters
        ----------
        robot_xy
            Robot position.
        planned_path
            ``(M, 2)`` the robot's planned path ahead, starting at the robot.
        pedestrian_xy
            The pedestrian's current position.
        predicted
            ``(12, 2)`` predicted positions, or ``None`` before enough observations exist
            (then only the red rule can fire).
        """
        if self.clearance(robot_xy, pedestrian_xy) < self.red_distance:
            return RED
        if predicted is not None:
            forecast = np.vstack([np.asarray(pedestrian_xy, dtype=np.float64)[None], predicted])
            if self.meets(forecast, planned_path):
                return BLUE
        return GREEN

    def meets(self, forecast: FloatArray, planned_path: FloatArray) -> bool:
        """Whether a forecast ``(P, 2)`` comes within ``meet_distance`` of the planned path ``(M, 2)``."""
        f = np.asarray(forecast, dtype=np.float64).reshape(-1, 2)
        plan = np.asarray(planned_path, dtype=np.float64).reshape(-1, 2)
        # Cheap rejection first: bounding boxes farther apart than the meet distance.
        m = self.meet_distance
        lo, hi = f.min(axis=0), f.max(axis=0)
        plo, phi = plan.min(axis=0), plan.max(axis=0)
        if lo[0] > phi[0] + m or lo[1] > phi[1] + m or plo[0] > hi[0] + m or plo[1] > hi[1] + m:
            return False
        return path_distance(f, plan) < m


class Walker(Protocol):
    """A simulated pedestrian."""

    def position(self) -> tuple[float, float]:
        """Current ``(x, y)``."""
        ...

    def present(self) -> bool:
        """Whether the walker is still in the scene (a walker that left is never detected)."""
        ...

    def advance(self, t: float, dt: float, robot_xy: tuple[float, float]) -> None:
        """Move from time ``t`` to ``t + dt`` (the robot's position lets walkers avoid it)."""
        ...


class ScriptedWalker:
    """A pedestrian following keyframes ``(t, x, y)``, linearly interpolated, held at both ends.

    Times are relative to the start of the drive the walker belongs to.
    """

    def __init__(self, keyframes: Sequence[Sequence[float]]) -> None:
        frames = np.asarray(keyframes, dtype=np.float64)
        if frames.ndim != 2 or frames.shape[1] != 3 or frames.shape[0] < 1:
            raise RobotStackError(f"ScriptedWalker: keyframes must be rows (t, x, y), got shape {frames.shape}")
        if np.any(np.diff(frames[:, 0]) < 0):
            raise RobotStackError("ScriptedWalker: keyframe times must be non-decreasing")
        self.keyframes = frames
        self._xy = (float(frames[0, 1]), float(frames[0, 2]))

    def position(self) -> tuple[float, float]:
        """Current ``(x, y)``."""
        return self._xy

    def present(self) -> bool:
        """Scripted walkers stay in the scene (held at their last keyframe)."""
        return True

    def advance(self, t: float, dt: float, robot_xy: tuple[float, float]) -> None:
        """Jump to the scripted position at ``t + dt``."""
        f = self.keyframes
        now = t + dt
        self._xy = (float(np.interp(now, f[:, 0], f[:, 1])), float(np.interp(now, f[:, 0], f[:, 2])))


class GoalSeekingWalker:
    """A pedestrian walking straight to a goal from ``start_time`` on, side-stepping the robot.

    Within ``avoid_radius`` of the robot the walker adds a push away from it, turned 40° to its
    left so that a walker heading straight at the robot slides around it instead of stalling.
    At its goal the walker leaves the scene (it walks on out of the sensor's view).
    """

    def __init__(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        *,
        speed: float = 1.3,
        start_time: float = 0.0,
        avoid_radius: float = 1.6,
    ) -> None:
        if not (math.isfinite(speed) and speed > 0):
            raise RobotStackError(f"GoalSeekingWalker.speed: must be positive, got {speed!r}")
        self._xy = (float(start[0]), float(start[1]))
        self.goal = (float(goal[0]), float(goal[1]))
        self.speed = float(speed)
        self.start_time = float(start_time)
        self.avoid_radius = float(avoid_radius)
        self._present = True

    def position(self) -> tuple[float, float]:
        """Current ``(x, y)``."""
        return self._xy

    def present(self) -> bool:
        """False once the walker has reached its goal and left."""
        return self._present

    def advance(self, t: float, dt: float, robot_xy: tuple[float, float]) -> None:
        """Step towards the goal."""
        if t + dt <= self.start_time:
            return
        x, y = self._xy
        gx, gy = self.goal[0] - x, self.goal[1] - y
        dist = math.hypot(gx, gy)
        if dist < 1e-6:
            self._present = False
            return
        dx, dy = gx / dist, gy / dist
        rx, ry = x - robot_xy[0], y - robot_xy[1]
        rd = math.hypot(rx, ry)
        if 1e-9 < rd < self.avoid_radius:
            w = 2.0 * (self.avoid_radius - rd) / self.avoid_radius
            c, s = math.cos(0.7), math.sin(0.7)
            px, py = (rx * c - ry * s) / rd, (rx * s + ry * c) / rd
            dx, dy = dx + w * px, dy + w * py
            norm = math.hypot(dx, dy)
            dx, dy = dx / norm, dy / norm
        move = min(self.speed * dt, dist)
        self._xy = (x + dx * move, y + dy * move)


@dataclass(frozen=True)
class VocalizerEvent:
    """The vocalizer spoke to a pedestrian."""

    t: float
    walker: int
    label: str
    message: str


#: What the vocalizer says for each urgent label.
VOCALIZER_MESSAGES = {
    BLUE: "Attention please, delivery robot approaching.",
    RED: "Please step aside, the robot has stopped for you.",
}


@dataclass
class PedestrianUpdate:
    """Result of one :meth:`PedestrianModule.update`."""

    stop: bool
    labels: list[tuple[int, str, float]] = field(default_factory=list)
    events: list[VocalizerEvent] = field(default_factory=list)


class PedestrianModule:
    """Tracks walkers, predicts, classifies and vocalizes.

    Parameters
    ----------
    walkers
        The simulated pedestrians.
    predictor
        Any :class:`Predictor` (default: constant velocity).
    classifier
        The labelling rules.
    observation_period
        Seconds between two observations (0.4 s).
    """

    def __init__(
        self,
        walkers: Sequence[Walker],
        *,
        predictor: Predictor | None = None,
        classifier: PedestrianClassifier | None = None,
        observation_period: float = 0.4,
    ) -> None:
        if not observation_period > 0:
            raise RobotStackError(f"observation_period: must be positive, got {observation_period!r}")
        self.walkers = list(walkers)
        self.predictor: Predictor = predictor or ConstantVelocityPredictor()
        self.classifier = classifier or PedestrianClassifier()
        self.observation_period = float(observation_period)
        self._history: list[deque[tuple[float, float]]] = [deque(maxlen=OBSERVED) for _ in self.walkers]
        self._label = [GREEN] * len(self.walkers)
        self._meets = [False] * len(self.walkers)
        self._next_observation = 0.0

    def label_of(self, walker: int) -> str:
        """The current label of a walker."""
        return self._label[walker]

    def update(
        self,
        t: float,
        dt: float,
        robot_xy: tuple[float, float],
        planned_path: FloatArray | Callable[[], FloatArray] | None,
    ) -> PedestrianUpdate:
        """Move the walkers to ``t + dt``; observe, predict and classify when an observation is due.

        The red rule is checked every step (it needs no prediction); blue/green are
        re-evaluated at each observation. Undetected walkers (beyond the range) are green and
        their track is dropped. ``planned_path`` may be a callable, evaluated only when a
        walker is in range.
        """
        for w in self.walkers:
            w.advance(t, dt, robot_xy)
        now = t + dt
        observe = now + 1e-9 >= self._next_observation
        if observe:
            self._next_observation += self.observation_period * max(
                1, math.floor((now - self._next_observation) / self.observation_period + 1e-9) + 1
            )
        out = PedestrianUpdate(stop=False)
        clf = self.classifier
        plan: FloatArray | None = None
        for k, w in enumerate(self.walkers):
            xy = w.position()
            distance = math.dist(xy, robot_xy) if w.present() else math.inf
            if distance > clf.detection_range:
                self._history[k].clear()
                self._meets[k] = False
                self._label[k] = GREEN
                continue
            if observe:
                if plan is None and planned_path is not None:
                    plan = np.asarray(planned_path() if callable(planned_path) else planned_path)
                hist = self._history[k]
                hist.append(xy)
                self._meets[k] = False
                if len(hist) >= 2 and plan is not None:
                    obs = np.array(hist)
                    if obs.shape[0] < OBSERVED:  # pad a fresh track with its first position
                        obs = np.vstack([np.repeat(obs[:1], OBSERVED - obs.shape[0], axis=0), obs])
                    predicted = np.asarray(self.predictor(obs, self.observation_period))
                    forecast = np.vstack([np.asarray(xy)[None], predicted])
                    self._meets[k] = clf.meets(forecast, plan)
            clearance = distance - clf.robot_radius
            # The red rule needs no prediction and is checked every step; blue/green follow
            # the last observation.
            label = RED if clearance < clf.red_distance else (BLUE if self._meets[k] else GREEN)
            if label != self._label[k] and label in VOCALIZER_MESSAGES:
                out.events.append(VocalizerEvent(now, k, label, VOCALIZER_MESSAGES[label]))
            self._label[k] = label
            if observe:
                out.labels.append((k, label, clearance))
            out.stop = out.stop or label == RED
        return out


@dataclass(frozen=True)
class PedestrianScenario:
    """A scripted interaction: the robot drives ``start → end`` while one walker follows ``keyframes``.

    ``phase_starts`` split the interaction into phases (times since the start); the expected
    ``sequence`` gives the most urgent label of each phase by its initial (``"G-B-R"``).
    """

    name: str
    description: str
    keyframes: tuple[tuple[float, float, float], ...]
    phase_starts: tuple[float, ...]
    sequence: str
    start: tuple[float, float] = (0.0, 0.0)
    end: tuple[float, float] = (30.0, 0.0)
    sigma: float = 0.01

    def walker(self) -> ScriptedWalker:
        """A fresh walker following the script."""
        return ScriptedWalker(self.keyframes)


#: Scripted interactions after the seed's pedestrian table; the robot drives 30 m east along y = 0.
SCENARIOS: dict[str, PedestrianScenario] = {
    s.name: s
    for s in (
        PedestrianScenario(
            name="far_parallel",
            description="walks the other way along a parallel lane 8 m to the side",
            keyframes=((0.0, 34.0, 8.0), (26.0, 0.0, 8.0)),
            phase_starts=(0.0, 8.0, 16.0),
            sequence="G-G-G",
        ),
        PedestrianScenario(
            name="approach_and_block",
            description="strolls alongside, turns towards the robot's path, stands on it, then leaves",
            keyframes=((0.0, 14.0, 6.0), (6.0, 20.0, 6.0), (12.0, 22.0, 0.0), (20.0, 22.0, 0.0), (26.0, 22.0, 8.0)),
            phase_starts=(0.0, 6.0, 12.0),
            sequence="G-B-R",
        ),
        PedestrianScenario(
            name="startled_start",
            description="stands right in front of the robot, walks ahead along its path, then turns away",
            keyframes=((0.0, 0.9, 0.3), (7.0, 10.7, 0.3), (11.0, 13.0, 6.0), (30.0, 13.0, 20.0)),
            phase_starts=(0.0, 3.0, 9.0),
            sequence="R-B-G",
        ),
        PedestrianScenario(
            name="crossing_ahead",
            description="walks alongside, crosses the robot's path well ahead of it, and walks on",
            keyframes=((0.0, 10.0, 5.0), (7.0, 16.0, 5.0), (17.0, 16.0, -7.0)),
            phase_starts=(0.0, 7.0, 13.0),
            sequence="G-B-G",
        ),
    )
}
