"""Compiled (numba) kernels: how they are compiled, whether they are cached, and telling the user when they are not.

:func:`njit` is the decorator of the kernels: numba's, compiling a kernel once per argument
type rather than once per constant it is called with (see ``_Kernel``).

numba compiles a kernel on its first call and stores the machine code next to the source
(``cache=True``), so only the first run after an install (or an edit) pays for compiling.
That wait is announced, never silent: :func:`announce_compile` passes a notice to the
caller's ``announce`` (a progress table's line with ``display``), or else logs it as a
warning, which Python prints on stderr even when logging is not set up.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from typing import Any

from numba import types
from numba.core.registry import CPUDispatcher

__all__ = ["announce_compile", "is_cached", "njit"]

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


class _Kernel(CPUDispatcher):  # type: ignore[misc]
    """A numba dispatcher that compiles one specialisation per argument type, never per constant.

    numba types a constant argument of a call between compiled functions as a literal
    (``Literal[int](0)``) and compiles the callee once per distinct constant: a kernel called
    with ``0``, ``1`` and ``2`` at different call sites is compiled three times, and so is
    everything its body inlines. Calls from compiled code here are typed on the plain types
    (``int64``), as calls from Python always are.
    """

    def get_call_template(self, args, kws):  # type: ignore[no-untyped-def]
        args = tuple(types.unliteral(a) for a in args)
        kws = {k: types.unliteral(v) for k, v in kws.items()}
        return super().get_call_template(args, kws)


def njit(function: Any = None, *, cache: bool = False, **options: Any) -> Any:
    """``numba.njit`` (used as ``@njit`` or ``@njit(cache=True, ...)``) with ``_Kernel`` dispatchers."""

    def wrap(py_func: Any) -> Any:
        kernel = _Kernel(py_func=py_func, locals={}, targetoptions={**options, "nopython": True, "boundscheck": None})
        if cache:
            kernel.enable_caching()
        return kernel

    return wrap if function is None else wrap(function)
