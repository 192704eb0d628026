"""A scenario as a self-contained value: what a Dask task carries to its worker.

Workers may not share a disk with the client, so a task never names a file:
the client loads (and so validates) every scenario, then turns it into a plain
mapping with the map's rows and the agents written out and every convention
explicit (a MovingAI ``.scen`` scenario keeps its MAPF defaults). The worker
rebuilds the :class:`~dpcopt.scenario.Scenario` with
:func:`dpcopt.loading.scenario_from_mapping`, which checks it again.
"""

from __future__ import annotations

from typing import Any

from dpcopt.loading import scenario_from_mapping
from dpcopt.scenario import Scenario

__all__ = ["scenario_to_mapping", "scenario_from_payload"]


def scenario_to_mapping(scenario: Scenario) -> dict[str, Any]:
    """The scenario file contents (SCENARIO.md keys) that rebuild ``scenario`` without any file.

    Parameters
    ----------
    scenario : Scenario
        A loaded (so already checked) scenario.

    Returns
    -------
    dict
        Plain data (lists, numbers, strings): ``name``, ``map`` as ``rows``,
        ``moves``, ``cost``, ``agents`` and ``constraints`` (``separation``,
        ``separation_check`` and, if any, ``communication``, as one window or a
        ``schedule``), plus ``horizon`` and ``control`` when the scenario has
        them.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap
    >>> s = Scenario(grid=GridMap.from_rows(["..", ".@"]), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> m = scenario_to_mapping(s)
    >>> m["map"], m["moves"], m["agents"]
    ({'rows': ['..', '.@']}, 8, [{'name': 'a', 'start': [0, 0], 'goal': [1, 0]}])
    >>> back = scenario_from_payload(m)
    >>> back.grid.to_rows() == s.grid.to_rows() and back.agents == s.agents
    True
    """
    names = scenario.agent_names
    data: dict[str, Any] = {
        "name": scenario.name,
        "map": {"rows": scenario.grid.to_rows()},
        "moves": scenario.moves,
        "cost": scenario.cost,
        "agents": [
            {"name": a.name, "start": list(a.start), "goal": list(a.goal)} for a in scenario.agents
        ],
        "constraints": {
            "separation": scenario.separation,
            "separation_check": scenario.separation_check,
        },
    }
    if scenario.horizon is not None:
        data["horizon"] = scenario.horizon
    windows = scenario.communication
    if len(windows) == 1 and windows[0].first == 0 and windows[0].last is None:
        w = windows[0]
        data["constraints"]["communication"] = {
            "distance": w.distance,
            "pairs": [[names[k], names[l]] for k, l in w.pairs],
        }
    elif windows:
        data["constraints"]["communication"] = {
            "schedule": [
                {
                    "from": w.first,
                    "to": w.last,
                    "distance": w.distance,
                    "pairs": [[names[k], names[l]] for k, l in w.pairs],
                }
                for w in windows
            ]
        }
    if scenario.control is not None:
        data["control"] = dict(scenario.control)
    return data


def scenario_from_payload(data: dict[str, Any], *, label: str | None = None) -> Scenario:
    """Rebuild a scenario from :func:`scenario_to_mapping`'s value (on a worker).

    Parameters
    ----------
    data : dict
        The mapping :func:`scenario_to_mapping` made (or any scenario file's
        contents that need no other file).
    label : str, optional
        Named as the file in error messages (the task's scenario id).

    Returns
    -------
    Scenario
        The scenario, checked again by :func:`dpcopt.loading.scenario_from_mapping`.

    Raises
    ------
    InputError
        ``data`` is not a valid scenario.

    Examples
    --------
    >>> s = scenario_from_payload({"map": {"rows": ["...", "..."]},
    ...     "agents": [{"name": "a", "start": [0, 0], "goal": [2, 1]}]}, label="demo")
    >>> s.num_agents, s.grid.width, s.grid.height
    (1, 3, 2)
    """
    return scenario_from_mapping(data, file=label)
