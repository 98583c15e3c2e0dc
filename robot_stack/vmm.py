"""Vibration monitoring module (VMM): roughness of the ground ahead and speed modulation.

Every metre of travel the robot scans the ground ahead with its LiDAR (here: a synthetic
point cloud of the surface), fits the ground plane with RANSAC, and measures the roughness of
each 1 m × 1 m cell as the mean point-to-plane distance of its points. The cells 2 m ahead
decide the speed factor β applied to the navigation speed: roughness below 5 cm is smooth
(β = 1), 5–20 cm moderate (β = 0.75), above 20 cm rough (β = 0.5), as in the seed paper (`docs/robot_stack.md`).

A simple vibration model stands in for the IMU: the vertical acceleration of a rigid body
driving over a random height profile of standard deviation ``σ`` and correlation length
``λ`` (squared-exponential covariance) at speed ``v`` has standard deviation
``v² σ √3 / λ²``; sensor noise adds a floor. Vibration thus grows with roughness and with the
square of speed, which is what makes slowing down on rough ground worthwhile.

References
----------
M. A. Fischler and R. C. Bolles, "Random sample consensus", Comm. ACM 24(6), 1981.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robot_stack.errors import RobotStackError
from robot_stack.map import Path

__all__ = [
    "Plane",
    "VMMAssessment",
    "VMMParams",
    "VibrationModel",
    "VibrationMonitor",
    "beta_for_roughness",
    "cell_roughness",
    "fit_plane_ransac",
    "fit_planes_ransac",
    "synthetic_scan",
    "synthetic_scans",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class VMMParams:
    """Settings of the vibration monitoring module (thresholds and β from the seed paper, `docs/robot_stack.md`).

    Attributes
    ----------
    cell_size
        Side of a roughness cell, m.
    lookahead
        Distance ahead of the robot of the cells that set β, m.
    smooth_threshold, rough_threshold
        Roughness (mean point-to-plane distance, m) separating smooth / moderate / rough.
    betas
        Speed factors for smooth, moderate and rough ground.
    scan_near, scan_far, scan_half_width
        Extent of the scanned ground patch in the robot frame, m.
    point_density
        LiDAR returns per m² of ground.
    sensor_noise
        Range noise of the LiDAR (standard deviation, m).
    outlier_fraction
        Share of returns from things above the ground (grass, dust, legs).
    ransac_iterations, ransac_threshold
        RANSAC hypotheses and inlier distance, m.
    obstacle_height
        Points farther than this from the plane are obstacles, not roughness, m.
    sensor_height
        Height of the LiDAR above the ground, m.
    """

    cell_size: float = 1.0
    lookahead: float = 2.0
    smooth_threshold: float = 0.05
    rough_threshold: float = 0.20
    betas: tuple[float, float, float] = (1.0, 0.75, 0.5)
    scan_near: float = 1.5
    scan_far: float = 3.5
    scan_half_width: float = 1.0
    point_density: float = 40.0
    sensor_noise: float = 0.01
    outlier_fraction: float = 0.03
    ransac_iterations: int = 12
    ransac_threshold: float = 0.05
    obstacle_height: float = 0.8
    sensor_height: float = 0.9

    def __post_init__(self) -> None:
        if not 0 < self.smooth_threshold < self.rough_threshold:
            raise RobotStackError(
                f"VMMParams: need 0 < smooth_threshold < rough_threshold, got {self.smooth_threshold!r} and "
                f"{self.rough_threshold!r}"
            )
        if len(self.betas) != 3 or not all(0 < b <= 1 for b in self.betas):
            raise RobotStackError(f"VMMParams.betas: need three speed factors in (0, 1], got {self.betas!r}")
        for name in ("cell_size", "point_density", "ransac_threshold", "obstacle_height", "scan_half_width"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise RobotStackError(f"VMMParams.{name}: must be a positive number, got {value!r}")
        if not 0 <= self.scan_near <= self.lookahead < self.lookahead + self.cell_size <= self.scan_far:
            raise RobotStackError(
                "VMMParams: the scanned patch [scan_near, scan_far] must contain the cells at "
                f"[lookahead, lookahead + cell_size] = [{self.lookahead:g}, {self.lookahead + self.cell_size:g}] m"
            )
        if not 0 <= self.outlier_fraction < 0.5:
            raise RobotStackError(f"VMMParams.outlier_fraction: must be in [0, 0.5), got {self.outlier_fraction!r}")
        if self.sensor_noise < 0:
            raise RobotStackError(f"VMMParams.sensor_noise: must be non-negative, got {self.sensor_noise!r}")
        if int(self.ransac_iterations) != self.ransac_iterations or self.ransac_iterations < 1:
            raise RobotStackError(f"VMMParams.ransac_iterations: need an integer >= 1, got {self.ransac_iterations!r}")


@dataclass(frozen=True)
class Plane:
    """A plane ``normal · p + offset = 0`` with a unit ``normal`` pointing up (``normal[2] >= 0``)."""

    normal: tuple[float, float, float]
    offset: float

    def distance(self, points: FloatArray) -> FloatArray:
        """Unsigned point-to-plane distances of ``(N, 3)`` points."""
        return np.abs(np.asarray(points, dtype=np.float64) @ np.asarray(self.normal) + self.offset)

    @classmethod
    def from_normal_point(cls, normal: FloatArray, point: FloatArray) -> Plane:
        """The plane through ``point`` with the given (not necessarily unit) normal."""
        n = np.asarray(normal, dtype=np.float64)
        n = n / np.linalg.norm(n)
        if n[2] < 0:
            n = -n
        return cls(normal=(float(n[0]), float(n[1]), float(n[2])), offset=float(-n @ np.asarray(point)))


def fit_planes_ransac(
    clouds: FloatArray, rng: np.random.Generator, *, iterations: int = 40, threshold: float = 0.05
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Fit one plane per cloud of a batch with RANSAC, refined by least squares on the inliers.

    Parameters
    ----------
    clouds
        ``(B, N, 3)``: ``B`` clouds of ``N >= 3`` points each.
    rng
        Random generator for the minimal samples.
    iterations
        Three-point hypotheses per cloud (all scored at once, vectorised).
    threshold
        Inlier distance, in the units of the points.

    Returns
    -------
    tuple
        Unit normals ``(B, 3)`` pointing up, offsets ``(B,)`` (plane ``n · p + d = 0``) and the
        inlier masks ``(B, N)`` of the refined planes.

    Raises
    ------
    RobotStackError
        A cloud of fewer than three points, or one whose samples were all degenerate.
    """
    pts = np.asarray(clouds, dtype=np.float64)
    if pts.ndim != 3 or pts.shape[2] != 3 or pts.shape[1] < 3:
        raise RobotStackError(f"fit_planes_ransac: need (B, N, 3) clouds with N >= 3, got shape {pts.shape}")
    b, n, _ = pts.shape
    rows = np.arange(b)[:, None]
    idx = rng.integers(0, n, size=(b, iterations, 3))
    p0 = pts[rows, idx[..., 0]]
    u = pts[rows, idx[..., 1]] - p0
    v = pts[rows, idx[..., 2]] - p0
    normals = np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )
    norms = np.sqrt((normals**2).sum(axis=-1))
    ok = norms > 1e-12
    if not ok.any(axis=1).all():
        raise RobotStackError("fit_planes_ransac: every sample of a cloud was degenerate; are its points collinear?")
    normals = normals / np.where(ok, norms, 1.0)[..., None]
    offsets = -(normals * p0).sum(axis=-1)
    dist = np.abs(np.matmul(pts, normals.transpose(0, 2, 1)) + offsets[:, None, :])
    scores = np.where(ok, (dist < threshold).sum(axis=1), -1)
    best = np.argmax(scores, axis=1)
    inliers = dist[np.arange(b), :, best] < threshold
    few = inliers.sum(axis=1) < 3
    inliers[few] = True
    normal, offset = _least_squares_planes(pts, inliers)
    final = np.abs(np.matmul(pts, normal[:, :, None])[..., 0] + offset[:, None]) < threshold
    return normal, offset, final


def _least_squares_planes(pts: FloatArray, mask: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """Total-least-squares plane of the masked points of every cloud (normals up)."""
    w = mask.astype(np.float64)
    centroid = (w[..., None] * pts).sum(axis=1) / np.maximum(w.sum(axis=1), 1.0)[:, None]
    centred = (pts - centroid[:, None, :]) * np.sqrt(w)[..., None]
    cov = np.matmul(centred.transpose(0, 2, 1), centred)
    _, vecs = np.linalg.eigh(cov)
    normal = vecs[:, :, 0]
    normal = np.where(normal[:, 2:3] < 0, -normal, normal)
    offset = -(normal * centroid).sum(axis=1)
    return normal, offset


def fit_plane_ransac(
    points: FloatArray, rng: np.random.Generator, *, iterations: int = 40, threshold: float = 0.05
) -> tuple[Plane, NDArray[np.bool_]]:
    """Fit a plane to one point cloud with RANSAC, refined by least squares on the inliers.

    Parameters
    ----------
    points
        ``(N, 3)`` points, ``N >= 3``.
    rng
        Random generator for the minimal samples.
    iterations
        Number of three-point hypotheses.
    threshold
        Inlier distance, in the units of ``points``.

    Returns
    -------
    tuple
        The refined :class:`Plane` and the boolean inlier mask.

    Raises
    ------
    RobotStackError
        Fewer than three points, or every sample degenerate (collinear points).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3:
        raise RobotStackError(f"fit_plane_ransac: need an (N, 3) cloud with N >= 3, got shape {pts.shape}")
    normal, offset, inliers = fit_planes_ransac(pts[None], rng, iterations=iterations, threshold=threshold)
    plane = Plane(normal=(float(normal[0, 0]), float(normal[0, 1]), float(normal[0, 2])), offset=float(offset[0]))
    return plane, inliers[0]


def cell_roughness(
    points: FloatArray, plane: Plane, *, cell_size: float = 1.0, obstacle_height: float = 0.8
) -> tuple[NDArray[np.int64], FloatArray, NDArray[np.int64]]:
    """Roughness of every grid cell: the mean point-to-plane distance of the points in it.

    Points farther than ``obstacle_height`` from the plane are objects on the ground, not
    roughness, and are left out.

    Returns
    -------
    tuple
        ``cells`` ``(K, 2)`` integer cell indices ``floor(x / cell_size), floor(y / cell_size)``,
        ``roughness`` ``(K,)`` in the units of ``points``, and ``counts`` ``(K,)`` points per cell.
    """
    pts = np.asarray(points, dtype=np.float64)
    dist = plane.distance(pts)
    keep = dist < obstacle_height
    ij = np.floor(pts[keep, :2] / cell_size).astype(np.int64)
    if ij.shape[0] == 0:
        return np.empty((0, 2), dtype=np.int64), np.empty(0), np.empty(0, dtype=np.int64)
    lo = ij.min(axis=0)
    span = int(ij[:, 1].max() - lo[1]) + 1
    key = (ij[:, 0] - lo[0]) * span + (ij[:, 1] - lo[1])
    keys, inverse = np.unique(key, return_inverse=True)
    counts = np.bincount(inverse, minlength=len(keys))
    sums = np.bincount(inverse, weights=dist[keep], minlength=len(keys))
    cells = np.column_stack([keys // span + lo[0], keys % span + lo[1]]).astype(np.int64)
    return cells, sums / counts, counts.astype(np.int64)


def beta_for_roughness(roughness: float, params: VMMParams | None = None) -> float:
    """Speed factor β for a roughness (m): 1 below 5 cm, 0.75 up to 20 cm, 0.5 above (defaults)."""
    p = params or VMMParams()
    if roughness < p.smooth_threshold:
        return p.betas[0]
    if roughness <= p.rough_threshold:
        return p.betas[1]
    return p.betas[2]


def synthetic_scans(
    path: Path,
    positions: FloatArray,
    rng: np.random.Generator,
    params: VMMParams | None = None,
    *,
    grade: tuple[float, float] = (0.0, 0.0),
) -> FloatArray:
    """LiDAR point clouds of the ground ahead of a robot at each arc length of ``positions``.

    Points are in the robot frame (``x`` forward along the path, ``y`` to the left, ``z`` up
    from the sensor). Ground heights are the site's grade plus Gaussian roughness with the
    path's ``σ`` at each point's position, plus sensor noise; a share of returns are outliers
    above the ground (vegetation, dust, legs).

    Returns
    -------
    numpy.ndarray
        ``(B, N, 3)`` clouds, ``N`` fixed by the scanned area and the point density.
    """
    p = params or VMMParams()
    at = np.atleast_1d(np.asarray(positions, dtype=np.float64))
    b = at.size
    area = (p.scan_far - p.scan_near) * 2.0 * p.scan_half_width
    count = max(round(area * p.point_density), 8)
    x = rng.uniform(p.scan_near, p.scan_far, (b, count))
    y = rng.uniform(-p.scan_half_width, p.scan_half_width, (b, count))
    heading = np.array([path.heading_at(float(s)) for s in at])[:, None]
    gx, gy = grade
    slope_x = gx * np.cos(heading) + gy * np.sin(heading)
    slope_y = -gx * np.sin(heading) + gy * np.cos(heading)
    sigma = path.sigma_between(at[:, None] + x)
    z = -p.sensor_height + slope_x * x + slope_y * y + sigma * rng.standard_normal((b, count))
    z += p.sensor_noise * rng.standard_normal((b, count))
    outliers = rng.random((b, count)) < p.outlier_fraction
    z[outliers] += rng.uniform(p.obstacle_height, 2.0 * p.obstacle_height + 0.4, int(outliers.sum()))
    return np.stack([x, y, z], axis=-1)


def synthetic_scan(
    path: Path,
    s: float,
    rng: np.random.Generator,
    params: VMMParams | None = None,
    *,
    grade: tuple[float, float] = (0.0, 0.0),
) -> FloatArray:
    """One ``(N, 3)`` cloud of the ground ahead of arc length ``s`` (see :func:`synthetic_scans`)."""
    return synthetic_scans(path, np.array([s]), rng, params, grade=grade)[0]


@dataclass(frozen=True)
class VMMAssessment:
    """What the VMM concluded from one scan."""

    roughness: float
    beta: float
    plane: Plane


class VibrationMonitor:
    """The VMM: plane fit, per-cell roughness, and β for the cells ``lookahead`` metres ahead."""

    def __init__(self, params: VMMParams | None = None) -> None:
        self.params = params or VMMParams()

    def betas(self, roughness: FloatArray) -> FloatArray:
        """Vectorised :func:`beta_for_roughness`."""
        p = self.params
        r = np.asarray(roughness, dtype=np.float64)
        return np.where(r < p.smooth_threshold, p.betas[0], np.where(r <= p.rough_threshold, p.betas[1], p.betas[2]))

    def assess_batch(self, clouds: FloatArray, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """Roughness of the cells ``lookahead`` ahead (worst across the width) and β, per cloud.

        Parameters
        ----------
        clouds
            ``(B, N, 3)`` clouds in the robot frame (``x`` forward).
        rng
            Random generator for RANSAC.

        Returns
        -------
        tuple of numpy.ndarray
            ``roughness`` ``(B,)`` (m) and ``beta`` ``(B,)``.
        """
        p = self.params
        pts = np.asarray(clouds, dtype=np.float64)
        normal, offset, _ = fit_planes_ransac(pts, rng, iterations=p.ransac_iterations, threshold=p.ransac_threshold)
        # Refit the ground to every return that is not an obstacle: roughness is measured
        # against the plane of the whole ground, not of its smoothest part.
        dist = np.abs(np.matmul(pts, normal[:, :, None])[..., 0] + offset[:, None])
        normal, offset = _least_squares_planes(pts, dist < p.obstacle_height)
        dist = np.abs(np.matmul(pts, normal[:, :, None])[..., 0] + offset[:, None])
        row = math.floor(p.lookahead / p.cell_size + 1e-9)
        iy0 = math.floor(-p.scan_half_width / p.cell_size)
        ny = math.ceil(p.scan_half_width / p.cell_size) - iy0
        ix = np.floor(pts[..., 0] / p.cell_size).astype(np.int64)
        iy = np.clip(np.floor(pts[..., 1] / p.cell_size).astype(np.int64) - iy0, 0, ny - 1)
        sel = (ix == row) & (dist < p.obstacle_height)
        b = pts.shape[0]
        key = (np.arange(b)[:, None] * ny + iy)[sel]
        counts = np.bincount(key, minlength=b * ny).reshape(b, ny)
        sums = np.bincount(key, weights=dist[sel], minlength=b * ny).reshape(b, ny)
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), -np.inf)
        rough = mean.max(axis=1)
        rough = np.where(np.isfinite(rough), rough, 0.0)
        return rough, self.betas(rough)

    def assess(self, points: FloatArray, rng: np.random.Generator) -> VMMAssessment:
        """Roughness of the cells at ``lookahead`` ahead (the worst across the robot's width) and β.

        Parameters
        ----------
        points
            ``(N, 3)`` cloud in the robot frame (``x`` forward).
        rng
            Random generator for RANSAC.
        """
        p = self.params
        pts = np.asarray(points, dtype=np.float64)
        plane, _ = fit_plane_ransac(pts, rng, iterations=p.ransac_iterations, threshold=p.ransac_threshold)
        normal, offset = _least_squares_planes(pts[None], (plane.distance(pts) < p.obstacle_height)[None])
        plane = Plane(normal=(float(normal[0, 0]), float(normal[0, 1]), float(normal[0, 2])), offset=float(offset[0]))
        cells, rough, _ = cell_roughness(pts, plane, cell_size=p.cell_size, obstacle_height=p.obstacle_height)
        row = math.floor(p.lookahead / p.cell_size + 1e-9)
        ahead = rough[cells[:, 0] == row] if cells.size else rough
        value = float(ahead.max()) if ahead.size else 0.0
        return VMMAssessment(roughness=value, beta=beta_for_roughness(value, p), plane=plane)


@dataclass(frozen=True)
class VibrationModel:
    """IMU-like vertical acceleration of the chassis, growing with speed² and roughness.

    Attributes
    ----------
    correlation_length
        Correlation length ``λ`` of the ground's height profile, m.
    noise_floor
        Standard deviation of the accelerometer's own noise, m/s².
    """

    correlation_length: float = 0.5
    noise_floor: float = 0.02

    def __post_init__(self) -> None:
        if not (math.isfinite(self.correlation_length) and self.correlation_length > 0):
            raise RobotStackError(
                f"VibrationModel.correlation_length: must be positive, got {self.correlation_length!r}"
            )
        if self.noise_floor < 0:
            raise RobotStackError(f"VibrationModel.noise_floor: must be non-negative, got {self.noise_floor!r}")

    def rms(self, speed: FloatArray | float, sigma: FloatArray | float) -> FloatArray:
        """Standard deviation of the vertical acceleration (m/s²) at ``speed`` over roughness ``sigma``."""
        v = np.asarray(speed, dtype=np.float64)
        sg = np.asarray(sigma, dtype=np.float64)
        ride = v**2 * sg * math.sqrt(3.0) / self.correlation_length**2
        return np.asarray(np.sqrt(ride**2 + self.noise_floor**2))

    def sample(self, speed: FloatArray, sigma: FloatArray, rng: np.random.Generator) -> FloatArray:
        """One accelerometer reading per (speed, sigma) pair."""
        scale = self.rms(speed, sigma)
        return np.asarray(scale * rng.standard_normal(scale.shape))
