"""dpcopt: plan and control teams of vehicles that must stay in range and apart.

>>> import dpcopt
>>> sorted(dpcopt.METHODS)
['dpc', 'independent', 'lp', 'milp', 'qp']
"""

from dpcopt.errors import InputError, OptionError, PlanError, ScenarioError
from dpcopt.loading import load_scenario, scenario_from_mapping
from dpcopt.result import Outcome, Result
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.solve import METHODS, method_options, solve

__version__ = "0.1.0"

__all__ = [
    "Agent",
    "CommunicationWindow",
    "GridMap",
    "InputError",
    "METHODS",
    "OptionError",
    "Outcome",
    "PlanError",
    "Result",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "method_options",
    "scenario_from_mapping",
    "solve",
    "validate_plan",
]


# Submodules that ``dpcopt.<name>`` reaches without an explicit import (they load
# matplotlib, casadi... only when first used).
_SUBMODULES = {
    "continuous",
    "control",
    "dpc",
    "formation",
    "graph",
    "independent",
    "paths",
    "plotting",
    "summary",
    "validate",
}


def __getattr__(name: str):
    # validate is imported lazily: it is the independent oracle, kept apart from the planners.
    if name == "validate_plan":
        from dpcopt.validate import validate_plan

        return validate_plan
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"dpcopt.{name}")
    raise AttributeError(f"module 'dpcopt' has no attribute {name!r}")
