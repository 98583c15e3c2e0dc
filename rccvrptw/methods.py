"""The seam between :func:`rccvrptw.solve` and the solution methods.

A method is registered once, as a :class:`Method`: its name, a frozen parameters dataclass
(validated at construction), ``supports(data)`` (``None`` or the reason it cannot solve
``data``) and a runner ``run(data, params, context) -> Result``. :func:`rccvrptw.solve`
checks options against the parameters' fields (an option that does not apply is an
error), asks ``supports``, resolves the warm start and calls the runner; it never knows a
method's internals. Methods are found lazily (``"module:ATTRIBUTE"``) so that importing
the library compiles nothing.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from rccvrptw.errors import InputError

if TYPE_CHECKING:
    from rccvrptw.evaluate import Solution
    from rccvrptw.problem import ProblemData
    from rccvrptw.result import Result

__all__ = [
    "METHODS",
    "Context",
    "Method",
    "PlanSearch",
    "StoppingCriterion",
    "get_method",
    "method_names",
    "register_method",
]


class StoppingCriterion(Protocol):
    """Called with the best objective so far (``inf`` without a feasible plan): stop now?"""

    def __call__(self, best_cost: float) -> bool: ...


class PlanSearch(Protocol):
    """A heuristic a runner may call on a plan of its own: improve ``plan`` within ``seconds``.

    Returns the best feasible plan it found (``plan`` itself or a better one; ``None``
    without one) and never runs past ``seconds``. ``seed`` varies the search between calls.
    :func:`rccvrptw.solve` wires one (a run of HGS from the plan) into the exact methods that
    declare ``accepts_plan_search``.
    """

    def __call__(self, plan: Solution, seconds: float, seed: int) -> Solution | None: ...


@dataclass(frozen=True)
class Context:
    """What every runner gets besides its own parameters.

    Attributes
    ----------
    time_limit
        Seconds left for the runner (``None``: no limit); the warm start's time is already
        deducted.
    deadline
        ``time.perf_counter()`` value at which the runner must stop (``inf``: none).
    initial_solution
        A plan to start from (already resolved from ``warm_start``), or ``None``.
    warm_start
        Where ``initial_solution`` came from (``"given"``, ``"construct"``, ``"hgs"``, ``"none"``).
    stop
        An extra stopping criterion (only methods that declare ``accepts_stop``).
    display
        Report progress.
    plan_search
        A heuristic to re-run from the runner's own incumbents (``None``: none; only for
        methods that declare ``accepts_plan_search``).
    """

    time_limit: float | None = None
    deadline: float = math.inf
    initial_solution: Solution | None = None
    warm_start: str = "none"
    stop: StoppingCriterion | None = None
    display: bool = False
    plan_search: PlanSearch | None = None

    @classmethod
    def starting_now(cls, time_limit: float | None, **kwargs: Any) -> Context:
        """A context whose deadline is ``time_limit`` seconds from now."""
        deadline = math.inf if time_limit is None else time.perf_counter() + time_limit
        return cls(time_limit=time_limit, deadline=deadline, **kwargs)


@dataclass(frozen=True)
class Method:
    """A registered solution method.

    Attributes
    ----------
    name
        What ``solve(method=...)`` and ``--method`` accept.
    params
        The frozen dataclass of this method's options (every field has a default).
    run
        ``run(data, params, context) -> Result``.
    supports
        ``supports(data) -> None | reason``: why this method cannot solve ``data``.
    exact
        Proves optimality (a ``bound`` comes with the result).
    accepts_stop, accepts_initial_solution
        Whether ``stop=`` / an initial plan (``warm_start``, ``initial_solution``) apply.
    accepts_plan_search
        Whether the runner uses ``Context.plan_search`` (see :class:`PlanSearch`).
    description
        One line for ``--help`` and errors.
    """

    name: str
    params: type
    run: Callable[[ProblemData, Any, Context], Result]
    supports: Callable[[ProblemData], str | None]
    exact: bool
    accepts_stop: bool = False
    accepts_initial_solution: bool = True
    accepts_plan_search: bool = False
    description: str = ""

    def make_params(self, params: Any = None, **options: Any) -> Any:
        """``params`` (or the defaults) with ``options`` applied; unknown options are errors."""
        if params is not None and not isinstance(params, self.params):
            raise InputError(f"params: method {self.name!r} takes {self.params.__name__}, got {type(params).__name__}")
        names = {f.name for f in dataclasses.fields(self.params)}
        unknown = sorted(set(options) - names)
        if unknown:
            shown = ", ".join(sorted(names)) or "none"
            raise InputError(
                f"option(s) {', '.join(repr(u) for u in unknown)} do not apply to method {self.name!r} "
                f"(its options: {shown})"
            )
        base: Any = params if params is not None else self.params()
        return dataclasses.replace(base, **options) if options else base


#: Built-in methods, imported on first use: name -> "module:ATTRIBUTE".
METHODS: dict[str, str] = {
    "enumerate": "rccvrptw.enumeration:METHOD",
    "milp": "rccvrptw.milp:METHOD",
    "bp": "rccvrptw.bp:METHOD",
    "hgs": "rccvrptw.hgs:METHOD",
}

_LOADED: dict[str, Method] = {}


def register_method(method: Method) -> None:
    """Add (or replace) a method, e.g. a user's own solver."""
    if not isinstance(method, Method):
        raise InputError(f"register_method: expected a Method, got {type(method).__name__}")
    _LOADED[method.name] = method
    METHODS.setdefault(method.name, "")


def method_names() -> tuple[str, ...]:
    """Every registered method name (``"auto"`` excluded)."""
    return tuple(METHODS)


def get_method(name: str) -> Method:
    """The registered method called ``name``."""
    if name in _LOADED:
        return _LOADED[name]
    if name not in METHODS:
        raise InputError(f"method {name!r}: unknown; choose one of auto, {', '.join(METHODS)}")
    module, _, attr = METHODS[name].partition(":")
    method = getattr(importlib.import_module(module), attr)
    _LOADED[name] = method
    return method
