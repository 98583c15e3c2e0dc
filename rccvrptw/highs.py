"""HiGHS process-wide state, handled in one place for every method that solves with it."""

from __future__ import annotations

__all__ = ["match_highs_threads"]

_highs_threads: list[int | None] = []


def match_highs_threads(threads: int | None) -> None:
    """Reset HiGHS's global thread pool when a solve asks for another thread count.

    HiGHS keeps one thread pool per process; a model asking for a different ``threads``
    value than an earlier one fails before solving unless the pool is reset first.
    """
    import highspy

    if _highs_threads and _highs_threads[0] != threads:
        highspy.Highs.resetGlobalScheduler(True)
    _highs_threads[:] = [threads]
