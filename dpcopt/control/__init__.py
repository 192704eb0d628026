"""Formation control with distributed position estimation and collision avoidance.

The paper's sections 3-5 (PAPER_NOTES section 2): double-integrator vehicles
(eq. 5) that measure only relative positions, estimate their own (eq. 13),
and follow a leader in formation (eq. 19) while the potential of eqs.
(17)-(18) keeps them apart and away from obstacles.

Build a :class:`ControlConfig` in code or from a scenario's ``control:``
section (:func:`config_from_scenario`), run :func:`simulate`, and summarise
with :func:`run_metrics`. ``docs/control.md`` documents the section.
"""

from dpcopt.control.config import DEFAULTS, ControlConfig
from dpcopt.control.links import RangeTopology
from dpcopt.control.potential import Obstacles, potential, potential_gradient
from dpcopt.control.references import CircleReference, Desired, PiecewiseLinearReference
from dpcopt.control.result import SimulationResult
from dpcopt.control.simulate import simulate

__all__ = [
    "DEFAULTS",
    "CircleReference",
    "ControlConfig",
    "Desired",
    "Obstacles",
    "PiecewiseLinearReference",
    "RangeTopology",
    "SimulationResult",
    "analyze_scenario",
    "config_from_scenario",
    "potential",
    "potential_gradient",
    "run_metrics",
    "simulate",
]


def __getattr__(name: str):
    # parse and metrics import the scenario/plan machinery; keep the kernels light
    if name == "config_from_scenario":
        from dpcopt.control.parse import config_from_scenario

        return config_from_scenario
    if name == "analyze_scenario":
        from dpcopt.control.stability import analyze_scenario

        return analyze_scenario
    if name == "run_metrics":
        from dpcopt.control.metrics import run_metrics

        return run_metrics
    raise AttributeError(name)
