"""`dpcopt generate`: seeded families that load as scenarios, keep their teams in range, and mostly solve."""

from __future__ import annotations

import math

import pytest
from conftest import movingai_or_skip
from hypothesis import given, settings
from hypothesis import strategies as st

import dpcopt
from dpcopt.cli import main
from dpcopt.errors import InputError
from dpcopt.generate import FAMILIES, generate_family
from dpcopt.loading import load_scenario, scenario_from_mapping


def _in_range(s, cells_of):
    for w in s.communication:
        for k, l in w.pairs:
            a, b = cells_of(s.agents[k]), cells_of(s.agents[l])
            if math.dist(a, b) > w.distance + 1e-9:
                return False
    return True


@settings(max_examples=25, deadline=None)
@given(
    family=st.sampled_from(FAMILIES),
    agents=st.integers(2, 6),
    seed=st.integers(0, 10_000),
    comm=st.sampled_from([2.0, 3.0, 4.5]),
)
def test_generated_scenarios_load_and_start_and_end_in_range(family, agents, seed, comm):
    out = generate_family(
        {
            "family": family,
            "agents": agents,
            "seed": seed,
            "communication": comm,
            "size": [14, 12],
            "count": 2,
        }
    )
    assert [n for n, _ in out] == [f"{family}-0", f"{family}-1"]
    for _, data in out:
        s = scenario_from_mapping(data)
        assert s.num_agents == agents and s.separation == 1.0
        assert all(s.grid.is_free(a.start) and s.grid.is_free(a.goal) for a in s.agents)
        assert (
            len({a.start for a in s.agents}) == agents and len({a.goal for a in s.agents}) == agents
        )
        if family != "switching":  # switching: each window's pairs hold in their own window only
            assert _in_range(s, lambda a: a.start) and _in_range(s, lambda a: a.goal)
        else:
            assert len(s.communication) == 2 and s.horizon is not None


def test_same_keys_same_scenarios_other_seed_other_scenarios():
    spec = {"family": "formation", "agents": [3, 4], "count": 3, "seed": 11}
    assert generate_family(spec) == generate_family(spec)
    assert generate_family(spec) != generate_family({**spec, "seed": 12})
    assert [scenario_from_mapping(d).num_agents for _, d in generate_family(spec)] == [
        3,
        3,
        3,
        4,
        4,
        4,
    ]


def test_most_generated_scenarios_are_solved():
    solved = total = 0
    for family in FAMILIES:
        for _, data in generate_family(
            {"family": family, "agents": 3, "count": 3, "size": [10, 10], "seed": 2}
        ):
            r = dpcopt.solve(scenario_from_mapping(data), "dpc", time_limit=10)
            total += 1
            solved += r.status in ("optimal", "feasible")
    assert solved >= 0.75 * total, (solved, total)


def test_cli_writes_loadable_files_and_never_overwrites(tmp_path, capsys):
    m = movingai_or_skip()
    out = tmp_path / "gen"
    args = [
        "generate",
        "relay",
        "--out",
        str(out),
        "--map",
        str(m / "maps" / "random-32-32-10.map"),
        "--agents",
        "4",
        "--count",
        "3",
        "--seed",
        "1",
        "--quiet",
    ]
    assert main(args) == 0
    files = sorted(out.glob("*.yaml"))
    assert [f.name for f in files] == ["relay-0.yaml", "relay-1.yaml", "relay-2.yaml"]
    for f in files:
        s = load_scenario(f)
        assert s.grid.name == "random-32-32-10" and s.num_agents == 4
        text = f.read_text()
        assert "file: " in text and "rows" not in text  # the map is referenced, not copied
    before = files[0].read_text()
    assert main(args) == 2
    assert "not overwriting" in capsys.readouterr().err
    assert files[0].read_text() == before


@pytest.mark.parametrize(
    ("spec", "key"),
    [
        ({"family": "swarm"}, "generate.family"),
        ({"family": "chain", "agents": 1}, "generate.agents"),
        ({"family": "chain", "communication": 0}, "generate.communication"),
        ({"family": "chain", "colour": 1}, "generate.colour"),
        ({"family": "chain", "map": "nowhere.map"}, "generate.map"),
    ],
)
def test_bad_keys_name_the_key(spec, key):
    with pytest.raises(InputError) as exc:
        generate_family(spec)
    assert key in str(exc.value)
