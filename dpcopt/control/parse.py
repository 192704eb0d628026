"""A scenario's ``control:`` section -> :class:`~dpcopt.control.config.ControlConfig`.

Every key is documented, with its default, in ``docs/control.md``. Unknown
keys and values of the wrong type raise :class:`~dpcopt.errors.InputError`
naming the scenario file, the key (``control.gamma``) and the value.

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

from dpcopt.control._fields import Section
from dpcopt.control.config import DEFAULTS, ControlConfig
from dpcopt.control.links import LinkSpec, RangeTopology
from dpcopt.control.plan import cells_to_metres
from dpcopt.control.potential import Obstacles
from dpcopt.control.references import CircleReference, Desired, PiecewiseLinearReference
from dpcopt.errors import InputError
from dpcopt.formation.topology import Topology
from dpcopt.formation.topology_files import load_topology, topology_from_mapping
from dpcopt.scenario import GridMap, Scenario

__all__ = ["config_from_scenario", "CONTROL_KEYS", "grid_boxes"]

CONTROL_KEYS = frozenset(
    {
        "dimension",
        "cell_size",
        "leader",
        "step",
        "duration",
        "record_every",
        "gamma",
        "l0",
        "pinning",
        "feedforward",
        "R",
        "r",
        "obstacle_R",
        "obstacle_r",
        "avoidance",
        "saturation",
        "reference",
        "plan",
        "offsets",
        "initial",
        "obstacles",
        "map_obstacles",
        "topology",
        "tracking_times",
        "settle_time",
        "approach_tolerance",
    }
)
MAX_STEPS = 50_000_000  # integration steps; beyond this a typo, not a study (350 s at 1e-5 s)
PLAN_TAIL = 30.0  # s simulated after a plan ends when no duration is given


def grid_boxes(
    grid: GridMap, cell_size: float
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Blocked cells as few axis-aligned boxes (metres): row runs, stacked when equal.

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


def _reference(sec: Section, d: int, hold: np.ndarray) -> tuple[Any, dict[str, Any]]:
    if not sec.has("reference"):
        return PiecewiseLinearReference.waypoints([hold], speed=1.0), {"reference": "hold"}
    ref = sec.sub("reference")
    ref.reject_unknown({"circle", "waypoints"})
    if len(ref.data) != 1:
        raise InputError(
            "expected exactly one of circle, waypoints",
            file=sec.file,
            key=ref.key,
            value=sorted(ref.data),
        )
    if "circle" in ref.data:
        c = ref.sub("circle")
        c.reject_unknown({"centre", "radius", "period", "start_angle", "clockwise"})
        if not c.has("centre") or not c.has("radius") or not c.has("period"):
            raise c.error("expected centre, radius and period", "", value=sorted(c.data))
        centre = c.vector("centre", (d,))
        radius = c.number("radius", None, low=0.0, strict=True)
        period = c.number("period", None, low=0.0, strict=True)
        angle = c.number("start_angle", 0.0)
        clockwise = c.boolean("clockwise", False)
        circle = CircleReference(tuple(centre), radius, period, math.radians(angle), clockwise)
        info = {
            "circle": {
                "centre": centre.tolist(),
                "radius": radius,
                "period": period,
                "start_angle": angle,
                "clockwise": clockwise,
                "speed": circle.speed,
            }
        }
        return circle, {"reference": info}
    w = ref.sub("waypoints")
    w.reject_unknown({"points", "speed"})
    if not w.has("points"):
        raise w.error("expected points", "points")
    pts = w.data["points"]
    if isinstance(pts, (str, bytes, Mapping)) or not isinstance(pts, list) or not pts:
        raise w.error("expected a non-empty list of points", "points")
    points = [w.vector(f"points[{i}]", (d,), value=p) for i, p in enumerate(pts)]
    speed = w.number("speed", 1.0, low=0.0, strict=True)
    info = {"waypoints": {"points": [p.tolist() for p in points], "speed": speed}}
    return PiecewiseLinearReference.waypoints(points, speed=speed), {"reference": info}


def _topology(sec: Section, names: tuple[str, ...], leader: int, base: Path | None) -> LinkSpec:
    if not sec.has("topology"):
        return Topology.complete(names)
    raw = sec.data["topology"]
    key = sec.path("topology")
    if raw == "complete":
        return Topology.complete(names)
    top = sec.sub("topology")
    if "range" in top.data:
        top.reject_unknown({"range", "weight", "leader_listens"})
        listens = top.boolean("leader_listens", False)
        return RangeTopology(
            range=top.number("range", None, low=0.0, strict=True),
            weight=top.number("weight", 1.0, low=0.0, strict=True),
            deaf=() if listens else (leader,),
        )
    try:
        if "file" in top.data:
            top.reject_unknown({"file"})
            path = Path(top.text("file", None))
            spec = load_topology(path if path.is_absolute() or base is None else base / path)
        else:
            data = dict(top.data)
            data.setdefault("agents", list(names))
            spec = topology_from_mapping(data, file=sec.file)
    except InputError as exc:
        inner = f"{key}.{exc.key}" if exc.key and "file" not in top.data else key
        raise InputError(
            exc.reason, file=exc.file or sec.file, key=inner, value=exc.value
        ) from None
    if set(spec.agents) != set(names):
        raise InputError(
            f"expected the scenario's agents {list(names)}",
            file=sec.file,
            key=f"{key}.agents",
            value=list(spec.agents),
        )
    order = [spec.agents.index(n) for n in names]
    if isinstance(spec, Topology):
        return Topology(names, spec.adjacency[np.ix_(order, order)])
    from dpcopt.formation.topology import SwitchingTopology

    return SwitchingTopology(
        names,
        tuple(
            (a, b, Topology(names, t.adjacency[np.ix_(order, order)])) for a, b, t in spec.windows
        ),
    )


def _obstacles(sec: Section, scenario: Scenario, d: int, cell: float) -> tuple[Obstacles, int]:
    circles, boxes = [], []
    if sec.has("obstacles"):
        items = sec.data["obstacles"]
        if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, list):
            raise sec.error("expected a list of {centre, radius} or {box: [lo, hi]}", "obstacles")
        for i, item in enumerate(items):
            o = Section(item, sec.path(f"obstacles[{i}]"), sec.file)
            if "box" in o.data:
                o.reject_unknown({"box"})
                b = o.data["box"]
                if not isinstance(b, list) or len(b) != 2:
                    raise o.error("expected [[x0, y0], [x1, y1]]", "box")
                lo = o.vector("box[0]", (2, d), value=b[0])
                hi = o.vector("box[1]", (2, d), value=b[1])
                if lo.shape != hi.shape or np.any(hi <= lo):
                    raise o.error("expected lo < hi in every coordinate", "box")
                boxes.append((tuple(lo), tuple(hi)))
            else:
                o.reject_unknown({"centre", "radius"})
                if not o.has("centre") or not o.has("radius"):
                    raise o.error("expected centre and radius (or box)", "", value=sorted(o.data))
                circles.append(
                    (
                        tuple(o.vector("centre", (2, d))),
                        o.number("radius", None, low=0.0, strict=True),
                    )
                )
    from_map = []
    if sec.boolean("map_obstacles", True):
        from_map = grid_boxes(scenario.grid, cell)
    return Obstacles.build(d, circles=circles, boxes=boxes + from_map), len(from_map)


def config_from_scenario(
    scenario: Scenario, *, plan: Mapping[str, np.ndarray] | None = None
) -> ControlConfig:
    """Validate ``scenario.control`` and resolve it into a :class:`ControlConfig`.

    Parameters
    ----------
    scenario : Scenario
        Its ``control`` mapping may be ``None`` (every default).
    plan : mapping of agent name to (tau + 1, 2) cells, optional
        From :func:`dpcopt.control.plan.read_plan`: the leader (and, with
        ``plan.followers: paths``, every agent) tracks its planned path.
    """
    file = scenario.source
    sec = Section({} if scenario.control is None else scenario.control, "control", file)
    sec.reject_unknown(CONTROL_KEYS)
    names = scenario.agent_names
    k = len(names)
    d = sec.integer("dimension", 2, low=2)
    if d not in (2, 3):
        raise sec.error("expected 2 or 3", "dimension")
    cell = sec.number("cell_size", 1.0, low=0.0, strict=True)
    leader_name = sec.text("leader", names[0])
    if leader_name not in names:
        raise sec.error(f"unknown agent (expected one of {', '.join(names)})", "leader")
    leader = names.index(leader_name)
    pad = np.zeros((k, d - 2))
    starts = np.hstack([cells_to_metres(scenario.starts, cell), pad])
    params: dict[str, Any] = {"cell_size": cell, "source": file}

    followers = "offsets"
    plan_time = None
    if plan is not None:
        p = sec.sub("plan") if sec.has("plan") else Section({}, "control.plan", file)
        p.reject_unknown({"speed", "step_time", "followers"})
        if p.has("speed") and p.has("step_time"):
            raise p.error("give speed or step_time, not both", "step_time")
        speed = p.number("speed", 1.0, low=0.0, strict=True)
        step_time = p.number("step_time", cell / speed, low=0.0, strict=True)
        followers = p.choice("followers", "offsets", ("offsets", "paths"))
        paths = np.stack(
            [
                np.hstack([cells_to_metres(plan[n], cell), np.zeros((len(plan[n]), d - 2))])
                for n in names
            ]
        )
        starts = paths[:, 0]
        plan_time = (paths.shape[1] - 1) * step_time
        params["plan"] = {
            "step_time": step_time,
            "followers": followers,
            "steps": paths.shape[1] - 1,
            "duration": plan_time,
        }
        if followers == "paths":
            reference: Any = PiecewiseLinearReference.uniform(paths, step_time=step_time)
        else:
            reference = PiecewiseLinearReference.uniform(paths[leader], step_time=step_time)
        params["reference"] = "plan"
    elif sec.has("plan"):
        sec.sub("plan").reject_unknown({"speed", "step_time", "followers"})

    offsets = starts - starts[leader]
    if followers == "paths":
        if sec.has("offsets"):
            raise sec.error(
                "offsets make no sense when every agent follows its own path"
                " (plan.followers: paths)",
                "offsets",
            )
        offsets = np.zeros((k, d))
    for who, v in sec.per_agent("offsets", names, (d,)).items():
        offsets[names.index(who)] = v
    if plan is None:
        reference, info = _reference(sec, d, starts[leader] - offsets[leader])
        params.update(info)
    desired = Desired(reference, offsets)
    d0 = desired.at(0.0)

    position, velocity = starts.copy(), np.zeros((k, d))
    if sec.has("initial"):
        ini = sec.sub("initial")
        ini.reject_unknown({"position", "tracking_error", "velocity", "estimate_error"})
        given = ini.per_agent("position", names, (d,))
        errors = ini.per_agent("tracking_error", names, (d,))
        both = sorted(set(given) & set(errors))
        if both:
            raise ini.error(
                "give position or tracking_error for an agent, not both",
                "tracking_error",
                value=both[0],
            )
        for who, v in given.items():
            position[names.index(who)] = v
        for who, v in errors.items():  # e = eta_d - eta  =>  eta = eta_d - e
            position[names.index(who)] = d0[0][names.index(who)] - v
        for who, v in ini.per_agent("velocity", names, (d,)).items():
            velocity[names.index(who)] = v
        estimate = position.copy()
        for who, v in ini.per_agent("estimate_error", names, (d,)).items():
            estimate[names.index(who)] += v
    else:
        estimate = position.copy()

    r_default = scenario.separation * cell if scenario.separation > 0 else DEFAULTS["r"]
    r = sec.number("r", r_default, low=0.0, strict=True)
    R = sec.number("R", 3.0 * r, low=0.0, strict=True)
    pin = sec.number("pinning", DEFAULTS["pinning"], low=0.0)
    pinning = np.full(k, pin) if followers == "paths" else np.eye(k)[leader] * pin
    ff = sec.choice("feedforward", "pinned", ("none", "pinned", "all"))
    feed = {"none": np.zeros(k, bool), "pinned": pinning > 0, "all": np.ones(k, bool)}[ff]
    obstacles, map_boxes = _obstacles(sec, scenario, d, cell)
    params["map_boxes"] = map_boxes
    duration = sec.number(
        "duration",
        DEFAULTS["duration"] if plan_time is None else plan_time + PLAN_TAIL,
        low=0.0,
        strict=True,
    )
    base = Path(file).parent if file else None
    step = sec.number("step", DEFAULTS["step"], low=0.0, strict=True)
    if duration / step > MAX_STEPS:
        raise InputError(
            f"duration / step gives {duration / step:.3g} steps, at most {MAX_STEPS:.0e} allowed",
            file=file,
            key="control.duration",
            value=duration,
        )
    try:
        return ControlConfig(
            names=names,
            position=position,
            velocity=velocity,
            estimate=estimate,
            desired=desired,
            topology=_topology(sec, names, leader, base),
            gamma=sec.number("gamma", DEFAULTS["gamma"], low=0.0, strict=True),
            l0=sec.number("l0", DEFAULTS["l0"], low=0.0, strict=True),
            pinning=pinning,
            feedforward=feed,
            R=R,
            r=r,
            obstacle_R=sec.number("obstacle_R", None, low=0.0, strict=True),
            obstacle_r=sec.number("obstacle_r", None, low=0.0, strict=True),
            avoidance=sec.boolean("avoidance", True),
            saturation=sec.number("saturation", None, low=0.0, strict=True),
            obstacles=obstacles,
            step=step,
            duration=duration,
            record_every=sec.integer("record_every", None, low=1),
            tracking_times=sec.numbers("tracking_times", None),
            settle_time=sec.number("settle_time", None, low=0.0),
            approach_tolerance=sec.number(
                "approach_tolerance", DEFAULTS["approach_tolerance"], low=0.0, strict=True
            ),
            leader=leader,
            parameters=params,
            source=file,
        )
    except InputError as exc:
        raise (exc.with_file(file) if file else exc) from None
