"""The Pyomo interfaces the MILP relies on, and the lower bound that promises them.

``rccvrptw.milp.solver`` drives HiGHS through ``pyomo.contrib.solver``'s persistent ``highs``
interface (package ``pyomo.contrib.solver.common``/``solvers``) and reaches into it for the
``highspy.Highs`` object and the variable-to-column map, to hand HiGHS a MIP start. That
interface first ships in Pyomo 6.9.2 (6.9.1 has neither ``pyomo.contrib.solver.common`` nor a
``highs`` solver there); the suite passes on 6.9.2.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import highspy
import pyomo.environ as pyo
from pyomo.contrib.solver.common.factory import SolverFactory
from pyomo.contrib.solver.common.results import SolutionStatus, TerminationCondition

#: The first Pyomo release with every interface used by :mod:`rccvrptw.milp.solver`.
FIRST_PYOMO = (6, 9, 2)

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"


def _version(text: str) -> tuple[int, ...]:
    return tuple(int(part) for part in re.findall(r"\d+", text)[:3])


def test_declared_lower_bound_has_the_interfaces() -> None:
    """pyproject's ``pyomo>=`` bound is no older than the first release with the persistent highs interface."""
    deps = tomllib.loads(PYPROJECT.read_text())["project"]["dependencies"]
    bounds = [d for d in deps if re.match(r"pyomo\s*>=", d, flags=re.IGNORECASE)]
    assert bounds, f"pyproject.toml declares no 'pyomo>=' lower bound: {deps}"
    declared = _version(bounds[0].split(">=", 1)[1])
    assert declared >= FIRST_PYOMO, f"{bounds[0]}: Pyomo older than {FIRST_PYOMO} lacks contrib.solver's highs"


def test_persistent_highs_exposes_what_the_mip_start_needs() -> None:
    """``set_instance`` builds a ``highspy.Highs`` and a map from ``id(var)`` to its column."""
    m = pyo.ConcreteModel()
    m.x = pyo.Var([0, 1], domain=pyo.Binary)
    m.c = pyo.Constraint(expr=m.x[0] + m.x[1] >= 1)
    m.obj = pyo.Objective(expr=2 * m.x[0] + 3 * m.x[1])
    solver = SolverFactory("highs")
    assert solver.available()
    solver.config.set_value({"load_solutions": False, "raise_exception_on_nonoptimal_result": False})
    solver.set_instance(m)
    assert isinstance(solver._solver_model, highspy.Highs)
    columns = sorted(solver._pyomo_var_to_solver_var_map[id(m.x[k])] for k in (0, 1))
    assert columns == [0, 1]
    results = solver.solve(m, rel_gap=0.0, abs_gap=0.0, solver_options={"output_flag": False})
    assert results.termination_condition == TerminationCondition.convergenceCriteriaSatisfied
    assert results.solution_status == SolutionStatus.optimal
    results.solution_loader.load_vars()
    assert results.incumbent_objective == 2.0 and results.objective_bound == 2.0
    assert pyo.value(m.x[0]) == 1.0
