"""Peer solvers as method labels of a suite: pymapf's CBS and any external MAPF binary.

A peer is a function ``f(scenario, *, time_limit, progress, ...) ->``
:class:`~dpcopt.result.Outcome`, like a dpcopt method, but it lives here (the
benchmark layer) rather than in :data:`dpcopt.solve.METHODS`: its rows land in
the same results table, priced and validated by the same front-door code
(:func:`dpcopt.solve.finish`), without making dpcopt's planners depend on it.

- ``cbs``: pymapf's CBS (``pip install pymapf``, the ``bench`` extra); optimal
  for the MAPF conventions (4 moves, ``time`` cost, ``steps`` separation 1, no
  communication).
- ``external``: a binary the user built (EECBS, LaCAM3...), run from a command
  template on a ``.map``/``.scen`` pair written from the task's scenario; its
  paths are read back from its output file (see ``docs/bench.md``).
"""

from __future__ import annotations

import inspect
import math
import re
import shlex
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dpcopt.bench._proc import die_with_parent
from dpcopt.errors import OptionError
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario

__all__ = [
    "PEERS",
    "check_peer_options",
    "peer",
    "peer_options",
    "solve_cbs",
    "solve_external",
    "parse_paths_file",
]

FORMATS = ("lacam", "eecbs")


def _mapf_reason(scenario: Scenario) -> str | None:
    if scenario.moves != 4 or scenario.cost != "time" or scenario.separation_check != "steps":
        return "a MAPF solver needs moves 4, cost time, separation_check steps"
    if scenario.separation > 1.0 or scenario.communication:
        return "a MAPF solver knows no separation above 1 and no communication constraint"
    return None


def solve_cbs(
    scenario: Scenario, *, time_limit: float | None = None, progress: bool = False
) -> Outcome:
    """pymapf's CBS on a MAPF-convention scenario (optimal sum of costs when it finishes).

    Parameters
    ----------
    scenario : Scenario
        Solved only under the MAPF conventions (4 moves, ``time`` cost,
        ``steps`` separation of at most 1, no communication); any other
        scenario gets an ``unknown`` outcome saying why, without importing pymapf.
    time_limit : float, optional
        Seconds given to pymapf (default 60).
    progress : bool
        Accepted like a dpcopt method's; CBS shows no progress.

    Returns
    -------
    Outcome
        ``optimal`` with the paths (each agent waits at its goal once there),
        or ``unknown`` with a message when the scenario is not MAPF or CBS
        found no plan within its limit.

    Raises
    ------
    ImportError
        pymapf is not installed (the ``bench`` extra) and the scenario is MAPF.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", "..."]), agents=(Agent("a", (0, 0), (2, 1)),))
    >>> out = solve_cbs(s)  # 8 moves and the distance cost: not a MAPF scenario
    >>> out.status, out.message
    ('unknown', 'a MAPF solver needs moves 4, cost time, separation_check steps')
    """
    reason = _mapf_reason(scenario)
    if reason:
        return Outcome("unknown", message=reason)
    import pymapf  # the ``bench`` extra; the suite checks it is installed

    blocked = (~scenario.grid.free).astype(int).tolist()
    # pymapf cells are (row, column); dpcopt's are (x, y) = (column, row).
    agents = [
        pymapf.Agent(a.name, (a.start[1], a.start[0]), (a.goal[1], a.goal[0]))
        for a in scenario.agents
    ]
    problem = pymapf.MAPFProblem(pymapf.GridMap(blocked), agents)
    solution = pymapf.solve(problem, "cbs", time_limit=time_limit or 60.0, max_expansions=10**9)
    if solution is None:
        return Outcome("unknown", message="CBS found no plan within its limit")
    paths = [[(c[1], c[0]) for c in solution.paths[a.name]] for a in scenario.agents]
    return Outcome(
        "optimal", paths=_pad(paths), horizon=max(len(p) for p in paths) - 1, bound_source="cbs"
    )


def solve_external(
    scenario: Scenario,
    *,
    time_limit: float | None = None,
    progress: bool = False,
    command: str = "",
    format: str = "lacam",
    optimal: bool = False,
) -> Outcome:
    """Run a MAPF binary on the scenario written as ``.map``/``.scen`` files; read its paths.

    Parameters
    ----------
    scenario : Scenario
        Solved only under the MAPF conventions (as :func:`solve_cbs`); any
        other scenario gets an ``unknown`` outcome saying why, and the binary
        does not run.
    time_limit : float, optional
        Seconds, rounded up to an integer >= 1 for ``{time_limit}`` (default
        60); the binary is stopped 30 s after it.
    progress : bool
        Accepted like a dpcopt method's; the binary's output is not shown.
    command : str
        A template with ``{map}``, ``{scen}``, ``{agents}``, ``{output}`` and
        ``{time_limit}`` (seconds, an integer >= 1), e.g.
        ``"/opt/lacam3/build/main -m {map} -i {scen} -N {agents} -o {output} -t {time_limit}"``.
        It is split like a shell command line (``shlex``) but run without a
        shell, in a temporary folder.
    format : {"lacam", "eecbs"}
        The output file: LaCAM's ``solution=`` block (one line ``t:(x,y),...``
        per step) or EECBS's ``--outputPaths`` file (``Agent i: (row,col)->...``).
    optimal : bool
        Whether the binary proves optimality (e.g. EECBS with suboptimality 1).

    Returns
    -------
    Outcome
        ``optimal`` (with ``optimal=True``) or ``feasible`` with the paths read
        back, or ``unknown`` with a message: not a MAPF scenario, the binary ran
        too long, wrote no output file, or no plan in it.

    Raises
    ------
    OptionError
        A bad option value (:func:`check_peer_options`): ``command`` empty,
        ``format`` not one of ``lacam``, ``eecbs``, ``optimal`` not a bool.
    RuntimeError
        The binary cannot be started.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", "..."]), agents=(Agent("a", (0, 0), (2, 1)),))
    >>> solve_external(s).status
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: command: an external solver needs a non-empty command template (got '')
    >>> solve_external(s, command="true {map}").message
    'a MAPF solver needs moves 4, cost time, separation_check steps'
    """
    check_peer_options("external", {"command": command, "format": format, "optimal": optimal})
    reason = _mapf_reason(scenario)
    if reason:
        return Outcome("unknown", message=reason)
    limit = max(1, math.ceil(time_limit or 60))
    with tempfile.TemporaryDirectory(prefix="dpcopt-external-") as tmp:
        tmp_path = Path(tmp)
        map_path, scen_path, out_path = (
            tmp_path / "task.map",
            tmp_path / "task.scen",
            tmp_path / "out.txt",
        )
        write_movingai(scenario, map_path, scen_path)
        argv = [
            part.format(
                map=map_path,
                scen=scen_path,
                agents=scenario.num_agents,
                output=out_path,
                time_limit=limit,
            )
            for part in shlex.split(command)
        ]
        try:
            proc = subprocess.run(
                argv,
                capture_output=True,
                text=True,
                timeout=limit + 30,
                cwd=tmp,
                preexec_fn=die_with_parent,  # the binary ends with the task that started it
            )
        except subprocess.TimeoutExpired:
            return Outcome("unknown", message=f"{argv[0]} ran past {limit + 30} s and was stopped")
        except OSError as exc:
            raise RuntimeError(f"cannot run {argv[0]}: {exc}") from None
        if not out_path.is_file():
            tail = (proc.stderr or proc.stdout or "").strip().splitlines()[-1:] or [""]
            return Outcome(
                "unknown",
                message=f"{argv[0]} exited {proc.returncode} without {out_path.name}: {tail[0]}",
            )
        paths = parse_paths_file(out_path.read_text(), format, scenario.num_agents)
    if paths is None:
        return Outcome("unknown", message=f"{argv[0]} wrote no plan")
    return Outcome(
        "optimal" if optimal else "feasible",
        paths=_pad(paths),
        horizon=max(len(p) for p in paths) - 1,
        bound_source="external" if optimal else None,
    )


def write_movingai(scenario: Scenario, map_path: Path, scen_path: Path) -> None:
    """The scenario's grid and agents as a MovingAI ``.map`` and ``.scen`` pair."""
    g = scenario.grid
    rows = g.to_rows()
    map_path.write_text(
        f"type octile\nheight {g.height}\nwidth {g.width}\nmap\n" + "\n".join(rows) + "\n"
    )
    lines = ["version 1"]
    for a in scenario.agents:
        length = math.hypot(a.goal[0] - a.start[0], a.goal[1] - a.start[1])
        lines.append(
            "\t".join(
                map(str, (0, map_path.name, g.width, g.height, *a.start, *a.goal, f"{length:.8f}"))
            )
        )
    scen_path.write_text("\n".join(lines) + "\n")


_CELL = re.compile(r"\(\s*(-?\d+)\s*,\s*(-?\d+)\s*\)")


def parse_paths_file(text: str, format: str, agents: int) -> list[list[tuple[int, int]]] | None:
    """Paths ``[(x, y), ...]`` per agent from a LaCAM or EECBS output file.

    Parameters
    ----------
    text : str
        The output file's contents.
    format : {"lacam", "eecbs"}
        LaCAM's ``solution=`` block (one line ``t:(x,y),...`` per step, cells
        ``(x, y)``) or EECBS's ``Agent i: (row,col)->...`` lines (cells
        ``(row, column)``, turned into ``(x, y)``).
    agents : int
        The number of agents the file must hold.

    Returns
    -------
    list of list of (int, int) or None
        One path per agent, in the scenario's agent order; None when the file
        holds no plan for exactly ``agents`` agents.

    Examples
    --------
    >>> parse_paths_file("agents=2\\nsolution=\\n0:(0,0),(2,0),\\n1:(1,0),(2,1),\\n", "lacam", 2)
    [[(0, 0), (1, 0)], [(2, 0), (2, 1)]]
    >>> parse_paths_file("Agent 0: (0,0)->(0,1)->\\nAgent 1: (1,2)->(1,1)->\\n", "eecbs", 2)
    [[(0, 0), (1, 0)], [(2, 1), (1, 1)]]
    >>> parse_paths_file("no plan", "lacam", 2) is None
    True
    """
    if format == "lacam":
        body = text.split("solution=", 1)
        if len(body) < 2:
            return None
        steps = []
        for line in body[1].splitlines():
            if ":" not in line:
                continue
            head, _, cells = line.partition(":")
            if not head.strip().isdigit():
                break
            steps.append([(int(x), int(y)) for x, y in _CELL.findall(cells)])
        if not steps or any(len(s) != agents for s in steps):
            return None
        return [[s[k] for s in steps] for k in range(agents)]
    paths: dict[int, list[tuple[int, int]]] = {}
    for line in text.splitlines():
        m = re.match(r"\s*Agent\s+(\d+)\s*:(.*)", line)
        if m:
            paths[int(m.group(1))] = [(int(c), int(r)) for r, c in _CELL.findall(m.group(2))]
    if sorted(paths) != list(range(agents)):
        return None
    return [paths[k] for k in range(agents)]


def _pad(paths: list[list[tuple[int, int]]]) -> np.ndarray:
    # An agent that arrived early waits at its goal until the last one arrives.
    horizon = max(len(p) for p in paths)
    return np.array([list(p) + [p[-1]] * (horizon - len(p)) for p in paths], dtype=int)


PEERS: dict[str, Callable[..., Outcome]] = {"cbs": solve_cbs, "external": solve_external}


def peer(name: str) -> Callable[..., Outcome]:
    """The peer function; raises ImportError with the reason when it cannot run here.

    Parameters
    ----------
    name : {"cbs", "external"}
        A key of :data:`PEERS`.

    Returns
    -------
    callable
        :func:`solve_cbs` or :func:`solve_external`.

    Raises
    ------
    ImportError
        ``cbs`` without pymapf installed.
    KeyError
        ``name`` is not a peer.

    Examples
    --------
    >>> peer("external") is solve_external
    True
    """
    if name == "cbs":
        import pymapf  # noqa: F401
    return PEERS[name]


def peer_options(name: str) -> dict[str, Any]:
    """The peer's keyword-only options with their defaults (like :func:`dpcopt.method_options`).

    Parameters
    ----------
    name : {"cbs", "external"}
        A key of :data:`PEERS`.

    Returns
    -------
    dict
        Option name to default value (``time_limit`` and ``progress`` included).

    Raises
    ------
    KeyError
        ``name`` is not a peer.

    Examples
    --------
    >>> peer_options("external")
    {'time_limit': None, 'progress': False, 'command': '', 'format': 'lacam', 'optimal': False}
    """
    sig = inspect.signature(PEERS[name])
    return {
        p.name: p.default
        for p in sig.parameters.values()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }


def check_peer_options(name: str, options: dict[str, Any]) -> None:
    """Check a peer's option values before any task runs; the peers check with it too.

    The one place a peer's options are judged: a suite calls it when it loads
    (so a bad entry is bad input, exit 2) and :func:`solve_external` calls it
    on its own arguments. Option names are checked against
    :func:`peer_options` (``time_limit`` and ``progress`` are the suite's).

    Parameters
    ----------
    name : {"cbs", "external"}
        A key of :data:`PEERS`.
    options : mapping
        The options the suite gives the peer.

    Raises
    ------
    OptionError
        ``key`` is the option's name (or ``method`` when the peer cannot run
        here: ``cbs`` without pymapf): an unknown option, ``external`` without
        a non-empty ``command`` string, a ``format`` not in :data:`FORMATS`,
        an ``optimal`` that is not a bool.
    KeyError
        ``name`` is not a peer.

    Examples
    --------
    >>> check_peer_options("external", {"command": "lacam -m {map}", "format": "eecbs"})
    >>> check_peer_options("external", {"format": "lacam"})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: command: missing (an external solver needs a command template)
    >>> check_peer_options("external", {"command": "x", "format": "json"})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: format: expected one of lacam, eecbs (got 'json')
    """
    valid = peer_options(name)
    for k, v in options.items():
        if k not in valid:
            raise OptionError(
                f"unknown option for method {name!r} (valid: {', '.join(sorted(valid))})",
                key=k,
                value=v,
            )
    try:
        peer(name)
    except ImportError as exc:
        raise OptionError(
            f"the {name!r} peer cannot run here ({exc}; pip install pymapf, the bench extra)",
            key="method",
            value=name,
        ) from None
    if name != "external":
        return
    if "command" not in options:
        raise OptionError("missing (an external solver needs a command template)", key="command")
    command = options["command"]
    if not isinstance(command, str) or not command.strip():
        raise OptionError(
            "an external solver needs a non-empty command template", key="command", value=command
        )
    if options.get("format", "lacam") not in FORMATS:
        raise OptionError(
            f"expected one of {', '.join(FORMATS)}", key="format", value=options["format"]
        )
    if not isinstance(options.get("optimal", False), bool):
        raise OptionError("expected true or false", key="optimal", value=options["optimal"])
