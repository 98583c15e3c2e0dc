"""What robot_stack's file schemas share: strict pydantic models and one-line error messages.

The site file (:mod:`robot_stack.site_model`) and the ROS-style mission YAML
(:func:`robot_stack.mission.mission_from_ros_yaml`) are validated by pydantic models that
forbid unknown keys and take values only of the right type: a number is a JSON/YAML number
(an integer is fine, a string or a boolean is not), a name is a string. A
:class:`pydantic.ValidationError` becomes one line listing field paths such as
``edges[3].surface`` or ``poses[2].pose.position.x``.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, ValidationError

__all__ = [
    "MAX_PROBLEMS",
    "NonNegative",
    "Number",
    "Positive",
    "StrictModel",
    "format_location",
    "join_problems",
    "validation_problems",
]

#: A finite number (an integer is fine, a string or a boolean is not).
Number = Annotated[float, Strict(), AllowInfNan(False)]
#: A finite number ``>= 0``.
NonNegative = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0)]
#: A finite number ``> 0``.
Positive = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0)]

#: How many problems one error message lists before "and N more".
MAX_PROBLEMS = 5


class StrictModel(BaseModel):
    """Base of the file schemas: frozen, unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def format_location(loc: tuple[int | str, ...]) -> str:
    """An error location as a field path: ``("edges", 3, "surface")`` → ``edges[3].surface``.

    A key that is not an identifier is quoted: ``("windows", "a b")`` → ``windows['a b']``.
    """
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part.isidentifier():
            out += f".{part}" if out else part
        else:
            out += f"[{part!r}]"
    return out


def validation_problems(exc: ValidationError, *, root: str) -> list[str]:
    """Every error of ``exc`` as ``"field.path: message (got value)"`` (``root`` when the path is empty)."""
    out = []
    for err in exc.errors():
        where = format_location(tuple(err["loc"])) or root
        value: Any = err.get("input")
        scalar = isinstance(value, str | int | float | bool) or value is None
        got = f" (got {value!r})" if scalar and err["type"] not in ("missing", "extra_forbidden") else ""
        message = "unknown key; remove it or fix its spelling" if err["type"] == "extra_forbidden" else err["msg"]
        out.append(f"{where}: {message}{got}")
    return out


def join_problems(problems: list[str]) -> str:
    """The first :data:`MAX_PROBLEMS` problems on one line, then how many more there are."""
    shown = "; ".join(problems[:MAX_PROBLEMS])
    more = len(problems) - MAX_PROBLEMS
    return shown if more <= 0 else f"{shown}; and {more} more"
