"""argparse types shared by the command lines: numbers with a sign rule, comma-separated lists.

Each type raises :class:`argparse.ArgumentTypeError` with a message naming the bad value, so
the parser reports it in one line (exit 2).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TypeVar

__all__ = ["comma_list", "nonnegative_float", "nonnegative_int", "positive_float", "positive_int"]

T = TypeVar("T")


def _number(text: str, kind: Callable[[str], T], what: str) -> T:
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def positive_float(text: str) -> float:
    """argparse type: a positive finite number."""
    value = _number(text, float, "a number")
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a non-negative finite number."""
    value = _number(text, float, "a number")
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a non-negative number, got {text}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    value = _number(text, int, "an integer")
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    value = _number(text, int, "an integer")
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be non-negative, got {value}")
    return value


def comma_list(kind: Callable[[str], T], option: str) -> Callable[[str], list[T]]:
    """argparse type: a non-empty comma-separated list of ``kind`` values (e.g. ``0,5``) for ``option``."""

    def parse(text: str) -> list[T]:
        try:
            values = [kind(t.strip()) for t in text.split(",") if t.strip()]
        except (ValueError, argparse.ArgumentTypeError):
            raise argparse.ArgumentTypeError(f"{option}: expected a comma-separated list, got {text!r}") from None
        if not values:
            raise argparse.ArgumentTypeError(f"{option}: empty list")
        return values

    return parse
