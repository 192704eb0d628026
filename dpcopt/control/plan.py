"""Plans from ``dpcopt solve`` as references for the controller.

A plan (SCENARIO.md, "Plan output") maps agent names to ``tau + 1`` cells.
The controller follows it in metres (cell centres times the cell size), one
plan step every ``step_time`` seconds for every agent alike, so the plan's
synchrony, and with it its separation guarantee, carries over.

Examples
--------
>>> plan = plan_paths({"paths": {"a": [[0, 0], [1, 0]]}, "horizon": 1}, ("a",))
>>> plan["a"].tolist()
[[0, 0], [1, 0]]
>>> cells_to_metres(plan["a"], 2.0).tolist()
[[1.0, 1.0], [3.0, 1.0]]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dpcopt import plan_io
from dpcopt.errors import PlanError
from dpcopt.scenario import Scenario

__all__ = ["read_plan", "plan_paths", "cells_to_metres"]


def cells_to_metres(cells: np.ndarray, cell_size: float) -> np.ndarray:
    """Cell ``(x, y)`` -> the centre of the cell in metres: ``((x + 0.5) c, (y + 0.5) c)``."""
    return (np.asarray(cells, dtype=float) + 0.5) * float(cell_size)


def plan_paths(
    data: Any, names: Sequence[str], *, file: str | None = None
) -> dict[str, np.ndarray]:
    """Check a parsed plan against the scenario's agents; ``{name: (tau + 1, 2) ints}``."""
    if not isinstance(data, Mapping):
        raise PlanError("expected a JSON object", file=file, value=type(data).__name__)
    paths = data.get("paths")
    if not isinstance(paths, Mapping):
        status = data.get("status")
        why = f" (status {status!r}: the plan has no paths)" if status else ""
        raise PlanError(f"expected a paths object{why}", file=file, key="paths", value=paths)
    for name in paths:
        if name not in names:
            raise PlanError(
                f"agent not in the scenario ({', '.join(names)})",
                file=file,
                key=f"paths.{name}",
                value=name,
            )
    out: dict[str, np.ndarray] = {}
    length = None
    for name in names:
        key = f"paths.{name}"
        if name not in paths:
            raise PlanError("missing path for this agent", file=file, key=key)
        cells = paths[name]
        ok = isinstance(cells, Sequence) and not isinstance(cells, (str, bytes)) and len(cells) > 0
        if ok:
            for c in cells:
                if (
                    not isinstance(c, Sequence)
                    or isinstance(c, (str, bytes))
                    or len(c) != 2
                    or not all(isinstance(v, int) and not isinstance(v, bool) for v in c)
                ):
                    ok = False
                    break
        if not ok:
            raise PlanError(
                "expected a non-empty list of [x, y] integer cells", file=file, key=key, value=cells
            )
        if length is not None and len(cells) != length:
            raise PlanError(
                f"expected {length} cells like the other paths",
                file=file,
                key=key,
                value=len(cells),
            )
        length = len(cells)
        out[name] = np.array(cells, dtype=int)
    horizon = data.get("horizon")
    if horizon is not None and horizon != length - 1:
        raise PlanError(
            f"paths have {length} cells, so horizon should be {length - 1}",
            file=file,
            key="horizon",
            value=horizon,
        )
    return out


def read_plan(path: str | Path, scenario: Scenario) -> dict[str, np.ndarray]:
    """Read ``plan.json`` (the output of ``dpcopt solve --json``) for ``scenario``'s agents.

    The file is read by :func:`dpcopt.plan_io.read_plan`; this adds the checks
    a controller needs (every agent, integer cells, equal lengths). Whether
    the plan is valid for the scenario is ``dpcopt validate``'s question.
    """
    data = plan_io.read_plan(path, scenario)
    return plan_paths(data, scenario.agent_names, file=str(path))
