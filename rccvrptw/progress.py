"""Progress tables for ``display=True``: fixed-width rows printed to standard output.

A method that reports progress builds a :class:`ProgressTable` with its columns, prints a
header, then offers a row as often as it likes; rows are printed at most every
``every`` seconds (a forced row always is). Output goes to :data:`sys.stdout` as it is when
the row is printed, so it shows in a terminal and in a Jupyter notebook alike, with no
logging setup. Nothing here is specific to a method.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TextIO

__all__ = ["Column", "ProgressTable", "format_value"]


@dataclass(frozen=True)
class Column:
    """One column: its heading, width and format (``"d"`` integer, ``"s"`` seconds, ``".2f"`` ...)."""

    heading: str
    width: int
    spec: str = ".2f"


def format_value(value: object, spec: str) -> str:
    """``value`` in ``spec``: ``"d"`` an integer, ``"s"`` seconds, ``"%"`` a share, else a float format.

    ``None`` and NaN print as ``-``; infinity as ``inf``.
    """
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, str):
        return value
    if spec == "d":
        return f"{int(value):d}"  # type: ignore[call-overload]
    number = float(value)  # type: ignore[arg-type]
    if math.isinf(number):
        return "inf" if number > 0 else "-inf"
    if spec == "s":
        return f"{number:.1f}s" if number < 1000 else f"{number:.0f}s"
    if spec == "%":
        return f"{100 * number:.2f}%"
    return format(number, spec)


class ProgressTable:
    """A table of progress rows, rate-limited, printed to ``stream`` (default: ``sys.stdout``).

    Parameters
    ----------
    columns
        The columns of every row, in order.
    every
        Minimum seconds between two rows that are not forced.
    stream
        Where to print; ``None`` means :data:`sys.stdout` at the time of printing.
    """

    def __init__(self, columns: Sequence[Column], *, every: float = 1.0, stream: TextIO | None = None) -> None:
        if not columns:
            raise ValueError("a progress table needs at least one column")
        self.columns = tuple(columns)
        self.every = float(every)
        self._stream = stream
        self._last = -math.inf

    @property
    def stream(self) -> TextIO:
        """The stream rows go to."""
        return self._stream if self._stream is not None else sys.stdout

    def say(self, text: str = "") -> None:
        """Print one free line (a title, a note, the final summary)."""
        print(text, file=self.stream, flush=True)

    def header(self) -> None:
        """Print the column headings and a rule."""
        self.say("  ".join(c.heading.rjust(c.width) for c in self.columns))
        self.say("  ".join("-" * c.width for c in self.columns))

    def due(self) -> bool:
        """Whether a row offered now would be printed (``every`` seconds since the last)."""
        return time.perf_counter() - self._last >= self.every

    def row(self, values: Sequence[object], *, force: bool = False) -> bool:
        """Print a row if one is due (or ``force``); whether it was printed."""
        if len(values) != len(self.columns):
            raise ValueError(f"a row needs {len(self.columns)} values, got {len(values)}")
        if not (force or self.due()):
            return False
        self._last = time.perf_counter()
        cells = (format_value(v, c.spec).rjust(c.width) for v, c in zip(values, self.columns, strict=True))
        self.say("  ".join(cells))
        return True
