"""Helpers for the benchmark tests: small suites written on the fly, and a stand-in MAPF binary.

``fake_solver.py`` is a real external program (run by the ``external`` method
label like EECBS or LaCAM3 would be): it reads the ``.scen`` dpcopt writes,
sleeps, and writes a LaCAM-style ``solution=`` file that moves each agent from
its start to its goal one cell away. Tests use it where they need tasks of a
known duration.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
PYTHON = sys.executable

FAKE_SOLVER = """
import sys, time
scen, out, pause = sys.argv[1], sys.argv[2], float(sys.argv[3])
rows = [l.split("\\t") for l in open(scen).read().splitlines()[1:] if l.strip()]
time.sleep(pause)
with open(out, "w") as fh:
    fh.write("solution=\\n")
    fh.write("0:" + "".join(f"({r[4]},{r[5]})," for r in rows) + "\\n")
    fh.write("1:" + "".join(f"({r[6]},{r[7]})," for r in rows) + "\\n")
"""

# Agents in their own columns, each one step down: a valid MAPF plan at horizon 1.
MAPF_SCENARIO = {
    "map": {"size": [6, 3]},
    "moves": 4,
    "cost": "time",
    "agents": [{"name": f"a{k}", "start": [k, 0], "goal": [k, 1]} for k in range(3)],
    "constraints": {"separation": 1.0, "separation_check": "steps"},
}


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + os.pathsep + e.get("PYTHONPATH", "")
    return e


def write_fake_suite(tmp: Path, *, tasks: int, pause: float, name: str = "fake") -> Path:
    """A suite of ``tasks`` external-solver tasks of about ``pause`` seconds each."""
    (tmp / "fake_solver.py").write_text(FAKE_SOLVER)
    scen_dir = tmp / "scenarios"
    scen_dir.mkdir(exist_ok=True)
    for k in range(tasks):
        (scen_dir / f"s{k:02d}.yaml").write_text(yaml.safe_dump({**MAPF_SCENARIO, "name": f"s{k}"}))
    suite = {
        "name": name,
        "time_limit": 20,
        "scenarios": [{"files": ["scenarios/*.yaml"]}],
        "methods": [
            {
                "method": "external",
                "label": "fake",
                "options": {
                    "command": f"{PYTHON} {tmp / 'fake_solver.py'} {{scen}} {{output}} {pause}"
                },
            }
        ],
    }
    path = tmp / "suite.yaml"
    path.write_text(yaml.safe_dump(suite, sort_keys=False))
    return path


def write_generated_suite(tmp: Path, *, name: str = "gen", count: int = 3, seeds=(1, 2)) -> Path:
    """A suite of real dpc and independent tasks on small generated formations."""
    suite = {
        "name": name,
        "time_limit": 10,
        "seeds": list(seeds),
        "scenarios": [
            {
                "generate": {
                    "family": "formation",
                    "agents": 3,
                    "size": [10, 10],
                    "count": count,
                    "seed": 5,
                }
            }
        ],
        "methods": ["dpc", "independent"],
    }
    path = tmp / "suite.yaml"
    path.write_text(yaml.safe_dump(suite, sort_keys=False))
    return path


def bench(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [PYTHON, "-m", "dpcopt", "bench", *args],
        env=env(),
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def wait_rows(results: Path, n: int, *, timeout: float = 120.0) -> int:
    """Wait until ``results`` holds at least ``n`` rows; return how many."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        have = len(list(results.glob("*.parquet"))) if results.is_dir() else 0
        if have >= n:
            return have
        time.sleep(0.1)
    raise TimeoutError(f"fewer than {n} rows in {results} after {timeout} s")
