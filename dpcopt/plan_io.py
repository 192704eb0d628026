"""Read plan files: the JSON object that ``dpcopt solve --json`` prints (SCENARIO.md "Plan output").

Two readers, two meanings:

- :func:`read_plan` gives a :class:`~dpcopt.plan.Plan` checked against the
  scenario's agents (every agent, integer cells, equal lengths): what a
  consumer of plans (the controller, a warm start) needs.
- :func:`read_plan_json` checks only the file's shape and returns the raw
  ``paths`` and ``horizon``: for the validator, which must see a bad path as
  a violation, not as an error.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dpcopt.errors import PlanError
from dpcopt.plan import Plan
from dpcopt.readers import parse_json, read_input_text
from dpcopt.scenario import Scenario

__all__ = ["read_plan", "read_plan_json"]


def read_plan(path: str | Path, scenario: Scenario) -> Plan:
    """Read a plan JSON file as a :class:`~dpcopt.plan.Plan` for ``scenario``'s agents.

    Whether the plan obeys the scenario's rules is ``dpcopt validate``'s question.

    Parameters
    ----------
    path : str or Path
        A plan JSON file (only its ``paths`` and ``horizon`` are read).
    scenario : Scenario
        Gives the agents the plan must cover; ``paths`` may be an object
        ``name -> cells`` or a list of paths in the scenario's agent order.

    Returns
    -------
    Plan
        Agents in the scenario's order.

    Raises
    ------
    PlanError
        What :func:`read_plan_json` raises, and an agent missing or unknown,
        non-integer cells, paths of different lengths, or a ``horizon`` that
        does not match the paths; the error names the file, key and value.

    Examples
    --------
    >>> import tempfile, os
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> p = os.path.join(tempfile.mkdtemp(), "plan.json")
    >>> _ = open(p, "w").write('{"horizon": 1, "paths": {"a": [[0, 0], [1, 0]]}}')
    >>> read_plan(p, s)
    Plan(1 agents, horizon 1)
    """
    data = read_plan_json(path, scenario)
    plan = Plan.from_any(scenario, data["paths"], file=str(path))
    if data["horizon"] is not None and data["horizon"] != plan.horizon:
        raise PlanError(
            f"paths have {plan.horizon + 1} cells, so horizon should be {plan.horizon}",
            file=str(path),
            key="horizon",
            value=data["horizon"],
        )
    return plan


def read_plan_json(path: str | Path, scenario: Scenario | None = None) -> dict[str, Any]:
    """Read a plan JSON file into ``{"paths": {name: cells}, "horizon": int | None}``.

    Parameters
    ----------
    path : str or Path
    scenario : Scenario, optional
        When given, ``paths`` may also be a list of paths in the scenario's
        agent order; it is keyed by the agents' names (paths beyond the
        agents get placeholder names ``"#k"``).

    Returns
    -------
    dict
        ``"paths"``: the file's ``paths`` as a dict, cells unchecked;
        ``"horizon"``: the file's ``horizon``, or ``None`` when absent or null.

    Raises
    ------
    PlanError
        The file is missing or unreadable, is not JSON, is not an object, has no
        ``paths`` (or ``paths`` is null: the plan holds no plan), or has a
        ``horizon`` that is not a non-negative integer. The error names the
        file, the key and the value.

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "plan.json")
    >>> text = '{"status": "optimal", "horizon": 1, "paths": {"a": [[0, 0], [1, 0]]}}'
    >>> _ = open(p, "w").write(text)
    >>> read_plan_json(p)
    {'paths': {'a': [[0, 0], [1, 0]]}, 'horizon': 1}
    """
    path = Path(path)
    text = read_input_text(path, key="file", error=PlanError)
    data = parse_json(text, file=str(path), key="file", error=PlanError)
    try:
        return _plan_data(data, scenario)
    except PlanError as exc:
        raise exc.with_file(str(path)) from None


def _plan_data(data: Any, scenario: Scenario | None = None) -> dict[str, Any]:
    """The ``paths`` and ``horizon`` of a parsed plan object (see :func:`read_plan_json`).

    Examples
    --------
    >>> _plan_data({"paths": {"a": [[0, 0]]}})
    {'paths': {'a': [[0, 0]]}, 'horizon': None}
    >>> _plan_data({"status": "infeasible", "paths": None})
    Traceback (most recent call last):
    ...
    dpcopt.errors.PlanError: paths: the plan holds no paths (status 'infeasible') (got None)
    """
    if not isinstance(data, Mapping):
        raise PlanError(
            "expected a JSON object with a paths key", key="(top level)", value=_brief(data)
        )
    if "paths" not in data:
        raise PlanError("missing key", key="paths")
    paths = data["paths"]
    if paths is None:
        status = data.get("status")
        why = f" (status {status!r})" if status is not None else ""
        raise PlanError(f"the plan holds no paths{why}", key="paths", value=None)
    if isinstance(paths, list) and scenario is not None:
        names = scenario.agent_names
        # extra paths get placeholder names, which the validator reports as unknown agents
        paths = {(names[k] if k < len(names) else f"#{k}"): p for k, p in enumerate(paths)}
    if not isinstance(paths, Mapping):
        expected = "an object name -> cells" + (" or a list in agent order" if scenario else "")
        raise PlanError(f"expected {expected}", key="paths", value=_brief(paths))
    horizon = data.get("horizon")
    if horizon is not None and (
        isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 0
    ):
        raise PlanError("expected a non-negative integer or null", key="horizon", value=horizon)
    return {"paths": dict(paths), "horizon": horizon}


def _brief(value: Any) -> Any:
    text = repr(value)
    return value if len(text) <= 60 else text[:57] + "..."
