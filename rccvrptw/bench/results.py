"""Result tables of benchmark runs: CSV appended row by row, flushed, resumable.

An interrupted run keeps every finished row; ``resume`` skips rows whose key is present.
Only the driver of a sweep writes (:mod:`rccvrptw.bench.sweep`); whole-file rewrites (a new
file, dropping a torn last line, the final ordering of a sweep) are atomic.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from rccvrptw.io.atomic import atomic_write_text

__all__ = ["ResultsWriter", "as_frame", "read_rows", "records"]


def read_rows(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """All complete rows of a results CSV (a torn last line is ignored)."""
    p = Path(path)
    if not p.exists():
        return []
    with p.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        fields = reader.fieldnames or []
        return [row for row in reader if None not in row.values() and len(row) == len(fields)]


def as_frame(rows: pd.DataFrame | Iterable[Mapping[str, Any]], numeric: Iterable[str] = ()) -> pd.DataFrame:
    """``rows`` (a DataFrame, or dicts as read from a CSV) as a DataFrame with ``numeric`` columns as numbers.

    Empty or unreadable numbers become ``NaN``; a missing ``numeric`` column is added as ``NaN``.
    """
    frame = rows.copy() if isinstance(rows, pd.DataFrame) else pd.DataFrame([dict(r) for r in rows])
    for column in numeric:
        frame[column] = pd.to_numeric(frame[column], errors="coerce") if column in frame else float("nan")
    return frame


def records(table: pd.DataFrame) -> list[dict[str, Any]]:
    """The rows of ``table`` (its index levels as columns first) as dicts keyed by column name."""
    return [{str(k): v for k, v in row.items()} for row in table.reset_index().to_dict("records")]


class ResultsWriter:
    """Append rows to a CSV, one at a time, flushing and syncing after each.

    Parameters
    ----------
    path
        The CSV file.
    columns
        Column names, in order.
    key
        Columns that identify a row (e.g. instance, formulation, epsilon); with
        ``resume=True`` rows whose key is already in the file are reported by :meth:`done`.
    resume
        Keep an existing file and skip its rows; otherwise the file is started anew.
    """

    def __init__(
        self, path: str | os.PathLike[str], columns: Sequence[str], key: Sequence[str], *, resume: bool = False
    ) -> None:
        self.path = Path(path)
        self.columns = list(columns)
        self.key = list(key)
        missing = [k for k in self.key if k not in self.columns]
        if missing:
            raise ValueError(f"key columns {missing} are not columns")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        existing = read_rows(self.path) if resume else []
        self._done = {self.key_of(r) for r in existing}
        self.rewrite(existing)  # a new file, or the old one without a torn last line

    def key_of(self, row: Mapping[str, Any]) -> tuple[str, ...]:
        """The key of ``row`` as written in the file (its key columns, formatted)."""
        return tuple(_fmt(row.get(k, "")) for k in self.key)

    def rewrite(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Replace the file by the header and ``rows``, atomically."""
        text = io.StringIO(newline="")
        w = csv.DictWriter(text, fieldnames=self.columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: _fmt(r.get(c, "")) for c in self.columns})
        atomic_write_text(self.path, text.getvalue())

    def done(self, **key: Any) -> bool:
        """True when a row with this key is already in the file."""
        return self.key_of(key) in self._done

    def write(self, row: Mapping[str, Any]) -> None:
        """Append one row and flush it to disk."""
        with self.path.open("a", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=self.columns, extrasaction="ignore")
            w.writerow({c: _fmt(row.get(c, "")) for c in self.columns})
            fh.flush()
            os.fsync(fh.fileno())
        self._done.add(self.key_of(row))

    def rows(self) -> list[dict[str, str]]:
        """Every row in the file."""
        return read_rows(self.path)

    def table(self, numeric: Iterable[str] = ()) -> pd.DataFrame:
        """Every row in the file as a DataFrame (columns in order; ``numeric`` ones as numbers)."""
        return as_frame(pd.DataFrame(self.rows(), columns=self.columns), numeric)


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if value == value else ""
    return str(value)
