"""rccvrptw.compiled.njit: numba's njit, one specialisation per argument type."""

from __future__ import annotations

import numpy as np
from numba import njit as numba_njit

from rccvrptw.compiled import njit


def _callee(x, n):  # type: ignore[no-untyped-def]
    total = 0.0
    for t in range(n):
        total += x[t]
    return total


def _caller_of(callee):  # type: ignore[no-untyped-def]
    def caller(x):  # type: ignore[no-untyped-def]
        return callee(x, 0) + callee(x, 1) + callee(x, 2) + callee(x, x.shape[0])

    return caller


def test_constants_passed_between_kernels_share_one_specialisation() -> None:
    callee = njit(_callee)
    caller = njit(_caller_of(callee))
    x = np.array([1.0, 2.0, 4.0])
    assert caller(x) == 0.0 + 1.0 + 3.0 + 7.0
    assert len(callee.signatures) == 1
    assert str(callee.signatures[0][1]) == "int64"


def test_numba_itself_compiles_one_specialisation_per_constant() -> None:
    """The behaviour :func:`rccvrptw.compiled.njit` removes (if numba changes it, the wrapper is moot)."""
    callee = numba_njit(_callee)
    caller = numba_njit(_caller_of(callee))
    assert caller(np.array([1.0, 2.0, 4.0])) == 11.0
    assert len(callee.signatures) == 4


def test_decorator_forms_and_options() -> None:
    plain = njit(_callee)
    configured = njit(inline="always")(_callee)
    caller = njit(_caller_of(configured))
    x = np.array([1.0, 2.0])
    assert plain(x, 2) == 3.0
    assert caller(x) == 0.0 + 1.0 + 3.0 + 3.0
    assert configured.targetoptions["inline"] == "always"
