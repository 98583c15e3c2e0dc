"""rccvrptw: robust cumulative capacitated vehicle routing with time windows.

Plan last-mile deliveries for fleets of delivery robots: every customer served once inside
their window, limited parcels per robot, uncertain travel times within known bounds, and
the total time customers wait for their parcels minimised.
"""

from rccvrptw.calibration import Calibration, calibrate
from rccvrptw.errors import EvaluationMismatchError, InputError, InstanceFormatError
from rccvrptw.evaluate import Evaluation, RouteSchedule, Solution, evaluate, evaluate_route
from rccvrptw.io import read_instance, read_solution, write_json, write_solution
from rccvrptw.methods import Method, method_names, register_method
from rccvrptw.objective import Objective
from rccvrptw.pareto import Front, FrontPoint, pareto
from rccvrptw.problem import ProblemData, VehicleStart
from rccvrptw.result import Result
from rccvrptw.schedule import Prefix, Tables, infeasibility_reasons, tables
from rccvrptw.simulate import SimulationResult, simulate
from rccvrptw.solve import solve
from rccvrptw.uncertainty import Box, Budget, Nominal, UncertaintySet

__all__ = [
    "Box",
    "Budget",
    "Calibration",
    "Evaluation",
    "EvaluationMismatchError",
    "Front",
    "FrontPoint",
    "InputError",
    "InstanceFormatError",
    "Method",
    "Nominal",
    "Objective",
    "Prefix",
    "ProblemData",
    "VehicleStart",
    "Result",
    "RouteSchedule",
    "SimulationResult",
    "Solution",
    "Tables",
    "UncertaintySet",
    "calibrate",
    "evaluate",
    "evaluate_route",
    "infeasibility_reasons",
    "method_names",
    "pareto",
    "read_instance",
    "read_solution",
    "register_method",
    "simulate",
    "solve",
    "tables",
    "write_json",
    "write_solution",
]


def _version() -> str:
    """The installed distribution's version (``pyproject.toml`` is the one source)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rccvrptw")
    except PackageNotFoundError:  # imported from a source tree that was never installed
        return "0+unknown"


__version__ = _version()
