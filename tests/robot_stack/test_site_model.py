"""Tests of the site file's schema: the bundled site validates, malformed files name the field."""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Callable
from importlib import resources
from typing import Any

import pytest

from robot_stack.errors import MapError, RobotStackError
from robot_stack.map import BUNDLED_SITE, load_site, load_site_map, load_site_model, read_site_file
from robot_stack.site_model import SiteModel, parse_site
from robot_stack.trials import load_field_trial_spec
from robot_stack.validation import format_location

BUNDLED: dict[str, Any] = json.loads(
    resources.files("robot_stack").joinpath("data", BUNDLED_SITE).read_text(encoding="utf-8")
)


def _site(**top: Any) -> dict[str, Any]:
    """A small valid site: three nodes in a line, paved and gravel, plus ``top`` keys."""
    return {
        "surfaces": {"paved": 0.01, "gravel": 0.09},
        "nodes": [
            {"name": "depot", "x": 0, "y": 0, "kind": "depot", "label": 0},
            {"name": "a", "x": 10, "y": 0, "kind": "delivery", "label": 1},
            {"name": "w", "x": 10, "y": 10},
        ],
        "edges": [{"u": "depot", "v": "a"}, {"u": "a", "v": "w", "surface": "gravel"}],
        **top,
    }


def test_bundled_site_validates_and_keeps_its_sections() -> None:
    """The bundled parking lot follows the schema, with its field and VMM trials."""
    model = load_site_model()
    assert isinstance(model, SiteModel)
    assert model == parse_site(BUNDLED, "bundled")
    assert load_site() == BUNDLED
    assert model.name == "parking_lot" and len(model.nodes) == 8 and len(model.edges) == 14
    assert model.field_trial is not None and model.field_trial.customers == ["D1", "D2", "D3", "D4", "D5"]
    assert model.vmm_trial is not None and (model.vmm_trial.start, model.vmm_trial.end) == ("strip_start", "strip_end")
    assert model.edges[9].patches == [(20.0, 30.0, "gravel")]


def test_minimal_site_loads_with_defaults(tmp_path) -> None:
    """Optional sections default: name ``site``, no boundary, flat ground, waypoint kind, paved edges."""
    path = tmp_path / "small.json"
    path.write_text(json.dumps(_site()))
    site = load_site_map(path)
    assert site.name == "site" and site.boundary is None and site.grade == (0.0, 0.0)
    assert site.graph.nodes["w"]["kind"] == "waypoint" and "label" not in site.graph.nodes["w"]
    assert site.graph.edges["depot", "a"]["roughness"] == [(0.0, 10.0, 0.01)]
    assert site.path(["a", "w"]).sigma == (0.09,)
    with pytest.raises(RobotStackError, match=r"small\.json: no 'field_trial' section"):
        load_field_trial_spec(path)


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """An edit that sets the item at a dotted path (``edges.3.surface``) to ``value``."""

    def edit(obj: dict[str, Any]) -> None:
        *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in parents:
            obj = obj[p]
        obj[last] = value

    return edit


def _drop(path: str) -> Callable[[dict[str, Any]], None]:
    """An edit that deletes the item at a dotted path."""

    def edit(obj: dict[str, Any]) -> None:
        *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in parents:
            obj = obj[p]
        del obj[last]

    return edit


MALFORMED = [
    # wrong types
    (_set("nodes.2.x", "115"), r"nodes\[2\]\.x: Input should be a valid number \(got '115'\)"),
    (_set("nodes.0.label", True), r"nodes\[0\]\.label: Input should be a valid integer \(got True\)"),
    (_set("nodes.0.name", 5), r"nodes\[0\]\.name: Input should be a valid string \(got 5\)"),
    (_set("nodes.1.y", float("nan")), r"nodes\[1\]\.y: Input should be a finite number"),
    (_set("nodes", {"depot": [5, 5]}), r"nodes: Input should be a valid list"),
    (_set("nodes.0.kind", "dock"), r"nodes\[0\]\.kind: Input should be 'depot', 'delivery' or 'waypoint'"),
    (_set("grade", [0.01]), r"grade\[1\]: Field required"),
    (_set("boundary", [[0, 0], [1, 1]]), r"boundary: List should have at least 3 items"),
    (_set("edges.9.patches.0", [20, "30", "gravel"]), r"edges\[9\]\.patches\[0\]\[1\]: Input should be a valid number"),
    (_set("field_trial.parcels.0.mass_kg", 0), r"field_trial\.parcels\[0\]\.mass_kg: Input should be greater than 0"),
    (_set("field_trial.windows.strict.D1", [440]), r"field_trial\.windows\.strict\.D1\[1\]: Field required"),
    # missing fields
    (_drop("nodes.1.y"), r"nodes\[1\]\.y: Field required"),
    (_drop("edges.3.u"), r"edges\[3\]\.u: Field required"),
    (_drop("nodes"), r"nodes: Field required"),
    (_drop("field_trial.depot"), r"field_trial\.depot: Field required"),
    (_drop("vmm_trial.start"), r"vmm_trial\.start: Field required"),
    # out of range
    (_set("surfaces.gravel", -0.1), r"surfaces\.gravel: Input should be greater than or equal to 0 \(got -0\.1\)"),
    (_set("edges.9.patches.0", [20, 300, "gravel"]), r"edges\[9\]\.patches\[0\]: \[20, 300\] must lie within the edge"),
    (
        _set("field_trial.windows.strict.D1", [700, 620]),
        r"field_trial\.windows\.strict\.D1: ready time 700 is after due time 620",
    ),
    # unknown keys
    (_set("nodez", []), r"nodez: unknown key; remove it or fix its spelling"),
    (_set("edges.3.surfce", "paved"), r"edges\[3\]\.surfce: unknown key"),
    (_set("field_trial.robots", 1), r"field_trial\.robots: unknown key"),
    # cross-references
    (_set("edges.3.v", "D9"), r"edges\[3\]\.v: edge 'depot'-'D9' names unknown node 'D9'"),
    (_set("edges.3.surface", "grass"), r"edges\[3\]\.surface: unknown surface 'grass'; define it in 'surfaces'"),
    (_set("edges.9.patches.0", [20, 30, "mud"]), r"edges\[9\]\.patches\[0\]: unknown surface 'mud'"),
    (_set("edges.1", {"u": "D1", "v": "depot"}), r"edges\[1\]: edge 'D1'-'depot' repeats edges\[0\]"),
    (_set("nodes.2.name", "D1"), r"nodes\[2\]\.name: 'D1' is already the name of nodes\[1\]"),
    (_set("nodes.2.label", 1), r"nodes\[2\]\.label: 1 is already the label of nodes\[1\]"),
    (_set("field_trial.customers.1", "D7"), r"field_trial\.customers\[1\]: unknown node 'D7'"),
    (_drop("field_trial.parcels.2"), r"field_trial\.parcels: customer 'D3' has no parcel"),
    (_drop("field_trial.windows.strict.D2"), r"field_trial\.windows\.strict: no window for 'D2'"),
    (_set("vmm_trial.end", "nowhere"), r"vmm_trial\.end: unknown node 'nowhere'"),
]


@pytest.mark.parametrize(("edit", "match"), MALFORMED)
def test_malformed_site_files_name_the_field(tmp_path, edit: Callable[[dict[str, Any]], None], match: str) -> None:
    """Wrong types, missing fields, bad values, unknown keys and dangling names: one MapError naming file and field."""
    obj = copy.deepcopy(BUNDLED)
    edit(obj)
    path = tmp_path / "lot.json"
    path.write_text(json.dumps(obj))
    with pytest.raises(MapError, match=rf"^{re.escape(str(path))}: (.*; )?{match}") as info:
        load_site_map(path)
    assert "\n" not in str(info.value)


def test_every_entry_point_validates(tmp_path) -> None:
    """read_site_file, load_site, load_site_model, load_site_map and load_field_trial_spec reject the same file."""
    obj = copy.deepcopy(BUNDLED)
    obj["field_trial"]["parcels"][0]["length_mm"] = -120
    path = tmp_path / "lot.json"
    path.write_text(json.dumps(obj))
    for load in (read_site_file, load_site, load_site_model, load_site_map, load_field_trial_spec):
        with pytest.raises(MapError, match=r"field_trial\.parcels\[0\]\.length_mm: Input should be greater than 0"):
            load(path)


def test_unreadable_files_and_many_problems(tmp_path) -> None:
    """Invalid JSON names the line, a list is no site, and a long list of problems is cut after five."""
    path = tmp_path / "bad.json"
    path.write_text('{\n  "nodes": [\n    {"name": "a",}\n  ]\n}\n')
    with pytest.raises(MapError, match=r"bad\.json, line 3: invalid JSON"):
        load_site_map(path)
    path.write_text("[]")
    with pytest.raises(MapError, match=r"bad\.json: expected a JSON object with nodes and edges, got list"):
        load_site_map(path)
    obj = _site(edges=[{"u": "depot", "v": f"n{k}"} for k in range(8)])
    path.write_text(json.dumps(obj))
    with pytest.raises(MapError, match=r"edges\[0\]\.v: .*; edges\[4\]\.v: .*; and 3 more$"):
        load_site_map(path)


def test_the_schema_alone_checks_nothing_across_fields() -> None:
    """An edge to an unknown node passes the schema; :meth:`SiteModel.problems` catches it."""
    model = SiteModel.model_validate(_site(edges=[{"u": "depot", "v": "x"}]))
    assert model.problems() == ["edges[0].v: edge 'depot'-'x' names unknown node 'x'"]
    assert parse_site(_site(), "ok.json").problems() == []


def test_field_paths() -> None:
    """Locations print as field paths; keys that are no identifiers are quoted."""
    assert format_location(("edges", 3, "surface")) == "edges[3].surface"
    assert format_location(("field_trial", "windows", "a b", "D1")) == "field_trial.windows['a b'].D1"
    assert format_location(()) == ""
