"""Scenario families with communication and separation constraints.

Every family places its agents on one connected region of the map (4-connected
free cells), the followers near the leader both at the start and at the goal
(the same offsets when those cells are free), so most generated scenarios are
solvable: a team that starts and ends in range only has to stay in range on
the way. Keys (the suite's ``generate:`` mapping and ``dpcopt generate``):

``family``
    ``formation`` (a leader and followers, each follower linked to the leader),
    ``chain`` (agent i linked to agent i+1), ``relay`` (a chain whose base stays
    home while the leader travels away, the relays spread out between them) or
    ``switching`` (the formation's star for the first half of the horizon, the
    chain for the second half).
``map``
    A MovingAI ``.map`` file (relative to the suite file or the current folder);
    absent: a random grid of ``size`` with ``obstacles``.
``size``, ``obstacles``
    ``[width, height]`` (default ``[16, 16]``) and the blocked fraction (default 0.1).
``agents``
    A count or a list of counts (default 4); ``count`` scenarios are made for each.
``communication``
    The link distance pi (default 3.0); ``separation`` r (default 1.0).
``count``, ``seed``
    Scenarios per agent count (default 1) and the seed (default 0): the same
    keys always give the same scenarios.
``moves``, ``cost``, ``horizon``
    As in a scenario file (defaults 8, ``distance``, none; ``switching`` sets a
    horizon, since its windows need one).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from dpcopt.errors import InputError
from dpcopt.movingai import read_map
from dpcopt.scenario import GridMap

__all__ = ["FAMILIES", "GENERATE_KEYS", "generate_family", "write_family"]

FAMILIES = ("formation", "chain", "relay", "switching")
GENERATE_KEYS = {
    "family",
    "map",
    "size",
    "obstacles",
    "agents",
    "communication",
    "separation",
    "count",
    "seed",
    "moves",
    "cost",
    "horizon",
}
_TRIES = 200


def generate_family(
    spec: Mapping[str, Any], *, base_dir: str | Path = ".", file: str | None = None
) -> list[tuple[str, dict[str, Any]]]:
    """Build the scenarios a ``generate:`` mapping describes.

    Parameters
    ----------
    spec : mapping
        The keys of the module docstring.
    base_dir : path
        Where a relative ``map`` path starts.
    file : str, optional
        Named in error messages (the suite file).

    Returns
    -------
    list of (name, mapping)
        ``<family>-<index>`` and the scenario file's contents, with the map
        written out as rows (``map.rows``) so it needs no other file.

    Raises
    ------
    InputError
        An unknown key or family, or a value out of range.

    Examples
    --------
    >>> from dpcopt.loading import scenario_from_mapping
    >>> out = generate_family({"family": "formation", "agents": 3, "count": 2, "seed": 1})
    >>> [name for name, _ in out]
    ['formation-0', 'formation-1']
    >>> s = scenario_from_mapping(out[0][1])
    >>> s.agent_names, s.communication[0].distance
    (('leader', 'f1', 'f2'), 3.0)
    """
    p = _parse(spec, Path(base_dir), file)
    grid: GridMap = p["grid"]
    region = _largest_region(grid.free)
    if region.sum() < max(p["agents"]) * 2:
        raise InputError(
            "the map's largest connected region is too small for this many agents",
            file=file,
            key="generate.agents",
            value=max(p["agents"]),
        )
    out = []
    index = 0
    for n in p["agents"]:
        for _ in range(p["count"]):
            rng = np.random.default_rng([p["seed"], index])
            name = f"{p['family']}-{index}"
            data = {"name": name, **_one(p, grid, region, n, rng)}
            out.append((name, data))
            index += 1
    return out


def write_family(
    spec: Mapping[str, Any],
    out_dir: str | Path,
    *,
    base_dir: str | Path = ".",
    force: bool = False,
) -> list[Path]:
    """Write :func:`generate_family`'s scenarios as ``OUT_DIR/<name>.yaml``; return the paths.

    Existing files are never overwritten unless ``force``: if any target exists,
    nothing is written.
    A MovingAI map is referenced by its path relative to ``out_dir`` instead of
    being copied as rows, so the files stay small.

    Parameters
    ----------
    spec : mapping
        The keys of the module docstring (as for :func:`generate_family`).
    out_dir : path
        The folder the files go to (created if missing).
    base_dir : path
        Where a relative ``map`` path starts.
    force : bool
        Replace files of the same names (``dpcopt generate --force``).

    Returns
    -------
    list of pathlib.Path
        The files written, in :func:`generate_family`'s order.

    Raises
    ------
    InputError
        A bad ``spec`` (see :func:`generate_family`), or a target file that
        already exists (key ``--out``).

    Examples
    --------
    >>> import tempfile
    >>> from dpcopt.loading import load_scenario
    >>> out = tempfile.mkdtemp()
    >>> paths = write_family({"family": "relay", "agents": 3, "size": [10, 10]}, out)
    >>> [p.name for p in paths]
    ['relay-0.yaml']
    >>> load_scenario(paths[0]).agent_names
    ('leader', 'r1', 'base')
    >>> write_family({"family": "relay", "agents": 3, "size": [10, 10]}, out)
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: --out: the file exists; not overwriting it (pass --force to replace it) (got '.../relay-0.yaml')
    """
    out_dir = Path(out_dir)
    made = generate_family(spec, base_dir=base_dir)
    taken = [out_dir / f"{name}.yaml" for name, _ in made if (out_dir / f"{name}.yaml").exists()]
    if taken and not force:
        raise InputError(
            "the file exists; not overwriting it (pass --force to replace it)",
            key="--out",
            value=str(taken[0]),
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    map_file = spec.get("map")
    paths = []
    for name, data in made:
        if map_file is not None:
            target = Path(map_file) if Path(map_file).is_absolute() else Path(base_dir) / map_file
            rel = os.path.relpath(target.resolve(), out_dir.resolve())
            data = {**data, "map": {"file": Path(rel).as_posix()}}
        path = out_dir / f"{name}.yaml"
        with open(path, "w" if force else "x", encoding="utf-8") as fh:
            yaml.safe_dump(data, fh, sort_keys=False, default_flow_style=None)
        paths.append(path)
    return paths


# -- parsing ------------------------------------------------------------------
def _parse(spec: Mapping[str, Any], base: Path, file: str | None) -> dict[str, Any]:
    def bad(key: str, msg: str, value: Any) -> InputError:
        return InputError(msg, file=file, key=f"generate.{key}", value=value)

    if not isinstance(spec, Mapping):
        raise InputError("expected a mapping", file=file, key="generate", value=spec)
    for k in spec:
        if k not in GENERATE_KEYS:
            raise bad(
                str(k), f"unknown key (expected one of {', '.join(sorted(GENERATE_KEYS))})", spec[k]
            )
    family = spec.get("family")
    if family not in FAMILIES:
        raise bad("family", f"expected one of {', '.join(FAMILIES)}", family)
    agents = spec.get("agents", 4)
    agents = [agents] if isinstance(agents, int) and not isinstance(agents, bool) else agents
    if not isinstance(agents, list) or not agents or not all(_is_int(a) and a >= 2 for a in agents):
        raise bad("agents", "expected a count >= 2 or a list of them", spec.get("agents"))
    p: dict[str, Any] = {"family": family, "agents": agents}
    for key, default in (("count", 1), ("seed", 0)):
        v = spec.get(key, default)
        if not _is_int(v) or v < (1 if key == "count" else 0):
            raise bad(key, f"expected an integer >= {1 if key == 'count' else 0}", v)
        p[key] = v
    for key, default, positive in (("communication", 3.0, True), ("separation", 1.0, False)):
        v = spec.get(key, default)
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(v)
            or v < 0
            or (positive and v == 0)
        ):
            raise bad(key, "expected a finite number " + ("> 0" if positive else ">= 0"), v)
        p[key] = float(v)
    if p["communication"] < max(1.0, p["separation"]) * 1.0:
        raise bad(
            "communication", "expected at least the separation (and 1 cell)", p["communication"]
        )
    p["moves"] = spec.get("moves", 8)
    p["cost"] = spec.get("cost", "distance")
    p["horizon"] = spec.get("horizon")
    if "map" in spec:
        m = spec["map"]
        if not isinstance(m, str) or not m:
            raise bad("map", "expected a .map file path", m)
        path = Path(m) if Path(m).is_absolute() else base / m
        if not path.is_file():
            raise bad("map", "file not found", m)
        p["grid"] = read_map(path)
    else:
        size = spec.get("size", [16, 16])
        if (
            not isinstance(size, list)
            or len(size) != 2
            or not all(_is_int(v) and 2 <= v <= 512 for v in size)
        ):
            raise bad("size", "expected [width, height], integers in 2..512", size)
        dens = spec.get("obstacles", 0.1)
        if isinstance(dens, bool) or not isinstance(dens, (int, float)) or not 0 <= dens < 0.6:
            raise bad("obstacles", "expected a fraction in [0, 0.6)", dens)
        rng = np.random.default_rng([p["seed"], 1 << 20])
        free = rng.random((size[1], size[0])) >= dens
        p["grid"] = GridMap(free=free, name=f"random-{size[0]}-{size[1]}")
    return p


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _largest_region(free: np.ndarray) -> np.ndarray:
    labels, n = ndimage.label(free)  # 4-connected: a route for every move set
    if n == 0:
        return np.zeros_like(free, dtype=bool)
    sizes = np.bincount(labels.ravel())[1:]
    return labels == (int(np.argmax(sizes)) + 1)


# -- placement ----------------------------------------------------------------
def _one(p: dict, grid: GridMap, region: np.ndarray, n: int, rng: np.random.Generator) -> dict:
    cells = np.argwhere(region)[:, ::-1]  # (x, y)
    comm, sep = p["communication"], p["separation"]
    diag = math.hypot(grid.width, grid.height)
    family = p["family"]
    for _ in range(_TRIES):
        if family == "relay":
            placed = _relay(cells, region, n, comm, sep, rng)
        else:
            placed = _team(
                cells, region, n, comm, sep, rng, chain=family == "chain", travel=diag / 3
            )
        if placed is not None:
            break
    else:
        raise InputError(
            f"could not place {n} agents in range on this map", key="generate.agents", value=n
        )
    starts, goals = placed
    names = _names(family, n)
    star = [[names[0], names[k]] for k in range(1, n)]
    chain = [[names[k], names[k + 1]] for k in range(n - 1)]
    data: dict[str, Any] = {
        "map": {"rows": grid.to_rows()},
        "moves": p["moves"],
        "cost": p["cost"],
        "agents": [
            {
                "name": names[k],
                "start": [int(v) for v in starts[k]],
                "goal": [int(v) for v in goals[k]],
            }
            for k in range(n)
        ],
        "constraints": {"separation": sep},
    }
    horizon = p["horizon"]
    if family == "switching":
        if horizon is None:
            reach = max(np.abs(goals - starts).max(axis=1))
            horizon = int(math.ceil(1.5 * reach)) + 6
        half = horizon // 2
        data["constraints"]["communication"] = {
            "distance": comm,
            "schedule": [
                {"from": 0, "to": half - 1, "pairs": star},
                {"from": half, "to": horizon, "pairs": chain},
            ],
        }
    else:
        data["constraints"]["communication"] = {
            "distance": comm,
            "pairs": star if family == "formation" else chain,
        }
    if horizon is not None:
        data["horizon"] = int(horizon)
    return data


def _names(family: str, n: int) -> list[str]:
    if family in ("formation", "switching"):
        return ["leader"] + [f"f{k}" for k in range(1, n)]
    if family == "relay":
        return ["leader"] + [f"r{k}" for k in range(1, n - 1)] + ["base"]
    return [f"c{k}" for k in range(n)]


def _ok(cell: np.ndarray, region: np.ndarray, taken: list[np.ndarray], sep: float) -> bool:
    x, y = int(cell[0]), int(cell[1])
    if not (0 <= y < region.shape[0] and 0 <= x < region.shape[1]) or not region[y, x]:
        return False
    return all(np.hypot(*(cell - t)) >= max(sep, 1.0) for t in taken)


def _near(anchor, cells, region, taken, comm, sep, rng) -> np.ndarray | None:
    d = np.hypot(*(cells - anchor).T)
    cand = cells[(d <= comm) & (d > 0)]
    rng.shuffle(cand)
    for c in cand:
        if _ok(c, region, taken, sep):
            return c
    return None


def _team(cells, region, n, comm, sep, rng, *, chain: bool, travel: float):
    s0 = cells[rng.integers(len(cells))]
    far = cells[np.hypot(*(cells - s0).T) >= travel]
    if len(far) == 0:
        return None
    g0 = far[rng.integers(len(far))]
    starts, goals = [s0], [g0]
    for k in range(1, n):
        anchor_s, anchor_g = (starts[k - 1], goals[k - 1]) if chain else (s0, g0)
        s = _near(anchor_s, cells, region, starts, comm, sep, rng)
        if s is None:
            return None
        g = anchor_g + (s - anchor_s)  # keep the shape: the same offset at the goal
        if not _ok(g, region, goals, sep):
            g = _near(anchor_g, cells, region, goals, comm, sep, rng)
            if g is None:
                return None
        starts.append(s)
        goals.append(g)
    return np.array(starts), np.array(goals)


def _relay(cells, region, n, comm, sep, rng):
    # Start: a chain around the base (the last agent); goal: the base stays,
    # the leader is up to 0.8 (n-1) pi away, the relays evenly in between.
    team = _team(cells, region, n, comm, sep, rng, chain=True, travel=0.0)
    if team is None:
        return None
    starts = team[0][::-1].copy()  # the base last
    base = starts[-1]
    reach = 0.8 * (n - 1) * comm
    d = np.hypot(*(cells - base).T)
    cand = cells[(d >= 0.5 * reach) & (d <= reach)]
    if len(cand) == 0:
        return None
    g_leader = cand[rng.integers(len(cand))]
    goals = []
    for k in range(n):
        frac = 1.0 - k / (n - 1)
        target = base + frac * (g_leader - base)
        order = np.argsort(np.hypot(*(cells - target).T))
        for idx in order[:50]:
            c = cells[idx]
            prev_ok = not goals or np.hypot(*(c - goals[-1])) <= comm
            if prev_ok and _ok(c, region, goals, sep):
                goals.append(c)
                break
        else:
            return None
    goals[-1] = base  # the base stays home
    if any(np.hypot(*(goals[k] - goals[k + 1])) > comm for k in range(n - 1)):
        return None
    if len({tuple(g) for g in goals}) < n:
        return None
    return starts, np.array(goals)
