"""Read a suite file (SUITE.md) into tasks: every mistake is bad input before any task runs.

A suite names scenario sources (``files``, ``movingai``, ``generate``) and
methods; a task is one (scenario, method label, seed). A method without a
``seed`` option is deterministic and runs once per scenario, with the first
seed. Everything the suite names is loaded here, on the client, so that a bad
suite exits 2 in one line (file, key, value) and the tasks carry their
scenarios as values (:mod:`dpcopt.bench.payload`).

Extensions of SUITE.md: ``hard_limit`` (seconds after which a running task is
stopped and recorded ``timeout``; default ``2 * time_limit + 10``) and the peer
method labels of :mod:`dpcopt.bench.peers` (``cbs``, ``external``).
"""

from __future__ import annotations

import glob
import hashlib
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dpcopt.bench.payload import scenario_to_mapping
from dpcopt.errors import InputError
from dpcopt.loading import load_scenario, read_structured, scenario_from_mapping
from dpcopt.movingai import read_scen

__all__ = ["MethodSpec", "ScenarioSpec", "Suite", "Task", "load_suite", "suite_from_mapping"]

SUITE_KEYS = {"name", "time_limit", "seeds", "scenarios", "methods", "hard_limit"}
MOVINGAI_KEYS = {"map", "scens", "counts", "horizon", "moves", "cost", "constraints"}
SET_BY_SUITE = {"time_limit", "progress", "seed"}
_NAME = re.compile(r"^[A-Za-z0-9_-]+$")
_NO_VALUE = object()


class SuiteError(InputError):
    """A suite file is malformed."""


@dataclass(frozen=True)
class MethodSpec:
    """One method entry: its label (the ``method`` column), the method and its options.

    Attributes
    ----------
    label : str
        The name of the entry in the results (``method`` column); unique in a
        suite, letters, digits, ``-`` and ``_``. Default: the method's name.
    method : str
        A method of :data:`dpcopt.solve.METHODS` or a peer of
        :data:`dpcopt.bench.peers.PEERS` (``cbs``, ``external``).
    options : mapping
        The method's keyword-only options (never ``time_limit``, ``progress``
        or ``seed``: the suite sets those).
    seeded : bool
        The method takes a ``seed`` option, so it runs once per suite seed
        (otherwise once, with the first seed).

    Examples
    --------
    >>> suite = suite_from_mapping({"name": "demo", "seeds": [1, 2],
    ...     "methods": ["independent", {"method": "dpc", "label": "dpc-a"}],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> suite.methods[1]
    MethodSpec(label='dpc-a', method='dpc', options={}, seeded=True)
    """

    label: str
    method: str
    options: Mapping[str, Any] = field(default_factory=dict)
    seeded: bool = False  # takes a ``seed`` option: runs once per suite seed


@dataclass(frozen=True)
class ScenarioSpec:
    """One scenario of the suite, as a value (no file the worker must read).

    Attributes
    ----------
    id : str
        The ``scenario`` column: the file's path relative to the suite file
        (``files``), ``<scen stem>-k<count>`` (``movingai``) or
        ``<family>-<index>`` (``generate``; ``<family>-<source>-<index>``
        when several sources name the family, ``<source>`` the position in
        ``scenarios``); unique in a suite.
    map : str
        The ``map`` column: the map's name, or ``grid-WxH`` for an unnamed
        grid, ``random-W-H`` for a generated random grid.
    agents : int
        The number of agents.
    payload : mapping
        The scenario file contents that rebuild it (:mod:`dpcopt.bench.payload`).

    Examples
    --------
    >>> suite = suite_from_mapping({"name": "demo", "seeds": [1, 2],
    ...     "methods": ["independent", {"method": "dpc", "label": "dpc-a"}],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> s = suite.scenarios[0]
    >>> s.id, s.map, s.agents
    ('chain-0', 'random-6-6', 2)
    """

    id: str
    map: str
    agents: int
    payload: Mapping[str, Any]


@dataclass(frozen=True)
class Task:
    """One (scenario, method label, seed): what a Dask task carries to its worker.

    Attributes
    ----------
    key : str
        The task's identity (:func:`task_key`): its results file is
        ``results/<key>.parquet`` and a rerun skips it once that exists.
    suite : str
        The suite's name (the ``suite`` column).
    scenario : ScenarioSpec
        The scenario, as a value.
    method : MethodSpec
        The method entry.
    seed : int
        The seed (passed as the ``seed`` option when the method is seeded).
    time_limit : float
        Seconds given to the method.
    hard_limit : float
        Seconds after which a running task is stopped and recorded ``timeout``.

    Examples
    --------
    >>> suite = suite_from_mapping({"name": "demo", "seeds": [1, 2],
    ...     "methods": ["independent", {"method": "dpc", "label": "dpc-a"}],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> t = suite.tasks()[-1]
    >>> t.scenario.id, t.method.label, t.seed, t.time_limit, t.hard_limit
    ('chain-0', 'dpc-a', 2, 60.0, 130.0)
    """

    key: str
    suite: str
    scenario: ScenarioSpec
    method: MethodSpec
    seed: int
    time_limit: float
    hard_limit: float


@dataclass(frozen=True)
class Suite:
    """A checked suite: its scenarios as values, its methods, seeds and limits.

    Attributes
    ----------
    name : str
        The ``suite`` column: letters, digits, ``-`` and ``_``.
    time_limit : float
        Seconds per task given to the method (> 0; suite default 60).
    seeds : tuple of int
        Distinct integers >= 0 (suite default ``(1,)``).
    scenarios : tuple of ScenarioSpec
        Every scenario of every source, ids unique.
    methods : tuple of MethodSpec
        The method entries, labels unique.
    hard_limit : float
        Seconds after which a running task is stopped and recorded
        ``timeout`` (> 0; suite default ``2 * time_limit + 10``).
    file : str or None
        The suite file it was read from.

    Examples
    --------
    >>> suite = suite_from_mapping({"name": "demo", "time_limit": 5,
    ...     "methods": ["independent"],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> suite.name, suite.time_limit, suite.hard_limit, suite.seeds, suite.file
    ('demo', 5.0, 20.0, (1,), None)
    """

    name: str
    time_limit: float
    seeds: tuple[int, ...]
    scenarios: tuple[ScenarioSpec, ...]
    methods: tuple[MethodSpec, ...]
    hard_limit: float
    file: str | None = None

    def tasks(self) -> list[Task]:
        """Every task, in a stable order (scenario, method, seed).

        A seeded method gives one task per seed, any other method one task
        with the first seed.

        Returns
        -------
        list of Task

        Examples
        --------
        >>> suite = suite_from_mapping({"name": "demo", "seeds": [1, 2],
        ...     "methods": ["independent", {"method": "dpc", "label": "dpc-a"}],
        ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
        >>> [(t.method.label, t.seed) for t in suite.tasks()]
        [('independent', 1), ('dpc-a', 1), ('dpc-a', 2)]
        """
        out = []
        for s in self.scenarios:
            for m in self.methods:
                for seed in self.seeds if m.seeded else self.seeds[:1]:
                    out.append(
                        Task(
                            task_key(s.id, m, seed),
                            self.name,
                            s,
                            m,
                            seed,
                            self.time_limit,
                            self.hard_limit,
                        )
                    )
        return out


def task_key(scenario_id: str, method: MethodSpec, seed: int) -> str:
    """The task's identity: a hash of scenario id, label, method, options and seed.

    Examples
    --------
    >>> task_key("a.yaml", MethodSpec("dpc", "dpc"), 1) == task_key("a.yaml", MethodSpec("dpc", "dpc"), 1)
    True
    >>> task_key("a.yaml", MethodSpec("dpc", "dpc"), 1) == task_key("a.yaml", MethodSpec("dpc", "dpc"), 2)
    False
    """
    text = json.dumps(
        [scenario_id, method.label, method.method, dict(method.options), seed],
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def load_suite(path: str | Path) -> Suite:
    """Read and check a suite file (YAML or JSON); raises :class:`InputError` on bad input.

    Parameters
    ----------
    path : path
        The suite file. Relative globs and map paths in it start at its folder.

    Returns
    -------
    Suite
        Every scenario loaded and checked, every method and option checked.

    Raises
    ------
    InputError
        The file cannot be read or parsed, or any key or value of it is bad
        (the message names the file, the key and the value).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "demo.yaml"
    >>> _ = path.write_text(
    ...     "name: demo\\n"
    ...     "time_limit: 5\\n"
    ...     "methods: [independent]\\n"
    ...     "scenarios:\\n"
    ...     "  - generate: {family: formation, agents: [2, 3], size: [8, 8]}\\n")
    >>> suite = load_suite(path)
    >>> [(s.id, s.agents) for s in suite.scenarios], suite.hard_limit
    ([('formation-0', 2), ('formation-1', 3)], 20.0)
    """
    path = Path(path)
    data = read_structured(path, key="suite")
    try:
        return suite_from_mapping(data, file=str(path), base_dir=path.parent)
    except InputError as exc:
        raise exc.with_file(str(path)) from None


def suite_from_mapping(data: Any, *, file: str | None = None, base_dir: str | Path = ".") -> Suite:
    """Build a :class:`Suite` from the parsed contents of a suite file.

    Parameters
    ----------
    data : mapping
        The suite file's contents: ``name``, ``scenarios`` and ``methods``
        (required), ``time_limit`` (default 60), ``seeds`` (default ``[1]``)
        and ``hard_limit`` (default ``2 * time_limit + 10``); docs/formats/suite.md.
    file : str, optional
        Named in error messages.
    base_dir : path
        Where relative globs and map paths start.

    Returns
    -------
    Suite

    Raises
    ------
    InputError
        A missing or unknown key, or a bad value (a :class:`SuiteError`, or
        the error of a scenario that does not load).

    Examples
    --------
    >>> suite = suite_from_mapping({"name": "demo", "seeds": [1, 2],
    ...     "methods": ["independent", {"method": "dpc", "label": "dpc-a"}],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> suite.name, suite.seeds, len(suite.tasks())
    ('demo', (1, 2), 3)
    >>> suite_from_mapping({"name": "x", "methods": ["dpc"], "scenarios": []}, file="s.yaml")
    Traceback (most recent call last):
    ...
    dpcopt.bench.suite.SuiteError: s.yaml: scenarios: expected a non-empty list of sources (got [])
    """
    base = Path(base_dir)

    def bad(key: str, msg: str, value: Any = _NO_VALUE) -> SuiteError:
        if value is _NO_VALUE:  # a missing key has no value to show
            return SuiteError(msg, file=file, key=key)
        return SuiteError(msg, file=file, key=key, value=value)

    if not isinstance(data, Mapping):
        raise bad("(top level)", "expected a mapping", data)
    for k in data:
        if k not in SUITE_KEYS:
            raise bad(
                str(k), f"unknown key (expected one of {', '.join(sorted(SUITE_KEYS))})", data[k]
            )
    for k in ("name", "scenarios", "methods"):
        if k not in data:
            raise bad(k, "missing key")
    name = data["name"]
    if not isinstance(name, str) or not _NAME.match(name):
        raise bad("name", "expected letters, digits, '-' and '_'", name)
    time_limit = _seconds(data.get("time_limit", 60), "time_limit", bad)
    hard = data.get("hard_limit")
    hard_limit = 2 * time_limit + 10 if hard is None else _seconds(hard, "hard_limit", bad)
    seeds = data.get("seeds", [1])
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
        or len(set(seeds)) != len(seeds)
    ):
        raise bad("seeds", "expected a non-empty list of distinct integers >= 0", seeds)
    methods = _methods(data["methods"], bad)
    scenarios = _scenarios(data["scenarios"], base, file, bad)
    return Suite(name, time_limit, tuple(seeds), tuple(scenarios), tuple(methods), hard_limit, file)


def _seconds(v: Any, key: str, bad) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise bad(key, "expected a finite number of seconds > 0", v)
    return float(v)


# -- methods --------------------------------------------------------------------
def _methods(value: Any, bad) -> list[MethodSpec]:
    from dpcopt.bench.peers import PEERS, peer_options
    from dpcopt.solve import METHODS, method_options

    if not isinstance(value, list) or not value:
        raise bad("methods", "expected a non-empty list", value)
    out: list[MethodSpec] = []
    labels: set[str] = set()
    for i, entry in enumerate(value):
        key = f"methods[{i}]"
        if isinstance(entry, str):
            entry = {"method": entry}
        if not isinstance(entry, Mapping):
            raise bad(key, "expected a method name or {method, options, label}", entry)
        for k in entry:
            if k not in ("method", "options", "label"):
                raise bad(
                    f"{key}.{k}", "unknown key (expected one of label, method, options)", entry[k]
                )
        method = entry.get("method")
        known = [*METHODS, *PEERS]
        if method not in known:
            raise bad(
                f"{key}.method", f"unknown method (expected one of {', '.join(known)})", method
            )
        options = entry.get("options", {}) or {}
        if not isinstance(options, Mapping):
            raise bad(f"{key}.options", "expected a mapping", options)
        valid = peer_options(method) if method in PEERS else method_options(method)
        for k in options:
            if k in SET_BY_SUITE:
                raise bad(
                    f"{key}.options.{k}",
                    "set by the suite (time_limit, seeds), not per method",
                    options[k],
                )
            if k not in valid:
                choices = ", ".join(sorted(set(valid) - SET_BY_SUITE))
                raise bad(
                    f"{key}.options.{k}",
                    f"unknown option for method {method!r} (valid: {choices})",
                    options[k],
                )
        if method in PEERS:
            _check_peer(method, dict(options), key, bad)
        else:
            _check_method(method, dict(options), key, bad)
        label = entry.get("label", method)
        if not isinstance(label, str) or not _NAME.match(label):
            raise bad(f"{key}.label", "expected letters, digits, '-' and '_'", label)
        if label in labels:
            raise bad(
                f"{key}.label", "duplicate method label (give each entry its own label)", label
            )
        labels.add(label)
        out.append(MethodSpec(label, method, dict(options), seeded="seed" in valid))
    return out


def _check_method(method: str, options: dict[str, Any], key: str, bad) -> None:
    # The front door's check without a scenario (the one every solve makes first), keyed into
    # the suite file: a bad value stops the suite here instead of becoming error rows.
    from dpcopt.errors import OptionError
    from dpcopt.solve import check_options

    try:
        check_options(method, options)
    except OptionError as exc:
        given = options.get(exc.key, _NO_VALUE)
        raise bad(f"{key}.options.{exc.key}", exc.reason, given) from None


def _check_peer(method: str, options: dict[str, Any], key: str, bad) -> None:
    # The peers' own check (the one a peer runs on its arguments), keyed into the suite file.
    from dpcopt.bench.peers import check_peer_options
    from dpcopt.errors import OptionError

    try:
        check_peer_options(method, options)
    except OptionError as exc:
        where = f"{key}.method" if exc.key == "method" else f"{key}.options.{exc.key}"
        if exc.key == "method":
            given = method
        else:
            given = options.get(exc.key, _NO_VALUE)
        raise bad(where, exc.reason, given) from None


# -- scenarios ------------------------------------------------------------------
def _scenarios(value: Any, base: Path, file: str | None, bad) -> list[ScenarioSpec]:
    if not isinstance(value, list) or not value:
        raise bad("scenarios", "expected a non-empty list of sources", value)
    out: list[ScenarioSpec] = []
    repeated = _repeated_families(value)
    for i, src in enumerate(value):
        key = f"scenarios[{i}]"
        if not isinstance(src, Mapping) or len(src) != 1:
            raise bad(key, "expected one of {files: ...}, {movingai: ...}, {generate: ...}", src)
        ((kind, body),) = src.items()
        if kind == "files":
            out += _files(body, base, f"{key}.files", bad)
        elif kind == "movingai":
            out += _movingai(body, base, f"{key}.movingai", bad)
        elif kind == "generate":
            from dpcopt.generate import generate_family

            for j, (sid, data) in enumerate(generate_family(body, base_dir=base, file=file)):
                if body["family"] in repeated:
                    # a family named by several sources: the source's position keeps ids apart
                    sid = f"{body['family']}-{i}-{j}"
                    data = {**data, "name": sid}
                s = scenario_from_mapping(data, file=file)
                out.append(ScenarioSpec(sid, _generated_map(body, s), s.num_agents, data))
        else:
            raise bad(key, "unknown source (expected files, movingai or generate)", kind)
    seen: set[str] = set()
    for s in out:
        if s.id in seen:
            raise bad(
                "scenarios", "duplicate scenario id (two sources give the same scenario)", s.id
            )
        seen.add(s.id)
    return out


def _repeated_families(sources: list) -> set[str]:
    """The families named by more than one ``generate`` source (their ids carry the source)."""
    seen: list[str] = [
        src["generate"]["family"]
        for src in sources
        if isinstance(src, Mapping)
        and isinstance(src.get("generate"), Mapping)
        and isinstance(src["generate"].get("family"), str)
    ]
    return {f for f in seen if seen.count(f) > 1}


def _generated_map(body: Mapping, s) -> str:
    if isinstance(body.get("map"), str):
        return Path(body["map"]).stem
    return f"random-{s.grid.width}-{s.grid.height}"


def _grid_name(s) -> str:
    return f"grid-{s.grid.width}x{s.grid.height}"


def _globs(patterns: Any, base: Path, key: str, bad) -> list[Path]:
    if isinstance(patterns, str):
        patterns = [patterns]
    if (
        not isinstance(patterns, list)
        or not patterns
        or not all(isinstance(p, str) for p in patterns)
    ):
        raise bad(key, "expected a glob or a list of globs", patterns)
    out: list[Path] = []
    for pat in patterns:
        full = pat if os.path.isabs(pat) else str(base / pat)
        found = sorted(glob.glob(full))
        if not found:
            raise bad(key, "the glob matches no file", pat)
        out += [Path(f) for f in found]
    return out


def _files(body: Any, base: Path, key: str, bad) -> list[ScenarioSpec]:
    out = []
    for path in _globs(body, base, key, bad):
        s = load_scenario(path)
        sid = Path(os.path.relpath(path, base)).as_posix()
        out.append(
            ScenarioSpec(sid, s.grid.name or _grid_name(s), s.num_agents, scenario_to_mapping(s))
        )
    return out


def _movingai(body: Any, base: Path, key: str, bad) -> list[ScenarioSpec]:
    if not isinstance(body, Mapping):
        raise bad(key, "expected a mapping with map, scens, counts", body)
    for k in body:
        if k not in MOVINGAI_KEYS:
            raise bad(
                f"{key}.{k}",
                f"unknown key (expected one of {', '.join(sorted(MOVINGAI_KEYS))})",
                body[k],
            )
    for k in ("map", "scens", "counts"):
        if k not in body:
            raise bad(f"{key}.{k}", "missing key")
    maps = _globs(body["map"], base, f"{key}.map", bad)
    if len(maps) != 1:
        raise bad(f"{key}.map", "expected one .map file", body["map"])
    counts = body["counts"]
    if isinstance(counts, int) and not isinstance(counts, bool):
        counts = [counts]
    if (
        not isinstance(counts, list)
        or not counts
        or not all(isinstance(c, int) and not isinstance(c, bool) and c >= 1 for c in counts)
    ):
        raise bad(f"{key}.counts", "expected a list of agent counts >= 1", body["counts"])
    overrides = {k: v for k, v in body.items() if k not in ("map", "scens", "counts")}
    out = []
    for scen in _globs(body["scens"], base, f"{key}.scens", bad):
        rows = len(read_scen(scen))
        for c in counts:
            if c > rows:
                raise bad(f"{key}.counts", f"{scen.name} has only {rows} agents", c)
            data = {
                "map": {"file": str(maps[0])},
                "agents": {"scen": str(scen), "count": c},
                **overrides,
            }
            s = scenario_from_mapping(data, file=str(scen))
            out.append(ScenarioSpec(f"{scen.stem}-k{c}", maps[0].stem, c, scenario_to_mapping(s)))
    return out
