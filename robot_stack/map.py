"""The site map: a networkx graph of waypoints and drivable edges with a surface roughness field.

Nodes carry their position ``(x, y)`` in metres, a ``kind`` (``depot``, ``delivery`` or
``waypoint``) and, for the depot and delivery nodes, the integer ``label`` the planner uses.
Edges carry their ``length`` and a roughness *field*: a list of ``(start_m, end_m, sigma_m)``
intervals, measured from the edge's ``u`` end, giving the standard deviation of the ground's
height about its plane. The vibration monitoring module senses that field through synthetic
LiDAR scans; the vibration model shakes the robot with it.

Site files are JSON validated by the schema of :mod:`robot_stack.site_model`. The bundled
site (:func:`load_site_map`) resembles the seed's field site: a paved L-shaped
parking lot of 10,000 m² with the depot and five delivery nodes 5 m inside its six corners, a
gravel patch on one lane, and a 50 m sandy, uneven test strip south of the lot.
"""

from __future__ import annotations

import bisect
import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path as FilePath
from typing import Any

import numpy as np

try:
    import networkx as nx
except ModuleNotFoundError as exc:  # the ``robot`` extra
    raise ModuleNotFoundError(
        'robot_stack needs networkx for its site map: pip install "rccvrptw[robot]"', name=exc.name
    ) from exc
from numpy.typing import NDArray

from robot_stack.errors import MapError
from robot_stack.site_model import SiteModel, parse_site

__all__ = ["BUNDLED_SITE", "Path", "SiteMap", "load_site", "load_site_map", "load_site_model", "read_site_file"]

FloatArray = NDArray[np.float64]

#: File name of the bundled parking-lot site (package data).
BUNDLED_SITE = "parking_lot.json"


@dataclass(frozen=True, eq=False)
class Path:
    """A polyline the robot follows, with the ground roughness along it.

    Attributes
    ----------
    points
        ``(P, 2)`` vertices in metres, ``P >= 2``.
    nodes
        Names of the map nodes the path passes through (empty for ad-hoc paths).
    breaks
        Arc-length positions (m) where the roughness changes, starting at 0.
    sigma
        Ground height standard deviation (m) on ``[breaks[k], breaks[k+1])``.
    """

    points: FloatArray
    nodes: tuple[str, ...] = ()
    breaks: tuple[float, ...] = (0.0,)
    sigma: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise MapError(f"path: expected at least two (x, y) points, got shape {pts.shape}")
        seg = np.diff(pts, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        keep = np.concatenate([[True], seg_len > 1e-9])
        pts = pts[keep]
        if pts.shape[0] < 2:
            raise MapError("path: all points coincide; a path needs two distinct points")
        if len(self.breaks) != len(self.sigma) or not self.breaks or self.breaks[0] != 0.0:
            raise MapError("path: breaks and sigma must have the same length and breaks must start at 0")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        seg = np.diff(pts, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1])
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        # Plain Python lists: the simulator queries these once per time step.
        object.__setattr__(self, "_cum", cum.tolist())
        object.__setattr__(self, "_seg", (seg / lengths[:, None]).tolist())
        object.__setattr__(self, "_pts", pts.tolist())
        object.__setattr__(self, "_breaks", list(self.breaks))

    @property
    def length(self) -> float:
        """Total length in metres."""
        return float(self._cum[-1])  # type: ignore[attr-defined]

    @property
    def num_segments(self) -> int:
        """Number of straight segments."""
        return len(self._seg)  # type: ignore[attr-defined]

    def point_at(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` (clamped to the path)."""
        cum: list[float] = self._cum  # type: ignore[attr-defined]
        s = min(max(s, 0.0), cum[-1])
        k = min(bisect.bisect_right(cum, s) - 1, len(cum) - 2)
        ux, uy = self._seg[k]  # type: ignore[attr-defined]
        px, py = self._pts[k]  # type: ignore[attr-defined]
        d = s - cum[k]
        return px + ux * d, py + uy * d

    def heading_at(self, s: float) -> float:
        """Direction of travel (rad) at arc length ``s``."""
        cum: list[float] = self._cum  # type: ignore[attr-defined]
        k = min(max(bisect.bisect_right(cum, s) - 1, 0), len(cum) - 2)
        ux, uy = self._seg[k]  # type: ignore[attr-defined]
        return math.atan2(uy, ux)

    def project(self, x: float, y: float, segment: int = 0, window: int = 2) -> tuple[float, int]:
        """Arc length of the closest point to ``(x, y)``, searching segments ``segment..segment+window``.

        Returns ``(s, k)`` with ``k`` the segment found, to be passed back as the next hint:
        progress is monotone, so the search never looks behind the robot.
        """
        cum: list[float] = self._cum  # type: ignore[attr-defined]
        best = math.inf
        best_s, best_k = cum[segment], segment
        last = min(segment + window, len(cum) - 2)
        for k in range(segment, last + 1):
            px, py = self._pts[k]  # type: ignore[attr-defined]
            ux, uy = self._seg[k]  # type: ignore[attr-defined]
            seg_len = cum[k + 1] - cum[k]
            t = min(max((x - px) * ux + (y - py) * uy, 0.0), seg_len)
            dx, dy = px + ux * t - x, py + uy * t - y
            dist = dx * dx + dy * dy
            if dist < best - 1e-12:
                best, best_s, best_k = dist, cum[k] + t, k
        return best_s, best_k

    def sigma_at(self, s: float) -> float:
        """Ground roughness (height standard deviation, m) at arc length ``s``."""
        k = bisect.bisect_right(self._breaks, s) - 1  # type: ignore[attr-defined]
        return self.sigma[max(k, 0)]

    def sigma_between(self, a: NDArray[np.float64]) -> FloatArray:
        """Vectorised :meth:`sigma_at` for an array of arc lengths."""
        k = np.searchsorted(np.asarray(self.breaks), a, side="right") - 1
        return np.asarray(self.sigma, dtype=np.float64)[np.clip(k, 0, len(self.sigma) - 1)]

    def ahead(self, s: float, distance: float) -> FloatArray:
        """The polyline of the path from ``s`` up to ``distance`` metres further (the planned path ahead)."""
        cum: list[float] = self._cum  # type: ignore[attr-defined]
        end = min(s + distance, cum[-1])
        k0 = bisect.bisect_right(cum, s)
        k1 = bisect.bisect_left(cum, end)
        pts = [self.point_at(s), *self._pts[k0:k1], self.point_at(end)]  # type: ignore[attr-defined]
        return np.array(pts, dtype=np.float64)

    @classmethod
    def straight(cls, start: Sequence[float], end: Sequence[float], sigma: float = 0.0) -> Path:
        """A straight path of uniform roughness (for tests and scenarios)."""
        return cls(points=np.array([start, end], dtype=np.float64), sigma=(float(sigma),))


class SiteMap:
    """Waypoint graph of a delivery site.

    Parameters
    ----------
    graph
        Undirected networkx graph; nodes need ``x``, ``y`` and ``kind`` attributes, edges a
        ``roughness`` field (list of ``(start_m, end_m, sigma_m)`` from the ``u`` end, stored
        with the ``u`` node name under ``origin``). ``length`` is computed from the positions.
    name
        Site name, for reports.
    boundary
        Optional polygon of the drivable area, for plots and checks.
    grade
        Ground slope ``(dz/dx, dz/dy)``; the VMM's plane fit must see through it.
    """

    def __init__(
        self,
        graph: nx.Graph,
        *,
        name: str = "site",
        boundary: Sequence[Sequence[float]] | None = None,
        grade: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        graph = graph.copy()  # edge lengths are added below; leave the caller's graph alone
        for node, attrs in graph.nodes(data=True):
            for key in ("x", "y", "kind"):
                if key not in attrs:
                    raise MapError(f"map {name!r}: node {node!r} lacks the {key!r} attribute")
        for u, v, attrs in graph.edges(data=True):
            length = math.dist(self._xy(graph, u), self._xy(graph, v))
            if length <= 0:
                raise MapError(f"map {name!r}: edge {u!r}-{v!r} joins two nodes at the same position")
            attrs["length"] = length
            attrs.setdefault("roughness", [(0.0, length, 0.0)])
            attrs.setdefault("origin", u)
        if not nx.is_connected(graph):
            parts = [sorted(c) for c in nx.connected_components(graph)]
            raise MapError(f"map {name!r}: the graph is not connected (components {parts}); add edges")
        self.graph = graph
        self.name = name
        self.boundary = None if boundary is None else np.asarray(boundary, dtype=np.float64)
        self.grade = (float(grade[0]), float(grade[1]))

    @staticmethod
    def _xy(graph: nx.Graph, node: str) -> tuple[float, float]:
        a = graph.nodes[node]
        return float(a["x"]), float(a["y"])

    # ------------------------------------------------------------------ queries
    def position(self, node: str) -> tuple[float, float]:
        """``(x, y)`` of a node."""
        self._check(node)
        return self._xy(self.graph, node)

    def _check(self, node: str) -> None:
        if node not in self.graph:
            raise MapError(f"map {self.name!r}: no node named {node!r} (known: {', '.join(sorted(self.graph))})")

    @property
    def depot(self) -> str:
        """Name of the (first) depot node."""
        for node, kind in self.graph.nodes(data="kind"):
            if kind == "depot":
                return str(node)
        raise MapError(f"map {self.name!r}: no node of kind 'depot'")

    @property
    def delivery_nodes(self) -> list[str]:
        """Names of the delivery nodes, in file order."""
        return [str(n) for n, kind in self.graph.nodes(data="kind") if kind == "delivery"]

    def label(self, node: str) -> int:
        """The planner's integer label of a depot or delivery node."""
        self._check(node)
        lab = self.graph.nodes[node].get("label")
        if lab is None:
            raise MapError(f"map {self.name!r}: node {node!r} has no planner label; only depot/delivery nodes do")
        return int(lab)

    def node_of_label(self, label: int) -> str:
        """The node whose planner label is ``label``."""
        for node, lab in self.graph.nodes(data="label"):
            if lab is not None and int(lab) == int(label):
                return str(node)
        raise MapError(f"map {self.name!r}: no node has planner label {label}")

    def shortest_path(self, a: str, b: str) -> list[str]:
        """Node names of the shortest drivable path from ``a`` to ``b`` (by length)."""
        self._check(a)
        self._check(b)
        return [str(n) for n in nx.shortest_path(self.graph, a, b, weight="length")]

    def path_length(self, a: str, b: str) -> float:
        """Length (m) of the shortest path from ``a`` to ``b``."""
        self._check(a)
        self._check(b)
        return float(nx.shortest_path_length(self.graph, a, b, weight="length"))

    def path(self, nodes: Sequence[str]) -> Path:
        """Geometry and roughness profile of a walk along consecutive map nodes."""
        if len(nodes) < 2:
            raise MapError("path: need at least two nodes")
        points = [self.position(nodes[0])]
        breaks: list[float] = []
        sigma: list[float] = []
        offset = 0.0
        for u, v in itertools.pairwise(nodes):
            if not self.graph.has_edge(u, v):
                raise MapError(f"map {self.name!r}: no edge between {u!r} and {v!r}; use shortest_path")
            attrs = self.graph.edges[u, v]
            length = float(attrs["length"])
            field = sorted(attrs["roughness"])
            if attrs["origin"] != u:  # traversed backwards: mirror the field
                field = sorted((length - b, length - a, sg) for a, b, sg in field)
            for a, _b, sg in field:
                pos = offset + a
                if breaks and abs(pos - breaks[-1]) < 1e-9:
                    sigma[-1] = sg
                elif not sigma or sigma[-1] != sg:
                    breaks.append(pos)
                    sigma.append(sg)
            offset += length
            points.append(self.position(v))
        breaks[0] = 0.0
        return Path(points=np.array(points), nodes=tuple(nodes), breaks=tuple(breaks), sigma=tuple(sigma))

    def route_path(self, a: str, b: str) -> Path:
        """The :class:`Path` along the shortest drivable route from ``a`` to ``b``."""
        return self.path(self.shortest_path(a, b))

    def distance_matrix(self, nodes: Sequence[str]) -> FloatArray:
        """Shortest-path lengths (m) between ``nodes`` (row = from)."""
        m = len(nodes)
        out = np.zeros((m, m))
        for i, a in enumerate(nodes):
            lengths = nx.single_source_dijkstra_path_length(self.graph, a, weight="length")
            for j, b in enumerate(nodes):
                self._check(b)
                out[i, j] = lengths[b]
        return out

    def travel_time_matrix(self, nodes: Sequence[str], speed: float = 1.2) -> FloatArray:
        """Nominal travel times (s): shortest-path length over ``speed`` (default: the 1.2 m/s cap).

        This is the planner's first guess before calibration; it ignores acceleration, turns,
        the VMM and pedestrians, which the calibration loop measures instead.
        """
        if not (math.isfinite(speed) and speed > 0):
            raise MapError(f"speed: must be a positive number of m/s, got {speed!r}")
        return self.distance_matrix(nodes) / speed

    def contains(self, points: FloatArray) -> NDArray[np.bool_]:
        """Whether each ``(x, y)`` lies inside the site's boundary polygon (all true without one)."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        if self.boundary is None:
            return np.ones(len(pts), dtype=bool)
        poly = self.boundary
        x, y = pts[:, 0][:, None], pts[:, 1][:, None]
        x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
        x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
        crosses = ((y0 > y) != (y1 > y)) & (x < (x1 - x0) * (y - y0) / np.where(y1 != y0, y1 - y0, 1.0) + x0)
        return np.asarray(crosses.sum(axis=1) % 2 == 1)

    def __repr__(self) -> str:
        return f"SiteMap({self.name!r}, {self.graph.number_of_nodes()} nodes, {self.graph.number_of_edges()} edges)"


def _site_from_model(model: SiteModel) -> SiteMap:
    """The :class:`SiteMap` of a validated site description."""
    surfaces = model.surfaces
    graph = nx.Graph()
    for node in model.nodes:
        attrs: dict[str, Any] = {"x": node.x, "y": node.y, "kind": node.kind}
        if node.label is not None:
            attrs["label"] = node.label
        graph.add_node(node.name, **attrs)
    for edge in model.edges:
        length = math.dist(SiteMap._xy(graph, edge.u), SiteMap._xy(graph, edge.v))
        field = _roughness_field(length, surfaces[edge.surface], edge.patches, surfaces)
        graph.add_edge(edge.u, edge.v, surface=edge.surface, roughness=field, origin=edge.u)
    return SiteMap(graph, name=model.name, boundary=model.boundary, grade=model.grade)


def _roughness_field(
    length: float, base: float, patches: Iterable[tuple[float, float, str]], surfaces: Mapping[str, float]
) -> list[tuple[float, float, float]]:
    """Split ``[0, length]`` into intervals of the base surface and the given patches (validated to lie on the edge)."""
    cuts = [(0.0, length, base)]
    for a, b, name in patches:
        out = []
        for s0, s1, sg in cuts:
            if s1 <= a or s0 >= b:
                out.append((s0, s1, sg))
                continue
            if s0 < a:
                out.append((s0, a, sg))
            out.append((max(s0, a), min(s1, b), surfaces[name]))
            if s1 > b:
                out.append((b, s1, sg))
        cuts = out
    return cuts


def _decode(text: str, source: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise MapError(f"{source}, line {exc.lineno}: invalid JSON ({exc.msg})") from exc


def _read(path: str | FilePath | None) -> tuple[Any, str]:
    """The decoded JSON of a site file (the bundled one when ``path`` is ``None``) and its name for messages."""
    if path is None:
        text = resources.files("robot_stack").joinpath("data", BUNDLED_SITE).read_text(encoding="utf-8")
        return _decode(text, BUNDLED_SITE), BUNDLED_SITE
    try:
        text = FilePath(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MapError(f"{path}: no such site file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"{path}: cannot read the site file ({exc})") from None
    return _decode(text, str(path)), str(path)


def load_site_model(path: str | FilePath | None = None) -> SiteModel:
    """The validated description of a site file (default: the bundled parking lot).

    Raises
    ------
    MapError
        When the file is missing, is not JSON, or does not follow the schema of
        :mod:`robot_stack.site_model`; the message names the file and the field path.
    """
    obj, source = _read(path)
    return parse_site(obj, source)


def read_site_file(path: str | FilePath) -> dict[str, Any]:
    """The raw JSON description of a site file, validated (see :func:`load_site_model`)."""
    return load_site(path)


def load_site(path: str | FilePath | None = None) -> dict[str, Any]:
    """The raw, validated site description: the bundled parking lot by default."""
    obj, source = _read(path)
    parse_site(obj, source)
    raw: dict[str, Any] = obj
    return raw


def load_site_map(path: str | FilePath | None = None) -> SiteMap:
    """Build the :class:`SiteMap` of a site file (default: the bundled parking lot).

    Parameters
    ----------
    path
        JSON file with ``nodes`` (name, x, y, kind, label), ``edges`` (u, v, surface,
        optional ``patches`` ``[start_m, end_m, surface]``), ``surfaces`` (name → height
        standard deviation in m), optional ``name``, ``description``, ``boundary``, ``grade``,
        ``field_trial`` and ``vmm_trial`` (the schema: :mod:`robot_stack.site_model`).

    Raises
    ------
    MapError
        When the file is missing or malformed; the message names the file and the field path.
    """
    return _site_from_model(load_site_model(path))
