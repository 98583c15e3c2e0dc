"""Compiled (numba) kernels: whether they are cached on disk, and telling the user when they are not.

numba compiles a kernel on its first call and stores the machine code next to the source
(``cache=True``), so only the first run after an install (or an edit) pays for compiling.
That wait is announced, never silent: :func:`announce_compile` passes a notice to the
caller's ``announce`` (a progress table's line with ``display``), or else logs it as a
warning, which Python prints on stderr even when logging is not set up.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable

__all__ = ["announce_compile", "is_cached"]

log = logging.getLogger(__name__)


def is_cached(dispatcher: object) -> bool:
    """Whether numba's on-disk cache holds an entry for ``dispatcher`` (for this source and version)."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())  # type: ignore[attr-defined]
    except Exception:  # numba internals moved: assume a compile
        return False


def announce_compile(
    dispatchers: Iterable[object], what: str, seconds: str, announce: Callable[[str], None] | None = None
) -> bool:
    """Announce that ``what`` will be compiled (taking about ``seconds``) unless all ``dispatchers`` are cached.

    Returns whether a notice was given.
    """
    if all(is_cached(d) for d in dispatchers):
        return False
    (announce or log.warning)(f"compiling {what} (first run only; this takes about {seconds})")
    return True
