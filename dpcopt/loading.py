"""Read scenario files (YAML or JSON) into :class:`~dpcopt.scenario.Scenario`.

Every mistake in a file raises :class:`~dpcopt.errors.ScenarioError` naming
the file, the key and the value, so the CLI can print one line and exit 2.
A well-formed scenario that cannot be solved is *not* an error here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dpcopt.control_schema import check_control_section
from dpcopt.errors import ScenarioError
from dpcopt.movingai import read_map, read_scen
from dpcopt.readers import parse_json, parse_yaml, read_input_text
from dpcopt.scenario import MAX_CELLS, Agent, CommunicationWindow, GridMap, Scenario, as_cell

__all__ = ["load_scenario", "scenario_from_mapping", "read_structured"]

TOP_KEYS = {"name", "map", "moves", "cost", "horizon", "agents", "constraints", "control"}
MAPF_DEFAULTS = {"moves": 4, "cost": "time", "separation": 1.0, "separation_check": "steps"}
LISTED_DEFAULTS = {"moves": 8, "cost": "distance", "separation": 0.0, "separation_check": "motion"}


def read_structured(path: str | Path, *, key: str = "file") -> Any:
    """Parse a YAML or JSON file (see :mod:`dpcopt.readers`); errors name the file and line.

    Parameters
    ----------
    path : str or Path
        A ``.json`` file is parsed as JSON (case-insensitive suffix), any other
        as YAML.
    key : str, default "file"
        The key named in error messages.

    Returns
    -------
    object
        The parsed document (for a scenario: a mapping).

    Raises
    ------
    ScenarioError
        If the file cannot be read or does not parse (a repeated key included).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = pathlib.Path(d, "x.json")
    ...     _ = p.write_text('{"moves": 4}')
    ...     read_structured(p)
    {'moves': 4}
    """
    path = Path(path)
    text = read_input_text(path, key=key)
    if path.suffix.lower() == ".json":
        return parse_json(text, file=str(path), key=key)
    return parse_yaml(text, file=str(path), key=key)


def load_scenario(path: str | Path) -> Scenario:
    """Load a scenario file (``.yaml``, ``.yml`` or ``.json``).

    Parameters
    ----------
    path : str or Path
        The scenario file (format: ``shared/spec/SCENARIO.md``). Relative
        ``map.file`` and ``agents.scen`` paths in it are read relative to its
        directory.

    Returns
    -------
    Scenario
        With ``source`` set to ``path`` and ``files`` listing every file read.

    Raises
    ------
    ScenarioError
        If the file, its map or its ``.scen`` cannot be read, or a key is
        unknown, missing or has a bad value (the message names file, key and
        value).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = pathlib.Path(d, "s.yaml")
    ...     _ = p.write_text("map: {size: [4, 4]}\\nagents: [{name: a, start: [0, 0], goal: [3, 3]}]\\n")
    ...     load_scenario(p).agents[0].goal
    (3, 3)
    """
    path = Path(path)
    data = read_structured(path)
    return scenario_from_mapping(data, file=str(path), base_dir=path.parent)


def scenario_from_mapping(
    data: Any, *, file: str | None = None, base_dir: str | Path | None = None
) -> Scenario:
    """Build a scenario from the parsed contents of a scenario file.

    Agents read from a MovingAI ``.scen`` take the MAPF defaults (``moves: 4``,
    ``cost: time``, ``separation: 1``, ``separation_check: steps``); listed
    agents take ``moves: 8``, ``cost: distance``, no separation, ``motion``.

    Parameters
    ----------
    data : object
        The parsed file: a mapping with the keys of SCENARIO.md (``map`` and
        ``agents`` required).
    file : str or None
        The file it came from: named in errors, stored as ``source`` and in
        ``files``.
    base_dir : str or Path or None
        The directory relative ``map.file`` / ``agents.scen`` paths (and the
        ``control`` section's files) are read from; ``None``: the current
        directory.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        For an unknown, missing or bad key, or a file it names that cannot be
        read (the message names the key and value, and ``file`` when given).

    Examples
    --------
    >>> s = scenario_from_mapping({"map": {"rows": ["...", ".@."]},
    ...     "agents": [{"name": "a", "start": [0, 0], "goal": [2, 1]}]})
    >>> s.moves, s.cost, s.grid.height
    (8, 'distance', 2)
    >>> scenario_from_mapping({"map": {"size": [2, 2]}, "agents": [], "mvoes": 4}, file="s.yaml")
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: s.yaml: mvoes: unknown key (expected one of agents, ...) (got 4)
    """
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    try:
        return _build(data, file, base)
    except ScenarioError as exc:
        if file:
            exc.with_file(file)
        raise


def _build(data: Any, file: str | None, base: Path) -> Scenario:
    top = _mapping(data, "(top level)", allowed=TOP_KEYS, required={"map", "agents"})
    files = [file] if file else []
    grid = _grid(top["map"], base, files)
    agents, from_scen = _agents(top["agents"], base, grid, files)
    defaults = MAPF_DEFAULTS if from_scen else LISTED_DEFAULTS
    constraints = _mapping(
        top.get("constraints", {}) or {},
        "constraints",
        allowed={"separation", "separation_check", "communication"},
    )
    names = {a.name: k for k, a in enumerate(agents)}
    horizon = top.get("horizon")
    if horizon is not None:
        horizon = _integer(horizon, "horizon")
    separation = constraints.get("separation", defaults["separation"])
    separation = 0.0 if separation is None else _number(separation, "constraints.separation")
    comm = constraints.get("communication")
    windows = _communication(comm, names, len(agents)) if comm is not None else ()
    name = top.get("name", "")
    if not isinstance(name, str):
        raise ScenarioError("expected text", key="name", value=name)
    control = top.get("control")
    if control is not None and not isinstance(control, Mapping):
        raise ScenarioError("expected a mapping", key="control", value=control)
    if control is not None:  # every command checks the section, not only `simulate`
        check_control_section(
            control, file=file, agents=list(names), separation=separation, base=base
        )
    return Scenario(
        grid=grid,
        agents=tuple(agents),
        moves=_integer(top.get("moves", defaults["moves"]), "moves"),
        cost=_text(top.get("cost", defaults["cost"]), "cost"),
        horizon=horizon,
        separation=separation,
        separation_check=_text(
            constraints.get("separation_check", defaults["separation_check"]),
            "constraints.separation_check",
        ),
        communication=windows,
        name=name,
        source=file,
        control=control,
        files=tuple(files),
    )


# -- one validation helper per kind of value ---------------------------------
def _mapping(
    value: Any, key: str, *, allowed: set[str], required: set[str] = frozenset()
) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError("expected a mapping", key=key, value=value)
    prefix = "" if key == "(top level)" else f"{key}."
    for k in value:
        if k not in allowed:
            raise ScenarioError(
                f"unknown key (expected one of {', '.join(sorted(allowed))})",
                key=f"{prefix}{k}",
                value=value[k],
            )
    for k in sorted(required):
        if k not in value:
            raise ScenarioError("missing key", key=f"{prefix}{k}")
    return value


def _integer(value: Any, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError("expected an integer", key=key, value=value)
    return value


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError("expected a number", key=key, value=value)
    if math.isnan(value) or value < 0:
        raise ScenarioError("expected a number >= 0", key=key, value=value)
    return float(value)


def _text(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError("expected text", key=key, value=value)
    return value


def _path(value: Any, key: str, base: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise ScenarioError("expected a file path", key=key, value=value)
    p = Path(value)
    return p if p.is_absolute() else base / p


# -- sections -------------------------------------------------------------------
def _grid(value: Any, base: Path, files: list[str]) -> GridMap:
    m = _mapping(value, "map", allowed={"file", "rows", "size"})
    given = [k for k in ("file", "rows", "size") if k in m]
    if len(given) != 1:
        raise ScenarioError("expected exactly one of file, rows, size", key="map", value=given)
    if "file" in m:
        path = _path(m["file"], "map.file", base)
        if not path.exists():
            raise ScenarioError("file not found", key="map.file", value=m["file"])
        files.append(str(path))
        return read_map(path)
    if "rows" in m:
        rows = m["rows"]
        if not isinstance(rows, list) or not all(isinstance(r, str) for r in rows):
            raise ScenarioError("expected a list of strings", key="map.rows", value=rows)
        return GridMap.from_rows(rows)
    size = m["size"]
    if (
        not isinstance(size, list)
        or len(size) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in size)
    ):
        raise ScenarioError(
            "expected [width, height], two integers >= 1", key="map.size", value=size
        )
    if size[0] * size[1] > MAX_CELLS:
        raise ScenarioError(f"expected at most {MAX_CELLS} cells", key="map.size", value=size)
    return GridMap.empty(size[0], size[1])


def _agents(value: Any, base: Path, grid: GridMap, files: list[str]) -> tuple[list[Agent], bool]:
    if isinstance(value, Mapping):
        m = _mapping(value, "agents", allowed={"scen", "count"}, required={"scen", "count"})
        count = _integer(m["count"], "agents.count")
        if count < 1:
            raise ScenarioError("expected at least one agent", key="agents.count", value=count)
        path = _path(m["scen"], "agents.scen", base)
        if not path.exists():
            raise ScenarioError("file not found", key="agents.scen", value=m["scen"])
        files.append(str(path))
        rows = read_scen(path)
        if len(rows) < count:
            raise ScenarioError(
                f"{path.name} has only {len(rows)} agents", key="agents.count", value=count
            )
        agents = []
        for i, row in enumerate(rows[:count]):
            if (row.width, row.height) != (grid.width, grid.height):
                raise ScenarioError(
                    f"{path.name} line {row.line} is for a {row.width}x{row.height} map,"
                    f" the map is {grid.width}x{grid.height}",
                    key="agents.scen",
                    value=row.map_name,
                )
            agents.append(Agent(f"a{i}", row.start, row.goal))
        return agents, True
    if not isinstance(value, list):
        raise ScenarioError("expected a list of agents or {scen, count}", key="agents", value=value)
    if not value:
        raise ScenarioError("expected at least one agent", key="agents", value=value)
    agents = []
    for k, a in enumerate(value):
        key = f"agents[{k}]"
        m = _mapping(a, key, allowed={"name", "start", "goal"}, required={"name", "start", "goal"})
        name = m["name"]
        if not isinstance(name, (str, int)) or isinstance(name, bool) or name == "":
            raise ScenarioError("expected a non-empty name", key=f"{key}.name", value=name)
        agents.append(
            Agent(str(name), as_cell(m["start"], f"{key}.start"), as_cell(m["goal"], f"{key}.goal"))
        )
    return agents, False


def _pairs(value: Any, key: str, names: dict[str, int], k_max: int) -> tuple[tuple[int, int], ...]:
    if value == "all":
        return tuple((k, l) for k in range(k_max) for l in range(k + 1, k_max))
    if not isinstance(value, list):
        raise ScenarioError('expected "all" or a list of [name, name]', key=key, value=value)
    out: set[tuple[int, int]] = set()
    for pair in value:
        if not isinstance(pair, list) or len(pair) != 2:
            raise ScenarioError("expected a pair [name, name]", key=key, value=pair)
        idx = []
        for n in pair:
            if str(n) not in names:
                raise ScenarioError("unknown agent", key=key, value=n)
            idx.append(names[str(n)])
        if idx[0] == idx[1]:
            raise ScenarioError("a pair needs two different agents", key=key, value=pair)
        out.add((min(idx), max(idx)))
    return tuple(sorted(out))


def _communication(
    value: Any, names: dict[str, int], k_max: int
) -> tuple[CommunicationWindow, ...]:
    key = "constraints.communication"
    m = _mapping(value, key, allowed={"distance", "pairs", "schedule"})
    if ("pairs" in m) == ("schedule" in m):
        raise ScenarioError("expected exactly one of pairs, schedule", key=key, value=sorted(m))
    distance = m.get("distance")
    if distance is not None:
        distance = _distance(distance, f"{key}.distance")
    if "pairs" in m:
        if distance is None:
            raise ScenarioError("missing key", key=f"{key}.distance")
        return (
            CommunicationWindow(
                0, None, _pairs(m["pairs"], f"{key}.pairs", names, k_max), distance
            ),
        )
    schedule = m["schedule"]
    if not isinstance(schedule, list) or not schedule:
        raise ScenarioError(
            "expected a non-empty list of windows", key=f"{key}.schedule", value=schedule
        )
    windows = []
    for i, w in enumerate(schedule):
        wkey = f"{key}.schedule[{i}]"
        wm = _mapping(
            w, wkey, allowed={"from", "to", "pairs", "distance"}, required={"from", "to", "pairs"}
        )
        first = _integer(wm["from"], f"{wkey}.from")
        last = _integer(wm["to"], f"{wkey}.to")
        d = _distance(wm["distance"], f"{wkey}.distance") if "distance" in wm else distance
        if d is None:
            raise ScenarioError(
                "missing key (no communication.distance to inherit)", key=f"{wkey}.distance"
            )
        windows.append(
            CommunicationWindow(first, last, _pairs(wm["pairs"], f"{wkey}.pairs", names, k_max), d)
        )
    return tuple(windows)


def _distance(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError("expected a number", key=key, value=value)
    if math.isnan(value) or math.isinf(value) or value <= 0:
        raise ScenarioError("expected a finite number > 0", key=key, value=value)
    return float(value)
