"""The hostile-input corpus, table-driven: each case, its exit code and a pattern for the message.

Exit 2 (bad input): exactly one line on stderr matching the pattern, no traceback.
Exit 1 (no plan): the JSON result's ``message`` matches. Exit 0: the plan is valid.
Files that are not regular files (FIFOs, devices, directories) or too large must
be refused at once: a test that hangs here is a failure (pytest-timeout aside,
a FIFO would block forever on open()).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from dpcopt.cli import main
from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.graph import time_expanded_graphs
from dpcopt.loading import load_scenario
from dpcopt.readers import MAX_INPUT_BYTES, parse_yaml
from dpcopt.validate import validate_plan

REPO = Path(__file__).resolve().parents[1]
AGENTS = "agents:\n  - {name: a, start: [0, 0], goal: [3, 0]}\n  - {name: b, start: [0, 2], goal: [3, 2]}\n"
SCEN = "map: {size: [4, 3]}\n" + AGENTS
PLAN = {"a": [[0, 0], [1, 0], [2, 0], [3, 0]], "b": [[0, 2], [1, 2], [2, 2], [3, 2]]}
MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n....\n....\n"
FIFO = hasattr(os, "mkfifo")


def _fifo(d: Path, name: str) -> Path:
    p = d / name
    os.mkfifo(p)
    return p


def _plan_with(cell: str) -> str:
    return (
        '{"horizon": 3, "paths": {"a": [[0, 0], '
        + cell
        + ', [2, 0], [3, 0]], "b": '
        + json.dumps(PLAN["b"])
        + "}}"
    )


# Each builder writes what it needs into the folder and returns the CLI arguments.
Build = Callable[[Path], list[str]]


def _solve(text: str, name: str = "s.yaml", *extra: str) -> Build:
    def build(d: Path) -> list[str]:
        (d / name).write_text(text, encoding="utf-8")
        return ["solve", str(d / name), "--method", "independent", "--json", *extra]

    return build


def _validate(plan_text: str) -> Build:
    def build(d: Path) -> list[str]:
        (d / "s.yaml").write_text(SCEN + "horizon: 3\n", encoding="utf-8")
        (d / "p.json").write_text(plan_text, encoding="utf-8")
        return ["validate", str(d / "s.yaml"), str(d / "p.json")]

    return build


def _fifo_scenario(d: Path) -> list[str]:
    return ["solve", str(_fifo(d, "s.yaml")), "--method", "independent"]


def _fifo_map(d: Path) -> list[str]:
    _fifo(d, "m.map")
    (d / "s.yaml").write_text("map: {file: m.map}\n" + AGENTS, encoding="utf-8")
    return ["solve", str(d / "s.yaml"), "--method", "independent"]


def _fifo_scen(d: Path) -> list[str]:
    (d / "m.map").write_text(MAP, encoding="utf-8")
    _fifo(d, "m.scen")
    (d / "s.yaml").write_text("map: {file: m.map}\nagents: {scen: m.scen, count: 1}\n")
    return ["solve", str(d / "s.yaml"), "--method", "independent"]


def _fifo_plan(d: Path) -> list[str]:
    (d / "s.yaml").write_text(SCEN, encoding="utf-8")
    return ["validate", str(d / "s.yaml"), str(_fifo(d, "p.json"))]


def _fifo_topology(d: Path) -> list[str]:
    return ["stability", "--topology", str(_fifo(d, "t.yaml"))]


def _device_scenario(d: Path) -> list[str]:
    return ["solve", "/dev/zero", "--method", "independent"]


def _device_plan(d: Path) -> list[str]:
    (d / "s.yaml").write_text(SCEN, encoding="utf-8")
    return ["validate", str(d / "s.yaml"), "/dev/zero"]


def _directory_map(d: Path) -> list[str]:
    (d / "m.map").mkdir()
    (d / "s.yaml").write_text("map: {file: m.map}\n" + AGENTS, encoding="utf-8")
    return ["solve", str(d / "s.yaml"), "--method", "independent"]


def _huge_scenario(d: Path) -> list[str]:
    p = d / "s.yaml"
    with open(p, "wb") as f:  # sparse: no disk used, but too large to read
        f.truncate(MAX_INPUT_BYTES + 1)
    return ["solve", str(p), "--method", "independent"]


def _not_utf8(d: Path) -> list[str]:
    (d / "s.yaml").write_bytes(b"map: {size: [4, 3]}\nname: \xff\xfe\n" + AGENTS.encode())
    return ["solve", str(d / "s.yaml"), "--method", "independent"]


FAR = (
    "map: {size: [1000, 1000]}\nagents:\n  - {name: a, start: [0, 0], goal: [0, 999]}\n"
    "  - {name: b, start: [999, 0], goal: [999, 999]}\n"
    "constraints: {communication: {distance: 5, pairs: all}}\n"
)
HUGE = FAR.replace("1000, 1000", "2000, 2000").replace("[0, 999]", "[1999, 1999]")
HUGE = HUGE.replace("[999, 0], goal: [999, 999]", "[2, 0], goal: [1997, 1999]")

# name: (builder, exit code, pattern, needs a FIFO)
CASES: dict[str, tuple[Build, int, str, bool]] = {
    # item 3: not regular files, too large, not text
    "fifo-scenario": (
        _fifo_scenario,
        2,
        r"s\.yaml: file: is a FIFO .*expected a regular file",
        True,
    ),
    "fifo-map": (_fifo_map, 2, r"m\.map: map\.file: is a FIFO", True),
    "fifo-scen": (_fifo_scen, 2, r"m\.scen: agents\.scen: is a FIFO", True),
    "fifo-plan": (_fifo_plan, 2, r"p\.json: file: is a FIFO", True),
    "fifo-topology": (_fifo_topology, 2, r"t\.yaml: file: is a FIFO", True),
    "dev-zero-scenario": (_device_scenario, 2, r"/dev/zero: file: is a character device", False),
    "dev-zero-plan": (_device_plan, 2, r"/dev/zero: file: is a character device", False),
    "directory-map": (_directory_map, 2, r"m\.map: map\.file: is a directory", False),
    "too-large": (_huge_scenario, 2, r"s\.yaml: file: is \d+ bytes, more than", False),
    "not-utf8": (_not_utf8, 2, r"s\.yaml: file: is not UTF-8 text", False),
    # item 6: repeated keys name both lines
    "yaml-duplicate-key": (
        _solve("map: {size: [4, 3]}\nmoves: 4\nmoves: 8\n" + AGENTS),
        2,
        r"duplicate key 'moves' at lines 2 and 3",
        False,
    ),
    "yaml-duplicate-nested-key": (
        _solve("map: {size: [4, 3]}\nagents:\n  - name: a\n    start: [0, 0]\n    name: b\n"),
        2,
        r"duplicate key 'name' at lines 3 and 5",
        False,
    ),
    "json-duplicate-key": (
        _solve(
            '{"map": {"size": [4, 3]},\n "moves": 4,\n "agents": [{"name": "a", "start": [0, 0],'
            ' "goal": [3, 0]}],\n "moves": 8}',
            "s.json",
        ),
        2,
        r"duplicate key 'moves' at lines 2 and 4",
        False,
    ),
    "json-duplicate-in-agent": (
        _solve(
            '{"map": {"size": [4, 3]},\n "agents": [{"name": "a", "start": [0, 0], "goal": [3, 0]},\n'
            '  {"name": "b",\n   "start": [0, 2], "goal": [3, 2], "name": "c"}]}',
            "s.json",
        ),
        2,
        r"duplicate key 'name' at lines 3 and 4",
        False,
    ),
    "yaml-deep-nesting": (
        _solve("a: " + "[" * 1000 + "]" * 1000 + "\n"),
        2,
        r"nested too deeply",
        False,
    ),
    "json-deep-nesting": (
        _solve('{"a": ' + "[" * 100_000 + "]" * 100_000 + "}", "s.json"),
        2,
        r"nested too deeply",
        False,
    ),
    # item 7: YAML 1.2 floats are numbers
    "yaml-float-1e0": (_solve(SCEN + "constraints: {separation: 1e0}\n"), 0, r"", False),
    "yaml-float-exponent-in-distance": (
        _solve(SCEN + "constraints: {communication: {distance: 3.0e0, pairs: all}}\n"),
        0,
        r"",
        False,
    ),
    # item 4: malformed plan cells are bad input, never off_map
    "plan-cell-nan": (
        _validate(_plan_with("[NaN, 0]")),
        2,
        r"paths\.a\[1\]: malformed plan: cell \[nan, 0\]",
        False,
    ),
    "plan-cell-infinity": (
        _validate(_plan_with("[Infinity, 0]")),
        2,
        r"paths\.a\[1\]: malformed",
        False,
    ),
    "plan-cell-string": (
        _validate(_plan_with('"x"')),
        2,
        r"paths\.a\[1\]: malformed plan: cell 'x'",
        False,
    ),
    "plan-cell-bool": (_validate(_plan_with("[true, 0]")), 2, r"paths\.a\[1\]: malformed", False),
    "plan-cell-fraction": (
        _validate(_plan_with("[1.5, 0]")),
        2,
        r"cell \[1\.5, 0\] is not \[x, y\]",
        False,
    ),
    "plan-cell-scalar": (
        _validate(_plan_with("5")),
        2,
        r"paths\.a\[1\]: malformed plan: cell 5",
        False,
    ),
    "plan-cell-three": (_validate(_plan_with("[1, 0, 0]")), 2, r"cell \[1, 0, 0\]", False),
    "plan-path-scalar": (
        _validate('{"horizon": 3, "paths": {"a": 7, "b": ' + json.dumps(PLAN["b"]) + "}}"),
        2,
        r"paths\.a: malformed plan: expected a list of \[x, y\] cells, got 7",
        False,
    ),
    "plan-duplicate-key": (
        _validate('{"horizon": 3,\n "paths": {}, "horizon": 4}'),
        2,
        r"p\.json: file: duplicate key 'horizon' at lines 1 and 2",
        False,
    ),
    "plan-off-map-is-invalid-not-malformed": (
        _validate(_plan_with("[9, 0]")),
        1,
        r"off_map",
        False,
    ),
    "plan-valid": (_validate(json.dumps({"horizon": 3, "paths": PLAN})), 0, r"valid plan", False),
    # item 2: cheap infeasibility first (a 1000x1000 map, never built)
    "far-apart-starts": (
        _solve(FAR),
        1,
        r"the starts of 'a' and 'b' are 999 apart at step 0",
        False,
    ),
    "unreachable-goal": (
        _solve(
            'map: {rows: [".@.", ".@.", ".@."]}\nagents: [{name: a, start: [0, 0], goal: [2, 2]}]\n'
        ),
        1,
        r"the goal of agent 'a' is unreachable from its start",
        False,
    ),
    "horizon-too-short": (
        _solve(SCEN + "horizon: 2\n"),
        1,
        r"horizon 2 is too short: agent 'a' needs at least 3 steps",
        False,
    ),
    # item 1: refused up front with the estimate and the option that raises the cap
    "memory-2000x2000": (
        _solve(HUGE),
        2,
        r"memory_limit: this solve needs about [\d.]+ GB .*4,000,000 free cells x horizon \d+"
        r" x 2 agents.*--memory-limit GB",
        False,
    ),
    "memory-limit-invalid": (
        _solve(SCEN, "s.yaml", "--memory-limit", "0"),
        2,
        r"memory_limit: expected a finite number of GB > 0",
        False,
    ),
    "memory-limit-too-small": (
        _solve(SCEN, "s.yaml", "--memory-limit", "1e-6"),
        2,
        r"more than the limit of 1e-06 GB",
        False,
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_input(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    build, expected, pattern, needs_fifo = CASES[case]
    if needs_fifo and not FIFO:
        pytest.skip("no named pipes on this platform")
    args = build(tmp_path)
    code = main(args)
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    assert code == expected, (out, err)
    if expected == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert re.search(pattern, lines[0]), lines[0]
        assert "off_map" not in lines[0]
    elif expected == 1 and args[0] == "solve":
        result = json.loads(out)
        assert result["status"] == "infeasible" and result["paths"] is None
        assert re.search(pattern, result["message"]), result["message"]
    elif args[0] == "validate":
        assert re.search(pattern, out), out
    else:
        assert json.loads(out)["status"] in ("optimal", "feasible")


def test_yaml_12_floats_are_numbers_everywhere() -> None:
    data = parse_yaml("a: 1e0\nb: 1.0e12\nc: -2.5E-3\nd: .5\ne: 1\nf: 1_000\ng: 1e\nh: .inf\n")
    assert data == {
        "a": 1.0,
        "b": 1e12,
        "c": -2.5e-3,
        "d": 0.5,
        "e": 1,
        "f": 1000,
        "g": "1e",
        "h": float("inf"),
    }
    assert isinstance(data["e"], int)


def test_yaml_merge_keys_may_override(write) -> None:
    data = parse_yaml("base: &b {x: 1, y: 2}\nuse: {<<: *b, x: 3}\n")
    assert data["use"] == {"x": 3, "y": 2}


def test_validator_labels_malformed_cells_malformed(write) -> None:
    s = load_scenario(write("s.yaml", SCEN + "horizon: 3\n"))
    for bad in ([float("nan"), 0], "x", [True, 0], [1.5, 0], 5, [1, 0, 0], [float("inf"), 0]):
        plan = dict(PLAN, a=[[0, 0], bad, [2, 0], [3, 0]])
        kinds = validate_plan(s, plan).kinds()
        assert kinds == {"malformed"}, (bad, kinds)


def test_graph_building_checks_the_deadline(write) -> None:
    s = load_scenario(write("s.yaml", SCEN))
    with pytest.raises(TimeLimitReached, match="graph building"):
        time_expanded_graphs(s, 4, deadline=Deadline(0.0))
    assert len(time_expanded_graphs(s, 4, deadline=Deadline(60.0))) == 2


def test_a_time_limit_during_the_method_is_unknown_not_a_crash(write) -> None:
    import dpcopt

    big = (
        SCEN.replace("[4, 3]", "[300, 300]")
        .replace("[3, 0]", "[299, 0]")
        .replace("[3, 2]", "[299, 2]")
    )
    r = dpcopt.solve(load_scenario(write("s.yaml", big)), method="independent", time_limit=1e-6)
    assert r.status == "unknown" and "time limit of 1e-06 s reached" in r.message


def test_windowed_graph_is_smaller_than_the_map(write) -> None:
    """A pruned graph keeps only the cells within its time window, not the whole map."""
    text = (
        "map: {size: [400, 400]}\nagents: [{name: a, start: [0, 0], goal: [10, 0]}]\nhorizon: 12\n"
    )
    (teg,) = time_expanded_graphs(load_scenario(write("s.yaml", text)))
    assert len(teg.window) < 400 * 400 // 100
    assert teg.num_nodes == int(teg.reach.sum())
    assert np.array_equal(teg.mask(6), teg.reach[6])


def test_the_project_does_not_speak_of_its_tracker() -> None:
    """What users read (the package, the examples) names no tracker issue."""
    files = [*(REPO / "dpcopt").rglob("*.py"), *(REPO / "examples").rglob("*.py")]
    found = [
        f"{f.relative_to(REPO)}: {m.group(0)}"
        for f in files
        for m in re.finditer(r"\b[Ii]ssue \d+", f.read_text(encoding="utf-8"))
    ]
    assert len(files) > 10 and not found, found
