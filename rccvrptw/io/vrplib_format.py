"""VRPLIB instance (``.vrp``) and solution (``.sol``) files.

Instances are parsed by the maintained `vrplib <https://github.com/PyVRP/VRPLIB>`_ package
(the optional extra ``rccvrptw[vrplib]``), with this project's strict checks on top: the raw
text is scanned first, so a malformed number, a missing column, a node id out of order or a
second depot is an :class:`~rccvrptw.InstanceFormatError` naming the file and the line, never
a silent ``-1``, ``NaN`` or shifted column. ``docs/formats.md`` states how a file maps to the
problem (CCVRP semantics, fleet, rounding, instances without time windows).

Solution files are read and written here without the package: ``Route #k: c1 c2 ...`` lines
with customer labels (the depot is ``0``), then ``Cost <objective>``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rccvrptw.errors import InputError, InstanceFormatError
from rccvrptw.evaluate import Solution
from rccvrptw.io.text_formats import Rounding
from rccvrptw.problem import ProblemData

__all__ = [
    "EDGE_WEIGHT_TYPES",
    "ROUNDINGS",
    "dump_solution_vrplib",
    "dump_vrplib",
    "open_horizon",
    "parse_solution_vrplib",
    "parse_vrplib",
]

Problems = list[tuple[int | None, str]]

#: Problem types read (``TYPE :``); time windows are read whenever the section is there.
TYPES = ("CVRP", "VRPTW", "CVRPTW")
#: Supported ``EDGE_WEIGHT_TYPE`` values: Euclidean (unrounded unless ``rounding`` says so),
#: Euclidean rounded up / down by definition of the type, and an explicit matrix.
EDGE_WEIGHT_TYPES = ("EUC_2D", "CEIL_2D", "FLOOR_2D", "EXPLICIT")
#: ``EDGE_WEIGHT_FORMAT`` values of an explicit matrix that the vrplib package reads.
EDGE_WEIGHT_FORMATS = ("FULL_MATRIX", "LOWER_ROW")
#: Accepted values of ``rounding=`` (Euclidean ``EUC_2D`` distances only).
ROUNDINGS: tuple[Rounding, ...] = ("none", "round", "truncate")

_SPECIFICATIONS = (
    "NAME",
    "COMMENT",
    "TYPE",
    "DIMENSION",
    "CAPACITY",
    "VEHICLES",
    "SERVICE_TIME",
    "EDGE_WEIGHT_TYPE",
    "EDGE_WEIGHT_FORMAT",
    "NODE_COORD_TYPE",
    "DISPLAY_DATA_TYPE",
)
_NOT_MODELLED = {
    "DISTANCE": "route length limits (DISTANCE) are not part of the problem",
    "CAPACITY_SECTION": "vehicle-specific capacities in a VRPLIB file are not read; give capacities in JSON",
    "VEHICLES_DEPOT_SECTION": "several depots are not part of the problem",
}
#: Data sections read, with the columns of each row after the node id.
_ROW_SECTIONS = {
    "NODE_COORD": ("x", "y"),
    "DEMAND": ("demand",),
    "TIME_WINDOW": ("ready", "due"),
    "SERVICE_TIME": ("service",),
}
_OTHER_SECTIONS = ("EDGE_WEIGHT", "DEPOT", "DISPLAY_DATA")
_FLEET_IN_NAME = re.compile(r"-k(\d+)(?![0-9])", re.IGNORECASE)


def _vrplib_parser() -> Any:
    """The vrplib package's text parser, imported on first use (an optional extra)."""
    try:
        from vrplib.parse import parse_vrplib as parse
    except ImportError:
        raise InputError('reading VRPLIB .vrp files needs the vrplib package: pip install "rccvrptw[vrplib]"') from None
    return parse


# ---------------------------------------------------------------------- the raw text


@dataclass(frozen=True)
class _Section:
    name: str
    line: int
    rows: tuple[tuple[int, tuple[str, ...]], ...]


@dataclass(frozen=True)
class _Layout:
    specs: dict[str, tuple[int, str]]
    sections: dict[str, _Section]


def _scan(text: str, source: str) -> _Layout:
    """Group the lines as the vrplib package does, keeping line numbers; reject what it would misread."""
    problems: Problems = []
    specs: dict[str, tuple[int, str]] = {}
    sections: dict[str, _Section] = {}
    current: tuple[str, int, list[tuple[int, tuple[str, ...]]]] | None = None

    def close() -> None:
        if current is not None:
            sections[current[0]] = _Section(current[0], current[1], tuple(current[2]))

    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line == "EOF":
            break
        if "EOF" in line:
            problems.append((no, "'EOF' inside a line ends the file for the vrplib package; remove it"))
            break
        if "_SECTION" in line:
            close()
            header = line.strip(" :")
            if not header.endswith("_SECTION") or len(header.split()) != 1:
                problems.append((no, f"expected a section header alone on its line, found {line[:40]!r}"))
                current = None
                continue
            name = header.removesuffix("_SECTION")
            if name in sections:
                problems.append((no, f"{header} appears twice"))
            current = (name, no, [])
        elif ":" in line:
            if current is not None:
                problems.append((no, f"a 'KEYWORD : value' line after {current[0]}_SECTION; specifications come first"))
                continue
            key, value = (part.strip() for part in line.split(":", 1))
            key = key.upper()
            if key in specs:
                problems.append((no, f"{key} is given twice (first on line {specs[key][0]})"))
            specs[key] = (no, value)
        elif current is not None:
            current[2].append((no, tuple(line.split())))
        else:
            problems.append((no, f"expected 'KEYWORD : value' or a *_SECTION header, found {line[:40]!r}"))
    close()
    if problems:
        raise InstanceFormatError(source, problems)
    if not specs and not sections:
        raise InstanceFormatError(source, [(None, "empty file")])
    return _Layout(specs, sections)


def _number(tok: str) -> float | None:
    try:
        value = float(tok)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _integer(tok: str) -> int | None:
    try:
        return int(tok)
    except ValueError:
        return None


# ---------------------------------------------------------------------- specifications


@dataclass(frozen=True)
class _Specs:
    name: str | None
    dimension: int
    edge_weight_type: str
    edge_weight_format: str | None
    capacity: float | None
    vehicles: int | None
    service_time: float | None


def _check_specs(layout: _Layout, source: str) -> _Specs:
    problems: Problems = []
    specs = layout.specs
    for key, (no, _) in specs.items():
        if key in _NOT_MODELLED:
            problems.append((no, _NOT_MODELLED[key]))
        elif key not in _SPECIFICATIONS:
            problems.append((no, f"unknown keyword {key!r}; rccvrptw reads {', '.join(_SPECIFICATIONS)}"))

    def get(key: str) -> tuple[int, str] | None:
        return specs.get(key)

    missing = [k for k in ("TYPE", "DIMENSION", "EDGE_WEIGHT_TYPE") if k not in specs]
    for key in missing:
        problems.append((None, f"missing '{key} :' line"))
    if (typ := get("TYPE")) is not None and typ[1].upper() not in TYPES:
        problems.append((typ[0], f"TYPE {typ[1]!r} is not read; rccvrptw reads {', '.join(TYPES)}"))
    dimension = 0
    if (dim := get("DIMENSION")) is not None:
        value = _integer(dim[1])
        if value is None or value < 2:
            problems.append((dim[0], f"DIMENSION: expected an integer >= 2 (depot + customers), found {dim[1]!r}"))
        else:
            dimension = value
    ewt = get("EDGE_WEIGHT_TYPE")
    if ewt is not None and ewt[1].upper() not in EDGE_WEIGHT_TYPES:
        problems.append(
            (ewt[0], f"EDGE_WEIGHT_TYPE {ewt[1]!r} is not supported; use one of {', '.join(EDGE_WEIGHT_TYPES)}")
        )
    ewf = get("EDGE_WEIGHT_FORMAT")
    if ewt is not None and ewt[1].upper() == "EXPLICIT":
        if ewf is None:
            problems.append(
                (ewt[0], f"EXPLICIT edge weights need 'EDGE_WEIGHT_FORMAT : {' | '.join(EDGE_WEIGHT_FORMATS)}'")
            )
        elif ewf[1].upper() not in EDGE_WEIGHT_FORMATS:
            problems.append(
                (ewf[0], f"EDGE_WEIGHT_FORMAT {ewf[1]!r} is not read; use {' or '.join(EDGE_WEIGHT_FORMATS)}")
            )
    elif ewf is not None and ewf[1].upper() != "FUNCTION":
        problems.append((ewf[0], f"EDGE_WEIGHT_FORMAT {ewf[1]!r} applies to EXPLICIT edge weights only"))
    if (nct := get("NODE_COORD_TYPE")) is not None and nct[1].upper() not in ("TWOD_COORDS", "NO_COORDS"):
        problems.append((nct[0], f"NODE_COORD_TYPE {nct[1]!r}: only two-dimensional coordinates are read"))
    capacity = _positive("CAPACITY", get("CAPACITY"), problems)
    service = _nonnegative("SERVICE_TIME", get("SERVICE_TIME"), problems)
    vehicles = None
    if (veh := get("VEHICLES")) is not None:
        vehicles = _integer(veh[1])
        if vehicles is None or vehicles < 1:
            problems.append((veh[0], f"VEHICLES: expected a positive integer, found {veh[1]!r}"))
    if problems:
        raise InstanceFormatError(source, problems)
    assert ewt is not None
    name = specs["NAME"][1] if "NAME" in specs else None
    return _Specs(
        name=name or None,
        dimension=dimension,
        edge_weight_type=ewt[1].upper(),
        edge_weight_format=ewf[1].upper() if ewf is not None else None,
        capacity=capacity,
        vehicles=vehicles,
        service_time=service,
    )


def _positive(key: str, spec: tuple[int, str] | None, problems: Problems) -> float | None:
    if spec is None:
        return None
    value = _number(spec[1])
    if value is None or value <= 0:
        problems.append((spec[0], f"{key}: expected a positive number, found {spec[1]!r}"))
    return value


def _nonnegative(key: str, spec: tuple[int, str] | None, problems: Problems) -> float | None:
    if spec is None:
        return None
    value = _number(spec[1])
    if value is None or value < 0:
        problems.append((spec[0], f"{key}: expected a non-negative number, found {spec[1]!r}"))
    return value


# ---------------------------------------------------------------------- data sections


def _check_sections(layout: _Layout, specs: _Specs, source: str) -> None:
    problems: Problems = []
    sections = layout.sections
    for name, sec in sections.items():
        if f"{name}_SECTION" in _NOT_MODELLED:
            problems.append((sec.line, _NOT_MODELLED[f"{name}_SECTION"]))
        elif name not in _ROW_SECTIONS and name not in _OTHER_SECTIONS:
            known = ", ".join(f"{s}_SECTION" for s in (*_ROW_SECTIONS, *_OTHER_SECTIONS))
            problems.append((sec.line, f"{name}_SECTION is not read (rccvrptw reads {known})"))
    typ = layout.specs["TYPE"]
    required = ["DEMAND", "DEPOT"]
    required.append("EDGE_WEIGHT" if specs.edge_weight_type == "EXPLICIT" else "NODE_COORD")
    if typ[1].upper() != "CVRP":
        required.append("TIME_WINDOW")
    for name in required:
        if name not in sections:
            problems.append((None, f"missing {name}_SECTION"))
    if specs.edge_weight_type != "EXPLICIT" and "EDGE_WEIGHT" in sections:
        problems.append(
            (sections["EDGE_WEIGHT"].line, f"EDGE_WEIGHT_SECTION with EDGE_WEIGHT_TYPE {specs.edge_weight_type}")
        )
    if specs.service_time is not None and "SERVICE_TIME" in sections:
        problems.append((sections["SERVICE_TIME"].line, "service times given both as SERVICE_TIME and a section"))
    for name, columns in _ROW_SECTIONS.items():
        if name in sections:
            _check_rows(sections[name], columns, specs.dimension, problems)
    if "DEPOT" in sections:
        _check_depot(sections["DEPOT"], specs.dimension, problems)
    if "EDGE_WEIGHT" in sections and specs.edge_weight_type == "EXPLICIT":
        _check_matrix(sections["EDGE_WEIGHT"], specs, problems)
    if problems:
        raise InstanceFormatError(source, problems)


def _check_rows(sec: _Section, columns: Sequence[str], size: int, problems: Problems) -> None:
    """Rows ``id value...``: ids 1..size in order, every value a finite number within its range."""
    shape = " ".join(("id", *columns))
    for expected, (no, toks) in enumerate(sec.rows, start=1):
        if expected > size:
            problems.append((no, f"{sec.name}_SECTION has more than DIMENSION = {size} rows"))
            return
        if len(toks) != 1 + len(columns):
            problems.append((no, f"{sec.name}_SECTION: expected '{shape}', found {' '.join(toks)!r}"))
            continue
        node = _integer(toks[0])
        if node is None:
            problems.append((no, f"{sec.name}_SECTION: node id {toks[0]!r} is not an integer"))
            continue
        if not 1 <= node <= size:
            problems.append((no, f"{sec.name}_SECTION: node id {node} is out of range 1..{size}"))
            continue
        if node != expected:
            problems.append(
                (no, f"{sec.name}_SECTION: node {node} where {expected} was expected (ids 1..{size} in order)")
            )
            continue
        values = [_number(t) for t in toks[1:]]
        bad = [t for t, v in zip(toks[1:], values) if v is None]
        if bad:
            problems.append((no, f"{sec.name}_SECTION, node {node}: expected a finite number, found {bad[0]!r}"))
            continue
        _check_values(sec.name, node, [v for v in values if v is not None], no, problems)
    if len(sec.rows) < size:
        problems.append((sec.line, f"{sec.name}_SECTION has {len(sec.rows)} rows; DIMENSION is {size}"))


def _check_values(section: str, node: int, values: list[float], no: int, problems: Problems) -> None:
    label = "depot" if node == 1 else f"node {node}"
    if section == "DEMAND":
        if values[0] < 0:
            problems.append((no, f"{label}: negative demand {values[0]:g}"))
        elif node == 1 and values[0] != 0:
            problems.append((no, f"depot: demand {values[0]:g}; the depot's demand must be 0"))
    elif section == "TIME_WINDOW":
        ready, due = values
        if ready < 0:
            problems.append((no, f"{label}: negative ready time {ready:g}"))
        elif ready > due:
            problems.append((no, f"{label}: ready time {ready:g} is after due time {due:g}"))
        elif node == 1 and ready != 0:
            problems.append((no, f"depot: ready time {ready:g}; routes leave the depot at time 0, so it must be 0"))
    elif section == "SERVICE_TIME" and values[0] < 0:
        problems.append((no, f"{label}: negative service time {values[0]:g}"))


def _check_depot(sec: _Section, size: int, problems: Problems) -> None:
    """``DEPOT_SECTION``: node 1 alone, then ``-1``."""
    depots: list[tuple[int, int]] = []
    ended = False
    for no, toks in sec.rows:
        node = _integer(toks[0]) if len(toks) == 1 else None
        if node is None:
            problems.append((no, f"DEPOT_SECTION: expected one node id per line, found {' '.join(toks)!r}"))
            return
        if ended:
            problems.append((no, "DEPOT_SECTION: content after the closing -1"))
            return
        if node == -1:
            ended = True
        elif not 1 <= node <= size:
            problems.append((no, f"DEPOT_SECTION: node id {node} is out of range 1..{size}"))
            return
        else:
            depots.append((no, node))
    if not ended:
        problems.append((sec.line, "DEPOT_SECTION must end with -1"))
    if not depots:
        problems.append((sec.line, "DEPOT_SECTION names no depot"))
    elif len(depots) > 1:
        ids = ", ".join(str(d) for _, d in depots)
        problems.append((depots[1][0], f"several depots ({ids}); the problem has one depot, node 1"))
    elif depots[0][1] != 1:
        problems.append((depots[0][0], f"the depot is node {depots[0][1]}; rccvrptw needs the depot to be node 1"))


def _check_matrix(sec: _Section, specs: _Specs, problems: Problems) -> None:
    size = specs.dimension
    for no, toks in sec.rows:
        for tok in toks:
            value = _number(tok)
            if value is None:
                problems.append((no, f"EDGE_WEIGHT_SECTION: expected a finite number, found {tok!r}"))
                return
            if value < 0:
                problems.append((no, f"EDGE_WEIGHT_SECTION: negative travel time {value:g}"))
                return
    if specs.edge_weight_format == "FULL_MATRIX":
        for row, (no, toks) in enumerate(sec.rows):
            if len(toks) != size:
                problems.append((no, f"EDGE_WEIGHT_SECTION: row {row + 1} has {len(toks)} entries, expected {size}"))
                return
        if len(sec.rows) != size:
            problems.append((sec.line, f"EDGE_WEIGHT_SECTION: {len(sec.rows)} FULL_MATRIX rows, expected {size}"))
    else:
        count = sum(len(toks) for _, toks in sec.rows)
        need = size * (size - 1) // 2
        if count != need:
            problems.append((sec.line, f"EDGE_WEIGHT_SECTION: {count} entries; LOWER_ROW of {size} nodes needs {need}"))


# ---------------------------------------------------------------------- building the instance


def open_horizon(travel_time: NDArray[np.float64], service_time: NDArray[np.float64]) -> float:
    """A due time no route can reach: the window ``[0, H]`` given to instances without windows.

    ``H`` bounds every arrival of every route, the return included: all service times plus,
    for every customer, its longest incoming arc, plus the longest arc back to the depot
    (rounded up). Pass the worst-case travel times (``d̄ + ε``) to keep the windows open under
    deviations. A tight bound keeps the MILP's big-M constants small.
    """
    d = np.array(travel_time, dtype=np.float64)
    np.fill_diagonal(d, 0.0)
    incoming = d[:, 1:].max(axis=0).sum()
    back = d[1:, 0].max()
    return float(math.ceil(float(service_time.sum() + incoming + back)))


def _euclidean(coords: NDArray[np.float64]) -> NDArray[np.float64]:
    # Differences first, as ProblemData.from_coordinates: the package's |a|² + |b|² − 2a·b form
    # returns NaN for coincident points with fractional coordinates.
    diff = coords[:, None, :] - coords[None, :, :]
    return np.asarray(np.sqrt((diff**2).sum(axis=2)), dtype=np.float64)


def _rounded(dist: NDArray[np.float64], rounding: str, decimals: int) -> NDArray[np.float64]:
    scale = 10.0**decimals
    if rounding == "round":  # TSPLIB's nint: halves round up
        return np.floor(dist * scale + 0.5) / scale
    # The 1e-9 guards against 2.9999999 truncating to 2.9 for exact decimal distances.
    return np.floor(dist * scale + 1e-9) / scale


def _fleet_size(specs: _Specs, vehicles: int | None, file_name: str, source: str) -> int:
    if vehicles is not None:
        return vehicles
    if specs.vehicles is not None:
        return specs.vehicles
    for text in (specs.name or "", file_name):
        hit = _FLEET_IN_NAME.search(text)
        if hit and int(hit.group(1)) >= 1:
            return int(hit.group(1))
    raise InputError(
        f"{source}: the file gives no fleet size (no VEHICLES keyword, no '-kN' in its name); "
        "give vehicles=K (CLI: --vehicles K)"
    )


def parse_vrplib(
    text: str,
    *,
    vehicles: int | None = None,
    capacity: float | None = None,
    rounding: Rounding = "none",
    decimals: int | None = None,
    name: str | None = None,
    file_name: str = "",
    source: str = "<text>",
    **kwargs: Any,
) -> ProblemData:
    """Parse a VRPLIB instance (CVRP or VRPTW sections) as a cumulative problem.

    The objective is the library's: the sum over customers of the (worst-case) service start
    times, the return to the depot free (CCVRP). Travel times are the file's distances.
    Nodes are labelled ``0..N-1`` (the file's ids minus one, as in VRPLIB solution files).

    Parameters
    ----------
    text
        The file's contents.
    vehicles
        Fleet size; default the ``VEHICLES`` keyword, else the ``-kN`` of the name (``NAME``,
        then ``file_name``), else an error.
    capacity
        Vehicle capacity; default the ``CAPACITY`` keyword.
    rounding, decimals
        ``EUC_2D`` distances: ``"none"`` (default, unrounded Euclidean as in the CCVRP
        literature), ``"round"`` (TSPLIB's nearest integer with ``decimals=0``, the default)
        or ``"truncate"``, to ``decimals`` places. Other edge weight types define their own.
    name
        Instance name; default ``NAME``, else ``file_name``'s stem.
    file_name, source
        The file's name (for the ``-kN`` convention) and the name used in error messages.
    **kwargs
        Other :class:`ProblemData` fields (``epsilon``, ``budget``, ``uncertainty``,
        ``return_to_depot``). Instances without ``TIME_WINDOW_SECTION`` get windows
        ``[0, H]`` with ``H`` from :func:`open_horizon` on the worst-case travel times of
        this uncertainty set; a set changed later with ``replace`` keeps that ``H``.
    """
    if rounding not in ROUNDINGS:
        raise InputError(f"rounding {rounding!r}: choose one of {', '.join(ROUNDINGS)}")
    if decimals is not None and (isinstance(decimals, bool) or not isinstance(decimals, int) or decimals < 0):
        raise InputError(f"decimals: expected a non-negative integer, got {decimals!r}")
    if rounding == "none" and decimals is not None:
        raise InputError("decimals: set rounding='round' or 'truncate' to round travel times")
    layout = _scan(text, source)
    specs = _check_specs(layout, source)
    _check_sections(layout, specs, source)
    if rounding != "none" and specs.edge_weight_type != "EUC_2D":
        raise InputError(
            f"{source}: rounding applies to EUC_2D distances; this file's EDGE_WEIGHT_TYPE is {specs.edge_weight_type}"
        )
    parsed = _parse_with_vrplib(text, source)
    size = specs.dimension
    coords = _array(parsed, "node_coord", (size, 2), source) if "NODE_COORD" in layout.sections else None
    if specs.edge_weight_type == "EXPLICIT":
        dist = _array(parsed, "edge_weight", (size, size), source)
    else:
        assert coords is not None
        dist = _euclidean(coords)
        if specs.edge_weight_type == "CEIL_2D":
            dist = np.ceil(dist)
        elif specs.edge_weight_type == "FLOOR_2D":
            dist = np.floor(dist)
        elif rounding != "none":
            dist = _rounded(dist, rounding, 0 if decimals is None else decimals)
    demand = _array(parsed, "demand", (size,), source)
    if "SERVICE_TIME" in layout.sections:
        service = _array(parsed, "service_time", (size,), source)
    else:
        service = np.full(size, specs.service_time or 0.0)
        service[0] = 0.0
    cap = capacity if capacity is not None else specs.capacity
    if cap is None:
        raise InputError(f"{source}: the file has no 'CAPACITY :' line; give capacity=C (CLI: --capacity C)")
    _check_demands_fit(layout.sections["DEMAND"], demand, cap, source)
    stem = re.sub(r"\.(vrp|txt)$", "", file_name.replace("\\", "/").rsplit("/", 1)[-1], flags=re.IGNORECASE)
    fields: dict[str, Any] = dict(
        travel_time=dist,
        service_time=service,
        demand=demand,
        capacity=cap,
        vehicles=_fleet_size(specs, vehicles, stem, source),
        name=name or specs.name or stem or "instance",
        node_ids=np.arange(size, dtype=np.int64),
        coordinates=coords,
        **kwargs,
    )
    if "TIME_WINDOW" in layout.sections:
        windows = _array(parsed, "time_window", (size, 2), source)
        return _build(source, ready=windows[:, 0], due=windows[:, 1], **fields)
    horizon = open_horizon(dist, service)
    data = _build(source, ready=np.zeros(size), due=np.full(size, horizon), **fields)
    worst = open_horizon(data.worst_travel_time, service)
    return data if worst <= horizon else data.replace(due=np.full(size, worst))


def _check_demands_fit(sec: _Section, demand: NDArray[np.float64], capacity: float, source: str) -> None:
    """A demand above the capacity, reported in the file's node ids and lines."""
    problems: Problems = [
        (no, f"node {i + 1}: demand {demand[i]:g} exceeds the vehicle capacity {capacity:g}")
        for i, (no, _) in enumerate(sec.rows)
        if demand[i] > capacity
    ]
    if problems:
        raise InstanceFormatError(source, problems)


def _parse_with_vrplib(text: str, source: str) -> dict[str, Any]:
    parse = _vrplib_parser()
    try:
        parsed: dict[str, Any] = parse(text, compute_edge_weights=False)
    except (ValueError, RuntimeError, TypeError, IndexError) as exc:
        raise InstanceFormatError(source, [(None, f"the vrplib package cannot read it: {exc}")]) from None
    return parsed


def _array(parsed: dict[str, Any], key: str, shape: tuple[int, ...], source: str) -> NDArray[np.float64]:
    try:
        arr = np.asarray(parsed[key], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        arr = np.empty(0)
    if arr.shape != shape:
        raise InstanceFormatError(
            source, [(None, f"{key.upper()}_SECTION: read as shape {arr.shape}, expected {shape}")]
        )
    return arr


def _build(source: str, **fields: Any) -> ProblemData:
    try:
        return ProblemData(**fields)
    except InstanceFormatError:
        raise
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from exc


# ---------------------------------------------------------------------- writing instances


def _num(x: float) -> str:
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 2**53 else repr(x)


def dump_vrplib(data: ProblemData) -> str:
    """Write a nominal instance as VRPLIB text (``VRPTW``, explicit ``FULL_MATRIX`` travel times).

    The travel times are written exactly (shortest round-trip decimals), so reading the text
    back gives the same instance. VRPLIB has no field for an uncertainty set, a per-vehicle
    capacity, ``return_to_depot`` or node labels other than ``0..n``: such instances raise
    :class:`~rccvrptw.InputError` rather than being written without them.
    """
    if not data.is_nominal:
        raise InputError("VRPLIB has no field for travel-time deviations; write data.replace(epsilon=0) or use JSON")
    if not np.all(data.capacity == data.capacity[0]):
        raise InputError("VRPLIB has one CAPACITY for every vehicle; this fleet is heterogeneous (use JSON)")
    if data.return_to_depot:
        raise InputError("VRPLIB has no keyword for return_to_depot; use JSON")
    size = data.num_customers + 1
    if data.node_ids is not None and not np.array_equal(data.node_ids, np.arange(size)):
        raise InputError("VRPLIB numbers nodes 1..N: relabel with data.replace(node_ids=range(n + 1)) or use JSON")
    if any(bad in data.name for bad in ("\n", "EOF", "_SECTION")) or data.name != data.name.strip():
        raise InputError(f"name {data.name!r}: a VRPLIB NAME is one line without 'EOF', '_SECTION' or edge spaces")
    lines = [
        f"NAME : {data.name}",
        "COMMENT : written by rccvrptw",
        "TYPE : VRPTW",
        f"DIMENSION : {size}",
        f"VEHICLES : {data.num_vehicles}",
        f"CAPACITY : {_num(data.capacity[0])}",
        "EDGE_WEIGHT_TYPE : EXPLICIT",
        "EDGE_WEIGHT_FORMAT : FULL_MATRIX",
        "EDGE_WEIGHT_SECTION",
    ]
    lines += [" ".join(_num(v) for v in row) for row in data.travel_time]
    if data.coordinates is not None:
        lines.append("NODE_COORD_SECTION")
        lines += [f"{i + 1} {_num(x)} {_num(y)}" for i, (x, y) in enumerate(data.coordinates)]
    lines.append("DEMAND_SECTION")
    lines += [f"{i + 1} {_num(q)}" for i, q in enumerate(data.demand)]
    lines.append("TIME_WINDOW_SECTION")
    lines += [f"{i + 1} {_num(r)} {_num(u)}" for i, (r, u) in enumerate(zip(data.ready, data.due))]
    lines.append("SERVICE_TIME_SECTION")
    lines += [f"{i + 1} {_num(s)}" for i, s in enumerate(data.service_time)]
    lines += ["DEPOT_SECTION", "1", "-1", "EOF"]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- solution files

_ROUTE = re.compile(r"^route\s*#?\s*(\S*?)\s*:(.*)$", re.IGNORECASE)


def dump_solution_vrplib(routes: Iterable[Iterable[int]], cost: float | None = None) -> str:
    """``Route #k: ...`` lines (customer labels, empty routes left out) and ``Cost <cost>``."""
    kept = [list(r) for r in routes]
    kept = [r for r in kept if r]
    if not kept:
        raise InputError("a VRPLIB solution file needs at least one non-empty route")
    lines = [f"Route #{k}: {' '.join(str(int(c)) for c in r)}" for k, r in enumerate(kept, start=1)]
    if cost is not None:
        if not math.isfinite(cost):
            raise InputError(f"cost: expected a finite number, got {cost!r}")
        lines.append(f"Cost {_num(cost)}")
    return "\n".join(lines) + "\n"


def parse_solution_vrplib(text: str, data: ProblemData, *, source: str = "<text>") -> Solution:
    """Read a VRPLIB solution: ``Route #k: c1 c2 ...`` lines with customer labels of ``data``.

    Other ``key value`` lines (``Cost 123.4``, ``Time 5``) are allowed; ``Cost`` must be a
    number. The cost is not used: the evaluator computes the objective of the routes.
    """
    problems: Problems = []
    routes: list[list[int]] = []
    labels = set(data.node_ids.tolist()) if data.node_ids is not None else set(range(data.num_customers + 1))
    depot = data.label(0)
    seen: dict[int, int] = {}
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        hit = _ROUTE.match(line)
        if hit is None:
            parts = re.split(r"\s*:\s*|\s+", line, maxsplit=1)
            key, value = parts[0], (parts[1] if len(parts) > 1 else "")
            if key.lower() == "cost" and _number(value) is None:
                problems.append((no, f"Cost: expected a number, found {value!r}"))
            elif not value:
                problems.append((no, f"expected 'Route #k: customers' or 'Key value', found {line[:40]!r}"))
            continue
        route = _route(hit.group(2).split(), no, labels, depot, seen, problems)
        if route is not None:
            routes.append(route)
    if not problems and not routes:
        problems.append((None, "no 'Route #k: ...' line"))
    if problems:
        raise InstanceFormatError(source, problems)
    return Solution.from_labels(data, routes)


def _route(
    toks: list[str], no: int, labels: set[int], depot: int, seen: dict[int, int], problems: Problems
) -> list[int] | None:
    if not toks:
        problems.append((no, "empty route"))
        return None
    route = []
    for tok in toks:
        c = _integer(tok)
        if c is None:
            problems.append((no, f"customer {tok!r} is not an integer"))
            return None
        if c == depot:
            problems.append((no, f"route contains the depot {c}; list customers only"))
            return None
        if c not in labels:
            problems.append((no, f"customer {c} is not in the instance"))
            return None
        if c in seen:
            problems.append((no, f"customer {c} is already on line {seen[c]}"))
            return None
        seen[c] = no
        route.append(c)
    return route
