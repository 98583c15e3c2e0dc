"""The benchmark instances: bundled with the package, or read from a folder the caller names.

The 30 Potvin–Bengio RC2 TSPTW files and the 56 Solomon instances (with the fleet and the
distance of their best-known VRPTW solutions) are package data (``rccvrptw/data``, read through
:mod:`importlib.resources`), copies of ``benchmarks/`` in the source tree. Every function
takes ``directory=None`` for the bundled copy, or a folder holding files of the same names.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

from rccvrptw.errors import InputError
from rccvrptw.io import parse_solomon, parse_tsptw
from rccvrptw.io.text_formats import Rounding
from rccvrptw.problem import ProblemData

__all__ = [
    "BKS_DISTANCE_COLUMN",
    "BKS_DISTANCE_SCALE",
    "RC2_FOLDER",
    "SOLOMON_FLEET_TABLE",
    "SOLOMON_FOLDER",
    "BestKnown",
    "Folder",
    "bundled",
    "rc2_names",
    "read_rc2",
    "read_solomon",
    "solomon_best_known",
    "solomon_fleet",
]

#: Folders of the bundled instances under ``rccvrptw/data``.
RC2_FOLDER, SOLOMON_FOLDER = "potvin_bengio", "solomon"
#: The table of the Solomon folder giving each instance's fleet (``instance,vehicles,...``).
SOLOMON_FLEET_TABLE = "vrptw_bks_distance_lkh3_x10.csv"
#: Its column of best-known distances: ten times the distance, every arc truncated to one decimal.
BKS_DISTANCE_COLUMN = "bks_distance_x10_floor1dec"
#: The factor of that column (distances × 10: integers, since every arc is a multiple of 0.1).
BKS_DISTANCE_SCALE = 10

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


@dataclass(frozen=True)
class BestKnown:
    """The best-known VRPTW solution of a Solomon instance: its vehicle count and total distance.

    The distance is that of the DIMACS convention, every arc's Euclidean length truncated to
    one decimal (``⌊10 d⌋ / 10``), the matrix :func:`read_solomon` gives with
    ``decimals=1, rounding="truncate"``.
    """

    vehicles: int
    distance: float


def _fleet_table(directory: Folder | None) -> list[dict[str, str]]:
    folder = _folder(directory, SOLOMON_FOLDER)
    table = folder.joinpath(SOLOMON_FLEET_TABLE)
    if not table.is_file():
        raise InputError(f"{table}: not found; give the folder of the Solomon files and {SOLOMON_FLEET_TABLE}")
    return list(csv.DictReader(io.StringIO(table.read_text(encoding="utf-8"))))


def solomon_fleet(directory: Folder | None = None) -> dict[str, int]:
    """Instance name (upper case) -> vehicles of its best-known VRPTW solution."""
    return {row["instance"].upper(): int(row["vehicles"]) for row in _fleet_table(directory)}


def solomon_best_known(directory: Folder | None = None) -> dict[str, BestKnown]:
    """Instance name (upper case) -> its best-known VRPTW solution (vehicles, truncated-distance total)."""
    out: dict[str, BestKnown] = {}
    for row in _fleet_table(directory):
        name = row["instance"].upper()
        try:
            scaled = int(row[BKS_DISTANCE_COLUMN])
        except (KeyError, TypeError, ValueError):
            raise InputError(
                f"{SOLOMON_FLEET_TABLE}: instance {name}: expected an integer in column {BKS_DISTANCE_COLUMN!r}"
            ) from None
        out[name] = BestKnown(vehicles=int(row["vehicles"]), distance=scaled / BKS_DISTANCE_SCALE)
    return out


def read_solomon(
    name: str,
    *,
    vehicles: int | None = None,
    directory: Folder | None = None,
    decimals: int | None = None,
    rounding: Rounding = "none",
) -> ProblemData:
    """The Solomon instance ``name`` (``C101``); ``vehicles`` overrides the file's fleet size.

    Travel times are unrounded Euclidean distances unless ``decimals`` and ``rounding`` say
    otherwise (:func:`rccvrptw.io.parse_solomon`; ``decimals=1, rounding="truncate"`` is the
    convention of the best-known distances, :func:`solomon_best_known`).
    """
    folder = _folder(directory, SOLOMON_FOLDER)
    file = folder.joinpath(f"{_stem(name).upper()}.txt")
    if not file.is_file():
        raise InputError(f"instance {name!r}: no file {file.name} in {folder}")
    return parse_solomon(
        file.read_text(encoding="utf-8"), vehicles=vehicles, decimals=decimals, rounding=rounding, source=str(file)
    )
