"""Parsers for the López-Ibáñez TSPTW and the Solomon VRPTW text formats.

``parse_*`` are pure functions from text to :class:`~rccvrptw.ProblemData`; problems are
collected and raised together as one :class:`~rccvrptw.InstanceFormatError` naming the file
and line. Validation of the values themselves (windows, demands...) is the problem data's.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from rccvrptw.errors import InputError, InstanceFormatError
from rccvrptw.problem import ProblemData

__all__ = ["parse_solomon", "parse_tsptw"]

Rounding = Literal["none", "round", "truncate"]


def _numbers(tokens: list[str], line_no: int, problems: list[tuple[int | None, str]]) -> list[float] | None:
    out = []
    for tok in tokens:
        try:
            value = float(tok)
        except ValueError:
            problems.append((line_no, f"expected a number, found {tok!r}"))
            return None
        if not math.isfinite(value):
            problems.append((line_no, f"expected a finite number, found {tok!r}"))
            return None
        out.append(value)
    return out


def _content_lines(text: str, *, comments: bool = False) -> list[tuple[int, list[str]]]:
    """Non-blank lines with their numbers; with ``comments``, lines starting with ``#`` are dropped."""
    return [
        (no, line.split())
        for no, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not (comments and line.lstrip().startswith("#"))
    ]


def _fleet(vehicles: int | None, capacity: float | None, source: str, fmt: str) -> tuple[int, float]:
    if vehicles is None or capacity is None:
        missing = " and ".join(x for x, v in (("vehicles", vehicles), ("capacity", capacity)) if v is None)
        raise InputError(f"{source}: {fmt} files define no fleet; give {missing} (CLI: --vehicles K --capacity C)")
    return vehicles, capacity


def _with_data_errors(source: str, build: Any) -> ProblemData:
    try:
        data: ProblemData = build()
    except InstanceFormatError:
        raise
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from exc
    return data


def parse_tsptw(
    text: str,
    *,
    vehicles: int | None = None,
    capacity: float | None = None,
    name: str = "instance",
    source: str = "<text>",
    **kwargs: Any,
) -> ProblemData:
    """Parse the López-Ibáñez TSPTW format.

    Line 1 holds ``n`` (nodes, depot included), then ``n`` rows of the travel-time matrix
    (row = from; each customer's service time is already added to its row, so the service
    time is 0 here), then ``n`` lines ``ready due``. Lines starting with ``#`` are comments,
    anywhere in the file (copies in circulation end with e.g. ``# Sum of service times: 1234``).
    The files define no fleet: ``vehicles`` and ``capacity`` are required. Demands default to
    one parcel per customer.

    Parameters
    ----------
    text
        The file's contents.
    vehicles, capacity
        The fleet (homogeneous).
    name, source
        Instance name and the file name used in error messages.
    **kwargs
        Other :class:`ProblemData` fields (``epsilon``, ``budget``, ``return_to_depot``...).
    """
    problems: list[tuple[int | None, str]] = []
    lines = _content_lines(text, comments=True)
    if not lines:
        raise InstanceFormatError(source, [(None, "empty file")])
    first_no, first = lines[0]
    if len(first) != 1 or not first[0].isdigit() or int(first[0]) < 2:
        raise InstanceFormatError(
            source, [(first_no, f"expected the number of nodes (an integer >= 2), found {' '.join(first)!r}")]
        )
    size = int(first[0])
    need = 1 + 2 * size
    if len(lines) < need:
        last = lines[-1][0]
        raise InstanceFormatError(
            source,
            [(last, f"file ends early: {size} nodes need {size} matrix rows and {size} window lines")],
        )
    matrix = np.zeros((size, size))
    for row in range(size):
        no, toks = lines[1 + row]
        if len(toks) != size:
            problems.append((no, f"matrix row {row} has {len(toks)} entries, expected {size}"))
            continue
        vals = _numbers(toks, no, problems)
        if vals is not None:
            matrix[row] = vals
    ready = np.zeros(size)
    due = np.zeros(size)
    for node in range(size):
        no, toks = lines[1 + size + node]
        if len(toks) != 2:
            problems.append((no, f"time window of node {node}: expected 'ready due', found {' '.join(toks)!r}"))
            continue
        vals = _numbers(toks, no, problems)
        if vals is not None:
            ready[node], due[node] = vals
            if vals[0] > vals[1]:
                label = "depot" if node == 0 else f"customer {node}"
                problems.append((no, f"{label}: ready time {vals[0]:g} is after due time {vals[1]:g}"))
    for no, toks in lines[need:]:
        problems.append((no, f"unexpected content after the time windows: {' '.join(toks)[:40]!r}"))
        break
    if problems:
        raise InstanceFormatError(source, problems)
    k, c = _fleet(vehicles, capacity, source, "TSPTW")
    return _with_data_errors(
        source,
        lambda: ProblemData(travel_time=matrix, ready=ready, due=due, capacity=c, vehicles=k, name=name, **kwargs),
    )


def parse_solomon(
    text: str,
    *,
    vehicles: int | None = None,
    capacity: float | None = None,
    decimals: int | None = None,
    rounding: Rounding = "none",
    name: str | None = None,
    source: str = "<text>",
    **kwargs: Any,
) -> ProblemData:
    """Parse the Solomon VRPTW format (name, ``VEHICLE`` block, ``CUSTOMER`` table).

    Travel times are Euclidean distances, unrounded by default. ``rounding="round"`` or
    ``"truncate"`` with ``decimals`` applies the usual conventions (e.g. truncation to one
    decimal for the exact VRPTW literature). Vehicle count and capacity come from the file
    unless ``vehicles``/``capacity`` override them. Customer ids are the ``CUST NO.`` column.
    """
    problems: list[tuple[int | None, str]] = []
    lines = _content_lines(text)
    if not lines:
        raise InstanceFormatError(source, [(None, "empty file")])
    inst_name = name or lines[0][1][0]
    upper = [(no, [t.upper() for t in toks]) for no, toks in lines]
    try:
        v_at = next(i for i, (_, toks) in enumerate(upper) if toks[0] == "VEHICLE")
        c_at = next(i for i, (_, toks) in enumerate(upper) if toks[0] == "CUSTOMER")
    except StopIteration:
        raise InstanceFormatError(source, [(None, "expected 'VEHICLE' and 'CUSTOMER' sections")]) from None
    if c_at < v_at + 3:
        raise InstanceFormatError(
            source, [(lines[v_at][0], "the VEHICLE section needs a header and 'NUMBER CAPACITY'")]
        )
    fleet_no, fleet_toks = lines[v_at + 2]
    fleet_vals = _numbers(fleet_toks, fleet_no, problems)
    if fleet_vals is not None and len(fleet_vals) != 2:
        problems.append((fleet_no, f"expected 'number capacity', found {' '.join(fleet_toks)!r}"))
        fleet_vals = None
    rows = []
    start = c_at + 1
    if start < len(lines) and not _is_number(lines[start][1][0]):
        start += 1  # the column header
    for no, toks in lines[start:]:
        if len(toks) != 7:
            problems.append((no, f"expected 7 columns (id x y demand ready due service), found {len(toks)}"))
            continue
        vals = _numbers(toks, no, problems)
        if vals is not None:
            rows.append((no, vals))
    if not problems and len(rows) < 2:
        problems.append((None, "the CUSTOMER table needs the depot and at least one customer"))
    for no, vals in rows:
        if vals[4] > vals[5]:
            label = "depot" if vals[0] == rows[0][1][0] else f"customer {int(vals[0])}"
            problems.append((no, f"{label}: ready time {vals[4]:g} is after due time {vals[5]:g}"))
        if not float(vals[0]).is_integer():
            problems.append((no, f"customer number {vals[0]:g} is not an integer"))
    if problems:
        raise InstanceFormatError(source, problems)
    assert fleet_vals is not None
    table = np.array([v for _, v in rows])
    k = int(fleet_vals[0]) if vehicles is None else vehicles
    cap = float(fleet_vals[1]) if capacity is None else capacity
    pts = table[:, 1:3]
    diff = pts[:, None, :] - pts[None, :, :]
    dist = np.sqrt((diff**2).sum(axis=2))
    if rounding != "none":
        if decimals is None:
            raise InputError("rounding: give decimals (e.g. decimals=1) with rounding='round' or 'truncate'")
        scale = 10.0**decimals
        # The 1e-9 guards against 2.9999999 truncating to 2.9 for exact decimal distances.
        dist = np.round(dist * scale) / scale if rounding == "round" else np.floor(dist * scale + 1e-9) / scale
    elif decimals is not None:
        raise InputError("decimals: set rounding='round' or 'truncate' to round travel times")
    return _with_data_errors(
        source,
        lambda: ProblemData(
            travel_time=dist,
            ready=table[:, 4],
            due=table[:, 5],
            service_time=table[:, 6],
            demand=table[:, 3],
            capacity=cap,
            vehicles=k,
            name=inst_name,
            node_ids=table[:, 0].astype(np.int64),
            coordinates=pts,
            **kwargs,
        ),
    )


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True
