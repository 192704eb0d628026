"""The ``control:`` section of a scenario, declared once: :data:`CONTROL`.

One table of keys (type, bounds, default, doc, sub-sections) drives:

- reading a scenario's ``control:`` section (:func:`read_control`, used by
  :func:`dpcopt.control.parse.config_from_scenario`), with errors naming the
  file, the key path (``control.reference.circle.radius``) and the value;
- the load-time check every command runs (:func:`check_control_section`,
  called by :func:`dpcopt.loading.scenario_from_mapping`), so ``solve``,
  ``show`` and ``validate`` reject what ``simulate`` rejects;
- the defaults and code-level checks of :class:`dpcopt.control.ControlConfig`
  (:func:`check_config_values`, errors naming the attribute);
- the key table of ``docs/control.md`` (:func:`markdown_table`; a test keeps
  the two equal).

This module is in the model layer (the loader imports it), so it imports
nothing from :mod:`dpcopt.control`: it checks what the section says on its
own (keys, types, bounds, agent names, relations between keys). What needs
the map or a plan (a start inside a barrier or an obstacle, a topology file's
contents) is checked when the simulation is set up.

Examples
--------
>>> v = read_control({"gamma": 3, "r": 0.5}, file="s.yaml", agents=("a", "b"))
>>> v["gamma"], v["R"], v["leader"], v["duration"], v["record_every"]
(3.0, 1.5, 'a', 350.0, 10)
>>> check_control_section({"stepp": 0.01}, file="s.yaml")
Traceback (most recent call last):
...
dpcopt.errors.ScenarioError: s.yaml: control.stepp: unknown key (expected one of R, ...) (got 'stepp')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from dpcopt.errors import ScenarioError
from dpcopt.schema import (
    Agent,
    Choice,
    Context,
    Flag,
    Forms,
    Integer,
    Key,
    ListOf,
    Number,
    PerAgent,
    Rule,
    Section,
    Text,
    Values,
    Vector,
    check_code,
    is_list,
    markdown_rows,
)

__all__ = [
    "CONTROL",
    "CONTROL_KEYS",
    "CONFIG_ATTRIBUTES",
    "DEFAULTS",
    "MAX_STEPS",
    "PLAN_TAIL",
    "check_control_section",
    "read_control",
    "check_config_values",
    "markdown_table",
]

GAMMA, L0, PINNING, R_SAFE, STEP, DURATION = 2.0, 1.0, 1.0, 1.0, 0.01, 350.0
RECORD_STEP = 0.1  # s between recorded samples by default
APPROACH_TOLERANCE = 0.5
TRACKING_TIMES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0)
MAX_STEPS = 50_000_000  # integration steps; beyond this a typo, not a study (350 s at 1e-5 s)
PLAN_TAIL = 30.0  # s simulated after a plan ends when no duration is given
POSITIVE, NONNEGATIVE = Number(low=0, above=True), Number(low=0)


# -- types of this section only --------------------------------------------------------
class _Box:
    text = "[[x0, y0], [x1, y1]]"

    def read(self, v: Any, path: str, ctx: Context) -> tuple[list[float], list[float]]:
        if not is_list(v) or len(v) != 2:
            ctx.fail(path, "expected [[x0, y0], [x1, y1]]", v)
        corner = Vector((2, "d"))
        lo, hi = (corner.read(c, f"{path}[{i}]", ctx) for i, c in enumerate(v))
        if len(lo) != len(hi) or any(b <= a for a, b in zip(lo, hi, strict=False)):
            ctx.fail(path, "expected lo < hi in every coordinate", v)
        return lo, hi


class _Edges:
    """``[[k, l], [k, l, w], ...]``: ``a_kl = w > 0`` (k uses l's information)."""

    text = "[[k, l, w], ...]"

    def read(self, v: Any, path: str, ctx: Context) -> list[tuple[str, str, float]]:
        if not is_list(v):
            ctx.fail(path, "expected a list of [k, l, w]", v)
        out, seen = [], set()
        for i, edge in enumerate(v):
            key = f"{path}[{i}]"
            if not is_list(edge) or len(edge) not in (2, 3):
                ctx.fail(key, "expected [k, l, w] or [k, l]", edge)
            for j in (0, 1):
                Agent().read(edge[j], f"{key}[{j}]", ctx)
            if edge[0] == edge[1]:
                ctx.fail(key, "self-loop (k == l)", list(edge))
            w = POSITIVE.read(edge[2], f"{key}[2]", ctx) if len(edge) == 3 else 1.0
            if (edge[0], edge[1]) in seen:
                ctx.fail(key, "duplicate edge", list(edge))
            seen.add((edge[0], edge[1]))
            out.append((edge[0], edge[1], w))
        return out


class _Agents:
    text = "agent names"

    def read(self, v: Any, path: str, ctx: Context) -> list[str]:
        ok = is_list(v) and (ctx.agents is None or sorted(map(str, v)) == sorted(ctx.agents))
        if not ok:
            ctx.fail(path, f"expected the scenario's agents {list(ctx.agents or ())}", v)
        return [str(a) for a in v]


def _found(v: Values, ctx: Context) -> str | None:
    base = ctx.inputs.get("base")  # the scenario's folder, when reading a file
    path = Path(v["file"])
    if base is None or (path if path.is_absolute() else Path(base) / path).is_file():
        return None
    return "file not found"


def _no_overlap(v: Values, ctx: Context) -> tuple[str, Any] | None:
    end = -math.inf
    for i, w in enumerate(v["schedule"]):
        if w["from"] <= end:
            return f"window {i} overlaps the previous one, which ends at {end:g}", w["from"]
        end = w["to"]
    return None


# fmt: off
WINDOW = Section(
    (
        Key("from", Number(), "start (s).", required=True),
        Key("to", Number(), "end (s), inclusive.", required=True),
        Key("edges", _Edges(), "the links in force.", required=True),
    ),
    rules=(Rule("to", lambda w, c: None if w["to"] >= w["from"]
                else f"ends before it starts at {w['from']:g}"),),
)
TOPOLOGY = Forms(
    words=("complete",),
    forms=(
        (("range",), Section((
            Key("range", POSITIVE, "link range (m).", required=True),
            Key("weight", POSITIVE, "a_kl of a link.", default=1.0),
            Key("leader_listens", Flag(), "the leader uses followers.", default=False),
        ))),
        (("file",), Section((Key("file", Text(), "topology file.", required=True),),
                            rules=(Rule("file", _found),))),
        (("edges", "schedule"), Section(
            (
                Key("agents", _Agents(), "the scenario's agents, any order."),
                Key("edges", _Edges(), "fixed links."),
                Key("schedule", ListOf(WINDOW, "a non-empty list of windows", True), "windows."),
            ),
            one_of=("edges", "schedule"),
            rules=(Rule("schedule", _no_overlap, needs=("schedule",)),),
        )),
    ),
    text="`complete` or mapping",
)
OBSTACLE = Forms(
    forms=((("box",), Section((Key("box", _Box(), "corners lo, hi.", required=True),))),),
    fallback=Section((
        Key("centre", Vector((2, "d")), "centre (m).", required=True),
        Key("radius", POSITIVE, "radius (m).", required=True),
    )),
)
# fmt: on


# -- derived defaults and rules ----------------------------------------------------------
def _duration(v: Values, ctx: Context) -> float:
    plan = ctx.inputs.get("plan_steps")
    base = DURATION if plan is None else plan * v["plan"]["step_time"] + PLAN_TAIL
    n = math.ceil(base / v["step"] - 1e-9)  # a multiple of step: the user did not choose it
    return base if abs(n * v["step"] - base) <= 1e-9 * max(1.0, base) else n * v["step"]


def _r(v: Values, ctx: Context) -> float:
    separation = ctx.inputs.get("separation") or 0.0  # cells
    return separation * (v.get("cell_size") or 1.0) if separation > 0 else R_SAFE


def _after_end(name: str):
    def test(v: Values, ctx: Context) -> tuple[str, Any] | None:
        if ctx.checking and "duration" not in v.given:
            return None  # a plan may lengthen the run
        times = v[name] if isinstance(v[name], list) else [v[name]]
        late = [t for t in times if t > v["duration"] + 1e-9]
        return (f"after the end of the run ({v['duration']:g} s)", late[0]) if late else None

    return test


def _multiple(v: Values, ctx: Context) -> str | None:
    n = round(v["duration"] / v["step"])
    if n >= 1 and abs(n * v["step"] - v["duration"]) <= 1e-9 * max(1.0, v["duration"]):
        return None
    return f"expected a multiple of step = {v['step']:g}"


def _steps(v: Values, ctx: Context) -> str | None:
    n = v["duration"] / v["step"]
    return (
        None
        if n <= MAX_STEPS
        else f"duration / step gives {n:.3g} steps, at most {MAX_STEPS:.0e} allowed"
    )


def _both_given(v: Values, ctx: Context) -> tuple[str, Any] | None:
    both = sorted(set(v["position"]) & set(v["tracking_error"]))
    return ("give position or tracking_error for an agent, not both", both[0]) if both else None


def _offsets_and_paths(v: Values, ctx: Context) -> str | None:
    if v["plan"]["followers"] != "paths":
        return None
    return "offsets make no sense when every agent follows its own path (plan.followers: paths)"


def _per_agent(name: str, doc: str, shown: str) -> Key:
    return Key(name, PerAgent(), doc, default={}, shown=shown)


# fmt: off
REFERENCE = Section(
    (
        Key("circle", Section((
            Key("centre", Vector(), "centre (m), `dimension` numbers.", required=True),
            Key("radius", POSITIVE, "radius (m).", required=True),
            Key("period", POSITIVE, "seconds per lap.", required=True),
            Key("start_angle", Number(), "degrees; 0 is on the +x side.", default=0.0),
            Key("clockwise", Flag(), "direction of travel.", default=False),
        )), "the paper's circular path.", shown="-"),
        Key("waypoints", Section((
            Key("points", ListOf(Vector(), "a non-empty list of points", True, "list of points"),
                "positions (m); the leader holds the last one.", required=True),
            Key("speed", POSITIVE, "m/s.", default=1.0),
        )), "a polyline travelled at constant speed.", shown="-"),
    ),
    one_of=("circle", "waypoints"),
)

CONTROL = Section(
    (
        Key("dimension", Integer(options=(2, 3)), "In 3-D the start cells are at depth 0.", default=2),
        Key("cell_size", POSITIVE, "metres per map cell.", default=1.0),
        Key("leader", Agent(), "the agent that tracks the reference.", shown="first agent",
            derive=lambda v, c: c.agents[0] if c.agents else None),
        Key("plan", Section(
            (
                Key("speed", POSITIVE, "m/s along a plan step of one cell.", default=1.0),
                Key("step_time", POSITIVE, "seconds per plan step, for every agent alike; give "
                    "`speed` or `step_time`.", shown="`cell_size / speed`",
                    derive=lambda v, c: (c.root or {}).get("cell_size", 1.0) / v["speed"]),
                Key("followers", Choice(("offsets", "paths")), "`offsets`: followers keep their "
                    "offsets to the leader; `paths`: every agent tracks its own path.",
                    default="offsets"),
            ),
            rules=(Rule("step_time", lambda v, c: "give speed or step_time, not both",
                        given=("speed", "step_time")),),
        ), "how `--plan` paths are followed; ignored without `--plan`.", default={}, shown="-"),
        Key("step", POSITIVE, "RK4 step (s).", default=STEP),
        Key("duration", POSITIVE, "simulated time (s), a multiple of `step`.", derive=_duration,
            shown=f"`{DURATION:g}` (with a plan: its duration + {PLAN_TAIL:g}), up to a multiple of `step`"),
        Key("record_every", Integer(low=1), "keep every m-th step for the output (plus "
            "`tracking_times` and the last step).", shown=f"steps of {RECORD_STEP:g} s",
            derive=lambda v, c: max(1, round(RECORD_STEP / v["step"]))),
        Key("gamma", POSITIVE, "velocity gain of eq. (19). Theorem 1 needs it above the threshold "
            "`gamma_threshold` (reported; 0 for graphs whose `L + B` has real eigenvalues).",
            default=GAMMA),
        Key("l0", POSITIVE, "estimator gain of eq. (13).", default=L0),
        Key("pinning", NONNEGATIVE, "`b`: gain towards the own desired trajectory, for the leader "
            "(or every agent with `plan.followers: paths`); 0 turns the reference off.",
            default=PINNING),
        Key("feedforward", Choice(("none", "pinned", "all")), "which agents add their desired "
            "acceleration (`pinned`: those with `b > 0`).", default="pinned"),
        Key("r", POSITIVE, "safe distance between agents (m); the barrier of eq. (17).",
            shown=f"`constraints.separation * cell_size`, else `{R_SAFE:g}`",
            derive=_r),
        Key("R", POSITIVE, "detection radius (m), `R > r`; the potential is 0 beyond it. Keep it "
            "below the formation's spacing, or the formation settles compressed.", shown="`3 r`",
            derive=lambda v, c: 3.0 * v["r"]),
        Key("obstacle_r", POSITIVE, "safe distance to an obstacle (m).", shown="`r`",
            derive=lambda v, c: v["r"]),
        Key("obstacle_R", POSITIVE, "detection radius for obstacles (m).", shown="`R`",
            derive=lambda v, c: v["R"]),
        Key("avoidance", Flag(), "`false` drops the potential (then no start check against `r`).",
            default=True),
        Key("saturation", POSITIVE, "largest thrust norm (m/s^2); it voids the no-collision "
            "property near the barrier.", shown="`null` (none)"),
        Key("reference", REFERENCE, "what the leader tracks: exactly one of `circle` or "
            "`waypoints`; ignored with `--plan`.", shown="hold the leader's start"),
        _per_agent("offsets", "formation offsets `eta_kd - reference` (m).",
                   "start positions relative to the leader's"),
        Key("initial", Section(
            (
                _per_agent("position", "true initial positions (m).", "start cell centres"),
                _per_agent("tracking_error", "instead of `position`: start at `eta_kd(0) - e` "
                           "(the paper's Table 1 at t = 0).", "-"),
                _per_agent("velocity", "initial velocities (m/s).", "zeros"),
                _per_agent("estimate_error", "`eta_hat(0) - eta(0)` (m).", "zeros"),
            ),
            rules=(Rule("tracking_error", _both_given),),
        ), "the initial state, per agent.", default={}, shown="-"),
        Key("obstacles", ListOf(OBSTACLE, "a list of {centre, radius} or {box: [lo, hi]}",
                                       text="list"),
            "`{centre, radius}` (a disc; in 3-D a 2-coordinate centre is a vertical cylinder, a "
            "3-coordinate one a ball) or `{box: [lo, hi]}`.", default=[], shown="`[]`"),
        Key("map_obstacles", Flag(), "add the map's blocked cells as square obstacles (merged "
            "into rectangles; columns in 3-D). Outside the map is open water.", default=True),
        Key("topology", TOPOLOGY, "`complete`; `{edges: [[k, l, w], ...]}` (`[k, l]` is `w = 1`; "
            "k uses l); `{schedule: [{from, to, edges}, ...]}` (seconds; a window holds until the "
            "next begins); `{range: m, weight: 1.0, leader_listens: false}` (a link while the true "
            "distance <= range; the leader ignores followers unless `leader_listens`); `{file: topology.yaml}` (relative to the scenario, format of "
            "`dpcopt stability --topology`).", default="complete", shown="`complete`"),
        Key("tracking_times", ListOf(NONNEGATIVE, "a list of numbers", text="list of numbers >= 0"), "times (s) at which the tracking error is reported.",
            shown=f"`{list(TRACKING_TIMES)}` (those within the run)".replace(".0", ""),
            derive=lambda v, c: [t for t in TRACKING_TIMES if t <= v["duration"]]),
        Key("settle_time", NONNEGATIVE, "start (s) of the window of the \"settled\" distance "
            "metrics.", shown="the approach time"),
        Key("approach_tolerance", POSITIVE, "tracking error (m) under which the team counts as "
            "arrived.", default=APPROACH_TOLERANCE),
    ),
    rules=(
        Rule("duration", _steps, needs=("step", "duration")),
        Rule("duration", _multiple, needs=("step", "duration"), given=("duration",)),
        Rule("r", lambda v, c: None if v["r"] < v["R"] else f"expected r < R = {v['R']:g}",
             needs=("r", "R")),
        Rule("obstacle_r", lambda v, c: None if v["obstacle_r"] < v["obstacle_R"]
             else f"expected obstacle_r < obstacle_R = {v['obstacle_R']:g}",
             needs=("obstacle_r", "obstacle_R")),
        Rule("tracking_times", _after_end("tracking_times"), needs=("tracking_times", "duration")),
        Rule("settle_time", _after_end("settle_time"), needs=("settle_time", "duration")),
        Rule("offsets", _offsets_and_paths, needs=("plan",), given=("offsets",)),
    ),
)
# fmt: on

CONTROL_KEYS = frozenset(k.name for k in CONTROL.keys)
# keys that are also ControlConfig attributes of the same name and meaning
CONFIG_ATTRIBUTES = ("gamma", "l0", "r", "R", "obstacle_r", "obstacle_R", "avoidance",
                     "saturation", "step", "duration", "record_every", "tracking_times",
                     "settle_time", "approach_tolerance")  # fmt: skip
DEFAULTS: Mapping[str, Any] = MappingProxyType(
    {
        "gamma": GAMMA,
        "l0": L0,
        "pinning": PINNING,
        "R": 3.0 * R_SAFE,
        "r": R_SAFE,
        "step": STEP,
        "duration": DURATION,
        "record_step": RECORD_STEP,
        "approach_tolerance": APPROACH_TOLERANCE,
        "tracking_times": TRACKING_TIMES,
    }
)


def read_control(
    raw: Mapping[str, Any] | None,
    *,
    file: str | None = None,
    agents: tuple[str, ...] | list[str] | None = None,
    separation: float = 0.0,
    plan_steps: int | None = None,
    base: str | Path | None = None,
    checking: bool = False,
) -> Values:
    """Check a ``control:`` mapping and return every key's value, defaults filled in.

    Parameters
    ----------
    raw : mapping or None
        The section as parsed (None: every default).
    file : str, optional
        Named in errors.
    agents : sequence of str, optional
        The scenario's agents (None: agent names are not checked).
    separation : float
        ``constraints.separation`` (cells), the default of ``r`` with ``cell_size``.
    plan_steps : int, optional
        Steps of the plan to follow: the default duration is their time
        (``plan.step_time`` each) plus :data:`PLAN_TAIL`.
    base : str or Path, optional
        The scenario's folder: ``topology.file`` must exist there.
    checking : bool
        A load-time check: relations with a defaulted duration are left for
        later, when a plan may set it.

    Returns
    -------
    Values
        Every key of :data:`CONTROL` (sub-sections as nested :class:`Values`),
        defaults filled in; ``given`` holds the keys ``raw`` set.

    Raises
    ------
    ScenarioError
        Names the file, the key (``control.reference.circle.radius``) and the value.

    Examples
    --------
    >>> v = read_control(None)
    >>> v["step"], v["duration"], v["r"], v["R"], v["topology"]
    (0.01, 350.0, 1.0, 3.0, 'complete')
    >>> read_control({"r": 2, "R": 1}, file="s.yaml")
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: s.yaml: control.r: expected r < R = 1 (got 2.0)
    """
    if raw is not None and not isinstance(raw, Mapping):
        raise ScenarioError("expected a mapping", file=file, key="control", value=raw)
    ctx = Context(
        file=file,
        agents=None if agents is None else tuple(agents),
        inputs={"separation": float(separation or 0.0), "plan_steps": plan_steps, "base": base},
        checking=checking,
    )
    ctx.root = Values()
    return CONTROL.read({} if raw is None else raw, "control", ctx, into=ctx.root)


def check_control_section(
    mapping: Any,
    *,
    file: str | None = None,
    agents: tuple[str, ...] | list[str] | None = None,
    separation: float = 0.0,
    base: str | Path | None = None,
) -> None:
    """The load-time check of a scenario's ``control:`` section (every command runs it).

    :func:`read_control` with ``checking=True``, its result dropped: relations
    with a defaulted duration are left for ``simulate``, when a plan may set it.

    Parameters
    ----------
    mapping : Any
        The section as parsed (None: nothing to check).
    file : str, optional
        Named in errors.
    agents : sequence of str, optional
        The scenario's agents (None: agent names are not checked).
    separation : float, default 0.0
        ``constraints.separation`` (cells), the default of ``r`` with ``cell_size``.
    base : str or Path, optional
        The scenario's folder: ``topology.file`` must exist there (None: not checked).

    Raises
    ------
    ScenarioError
        For the first unknown key or bad value, naming file, key and value.

    Examples
    --------
    >>> check_control_section({"gamma": 3}, file="s.yaml", agents=("a", "b"))
    >>> check_control_section({"leader": "c"}, file="s.yaml", agents=("a", "b"))
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: s.yaml: control.leader: unknown agent (expected one of a, b) (got 'c')
    """
    read_control(mapping, file=file, agents=agents, separation=separation, base=base, checking=True)


def check_config_values(values: Mapping[str, Any]) -> Values:
    """Check and complete the :data:`CONFIG_ATTRIBUTES` of a config built in code.

    ``None`` takes the documented default.

    Parameters
    ----------
    values : Mapping of str to Any
        Attribute values; only the names in :data:`CONFIG_ATTRIBUTES` are
        read, and a missing one counts as None.

    Returns
    -------
    Values
        Every name in :data:`CONFIG_ATTRIBUTES`, checked and converted (or
        defaulted); ``given`` holds those that were not None.

    Raises
    ------
    TypeError or ValueError
        Naming the attribute (``r: expected r < R = 1 (got 2.0)``).

    Examples
    --------
    >>> v = check_config_values({"gamma": 3})
    >>> v["gamma"], v["R"], v["record_every"], v["settle_time"]
    (3.0, 3.0, 10, None)
    >>> check_config_values({"r": 2.0, "R": 1.0})
    Traceback (most recent call last):
    ...
    ValueError: r: expected r < R = 1 (got 2.0)
    """
    given = {k: values.get(k) for k in CONFIG_ATTRIBUTES}
    return check_code(CONTROL, given)


def markdown_table() -> str:
    """The key table of ``docs/control.md``, generated from :data:`CONTROL`.

    Returns
    -------
    str
        A Markdown table (header, rule, one row per key; sub-section keys as
        ``plan.speed``), ending in a newline.

    Examples
    --------
    >>> markdown_table().splitlines()[2]
    '| `dimension` | 2 or 3 | `2` | In 3-D the start cells are at depth 0. |'
    """
    head = ["| key | value | default | meaning |", "|---|---|---|---|"]
    return "\n".join(head + markdown_rows(CONTROL)) + "\n"
