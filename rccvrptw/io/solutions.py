"""Solution files: the rccvrptw JSON result and the VRPLIB ``.sol`` format.

A solution names customers by their labels in the instance (``ProblemData.node_ids``): the
ids of a JSON or Solomon file, ``0..N-1`` for a VRPLIB instance (the file's ids minus one,
as VRPLIB solution files number them).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from rccvrptw.errors import InputError
from rccvrptw.evaluate import Solution
from rccvrptw.io.atomic import atomic_write_text
from rccvrptw.io.json_format import parse_solution_json
from rccvrptw.io.vrplib_format import dump_solution_vrplib, parse_solution_vrplib
from rccvrptw.problem import ProblemData
from rccvrptw.result import Result

__all__ = ["SOLUTION_FORMATS", "detect_solution_format", "read_solution", "write_solution"]

SolutionFormat = Literal["auto", "json", "vrplib"]
SOLUTION_FORMATS: tuple[str, ...] = ("auto", "json", "vrplib")


def detect_solution_format(text: str, path: str = "") -> str:
    """``json`` for a document starting with ``{`` or ``[``, ``vrplib`` for ``Route #k:`` lines."""
    stripped = text.lstrip()
    if stripped.startswith(("{", "[")):
        return "json"
    if any(line.strip().lower().startswith("route") for line in text.splitlines()):
        return "vrplib"
    raise InputError(f"{path or '<text>'}: not a solution file (neither JSON nor VRPLIB 'Route #k:' lines)")


def read_solution(
    path: str | os.PathLike[str], data: ProblemData, *, format: SolutionFormat | str = "auto"
) -> Solution:
    """Read a solution file for ``data``.

    Parameters
    ----------
    path
        The file.
    data
        The instance the routes refer to (customer labels as in its file).
    format
        ``"auto"`` (default: from the contents), ``"json"`` (``rccvrptw solve --output``) or
        ``"vrplib"`` (``Route #k: ...`` lines).
    """
    if format not in SOLUTION_FORMATS:
        raise InputError(f"format {format!r}: unknown; choose one of {', '.join(SOLUTION_FORMATS)}")
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a text file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read solution file ({exc.strerror})") from None
    fmt = detect_solution_format(text, str(p)) if format == "auto" else format
    if fmt == "vrplib":
        return parse_solution_vrplib(text, data, source=str(p))
    return parse_solution_json(text, data, source=str(p))


def write_solution(
    result: Result | Mapping[str, Any],
    path: str | os.PathLike[str],
    *,
    format: SolutionFormat | str = "auto",
) -> Path:
    """Write a result atomically, as JSON or as a VRPLIB ``.sol`` file.

    Parameters
    ----------
    result
        A :class:`~rccvrptw.Result` or its dictionary (:meth:`Result.to_dict`, possibly with
        extra keys); the VRPLIB format uses its ``routes`` and ``objective``.
    path
        The file to write.
    format
        ``"auto"`` (default: ``vrplib`` for a ``.sol`` file, JSON otherwise), ``"json"`` or
        ``"vrplib"``.
    """
    if format not in SOLUTION_FORMATS:
        raise InputError(f"format {format!r}: unknown; choose one of {', '.join(SOLUTION_FORMATS)}")
    doc = dict(result.to_dict() if isinstance(result, Result) else result)
    fmt = format if format != "auto" else ("vrplib" if Path(path).suffix.lower() == ".sol" else "json")
    if fmt == "json":
        return atomic_write_text(path, json.dumps(doc, indent=2) + "\n")
    routes = doc.get("routes")
    if not isinstance(routes, list) or not routes:
        raise InputError(f"{path}: the result has no routes to write as a VRPLIB solution")
    owners = doc.get("route_vehicle") or []
    if len(set(owners)) < len(owners):
        raise InputError(
            f"{path}: a VRPLIB solution lists routes, not which vehicle drives them, and this plan has vehicles "
            "with several trips; write it as JSON"
        )
    cost = doc.get("objective")
    return atomic_write_text(path, dump_solution_vrplib(routes, None if cost is None else float(cost)))
