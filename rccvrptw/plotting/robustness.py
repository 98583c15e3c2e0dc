"""Figures of the robustness study (``rccvrptw bench robustness --plot``).

Left: the worst-case objective a plan promises against the on-time rate it achieves on
samples of the box; right: against the mean realised latency. One marker per plan kind
(nominal, budget Γ, box), one colour per instance and ε.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from rccvrptw.plotting._common import new_axes
from rccvrptw.plotting.files import save_figure

__all__ = ["plot_price_of_robustness", "save_robustness_figure"]

_MARKERS = {"nominal": "o", "box": "s"}


def _num(value: Any) -> float | None:
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _marker(plan: str) -> str:
    return _MARKERS.get(plan, "^")


def plot_price_of_robustness(
    rows: Sequence[dict[str, Any]],
    y: str = "on_time_rate",
    sample_set: str = "box",
    ax: Axes | None = None,
    relative: bool = True,
) -> Axes:
    """Worst-case objective (x) against a simulated figure (y), one line per instance and ε.

    Parameters
    ----------
    rows
        Rows of the study's CSV (strings are fine).
    y
        Column to plot upwards: ``"on_time_rate"`` (default), ``"mean_latency"``...
    sample_set
        Which samples: ``"box"`` (default) or ``"budget-G"``.
    ax
        Axes to draw on (default: a new figure).
    relative
        Plot the objective (and a latency ``y``) as % above the nominal plan's, so that
        instances of different sizes share the axes (default).
    """
    ax = new_axes(ax, (6.0, 4.0))
    groups: dict[str, list[tuple[float, float, str]]] = {}
    for r in rows:
        if str(r.get("sample_set")) != sample_set:
            continue
        xv, yv = _num(r.get("objective")), _num(r.get(y))
        if xv is None or yv is None:
            continue
        rel = "ρ" if str(r.get("relative")).lower() in ("true", "1") else ""
        label = f"{r['instance']}, ε={float(r['epsilon']):g}{rel}"
        groups.setdefault(label, []).append((xv, yv, str(r["plan"])))
    latency_like = y.endswith("latency")
    for label, points in sorted(groups.items()):
        if relative:
            ref = next((p for p in points if p[2] == "nominal"), None)
            if ref is None or ref[0] <= 0:
                continue
            points = [
                (100 * (xv / ref[0] - 1), 100 * (yv / ref[1] - 1) if latency_like and ref[1] else yv, plan)
                for xv, yv, plan in points
            ]
        points.sort()
        (line,) = ax.plot([p[0] for p in points], [p[1] for p in points], alpha=0.6, label=label)
        for xv, yv, plan in points:
            ax.plot([xv], [yv], marker=_marker(plan), color=line.get_color(), linestyle="none")
    what = "worst-case objective (promised total latency)"
    ax.set_xlabel(f"{what}, % above the nominal plan's" if relative else what)
    ylabel = f"{y.replace('_', ' ')} on {sample_set} samples"
    ax.set_ylabel(f"{ylabel}, % vs nominal plan" if relative and latency_like else ylabel)
    ax.grid(True, alpha=0.3)
    if groups:
        ax.legend(fontsize="x-small", title="o nominal  ^ budget  s box", title_fontsize="x-small")
    return ax


def save_robustness_figure(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Draw on-time rate and mean latency against the worst-case objective, and save a PNG.

    ``path`` is a ``.png`` file or a folder (then ``robustness.png`` inside it); the file is
    written atomically. Returns the path written.
    """
    figure = Figure(figsize=(12, 4.5), layout="constrained")
    left, right = figure.subplots(1, 2)
    plot_price_of_robustness(rows, "on_time_rate", ax=left)
    plot_price_of_robustness(rows, "mean_latency", ax=right)
    figure.suptitle("Price of robustness: promised worst case vs realised on-time rate and latency (box samples)")
    target = Path(path)
    if target.is_dir() or target.suffix.lower() != ".png":
        target = target / "robustness.png"  # a folder, as for `bench paper --plot DIR`
    return save_figure(figure, target)
