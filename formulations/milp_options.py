"""The ``milp`` method's option values checked without a scenario (:func:`dpcopt.solve.check_options`).

The very check :func:`formulations.milp.solve_milp` runs first; a plan given
as ``warm_start`` needs the scenario and is read when the method runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from formulations.milp import _check_options

__all__ = ["check_milp_options"]


def check_milp_options(options: Mapping[str, Any]) -> None:
    """Raise for a value :func:`~formulations.milp.solve_milp` would reject before building.

    Parameters
    ----------
    options : mapping
        Every keyword option of :func:`~formulations.milp.solve_milp` (defaults filled in).

    Raises
    ------
    OptionError
        The first bad value, naming its option and the value.

    Examples
    --------
    >>> check_milp_options({"mip_gap": None, "horizon": None, "strategy": "budget",
    ...     "interface": "auto"})
    >>> check_milp_options({"mip_gap": 2.0, "horizon": None, "strategy": "budget",
    ...     "interface": "auto"})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: mip_gap: expected a relative gap in [0, 1) (got 2.0)
    """
    # solve_milp's own check (formulations/milp.py), shared rather than copied
    _check_options(
        options["mip_gap"],
        options["horizon"],
        options["strategy"],
        options["interface"],
        options.get("joint", True),
    )
