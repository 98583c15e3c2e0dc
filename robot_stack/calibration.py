"""The seed's field protocol in the simulator: drive every edge ten times each way, then calibrate.

Every ordered pair of planner nodes (depot and delivery nodes) is an edge of the planner's
graph; the robot drives the shortest path between the two, back and forth, ``repetitions``
times each way. The log of traversals goes to :func:`rccvrptw.calibration.calibrate`, which
returns the nominal matrix (the mean per arc) and ``ε`` (the largest absolute deviation).

A real robot rarely starts a drive facing its path, so every calibration drive starts from a
random heading: the turn on the spot is part of the measured travel time, as it is in the
field, and its variability is part of ``ε``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from itertools import combinations

import pandas as pd

from rccvrptw.calibration import Calibration, calibrate
from robot_stack.errors import RobotStackError
from robot_stack.map import SiteMap
from robot_stack.simulator import STREAM_CALIBRATION, SimulationConfig, crossing_walkers, drive, drive_rng

__all__ = ["calibrate_site", "drive_every_edge"]


def drive_every_edge(
    site: SiteMap,
    nodes: Sequence[str],
    *,
    repetitions: int = 10,
    seed: int = 0,
    config: SimulationConfig | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Drive the shortest path between every pair of ``nodes``, ``repetitions`` times each way.

    Parameters
    ----------
    site
        The map.
    nodes
        Map nodes with planner labels (e.g. the depot and the delivery nodes).
    repetitions
        Drives per direction (10 in the seed's protocol).
    seed
        Seed of the drives' random streams.
    config
        Simulation settings (VMM, pedestrians, speed efficiency...).
    progress
        Called as ``progress(done, total)`` after every drive.

    Returns
    -------
    pandas.DataFrame
        One row per drive: ``origin``, ``destination`` (planner labels), ``travel_time`` (s),
        ``repetition``, ``length_m``, ``pedestrians``.
    """
    if isinstance(repetitions, bool) or not isinstance(repetitions, int) or repetitions < 2:
        raise RobotStackError(f"repetitions: need an integer >= 2 (the seed drives 10), got {repetitions!r}")
    if len(set(nodes)) != len(nodes) or len(nodes) < 2:
        raise RobotStackError(f"nodes: need at least two distinct map nodes, got {list(nodes)}")
    cfg = config or SimulationConfig()
    labels = {n: site.label(n) for n in nodes}
    pairs = list(combinations(nodes, 2))
    total = 2 * repetitions * len(pairs)
    rows = []
    done = 0
    for a, b in pairs:
        paths = {(a, b): site.route_path(a, b), (b, a): site.route_path(b, a)}
        for rep in range(repetitions):
            for origin, destination in ((a, b), (b, a)):
                path = paths[(origin, destination)]
                rng = drive_rng(seed, STREAM_CALIBRATION, labels[origin], labels[destination], rep)
                yaw = path.heading_at(0.0) + float(rng.uniform(-math.pi, math.pi))
                walkers = (
                    crossing_walkers(path, rng, cfg.crossing_rate_per_100m, cfg.vehicle.nav_speed)
                    if cfg.pedestrians
                    else []
                )
                result = drive(path, rng, cfg, yaw=yaw, walkers=walkers, grade=site.grade)
                rows.append(
                    {
                        "origin": labels[origin],
                        "destination": labels[destination],
                        "travel_time": result.duration,
                        "repetition": rep,
                        "length_m": path.length,
                        "pedestrians": len(walkers),
                    }
                )
                done += 1
                if progress is not None:
                    progress(done, total)
    return pd.DataFrame(rows)


def calibrate_site(
    site: SiteMap,
    nodes: Sequence[str],
    *,
    repetitions: int = 10,
    seed: int = 0,
    config: SimulationConfig | None = None,
    method: str = "max",
    quantile: float = 0.95,
) -> tuple[Calibration, pd.DataFrame]:
    """The field protocol end to end: :func:`drive_every_edge`, then calibrate.

    Parameters
    ----------
    site, nodes, repetitions, seed, config
        As for :func:`drive_every_edge`.
    method, quantile
        How ``ε`` is taken from the deviations (see :func:`rccvrptw.calibration.calibrate`);
        the seed's protocol is ``"max"``.

    Returns
    -------
    tuple
        The :class:`~rccvrptw.calibration.Calibration` over the nodes' planner labels, in the
        order of ``nodes``, and the log of drives.

    References
    ----------
    The seed paper's field protocol (`docs/robot_stack.md`): ten drives per edge and direction,
    nominal = mean, the observed deviations give ``ε``.
    """
    samples = drive_every_edge(site, nodes, repetitions=repetitions, seed=seed, config=config)
    labels = [site.label(n) for n in nodes]
    return calibrate(samples, method=method, quantile=quantile, nodes=labels), samples
