"""The site file's schema: a pydantic model of the JSON that describes a delivery site.

A site file (the bundled one is ``robot_stack/data/parking_lot.json``)::

    {
      "name": "parking_lot",                          # optional, default "site"
      "description": "...",                           # optional
      "boundary": [[0, 0], [120, 0], [120, 50], ...],   # optional polygon, >= 3 vertices
      "grade": [0.01, 0.005],                         # optional slope (dz/dx, dz/dy)
      "surfaces": {"paved": 0.01, "gravel": 0.09},    # name -> height std. dev. sigma (m), >= 0
      "nodes": [{"name": "depot", "x": 5, "y": 5, "kind": "depot", "label": 0}, ...],
      "edges": [{"u": "D3", "v": "D4", "surface": "paved", "patches": [[20, 30, "gravel"]]}, ...],
      "field_trial": {                                # optional
        "depot": "depot", "customers": ["D1", ...],
        "parcels": [{"customer": "D1", "length_mm": 120, "mass_kg": 1.5}, ...],
        "windows": {"relaxed": {"D1": [0, 1500], ...}, ...}
      },
      "vmm_trial": {"start": "strip_start", "end": "strip_end"}   # optional
    }

A node's ``kind`` is ``depot``, ``delivery`` or ``waypoint`` (the default) and ``label`` is
the planner's integer id of a depot or delivery node. An edge's ``surface`` defaults to
``paved``; a patch ``[start_m, end_m, surface]`` is measured from the ``u`` end. Unknown keys
are errors, and so are wrong types: numbers must be JSON numbers, names JSON strings.

:func:`parse_site` validates the schema, then what a schema cannot say (edges and trials name
known nodes and surfaces, names and labels are unique, patches lie on their edge, every
customer of the field trial has a parcel and a window). Every problem is reported as one
:class:`~robot_stack.errors.MapError` line that names the file and the field path, e.g.
``site.json: edges[3].surface: unknown surface 'grass'; define it in 'surfaces'``.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any, Literal

from pydantic import Field, StrictInt, StrictStr, ValidationError

from robot_stack.errors import MapError
from robot_stack.validation import (
    NonNegative,
    Number,
    Positive,
    StrictModel,
    format_location,
    join_problems,
    validation_problems,
)

__all__ = [
    "EdgeModel",
    "FieldTrialModel",
    "NodeModel",
    "ParcelModel",
    "SiteModel",
    "VMMTrialModel",
    "parse_site",
]


class NodeModel(StrictModel):
    """A map node: its name, position (m), kind and, for the depot and deliveries, planner label."""

    name: StrictStr
    x: Number
    y: Number
    kind: Literal["depot", "delivery", "waypoint"] = "waypoint"
    label: StrictInt | None = None


class EdgeModel(StrictModel):
    """A drivable edge between two nodes, its surface and rougher patches ``[start_m, end_m, surface]``."""

    u: StrictStr
    v: StrictStr
    surface: StrictStr = "paved"
    patches: list[tuple[NonNegative, NonNegative, StrictStr]] = Field(default_factory=list)


class ParcelModel(StrictModel):
    """The parcel of one field-trial customer."""

    customer: StrictStr
    length_mm: Positive
    mass_kg: Positive


class FieldTrialModel(StrictModel):
    """The ``field_trial`` section: depot, customers, their parcels, and named sets of time windows (s)."""

    depot: StrictStr
    customers: list[StrictStr] = Field(min_length=1)
    parcels: list[ParcelModel]
    windows: dict[str, dict[str, tuple[NonNegative, NonNegative]]] = Field(min_length=1)


class VMMTrialModel(StrictModel):
    """The ``vmm_trial`` section: the two ends of the rough test strip."""

    start: StrictStr
    end: StrictStr


class SiteModel(StrictModel):
    """Schema of a site file; :meth:`problems` lists what the schema alone cannot check."""

    name: StrictStr = "site"
    description: StrictStr = ""
    boundary: list[tuple[Number, Number]] | None = Field(default=None, min_length=3)
    grade: tuple[Number, Number] = (0.0, 0.0)
    surfaces: dict[str, NonNegative] = Field(default_factory=dict)
    nodes: list[NodeModel] = Field(min_length=1)
    edges: list[EdgeModel] = Field(default_factory=list)
    field_trial: FieldTrialModel | None = None
    vmm_trial: VMMTrialModel | None = None

    def problems(self) -> list[str]:
        """Cross-references the schema cannot express, each as ``"field.path: what is wrong"``."""
        return [*self._node_problems(), *self._edge_problems(), *self._trial_problems()]

    def _node_problems(self) -> list[str]:
        out = []
        seen_names: dict[str, int] = {}
        seen_labels: dict[int, int] = {}
        for i, node in enumerate(self.nodes):
            if node.name in seen_names:
                out.append(f"nodes[{i}].name: {node.name!r} is already the name of nodes[{seen_names[node.name]}]")
            seen_names.setdefault(node.name, i)
            if node.label is None:
                continue
            if node.label in seen_labels:
                out.append(f"nodes[{i}].label: {node.label} is already the label of nodes[{seen_labels[node.label]}]")
            seen_labels.setdefault(node.label, i)
        return out

    def _edge_problems(self) -> list[str]:
        out = []
        position = {n.name: (n.x, n.y) for n in self.nodes}
        seen: dict[frozenset[str], int] = {}
        for i, edge in enumerate(self.edges):
            where = f"edges[{i}]"
            unknown = [(key, name) for key, name in (("u", edge.u), ("v", edge.v)) if name not in position]
            for key, name in unknown:
                out.append(f"{where}.{key}: edge {edge.u!r}-{edge.v!r} names unknown node {name!r}")
            if edge.surface not in self.surfaces:
                out.append(f"{where}.surface: unknown surface {edge.surface!r}; define it in 'surfaces'")
            if unknown:
                continue
            pair = frozenset((edge.u, edge.v))
            if pair in seen:
                out.append(f"{where}: edge {edge.u!r}-{edge.v!r} repeats edges[{seen[pair]}]")
            seen.setdefault(pair, i)
            length = math.dist(position[edge.u], position[edge.v])
            if length <= 0:
                out.append(f"{where}: edge {edge.u!r}-{edge.v!r} joins two nodes at the same position")
                continue
            for k, (start, end, surface) in enumerate(edge.patches):
                if not start < end <= length:
                    out.append(
                        f"{where}.patches[{k}]: [{start:g}, {end:g}] must lie within the edge "
                        f"{edge.u!r}-{edge.v!r} (length {length:.2f} m) with start < end"
                    )
                if surface not in self.surfaces:
                    out.append(f"{where}.patches[{k}]: unknown surface {surface!r}; define it in 'surfaces'")
        return out

    def _trial_problems(self) -> list[str]:
        out = []
        known = {n.name for n in self.nodes}
        if self.vmm_trial is not None:
            for end in ("start", "end"):
                name = getattr(self.vmm_trial, end)
                if name not in known:
                    out.append(f"vmm_trial.{end}: unknown node {name!r}")
        trial = self.field_trial
        if trial is None:
            return out
        if trial.depot not in known:
            out.append(f"field_trial.depot: unknown node {trial.depot!r}")
        for i, name in enumerate(trial.customers):
            if name not in known:
                out.append(f"field_trial.customers[{i}]: unknown node {name!r}")
        for name, count in Counter(trial.customers).items():
            if count > 1:
                out.append(f"field_trial.customers: {name!r} is listed {count} times")
        parcels = Counter(p.customer for p in trial.parcels)
        for name, count in parcels.items():
            if count > 1:
                out.append(f"field_trial.parcels: customer {name!r} has {count} parcels; give one")
        for name in trial.customers:
            if name not in parcels:
                out.append(f"field_trial.parcels: customer {name!r} has no parcel")
        for set_name, windows in trial.windows.items():
            where = format_location(("field_trial", "windows", set_name))
            missing = [c for c in trial.customers if c not in windows]
            if missing:
                out.append(f"{where}: no window for {', '.join(map(repr, missing))}")
            for customer, (ready, due) in windows.items():
                if ready > due:
                    at = format_location(("field_trial", "windows", set_name, customer))
                    out.append(f"{at}: ready time {ready:g} is after due time {due:g}")
        return out


def parse_site(obj: Any, source: str) -> SiteModel:
    """Validate a decoded site file.

    Parameters
    ----------
    obj
        The decoded JSON.
    source
        The file's name, for messages.

    Raises
    ------
    MapError
        One line naming ``source`` and every field path that is wrong (at most
        :data:`~robot_stack.validation.MAX_PROBLEMS`, then how many more).
    """
    if not isinstance(obj, dict):
        raise MapError(f"{source}: expected a JSON object with nodes and edges, got {type(obj).__name__}")
    try:
        model = SiteModel.model_validate(obj)
    except ValidationError as exc:
        raise MapError(f"{source}: {join_problems(validation_problems(exc, root='site'))}") from None
    problems = model.problems()
    if problems:
        raise MapError(f"{source}: {join_problems(problems)}")
    return model
