"""Plots of simulated trials; the only module of robot_stack that imports matplotlib.

Each ``plot_*`` draws on a given ``Axes`` (or a new figure) and returns the ``Axes``;
:func:`save_field_trial_plots` and :func:`save_vmm_trial_plots` write PNG files atomically.
"""

from __future__ import annotations

import io
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rccvrptw.io import atomic_write_bytes
from robot_stack.map import SiteMap

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from robot_stack.trials import FieldTrialResult, VMMTrialResult

__all__ = [
    "plot_replan_study",
    "plot_site",
    "plot_speed_profile",
    "plot_trajectory",
    "plot_vibration",
    "plot_windows",
    "save_field_trial_plots",
    "save_figure",
    "save_replan_study_plots",
    "save_vmm_trial_plots",
]


def _axes(ax: Axes | None, size: tuple[float, float] = (7.0, 4.0)) -> Axes:
    if ax is not None:
        return ax
    _, new = plt.subplots(figsize=size)
    return new


def plot_site(site: SiteMap, ax: Axes | None = None) -> Axes:
    """The map: boundary, edges (shaded by roughness) and labelled nodes."""
    ax = _axes(ax, (6.0, 6.0))
    if site.boundary is not None:
        poly = np.vstack([site.boundary, site.boundary[:1]])
        ax.fill(poly[:, 0], poly[:, 1], color="0.92", zorder=0)
        ax.plot(poly[:, 0], poly[:, 1], color="0.6", lw=1)
    for u, v in site.graph.edges:
        path = site.path([u, v])
        rough = max(path.sigma)
        ax.plot(*path.points.T, color="peru" if rough > 0.05 else "0.7", lw=2 if rough > 0.05 else 1, zorder=1)
    for node, attrs in site.graph.nodes(data=True):
        kind = attrs["kind"]
        marker = {"depot": "s", "delivery": "o"}.get(kind, ".")
        ax.plot(attrs["x"], attrs["y"], marker, color="k" if kind == "depot" else "tab:blue", zorder=3)
        ax.annotate(node, (attrs["x"], attrs["y"]), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return ax


def plot_trajectory(site: SiteMap, trace: pd.DataFrame, ax: Axes | None = None) -> Axes:
    """The driven trajectory on the map, coloured by speed."""
    ax = plot_site(site, ax)
    moving = trace[trace["v"] > 0]
    points = ax.scatter(moving["x"], moving["y"], c=moving["v"], s=2, cmap="viridis", zorder=2)
    ax.figure.colorbar(points, ax=ax, label="speed (m/s)", shrink=0.7)
    ax.set_title("trajectory")
    return ax


def plot_speed_profile(trace: pd.DataFrame, ax: Axes | None = None) -> Axes:
    """Speed and the VMM's β over time."""
    ax = _axes(ax)
    ax.plot(trace["t"], trace["v"], lw=0.8, label="speed (m/s)")
    ax.step(trace["t"], trace["beta"], where="post", lw=0.8, color="tab:orange", label="β")
    stopped = trace["stopped"].to_numpy(dtype=bool)
    if stopped.any():
        ax.scatter(trace["t"][stopped], np.zeros(int(stopped.sum())), s=4, color="tab:red", label="stopped (red)")
    ax.set_xlabel("time (s)")
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("speed and β")
    return ax


def plot_vibration(trace: pd.DataFrame, ax: Axes | None = None, label: str | None = None) -> Axes:
    """Vertical acceleration over time."""
    ax = _axes(ax)
    ax.plot(trace["t"] - trace["t"].iloc[0], trace["vibration"], lw=0.5, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("vertical acceleration (m/s²)")
    ax.set_title("vibration")
    return ax


def plot_windows(stops: pd.DataFrame, ax: Axes | None = None) -> Axes:
    """Each customer's time window, the promised (worst-case) service start and the actual one."""
    ax = _axes(ax)
    y = np.arange(len(stops))
    ax.barh(y, stops["due"] - stops["ready"], left=stops["ready"], height=0.5, color="0.85", label="window")
    ax.scatter(stops["arrival"], y, marker="|", s=120, color="tab:blue", label="arrival")
    ax.scatter(stops["service_start"], y, marker="o", color="tab:green", label="service start")
    ax.scatter(stops["planned_service_start"], y, marker="x", color="tab:red", label="promised (worst case)")
    ax.set_yticks(y, [f"customer {c}" for c in stops["customer"]])
    ax.invert_yaxis()
    ax.set_xlabel("time (s)")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("time windows vs actual service")
    return ax


def save_figure(fig: Figure, path: str | FilePath, **kwargs: Any) -> FilePath:
    """Render ``fig`` to PNG and write it atomically; the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=kwargs.pop("dpi", 120), bbox_inches="tight", **kwargs)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def save_field_trial_plots(trial: FieldTrialResult, folder: str | FilePath) -> list[FilePath]:
    """Trajectory, speed/β profile, vibration and windows of a field trial as PNG files."""
    out = FilePath(folder)
    trace = trial.execution.trace
    written = []
    ax = plot_trajectory(trial.site, trace)
    written.append(save_figure(ax.figure, out / "trajectory.png"))  # type: ignore[arg-type]
    ax = plot_speed_profile(trace)
    written.append(save_figure(ax.figure, out / "speed_profile.png"))  # type: ignore[arg-type]
    ax = plot_vibration(trace)
    written.append(save_figure(ax.figure, out / "vibration.png"))  # type: ignore[arg-type]
    ax = plot_windows(trial.execution.stops)
    written.append(save_figure(ax.figure, out / "windows.png"))  # type: ignore[arg-type]
    return written


def save_vmm_trial_plots(trial: VMMTrialResult, folder: str | FilePath) -> list[FilePath]:
    """Speed/β profiles and vibration of the VMM trial, off vs on, as PNG files."""
    out = FilePath(folder)
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    for ax, (name, log) in zip(axes, (("VMM off", trial.off), ("VMM on", trial.on))):
        plot_speed_profile(log.trace, ax)
        ax.set_title(f"{name}: {log.duration:.1f} s")
    axes[0].set_xlabel("")
    fig.tight_layout()
    speed = save_figure(fig, out / "speed_profile.png")
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    plot_vibration(trial.off.trace, ax, label=f"VMM off (RMS {trial.summary['vibration_off']:.2f})")
    plot_vibration(trial.on.trace, ax, label=f"VMM on (RMS {trial.summary['vibration_on']:.2f})")
    ax.legend(fontsize=8)
    vib = save_figure(fig, out / "vibration.png")
    return [speed, vib]


#: The measures of the re-planning study's figure: CSV column and axis label.
_STUDY_MEASURES = (
    ("window_violations", "window violations per run"),
    ("max_lateness_s", "largest lateness (s)"),
    ("total_latency", "total latency (s)"),
    ("served", "orders served"),
)


def plot_replan_study(frame: pd.DataFrame, axes: Any = None) -> Any:
    """Violations, largest lateness, total latency and orders served per setting, re-planning off vs on.

    Bars are means with one standard deviation; dots are the runs.
    """
    if axes is None:
        _, axes = plt.subplots(1, len(_STUDY_MEASURES), figsize=(13.0, 3.6))
    settings = list(dict.fromkeys(frame["setting"]))
    x = np.arange(len(settings))
    width = 0.38
    colours = {"off": "0.6", "on": "tab:blue"}
    for ax, (column, label) in zip(axes, _STUDY_MEASURES):
        for k, policy in enumerate(("off", "on")):
            rows = frame[frame["replanning"] == policy]
            means = [float(rows.loc[rows["setting"] == s, column].mean()) for s in settings]
            sds = [float(rows.loc[rows["setting"] == s, column].std(ddof=0)) for s in settings]
            pos = x + (k - 0.5) * width
            ax.bar(pos, means, width, yerr=sds, color=colours[policy], capsize=3, label=f"re-planning {policy}")
            for p, s in zip(pos, settings):
                values = rows.loc[rows["setting"] == s, column].to_numpy(dtype=float)
                jitter = np.linspace(-0.1, 0.1, values.size) if values.size > 1 else np.zeros(values.size)
                ax.scatter(p + jitter, values, s=6, color="k", zorder=3)
        ax.set_xticks(x, settings)
        ax.set_ylabel(label)
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=8)
    axes[0].figure.suptitle("re-planning in the closed loop")
    return axes


def save_replan_study_plots(frame: pd.DataFrame, folder: str | FilePath) -> list[FilePath]:
    """The re-planning study's figure (:func:`plot_replan_study`) as ``replan_study.png``."""
    axes = plot_replan_study(frame)
    fig = axes[0].figure
    fig.tight_layout()
    return [save_figure(fig, FilePath(folder) / "replan_study.png")]
