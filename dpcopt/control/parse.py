"""A scenario's ``control:`` section -> :class:`~dpcopt.control.config.ControlConfig`.

Every key, its type, bounds and default are declared once, in
:data:`dpcopt.control_schema.CONTROL` (rendered in ``docs/control.md``).
:func:`~dpcopt.control_schema.read_control` checks the section and fills in
the defaults; this module turns those plain values into the simulator's
objects (references, topologies, obstacles). Mistakes raise
:class:`~dpcopt.errors.InputError` naming the scenario file, the key
(``control.gamma``) and the value.

Positions are metres: cell ``(x, y)`` has its centre at ``((x + 0.5) c,
(y + 0.5) c)`` with ``c = cell_size``, on the same axes as the grid (``y``
grows with the row number). In 3-D the third coordinate is depth (start
cells are at depth 0 unless ``initial.position`` says otherwise).

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(10, 10), agents=(Agent("l", (1, 1), (8, 8)),
...     Agent("f", (3, 1), (8, 6))), control={"gamma": 3, "duration": 5, "r": 0.5})
>>> cfg = config_from_scenario(s)
>>> cfg.gamma, cfg.R, cfg.desired.offsets.tolist(), cfg.position.tolist()
(3.0, 1.5, [[0.0, 0.0], [2.0, 0.0]], [[1.5, 1.5], [3.5, 1.5]])
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from dpcopt.control.config import ConfigError, ControlConfig
from dpcopt.control.links import LinkSpec, RangeTopology
from dpcopt.control.plan import cells_to_metres
from dpcopt.control.potential import Obstacles
from dpcopt.control.references import CircleReference, Desired, PiecewiseLinearReference
from dpcopt.control_schema import (
    CONFIG_ATTRIBUTES,
    CONTROL_KEYS,
    MAX_STEPS,
    PLAN_TAIL,
    read_control,
)
from dpcopt.errors import InputError
from dpcopt.formation.topology import SwitchingTopology, Topology
from dpcopt.formation.topology_files import load_topology
from dpcopt.scenario import GridMap, Scenario

__all__ = ["config_from_scenario", "CONTROL_KEYS", "MAX_STEPS", "PLAN_TAIL", "grid_boxes"]

# ControlConfig attribute -> its key in the control: section, for messages
_KEY_OF = {
    "position": "initial.position",
    "estimate": "initial.estimate_error",
    "velocity": "initial.velocity",
    "desired": "offsets",
}


def grid_boxes(
    grid: GridMap, cell_size: float
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Blocked cells as few axis-aligned boxes (metres): row runs, stacked when equal.

    Parameters
    ----------
    grid : GridMap
        The map; cell ``(x, y)`` covers ``[x c, (x + 1) c] x [y c, (y + 1) c]``.
    cell_size : float
        Metres per cell ``c``.

    Returns
    -------
    list of ((float, float), (float, float))
        ``(lo, hi)`` corners of boxes covering exactly the blocked cells:
        each maximal horizontal run of blocked cells, merged with the runs of
        the same columns in the rows below; sorted by ``lo`` (``y``, then ``x``).

    Examples
    --------
    >>> grid_boxes(GridMap.from_rows(["@@.", "@@.", "..@"]), 1.0)
    [((0.0, 0.0), (2.0, 2.0)), ((2.0, 2.0), (3.0, 3.0))]
    """
    blocked = ~grid.free
    open_runs: dict[tuple[int, int], int] = {}  # (x0, x1) -> first row
    boxes = []
    for y in range(grid.height + 1):
        runs = set()
        if y < grid.height:
            row, x = blocked[y], 0
            while x < grid.width:
                if row[x]:
                    x0 = x
                    while x < grid.width and row[x]:
                        x += 1
                    runs.add((x0, x))
                else:
                    x += 1
        for run in sorted(set(open_runs) - runs):
            y0 = open_runs.pop(run)
            boxes.append(
                ((run[0] * cell_size, y0 * cell_size), (run[1] * cell_size, y * cell_size))
            )
        for run in runs:
            open_runs.setdefault(run, y)
    return sorted(boxes, key=lambda b: (b[0][1], b[0][0]))


def _reference(v: Mapping[str, Any], hold: np.ndarray) -> tuple[Any, Any]:
    """The leader's reference and its description; none given: hold ``hold``."""
    ref = v["reference"]
    if ref is None:
        return PiecewiseLinearReference.waypoints([hold], speed=1.0), "hold"
    if ref["circle"] is not None:
        c = ref["circle"]
        circle = CircleReference(
            tuple(c["centre"]),
            c["radius"],
            c["period"],
            math.radians(c["start_angle"]),
            c["clockwise"],
        )
        keys = ("centre", "radius", "period", "start_angle", "clockwise")
        return circle, {"circle": {**{k: c[k] for k in keys}, "speed": circle.speed}}
    w = ref["waypoints"]
    info = {"waypoints": {"points": w["points"], "speed": w["speed"]}}
    return PiecewiseLinearReference.waypoints(w["points"], speed=w["speed"]), info


def _adjacency(names: tuple[str, ...], edges: list[tuple[str, str, float]]) -> Topology:
    a = np.zeros((len(names), len(names)))
    for k, l, w in edges:
        a[names.index(k), names.index(l)] = w
    return Topology(names, a)


def _topology(
    v: Mapping[str, Any], names: tuple[str, ...], leader: int, file: str | None
) -> LinkSpec:
    top = v["topology"]
    if top == "complete":
        return Topology.complete(names)
    if top["form"] == "range":
        deaf = () if top["leader_listens"] else (leader,)
        return RangeTopology(range=top["range"], weight=top["weight"], deaf=deaf)
    if top["form"] == "edges":
        if top["edges"] is not None:
            return _adjacency(names, top["edges"])
        windows = tuple(
            (w["from"], w["to"], _adjacency(names, w["edges"])) for w in top["schedule"]
        )
        return SwitchingTopology(names, windows)
    # a file of its own format, read and checked by dpcopt.formation.topology_files
    path = Path(top["file"])
    base = Path(file).parent if file else None
    try:
        spec = load_topology(path if path.is_absolute() or base is None else base / path)
    except InputError as exc:
        if exc.key not in (None, "file"):
            raise  # a bad value inside the topology file: it names that file and key
        key = "control.topology.file"
        raise InputError(exc.reason, file=file, key=key, value=top["file"]) from None
    if set(spec.agents) != set(names):
        raise InputError(
            f"expected the scenario's agents {list(names)}",
            file=file,
            key="control.topology.file",
            value=list(spec.agents),
        )
    order = [spec.agents.index(n) for n in names]
    if isinstance(spec, Topology):
        return Topology(names, spec.adjacency[np.ix_(order, order)])
    return SwitchingTopology(
        names,
        tuple(
            (a, b, Topology(names, t.adjacency[np.ix_(order, order)])) for a, b, t in spec.windows
        ),
    )


def _obstacles(v: Mapping[str, Any], grid: GridMap) -> tuple[Obstacles, int]:
    circles = [(tuple(o["centre"]), o["radius"]) for o in v["obstacles"] if "box" not in o]
    boxes = [(tuple(o["box"][0]), tuple(o["box"][1])) for o in v["obstacles"] if "box" in o]
    from_map = grid_boxes(grid, v["cell_size"]) if v["map_obstacles"] else []
    return Obstacles.build(v["dimension"], circles=circles, boxes=boxes + from_map), len(from_map)


def config_from_scenario(
    scenario: Scenario, *, plan: Mapping[str, np.ndarray] | None = None
) -> ControlConfig:
    """Validate ``scenario.control`` and resolve it into a :class:`ControlConfig`.

    Parameters
    ----------
    scenario : Scenario
        Its ``control`` mapping may be ``None`` (every default).
    plan : mapping of agent name to (tau + 1, 2) cells, optional
        From :func:`dpcopt.plan_io.read_plan` (a :class:`dpcopt.plan.Plan`): the leader (and, with
        ``plan.followers: paths``, every agent) tracks its planned path.

    Returns
    -------
    ControlConfig
        In metres and seconds: cell centres as positions, the reference (the
        plan, ``control.reference``, or holding the leader's start), offsets,
        the topology, the obstacles (with the map's blocked cells unless
        ``map_obstacles: false``); ``parameters`` records the cell size, the
        source, the reference and the plan.

    Raises
    ------
    InputError
        A bad key or value, or a start inside a barrier or an obstacle:
        names the file, the key (``control.initial.position``) and the value.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(6, 6), agents=(Agent("l", (1, 1), (4, 4)),
    ...     Agent("f", (3, 1), (4, 2))), control={"duration": 5, "r": 0.5})
    >>> plan = {"l": [[1, 1], [2, 1]], "f": [[3, 1], [4, 1]]}
    >>> cfg = config_from_scenario(s, plan=plan)
    >>> cfg.desired.at(1.0)[0].tolist(), cfg.parameters["reference"], cfg.duration
    ([[2.5, 1.5], [4.5, 1.5]], 'plan', 5.0)
    >>> config_from_scenario(Scenario(grid=GridMap.empty(6, 6), agents=s.agents,
    ...     control={"r": 3.0}))
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: control.initial.position: agents l and f start 2 m apart, expected more than r = 3 (got ['l', 'f'])
    """
    file = scenario.source
    names = scenario.agent_names
    steps = None if plan is None else len(plan[names[0]]) - 1
    base = Path(file).parent if file else None
    v = read_control(
        scenario.control,
        file=file,
        agents=names,
        separation=scenario.separation,
        plan_steps=steps,
        base=base,
    )
    k, d, cell = len(names), v["dimension"], v["cell_size"]
    leader = names.index(v["leader"])

    def metres(cells: np.ndarray) -> np.ndarray:
        return np.hstack([cells_to_metres(cells, cell), np.zeros((len(cells), d - 2))])

    starts = metres(scenario.starts)
    params: dict[str, Any] = {"cell_size": cell, "source": file}
    followers = v["plan"]["followers"] if plan is not None else "offsets"
    if plan is not None:
        step_time = v["plan"]["step_time"]
        paths = np.stack([metres(plan[n]) for n in names])
        starts = paths[:, 0]
        params["plan"] = {
            "step_time": step_time,
            "followers": followers,
            "steps": steps,
            "duration": steps * step_time,
        }
        track = paths if followers == "paths" else paths[leader]
        reference: Any = PiecewiseLinearReference.uniform(track, step_time=step_time)
        params["reference"] = "plan"

    offsets = np.zeros((k, d)) if followers == "paths" else starts - starts[leader]
    for who, x in v["offsets"].items():
        offsets[names.index(who)] = x
    if plan is None:
        reference, params["reference"] = _reference(v, starts[leader] - offsets[leader])
    desired = Desired(reference, offsets)

    ini = v["initial"]
    position, velocity = starts.copy(), np.zeros((k, d))
    for who, x in ini["position"].items():
        position[names.index(who)] = x
    d0 = desired.at(0.0)[0]
    for who, e in ini["tracking_error"].items():  # eps = eta_d - eta  =>  eta = eta_d - eps
        position[names.index(who)] = d0[names.index(who)] - e
    for who, x in ini["velocity"].items():
        velocity[names.index(who)] = x
    estimate = position.copy()
    for who, e in ini["estimate_error"].items():
        estimate[names.index(who)] += e

    pinning = np.full(k, v["pinning"]) if followers == "paths" else np.eye(k)[leader] * v["pinning"]
    feed = {"none": np.zeros(k, bool), "pinned": pinning > 0, "all": np.ones(k, bool)}
    obstacles, params["map_boxes"] = _obstacles(v, scenario.grid)
    try:
        return ControlConfig(
            names=names,
            position=position,
            velocity=velocity,
            estimate=estimate,
            desired=desired,
            topology=_topology(v, names, leader, file),
            pinning=pinning,
            feedforward=feed[v["feedforward"]],
            obstacles=obstacles,
            leader=leader,
            parameters=params,
            source=file,
            **{a: v[a] for a in CONFIG_ATTRIBUTES},
        )
    except ConfigError as exc:  # an invariant that needs the geometry, e.g. a start in a barrier
        key = f"control.{_KEY_OF.get(exc.attribute, exc.attribute)}"
        shown = {"value": exc.value} if exc.has_value else {}
        raise InputError(exc.reason, file=file, key=key, **shown) from None
