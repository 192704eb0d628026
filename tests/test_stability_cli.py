"""``dpcopt stability``: human and JSON output, plots, scenarios, bad input."""

from __future__ import annotations

import json
import math

import pytest

import dpcopt.cli as cli

CYCLE = "agents: [a, b, c, d]\nedges: [[a, b, 1], [b, c, 1], [c, d, 1], [d, a, 1]]\n"


@pytest.fixture
def run(monkeypatch, capsys):
    # only this command: the others are written in parallel and may not import yet
    monkeypatch.setattr(cli, "COMMANDS", {"stability": "stability_cmd"})

    def invoke(*argv: str) -> tuple[int, str, str]:
        code = cli.main(["stability", *argv])
        out, err = capsys.readouterr()
        return code, out, err

    return invoke


@pytest.fixture
def cycle_file(tmp_path):
    p = tmp_path / "cycle.yaml"
    p.write_text(CYCLE)
    return p


def test_human_summary_names_the_three_thresholds(run, cycle_file):
    code, out, err = run("--topology", str(cycle_file), "--gamma", "1")
    assert code == 0 and err == ""
    assert "paper" in out and "1.41421" in out
    assert "exact" in out and "0.707107" in out
    assert "numeric" in out and "STABLE" in out


def test_json_output_below_the_threshold(run, cycle_file):
    code, out, _ = run("--topology", str(cycle_file), "--gamma", "0.5", "--json")
    d = json.loads(out)
    assert code == 0
    assert d["gamma"] == 0.5 and d["stable"] is False and d["spanning_tree"] is True
    assert d["gamma_exact"] == pytest.approx(math.sqrt(2) / 2)
    assert d["max_real_nonzero"] > 0 and len(d["eigenvalues"]) == 8


def test_beta_option(run, cycle_file):
    _, out, _ = run("--topology", str(cycle_file), "--beta", "1.5", "--gamma", "0", "--json")
    d = json.loads(out)
    assert d["beta"] == 1.5 and d["gamma_exact"] == 0.0 and d["stable"] is True


def test_plot_is_written_where_asked_and_replaced_only_with_force(run, cycle_file, tmp_path):
    png = tmp_path / "eig.png"
    png.write_bytes(b"old")
    before = set(tmp_path.iterdir())
    code, _, err = run("--topology", str(cycle_file), "--plot", str(png))
    assert code == 2 and "--force" in err and png.read_bytes() == b"old"
    code, out, _ = run("--topology", str(cycle_file), "--plot", str(png), "--force")
    assert code == 0 and "plot written" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(tmp_path.iterdir()) == before  # nothing else written


def test_scenario_with_a_schedule_is_analysed_per_mode(run, tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "map: {size: [6, 3]}\n"
        "horizon: 10\n"
        "agents:\n"
        "  - {name: a, start: [0, 0], goal: [5, 0]}\n"
        "  - {name: b, start: [0, 1], goal: [5, 1]}\n"
        "  - {name: c, start: [0, 2], goal: [5, 2]}\n"
        "constraints:\n"
        "  communication:\n"
        "    distance: 3.0\n"
        "    schedule:\n"
        "      - {from: 0, to: 4, pairs: [[a, b], [b, c]]}\n"
        "      - {from: 5, to: 10, pairs: [[a, c]]}\n"
    )
    code, out, _ = run(str(scenario), "--json", "--plot", str(tmp_path / "p.png"))
    d = json.loads(out)
    assert code == 0 and d["switching"] is True
    assert [m["spanning_tree"] for m in d["modes"]] == [True, False]
    assert d["stable"] is False and d["union"]["stable"] is True
    assert "necessary, not sufficient" in d["note"]
    _, text, _ = run(str(scenario))
    assert "mode [0, 4]" in text and "union graph" in text


def test_scenario_without_communication_is_the_complete_graph(run, tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "map: {size: [4, 4]}\n"
        "agents:\n"
        "  - {name: a, start: [0, 0], goal: [3, 3]}\n"
        "  - {name: b, start: [1, 0], goal: [2, 3]}\n"
    )
    code, out, _ = run(str(scenario), "--json")
    d = json.loads(out)
    assert code == 0 and d["agents"] == ["a", "b"] and d["mu"][1] == [-2.0, 0.0]


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("agents: [a, b]\nedges: [[a, z, 1]]\n", "edges[0][1]: unknown agent"),
        ("agents: [a, b]\nedges: [[a, b, 0]]\n", "edges[0][2]"),
        ("agents: [a, b\n", "line"),
    ],
)
def test_bad_topology_is_one_line_and_exit_2(run, tmp_path, text, fragment):
    p = tmp_path / "t.yaml"
    p.write_text(text)
    code, out, err = run("--topology", str(p))
    assert code == 2 and out == ""
    assert fragment in err and str(p) in err and err.count("\n") == 1


def test_needs_exactly_one_input(run, cycle_file):
    code, _, err = run()
    assert code == 2 and "SCENARIO or --topology" in err
    code, _, err = run(str(cycle_file), "--topology", str(cycle_file))
    assert code == 2


def test_negative_gain_is_a_usage_error(run, cycle_file):
    with pytest.raises(SystemExit) as info:
        run("--topology", str(cycle_file), "--gamma", "-1")
    assert info.value.code == 2


def _control_scenario(tmp_path, control: str):
    scenario = tmp_path / "c.yaml"
    scenario.write_text(
        "map: {size: [8, 8]}\n"
        "agents:\n"
        "  - {name: a, start: [0, 0], goal: [0, 0]}\n"
        "  - {name: b, start: [3, 0], goal: [3, 0]}\n"
        "  - {name: c, start: [3, 3], goal: [3, 3]}\n"
        "  - {name: d, start: [0, 3], goal: [0, 3]}\n" + control
    )
    return scenario


def test_pinned_leader_reports_both_loops(run, tmp_path):
    # the directed 4-cycle (a uses b, b uses c, ...) with the leader a pinned (b = 1)
    scenario = _control_scenario(
        tmp_path,
        "control:\n  leader: a\n  topology: {edges: [[a, b], [b, c], [c, d], [d, a]]}\n",
    )
    code, out, _ = run(str(scenario), "--json", "--gamma", "0.6")
    d = json.loads(out)
    assert code == 0 and d["topology_source"] == "control.topology"
    assert d["gamma_exact"] == pytest.approx(math.sqrt(2) / 2) and d["stable"] is False
    assert d["pinned"]["pinned_agents"] == ["a"] and d["pinned"]["pinning"] == [1.0, 0, 0, 0]
    assert round(d["pinned"]["gamma_exact"], 3) == 0.543 and d["pinned"]["stable"] is True
    _, text, _ = run(str(scenario), "--gamma", "0.6")
    assert "consensus loop on L" in text and "pinned loop on L + B" in text
    assert "0.543" in text and "0.707107" in text


def test_pinning_gain_and_leader_come_from_the_control_section(run, tmp_path):
    scenario = _control_scenario(
        tmp_path,
        "control:\n  leader: c\n  pinning: 2.5\n  gamma: 3\n"
        "  topology: {edges: [[a, b], [b, c], [c, d], [d, a]]}\n",
    )
    d = json.loads(run(str(scenario), "--json")[1])
    assert d["pinned"]["pinning"] == [0, 0, 2.5, 0] and d["gamma"] == 3.0
    assert d["gamma_given"] is True


@pytest.mark.parametrize("form", ["complete", None])
def test_complete_topology_of_the_control_section_is_honoured(run, tmp_path, form):
    # the scenario's communication pairs form a chain; the controller runs the complete graph
    comm = "constraints:\n  communication: {distance: 5, pairs: [[a, b], [b, c], [c, d]]}\n"
    control = "control:\n  leader: a\n" + (f"  topology: {form}\n" if form else "")
    d = json.loads(run(str(_control_scenario(tmp_path, comm + control)), "--json")[1])
    assert sorted(round(m[0], 9) for m in d["mu"]) == [-4.0, -4.0, -4.0, 0.0]
    assert d["pinned"]["reached"] is True


def test_bad_control_section_is_bad_input(run, tmp_path):
    scenario = _control_scenario(tmp_path, "control:\n  leader: zz\n")
    code, out, err = run(str(scenario))
    assert code == 2 and out == "" and "control.leader" in err


def test_control_topology_file_schedule_and_range_forms(run, tmp_path):
    (tmp_path / "t.yaml").write_text(CYCLE)
    d = json.loads(
        run(str(_control_scenario(tmp_path, "control:\n  topology: {file: t.yaml}\n")), "--json")[1]
    )
    assert d["gamma_exact"] == pytest.approx(math.sqrt(2) / 2) and d["pinned"]["pinned_agents"] == [
        "a"
    ]
    schedule = (
        "control:\n  topology:\n    schedule:\n"
        "      - {from: 0, to: 5, edges: [[b, a], [c, a], [d, a]]}\n"
        "      - {from: 6, to: 9, edges: [[b, a], [c, b]]}\n"
    )
    d = json.loads(run(str(_control_scenario(tmp_path, schedule)), "--json")[1])
    assert d["switching"] is True and [m["pinned"]["reached"] for m in d["modes"]] == [True, False]
    # range 3.5 m with 1 m cells: a-b and b-c and c-d and d-a are 3 m apart, the diagonals 4.24 m
    d = json.loads(
        run(str(_control_scenario(tmp_path, "control:\n  topology: {range: 3.5}\n")), "--json")[1]
    )
    assert "range" in d["topology_source"]
    # the leader listens to no one (leader_listens: false), so only it roots a spanning tree
    assert d["roots"] == ["a"] and d["pinned"]["reached"] is True
