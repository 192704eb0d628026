"""Suite files: bad input exits 2 in one line before any task runs; tasks, keys and payloads."""

from __future__ import annotations

import json
import sys

import pytest
import yaml
from conftest import EXAMPLES, movingai_or_skip

from dpcopt.bench.payload import scenario_from_payload, scenario_to_mapping
from dpcopt.bench.suite import load_suite
from dpcopt.cli import main
from dpcopt.loading import load_scenario

GOOD_FILES = {"files": [str(EXAMPLES / "crossing-8x8.yaml")]}


def _suite(tmp_path, **over):
    data = {"name": "s", "scenarios": [GOOD_FILES], "methods": ["dpc"], **over}
    p = tmp_path / "suite.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _bad(tmp_path, capsys, suite, key, *words):
    code = main(["bench", str(suite), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert str(suite) in err and key in err, err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "out" / "results").exists() or not any(
        (tmp_path / "out" / "results").iterdir()
    )


@pytest.mark.parametrize(
    ("over", "key", "words"),
    [
        ({"methods": ["nosuch"]}, "methods[0].method", ["unknown method", "nosuch"]),
        (
            {"methods": [{"method": "dpc", "options": {"bogus": 1}}]},
            "methods[0].options.bogus",
            ["unknown option"],
        ),
        ({"methods": ["dpc", "dpc"]}, "methods[1].label", ["duplicate"]),
        (
            {"methods": [{"method": "dpc", "options": {"seed": 3}}]},
            "methods[0].options.seed",
            ["set by the suite"],
        ),
        (
            {"scenarios": [{"files": ["nothing-*.yaml"]}]},
            "scenarios[0].files",
            ["matches no file", "nothing-*.yaml"],
        ),
        ({"seeds": []}, "seeds", ["seeds"]),
        ({"seeds": [1, 1]}, "seeds", ["distinct"]),
        ({"time_limit": -1}, "time_limit", ["-1"]),
        ({"time_limit": "fast"}, "time_limit", ["fast"]),
        ({"colour": "red"}, "colour", ["unknown key"]),
        ({"name": "has space"}, "name", ["has space"]),
        ({"scenarios": [{"generate": {"family": "swarm"}}]}, "generate.family", ["swarm"]),
    ],
)
def test_bad_suite_exits_2_in_one_line(tmp_path, capsys, over, key, words):
    _bad(tmp_path, capsys, _suite(tmp_path, **over), key, *words)


def test_count_above_the_scen_rows_is_bad_input(tmp_path, capsys):
    m = movingai_or_skip()
    entry = {
        "movingai": {
            "map": str(m / "maps" / "empty-8-8.map"),
            "scens": [str(m / "scens" / "empty-8-8-random-1.scen")],
            "counts": [4, 1000],
        }
    }
    _bad(tmp_path, capsys, _suite(tmp_path, scenarios=[entry]), "counts", "only", "1000")


def test_tasks_keys_and_seeds(tmp_path):
    suite = load_suite(_suite(tmp_path, seeds=[1, 2, 3], methods=["dpc", "independent"]))
    tasks = suite.tasks()
    # dpc takes a seed: three runs; independent is deterministic: one.
    assert [(t.method.label, t.seed) for t in tasks] == [
        ("dpc", 1),
        ("dpc", 2),
        ("dpc", 3),
        ("independent", 1),
    ]
    assert len({t.key for t in tasks}) == 4
    assert [
        t.key
        for t in load_suite(
            _suite(tmp_path, seeds=[1, 2, 3], methods=["dpc", "independent"])
        ).tasks()
    ] == [t.key for t in tasks]
    assert tasks[0].scenario.id.endswith("crossing-8x8.yaml")


def test_payload_is_a_value_that_rebuilds_the_scenario(tmp_path):
    for path in sorted(EXAMPLES.glob("*.yaml")):
        s = load_scenario(path)
        data = scenario_to_mapping(s)
        json.dumps(data)  # plain values only: no paths, no arrays
        back = scenario_from_payload(data)
        assert back.grid.to_rows() == s.grid.to_rows()
        for field in (
            "agents",
            "moves",
            "cost",
            "horizon",
            "separation",
            "separation_check",
            "communication",
        ):
            assert getattr(back, field) == getattr(s, field), (path, field)


def test_movingai_payload_keeps_the_mapf_conventions(tmp_path):
    m = movingai_or_skip()
    entry = {
        "movingai": {
            "map": str(m / "maps" / "empty-8-8.map"),
            "scens": [str(m / "scens" / "empty-8-8-random-1.scen")],
            "counts": [3],
            "horizon": 20,
        }
    }
    suite = load_suite(_suite(tmp_path, scenarios=[entry]))
    (spec,) = suite.scenarios
    assert spec.id == "empty-8-8-random-1-k3" and spec.map == "empty-8-8" and spec.agents == 3
    s = scenario_from_payload(dict(spec.payload))
    assert (s.moves, s.cost, s.separation, s.separation_check, s.horizon) == (
        4,
        "time",
        1.0,
        "steps",
        20,
    )
    assert "file" not in json.dumps(spec.payload)


@pytest.mark.parametrize(
    ("entry", "key", "words"),
    [
        ({"method": "external"}, "methods[1].options.command", ["missing"]),
        (
            {"method": "external", "options": {"command": "  "}},
            "methods[1].options.command",
            ["non-empty"],
        ),
        (
            {"method": "external", "options": {"command": "x {map}", "format": "json"}},
            "methods[1].options.format",
            ["lacam", "'json'"],
        ),
        (
            {"method": "external", "options": {"command": "x {map}", "optimal": "yes"}},
            "methods[1].options.optimal",
            ["'yes'"],
        ),
        (
            {"method": "external", "options": {"command": "x {map}", "binary": "lacam"}},
            "methods[1].options.binary",
            ["unknown option"],
        ),
    ],
)
def test_bad_peer_options_exit_2_before_any_task(tmp_path, capsys, entry, key, words):
    _bad(tmp_path, capsys, _suite(tmp_path, methods=["independent", entry]), key, *words)


def test_cbs_without_pymapf_is_bad_input(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pymapf", None)  # import pymapf now raises ImportError
    _bad(tmp_path, capsys, _suite(tmp_path, methods=["cbs"]), "methods[0].method", "pymapf")


def test_good_peer_options_load(tmp_path):
    entry = {"method": "external", "options": {"command": "x {map}", "format": "eecbs"}}
    suite = load_suite(_suite(tmp_path, methods=[entry]))
    assert suite.methods[0].options == {"command": "x {map}", "format": "eecbs"}


def test_two_sources_of_one_family_get_distinct_stable_ids(tmp_path):
    chain = {"family": "chain", "agents": 2, "size": [6, 6], "count": 2}
    other = {"family": "formation", "agents": 2, "size": [6, 6]}
    suite = load_suite(
        _suite(
            tmp_path,
            methods=["independent"],
            scenarios=[
                {"generate": chain},
                {"generate": other},
                {"generate": {**chain, "seed": 5}},
            ],
        )
    )
    ids = [s.id for s in suite.scenarios]
    assert ids == ["chain-0-0", "chain-0-1", "formation-0", "chain-2-0", "chain-2-1"]
    assert [s.payload["name"] for s in suite.scenarios] == ids
    # the two chain sources differ by seed: their scenarios differ too
    assert suite.scenarios[0].payload != suite.scenarios[3].payload
    # one source per family: the ids of SUITE.md, unchanged (finished sweeps still resume)
    single = load_suite(_suite(tmp_path, methods=["independent"], scenarios=[{"generate": chain}]))
    assert [s.id for s in single.scenarios] == ["chain-0", "chain-1"]
    assert single.scenarios[0].payload == {**suite.scenarios[0].payload, "name": "chain-0"}
