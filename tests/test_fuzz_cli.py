"""Fuzzing the command line: generated scenario dicts and mutated valid files.

Whatever a user writes, the CLI exits 0, 1 or 2, never prints a traceback,
prints one line on stderr for bad input, and stays under a memory ceiling.
``make test`` runs a few examples (:data:`QUICK`); ``make test-all`` also runs
the slow tests, with many more (:data:`THOROUGH`).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dpcopt.cli import main

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((REPO / "examples" / "scenarios").glob("*.yaml"))
QUICK = 30
THOROUGH = 400
CEILING = 3 * 1024**3  # bytes of address space for the subprocess runs

# -- generated scenario dicts ---------------------------------------------------
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.lists(st.integers(-3, 10), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)
small = st.integers(min_value=-2, max_value=12)
cell = st.one_of(st.lists(small, min_size=2, max_size=2), junk)
agent = st.fixed_dictionaries(
    {"name": st.one_of(st.sampled_from(["a", "b", "c"]), junk), "start": cell, "goal": cell},
    optional={"colour": junk},
)
map_section = st.one_of(
    st.fixed_dictionaries(
        {"size": st.one_of(st.lists(st.integers(0, 40), min_size=2, max_size=2), junk)}
    ),
    st.fixed_dictionaries(
        {"rows": st.lists(st.text(alphabet=".@GTx", min_size=1, max_size=8), max_size=8)}
    ),
    st.fixed_dictionaries({"file": st.one_of(st.text(max_size=8), junk)}),
    junk,
)
communication = st.fixed_dictionaries(
    {},
    optional={
        "distance": st.one_of(st.floats(-1, 20), junk),
        "pairs": st.one_of(st.just("all"), st.lists(st.lists(st.sampled_from("abcz"), max_size=3))),
        "schedule": st.lists(
            st.fixed_dictionaries(
                {"from": small, "to": small, "pairs": st.just("all")},
                optional={"distance": st.floats(0, 9)},
            ),
            max_size=3,
        ),
    },
)
scenario_dicts = st.fixed_dictionaries(
    {"map": map_section, "agents": st.one_of(st.lists(agent, max_size=3), junk)},
    optional={
        "moves": st.one_of(st.sampled_from([4, 8]), junk),
        "cost": st.one_of(st.sampled_from(["distance", "time"]), junk),
        "horizon": st.one_of(st.integers(-2, 30), junk),
        "name": junk,
        "constraints": st.one_of(
            st.fixed_dictionaries(
                {},
                optional={
                    "separation": st.one_of(st.floats(-1, 3), junk),
                    "separation_check": st.one_of(st.sampled_from(["motion", "steps"]), junk),
                    "communication": st.one_of(communication, junk),
                },
            ),
            junk,
        ),
        "control": junk,
    },
)


def _dump(data: Any, as_json: bool) -> str:
    if as_json:
        return json.dumps(data, allow_nan=True)
    return yaml.safe_dump(data, allow_unicode=True)


def _run_cli(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(args)
        except SystemExit as exc:  # argparse usage errors
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def _check(code: int, out: str, err: str) -> None:
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err and "Traceback" not in out, err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err


def _fuzz_dict(data: dict[str, Any], as_json: bool, command: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / ("s.json" if as_json else "s.yaml")
        path.write_text(_dump(data, as_json), encoding="utf-8")
        if command == "solve":
            args = ["solve", str(path), "--method", "independent", "--json", "--quiet"]
        elif command == "validate":
            plan = Path(d) / "p.json"
            plan.write_text(json.dumps({"paths": {"a": [[0, 0], [1, 0]]}}), encoding="utf-8")
            args = ["validate", str(path), str(plan)]
        else:
            args = ["show", str(path)]
        _check(*_run_cli(args))


COMMANDS = st.sampled_from(["solve", "solve", "validate", "show"])


@settings(max_examples=QUICK, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario_dicts, st.booleans(), COMMANDS)
def test_generated_scenarios_exit_0_1_or_2(data, as_json, command):
    _fuzz_dict(data, as_json, command)


@pytest.mark.slow
@settings(max_examples=THOROUGH, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario_dicts, st.booleans(), COMMANDS)
def test_generated_scenarios_exit_0_1_or_2_thoroughly(data, as_json, command):
    _fuzz_dict(data, as_json, command)


# -- mutated valid files -----------------------------------------------------------
mutation = st.tuples(
    st.sampled_from(["delete", "insert", "replace", "duplicate-line", "swap-lines"]),
    st.floats(0, 1),
    st.integers(1, 12),
    st.text(alphabet=" \t\n:-[]{},.#&*!|>'\"0123456789eE@abcxyz\x00\xff", min_size=1, max_size=6),
)


def _mutate(text: str, ops: list[tuple[str, float, int, str]]) -> str:
    for op, where, n, chars in ops:
        i = int(where * len(text))
        lines = text.splitlines(keepends=True)
        j = int(where * max(len(lines) - 1, 0))
        if op == "delete":
            text = text[:i] + text[i + n :]
        elif op == "insert":
            text = text[:i] + chars + text[i:]
        elif op == "replace":
            text = text[:i] + chars + text[i + len(chars) :]
        elif op == "duplicate-line" and lines:
            text = "".join(lines[: j + 1] + [lines[j]] + lines[j + 1 :])
        elif op == "swap-lines" and len(lines) > 1:
            k = min(j + 1, len(lines) - 1)
            lines[j], lines[k] = lines[k], lines[j]
            text = "".join(lines)
    return text


def _fuzz_file(example: int, ops, command: str) -> None:
    source = EXAMPLES[example % len(EXAMPLES)]
    text = _mutate(source.read_text(encoding="utf-8"), ops)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / source.name
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        if command == "solve":
            args = ["solve", str(path), "--method", "independent", "--json", "--quiet"]
        else:
            args = [command, str(path)]
        _check(*_run_cli(args))


@settings(max_examples=QUICK, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 100),
    st.lists(mutation, min_size=1, max_size=4),
    st.sampled_from(["solve", "show"]),
)
def test_mutated_examples_exit_0_1_or_2(example, ops, command):
    _fuzz_file(example, ops, command)


@pytest.mark.slow
@settings(max_examples=THOROUGH, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 100),
    st.lists(mutation, min_size=1, max_size=6),
    st.sampled_from(["solve", "show"]),
)
def test_mutated_examples_exit_0_1_or_2_thoroughly(example, ops, command):
    _fuzz_file(example, ops, command)


# -- a few through a real process, under a memory ceiling -----------------------
def _limited() -> None:  # pragma: no cover - runs in the child
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (CEILING, CEILING))


BIG = (
    "map: {size: [2000, 2000]}\nagents:\n  - {name: a, start: [0, 0], goal: [1999, 1999]}\n"
    "  - {name: b, start: [2, 0], goal: [1997, 1999]}\n"
    "constraints: {communication: {distance: 5, pairs: all}}\n"
)


@pytest.mark.skipif(sys.platform != "linux", reason="RLIMIT_AS is enforced on Linux")
@pytest.mark.parametrize(
    ("text", "codes"),
    [
        (BIG, {2}),  # refused up front by the memory estimate, far below the ceiling
        (
            BIG.replace("2000, 2000", "1000, 1000")
            .replace("1999, 1999", "0, 999")
            .replace("[2, 0], goal: [1997, 1999]", "[999, 0], goal: [999, 999]"),
            {1},
        ),
    ],
    ids=["2000x2000", "far-apart-1000x1000"],
)
def test_subprocess_under_a_memory_ceiling(text, codes, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONPATH=str(REPO))
    proc = subprocess.run(
        [sys.executable, "-m", "dpcopt", "solve", str(path), "--method", "independent", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        preexec_fn=_limited,
    )
    assert proc.returncode in codes, proc.stderr
    assert "Traceback" not in proc.stderr and "MemoryError" not in proc.stderr
