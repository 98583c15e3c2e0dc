"""The benchmark instances: bundled with the package, or read from a folder the caller names.

The 30 Potvin–Bengio RC2 TSPTW files and the 56 Solomon instances (with the fleet of their
best-known VRPTW solutions) are package data (``rccvrptw/data``, read through
:mod:`importlib.resources`), copies of ``benchmarks/`` in the source tree. Every function
takes ``directory=None`` for the bundled copy, or a folder holding files of the same names.
"""

from __future__ import annotations

import csv
import io
import os
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

from rccvrptw.errors import InputError
from rccvrptw.io import parse_solomon, parse_tsptw
from rccvrptw.problem import ProblemData

__all__ = [
    "RC2_FOLDER",
    "SOLOMON_FLEET_TABLE",
    "SOLOMON_FOLDER",
    "Folder",
    "bundled",
    "rc2_names",
    "read_rc2",
    "read_solomon",
    "solomon_fleet",
]

#: Folders of the bundled instances under ``rccvrptw/data``.
RC2_FOLDER, SOLOMON_FOLDER = "potvin_bengio", "solomon"
#: The table of the Solomon folder giving each instance's fleet (``instance,vehicles,...``).
SOLOMON_FLEET_TABLE = "vrptw_bks_distance_lkh3_x10.csv"

#: A folder of instance files: a path, or a bundled resource folder.
Folder = str | os.PathLike[str] | Traversable


def bundled(folder: str) -> Traversable:
    """The bundled folder ``rccvrptw/data/<folder>``."""
    return files("rccvrptw").joinpath("data", folder)


def _folder(directory: Folder | None, default: str) -> Traversable:
    if directory is None:
        return bundled(default)
    if isinstance(directory, str | os.PathLike):
        return Path(directory)
    return directory


def _stem(name: str) -> str:
    return name[: -len(".txt")] if name.endswith(".txt") else name


def rc2_names(directory: Folder | None = None) -> list[str]:
    """Sorted names (``rc_201.1`` ...) of the RC2 TSPTW files in ``directory`` (default: bundled)."""
    folder = _folder(directory, RC2_FOLDER)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder; point it at the Potvin–Bengio rc_2*.txt files")
    names = sorted(_stem(f.name) for f in folder.iterdir() if f.name.startswith("rc_2") and f.name.endswith(".txt"))
    if not names:
        raise InputError(f"{folder}: no rc_2*.txt files there; point it at the Potvin–Bengio folder")
    return names


def read_rc2(name: str, *, vehicles: int, capacity: float, directory: Folder | None = None) -> ProblemData:
    """The RC2 TSPTW instance ``name`` (``rc_207.4``) with ``vehicles`` vehicles of ``capacity``."""
    folder = _folder(directory, RC2_FOLDER)
    stem = _stem(name)
    file = folder.joinpath(f"{stem}.txt")
    if not file.is_file():
        raise InputError(f"instance {name!r}: no file {stem}.txt in {folder}")
    return parse_tsptw(
        file.read_text(encoding="utf-8"), vehicles=vehicles, capacity=capacity, name=stem, source=str(file)
    )


def solomon_fleet(directory: Folder | None = None) -> dict[str, int]:
    """Instance name (upper case) -> vehicles of its best-known VRPTW solution."""
    folder = _folder(directory, SOLOMON_FOLDER)
    table = folder.joinpath(SOLOMON_FLEET_TABLE)
    if not table.is_file():
        raise InputError(f"{table}: not found; give the folder of the Solomon files and {SOLOMON_FLEET_TABLE}")
    rows = csv.DictReader(io.StringIO(table.read_text(encoding="utf-8")))
    return {row["instance"].upper(): int(row["vehicles"]) for row in rows}


def read_solomon(name: str, *, vehicles: int | None = None, directory: Folder | None = None) -> ProblemData:
    """The Solomon instance ``name`` (``C101``); ``vehicles`` overrides the file's fleet size."""
    folder = _folder(directory, SOLOMON_FOLDER)
    file = folder.joinpath(f"{_stem(name).upper()}.txt")
    if not file.is_file():
        raise InputError(f"instance {name!r}: no file {file.name} in {folder}")
    return parse_solomon(file.read_text(encoding="utf-8"), vehicles=vehicles, source=str(file))
