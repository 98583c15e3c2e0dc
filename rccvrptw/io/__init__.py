"""Reading and writing instances and solutions.

``read_instance`` does the file I/O and dispatches on the format; the ``parse_*`` functions
are pure (text in, :class:`~rccvrptw.ProblemData` out), so tests use inline strings.
``docs/formats.md`` describes every format and how it maps to the problem.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any, Literal

from rccvrptw.errors import InputError
from rccvrptw.io.atomic import atomic_write_bytes, atomic_write_text
from rccvrptw.io.json_format import InstanceModel, dump_json, parse_json, parse_solution_json, write_json
from rccvrptw.io.solutions import SOLUTION_FORMATS, detect_solution_format, read_solution, write_solution
from rccvrptw.io.text_formats import parse_solomon, parse_tsptw
from rccvrptw.io.vrplib_format import (
    dump_solution_vrplib,
    dump_vrplib,
    open_horizon,
    parse_solution_vrplib,
    parse_vrplib,
)
from rccvrptw.problem import ProblemData

__all__ = [
    "FORMATS",
    "SOLUTION_FORMATS",
    "InstanceModel",
    "atomic_write_bytes",
    "atomic_write_text",
    "detect_format",
    "detect_solution_format",
    "dump_json",
    "dump_solution_vrplib",
    "dump_vrplib",
    "open_horizon",
    "parse_json",
    "parse_solomon",
    "parse_solution_json",
    "parse_solution_vrplib",
    "parse_tsptw",
    "parse_vrplib",
    "read_instance",
    "read_solution",
    "write_json",
    "write_solution",
    "write_vrplib",
]

Format = Literal["auto", "tsptw", "solomon", "json", "vrplib"]
FORMATS: tuple[str, ...] = ("auto", "tsptw", "solomon", "json", "vrplib")

#: A VRPLIB file opens with ``KEYWORD : value`` lines such as these (TSPLIB's header keywords).
_VRPLIB_HEADER = re.compile(r"^(NAME|TYPE|COMMENT|DIMENSION|CAPACITY|EDGE_WEIGHT_TYPE|VEHICLES)\s*:", re.IGNORECASE)


def detect_format(text: str, path: str = "") -> str:
    """Tell the format from the contents (never from the file name).

    ``json``: the text starts with ``{``. ``vrplib``: the first line that is not blank or a
    ``#`` comment is a ``NAME :``/``TYPE :``/``DIMENSION :``... keyword line. ``tsptw``: that
    line is a lone integer. ``solomon``: a ``VEHICLE`` line among the first ten.
    """
    stripped = text.lstrip()
    if stripped.startswith("{"):
        return "json"
    content = [line.strip() for line in text.splitlines() if line.strip() and not line.strip().startswith("#")]
    first = content[0] if content else ""
    if _VRPLIB_HEADER.match(first):
        return "vrplib"
    if len(first.split()) == 1 and first.isdigit():
        return "tsptw"
    if any(line.strip().upper().startswith("VEHICLE") for line in text.splitlines()[:10]):
        return "solomon"
    raise InputError(f"{path or '<text>'}: cannot tell the format; pass --format {'|'.join(FORMATS[1:])}")


def read_instance(
    path: str | os.PathLike[str],
    format: Format | str = "auto",
    *,
    vehicles: int | None = None,
    capacity: float | None = None,
    **kwargs: Any,
) -> ProblemData:
    """Read an instance file.

    Parameters
    ----------
    path
        The file.
    format
        ``"auto"`` (default: detected from the contents), ``"tsptw"``, ``"solomon"``,
        ``"json"`` or ``"vrplib"`` (``.vrp`` files; needs the ``vrplib`` extra).
    vehicles, capacity
        Fleet; required for TSPTW files (which have none) and for VRPLIB files that give no
        fleet size; overrides for the others.
    **kwargs
        Other :class:`ProblemData` fields (``epsilon``, ``budget``, ``uncertainty``,
        ``return_to_depot``) and, for Solomon and VRPLIB, ``decimals``/``rounding``.
    """
    p = Path(path)
    if format not in FORMATS:
        raise InputError(f"format {format!r}: unknown; choose one of {', '.join(FORMATS)}")
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{p}: is a directory, expected an instance file") from None
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a text file") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from None
    fmt = detect_format(text, str(p)) if format == "auto" else format
    name = p.name[: -len(".txt")] if p.name.endswith(".txt") else p.stem
    if fmt == "tsptw":
        return parse_tsptw(text, vehicles=vehicles, capacity=capacity, name=name, source=str(p), **kwargs)
    if fmt == "solomon":
        return parse_solomon(text, vehicles=vehicles, capacity=capacity, source=str(p), **kwargs)
    if fmt == "vrplib":
        return parse_vrplib(text, vehicles=vehicles, capacity=capacity, file_name=p.name, source=str(p), **kwargs)
    return parse_json(text, source=str(p), vehicles=vehicles, capacity=capacity, **kwargs)


def write_vrplib(data: ProblemData, path: str | os.PathLike[str]) -> Path:
    """Write a nominal instance as a VRPLIB ``.vrp`` file, atomically (see :func:`dump_vrplib`)."""
    return atomic_write_text(path, dump_vrplib(data))
