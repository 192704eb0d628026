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
    """Rebuild a scenario from :func:`scenario_to_mapping`'s value (on a worker)."""
    return scenario_from_mapping(data, file=label)
