"""Distributed DPC (``execution="distributed"``): the protocol, its network and its honesty.

Every returned plan is re-checked by the independent validator; the 2-agent
trace below is derived by hand from the protocol's rules (docs/dpc.md,
"Distributed execution"), not recorded from a run.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import dpcopt
from dpcopt.dpc.options import Settings
from dpcopt.dpc.protocol.agent import Agent
from dpcopt.dpc.protocol.messages import State
from dpcopt.dpc.protocol.network import DelayModel, Network, topology
from dpcopt.dpc.protocol.run import resend_period
from dpcopt.dpc.protocol.simulated import run_simulated
from dpcopt.errors import OptionError
from dpcopt.loading import load_scenario
from dpcopt.scenario import Agent as ScenarioAgent
from dpcopt.scenario import CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

MAPF = {"moves": 4, "cost": "time", "separation": 1.0, "separation_check": "steps"}
CROSSING = EXAMPLES / "crossing-8x8.yaml"


def _valid(scenario, result):
    check = validate_plan(scenario, result.path_array(), horizon=result.horizon)
    return check.valid


def _distributed(scenario, **options):
    return dpcopt.solve(scenario, method="dpc", execution="distributed", **options)


# -- the hand-computed trace ----------------------------------------------------
#
# 3x3 map, (1, 2) blocked, 4 moves, time cost, r = 1 with the steps rule, horizon 2.
# a: (0, 1) -> (2, 1). Its only path in 2 steps is straight through the centre:
#    A1 = (0,1) (1,1) (2,1), cost 2 (its bound).
# b: starts and ends at the centre (1, 1). Alone it stays: B1 = (1,1) x 3, cost 0.
# Complete graph (no communication constraint); one hop; delay 0: read next round.
# Options: step 0.3, weights both, constant, avoid 0, jitter 0, inertia 0 (no coins).
#
# round 0: both plan alone and broadcast v1 (2 transmissions of 15 + 3*4 = 27 bytes).
# round 1: both hear v1. A1 and B1 share the centre at t = 1: V = [0, 1, 0] (a
#   hinge r - 0 = 1; no swap). Both own rows violate, so both grow their weights:
#   pair +0.3 everywhere, step +0.3 at t = 1: W = [0.3, 0.6, 0.3].
#   a: one path only, A1 again: nothing changes.
#   b: stay = 2 * 0.6 * 1 = 1.2; dodge to (1, 0) and back = 2 (arrives at t = 2),
#   no penalty; dodge to (0, 1) = 2 + swap with a on edge 0 (2 * 0.3) = 2.6; to
#   (2, 1) = 2 + swap on edge 1 (2 * 0.6) = 3.2. b stays: nothing changes, nothing sent.
# round 2: nothing heard. Both still violate in their views: W = [0.6, 1.2, 0.6].
#   a: A1 again. b: stay 2.4 > dodge (1, 0) 2.0 (< 3.2, < 4.4): B2 = (1,1) (1,0) (1,1),
#   version 2. b's view (A1, B2) is valid, but b costs 2 > its bound 0 and has not
#   yet checked for an improvement: not content. b broadcasts v2 (27 bytes).
# round 3: a hears B2. Its view (A1 v1, B2 v2) is valid and a costs its bound:
#   content, announces (1, 2) with support {a} (15 + 12 + 2*4 + 1 mask byte = 36 bytes).
#   b hears nothing; its improvement check (hard constraints against A1) finds
#   nothing cheaper than 2 (staying collides): content, announces (1, 2), support {b}.
# round 4: each hears the other's announcement of (1, 2): the support is {a, b},
#   everyone: both decide, and broadcast the decision (36 bytes each, still in
#   flight when the run ends). 4 rounds, 7 transmissions, 5 delivered, 2 in
#   flight, 3 * 27 + 4 * 36 = 225 bytes.
TRACE = Scenario(
    grid=GridMap.from_rows(["...", "...", ".@."]),
    agents=(ScenarioAgent("a", (0, 1), (2, 1)), ScenarioAgent("b", (1, 1), (1, 1))),
    horizon=2,
    **MAPF,
)
TRACE_OPTIONS = {"step": 0.3, "avoid": 0.0, "jitter": 0.0, "inertia": 0.0}


def test_hand_computed_trace():
    r = _distributed(TRACE, **TRACE_OPTIONS)
    assert r.status == "feasible" and _valid(TRACE, r)
    assert r.paths["a"] == ((0, 1), (1, 1), (2, 1))
    assert r.paths["b"] == ((1, 1), (1, 0), (1, 1))
    assert r.cost == 4.0 and r.lower_bound == 2.0
    m = r.extra["messages"]
    assert m == {"sent": 7, "delivered": 5, "lost": 0, "in_flight": 2, "bytes": 225, "rounds": 4}
    h = r.extra["history"]
    assert [x["round"] for x in h] == [0, 1, 2, 3, 4]
    assert [x["sent"] for x in h] == [2, 2, 3, 5, 7]
    assert [x["violation"] for x in h] == [1.0, 1.0, 0.0, 0.0, 0.0]
    assert [x["cost"] for x in h] == [2.0, 2.0, 4.0, 4.0, 4.0]
    assert [x["replanned"] for x in h] == [0, 0, 1, 0, 0]
    assert [x["announced"] for x in h] == [0, 0, 0, 2, 2]
    assert [x["decided"] for x in h] == [0, 0, 0, 0, 2]
    assert [x["max_weight"] for x in h] == pytest.approx([0.0, 0.6, 1.2, 1.2, 1.2])
    assert [x["valid"] for x in h] == [False, False, True, True, True]
    assert [x["best_cost"] for x in h] == [None, None, 4.0, 4.0, 4.0]
    assert r.extra["agreed"] is True
    assert "agreed" in r.message and "4 rounds" in r.message


# -- determinism, honesty, tallies ---------------------------------------------


def test_same_seed_same_run():
    s = load_scenario(CROSSING)
    opts = {"loss": 0.3, "delay": "uniform:0-3", "seed": 5, "max_rounds": 400}
    a, b = _distributed(s, **opts), _distributed(s, **opts)
    assert a.extra["messages"] == b.extra["messages"]
    assert a.paths == b.paths and a.status == b.status
    clocks = ("time", "cpu_time")
    strip = [{k: v for k, v in h.items() if k not in clocks} for h in a.extra["history"]]
    assert strip == [{k: v for k, v in h.items() if k not in clocks} for h in b.extra["history"]]
    c = _distributed(s, **{**opts, "seed": 6})
    assert c.extra["messages"] != a.extra["messages"]  # the seed does drive the run


def test_total_loss_never_claims_agreement():
    s = load_scenario(CROSSING)  # 4 agents: nobody can know the others' paths without messages
    r = _distributed(s, loss=1.0, max_rounds=30)
    assert r.status == "unknown" and r.extra["agreed"] is False
    assert r.message.startswith("no agreement within 30 rounds")
    assert r.paths is None  # no agent ever heard a consistent plan
    m = r.extra["messages"]
    assert m["rounds"] == 30 and m["delivered"] == 0 and m["lost"] == m["sent"] > 0
    assert len(r.extra["history"]) == 31


def test_counts_match_the_network_tally():
    s = load_scenario(EXAMPLES / "leader-three-followers.yaml")  # a range graph, relaying
    topo = topology(s)
    opts = Settings(
        max_iterations=200, update="synchronous", increment="constant", step=0.25,
        scope="both", avoid=1e-3, jitter=1e-3, inertia=0.5, improve=True,
        max_improve_sweeps=20, seed=3, patience=50, start="independent", repair_avoid=10.0,
    )  # fmt: skip
    net = Network(topo, 0.4, DelayModel.parse({0: 1, 3: 1}), seed=3)
    resend = resend_period(topo.diameter, 3)
    agents = [Agent(s, k, 20, opts, topo, resend=resend) for k in range(s.num_agents)]
    counted = {"sent": 0, "read": 0, "bytes": 0}

    def counting(agent):
        start, step = agent.start, agent.step

        def _start(now=0):
            out = start(now)
            counted["sent"] += len(out)
            counted["bytes"] += sum(len(p) for _, p in out)
            return out

        def _step(now, inbox):
            counted["read"] += len(inbox)
            out = step(now, inbox)
            counted["sent"] += len(out)
            counted["bytes"] += sum(len(p) for _, p in out)
            return out

        agent.start, agent.step = _start, _step

    for agent in agents:
        counting(agent)
    rounds = run_simulated(agents, net, max_rounds=25, observe=lambda now, reports: False)
    t = net.tally
    assert rounds == 25
    assert t.sent == counted["sent"] and t.delivered == counted["read"]
    assert t.bytes == counted["bytes"]
    assert t.lost > 0 and t.delivered > 0
    waiting = sum(len(v) for v in net._queue.values())
    assert t.in_flight == waiting and t.sent == t.delivered + t.lost + waiting


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    loss=st.sampled_from([0.0, 0.1, 0.3, 0.5, 0.8]),
    delay=st.sampled_from([0, 1, 3, "uniform:0-2", {0: 1, 4: 1}]),
    seed=st.integers(0, 1000),
    which=st.sampled_from(["trace", "chain", "passing"]),
)
def test_every_returned_plan_validates(loss, delay, seed, which):
    s = {"trace": TRACE, "chain": CHAIN, "passing": PASSING}[which]
    r = _distributed(s, loss=loss, delay=delay, seed=seed, max_rounds=60)
    assert r.extra["messages"]["sent"] == sum(
        r.extra["messages"][k] for k in ("delivered", "lost", "in_flight")
    )
    if r.extra["agreed"]:
        assert r.success
    else:
        assert r.status == "unknown" and "no agreement" in r.message
    assume(r.paths is not None)
    assert _valid(s, r)


# A chain a - b - c (range 2 between neighbours only): a's messages reach c over two hops.
CHAIN = Scenario(
    grid=GridMap.empty(7, 3),
    agents=(
        ScenarioAgent("a", (0, 0), (6, 0)),
        ScenarioAgent("b", (2, 0), (6, 2)),
        ScenarioAgent("c", (4, 0), (4, 2)),
    ),
    moves=8,
    separation=1.0,
    communication=(CommunicationWindow(0, None, ((0, 1), (1, 2)), 2.0),),
)
PASSING = Scenario(
    grid=GridMap.from_rows(["@@..@@", "......"]),
    agents=(ScenarioAgent("a", (0, 1), (5, 1)), ScenarioAgent("b", (5, 1), (0, 1))),
    **MAPF,
)


def test_relaying_over_two_hops():
    topo = topology(CHAIN)
    assert topo.neighbors == ((1,), (0, 2), (1,)) and topo.diameter == 2
    r = _distributed(CHAIN)
    assert r.success and _valid(CHAIN, r) and r.extra["network"]["diameter"] == 2
    # Round 0 sends the first hops only: a -> b, b -> a, b -> c, c -> b. In round 1
    # b relays a's broadcast to c and c's to a (each broadcast: K - 1 = 2 hops).
    h = r.extra["history"]
    assert h[0]["sent"] == 4 and h[1]["sent"] >= 6 and h[1]["delivered"] == 4


def test_processes_backend_matches_simulated():
    sim = _distributed(PASSING, loss=0.2, delay=1, seed=4)
    proc = _distributed(PASSING, loss=0.2, delay=1, seed=4, backend="processes")
    assert proc.success and _valid(PASSING, proc)
    assert proc.paths == sim.paths and proc.extra["messages"] == sim.extra["messages"]
    assert proc.extra["network"]["backend"] == "processes"


def test_processes_backend_takes_a_scenario_with_a_control_section():
    s = load_scenario(EXAMPLES / "paper-circle.yaml")  # its control: mapping cannot be pickled
    r = _distributed(s, backend="processes")
    assert r.success and _valid(s, r)


def test_loss_free_matches_centralised_quality_on_crossing():
    s = load_scenario(CROSSING)
    central = dpcopt.solve(s, method="dpc")
    r = _distributed(s)
    assert r.success and _valid(s, r)
    assert r.cost <= central.cost * 1.01


def test_plan_json_has_messages():
    r = _distributed(PASSING)
    d = r.to_dict()
    assert set(d["messages"]) == {"sent", "delivered", "lost", "in_flight", "bytes", "rounds"}
    assert "messages" not in dpcopt.solve(PASSING, method="dpc").to_dict()


@pytest.mark.parametrize(
    "key, value",
    [
        ("execution", "gossip"),
        ("loss", 1.5),
        ("loss", True),
        ("delay", -1),
        ("delay", "uniform:3-1"),
        ("delay", {"x": 1}),
        ("max_rounds", 0),
        ("backend", "threads"),
    ],
)
def test_bad_options_name_key_and_value(key, value):
    opts = {"execution": "distributed", key: value}
    with pytest.raises(OptionError) as err:
        dpcopt.solve(PASSING, method="dpc", **opts)
    assert err.value.key == key


def test_network_options_need_distributed():
    with pytest.raises(OptionError, match="only with execution=distributed") as err:
        dpcopt.solve(PASSING, method="dpc", loss=0.2)
    assert err.value.key == "loss"


def test_state_message_round_trip():
    m = State(origin=2, seq=7, version=3, cells=((1, 2), (3, 4), (5, 6)), announce=None)
    raw = m.encode()
    assert State.decode(raw) == m and len(raw) == 15 + 3 * 4
    with pytest.raises(ValueError):
        State.decode(raw[:-1])


def test_unknown_outcome_returns_latest_consistent_plan():
    # Heavy loss and few rounds: some agent may announce without everyone deciding.
    s = load_scenario(EXAMPLES / "leader-three-followers.yaml")
    found = False
    for seed in range(10):
        r = _distributed(s, loss=0.5, delay=1, seed=seed, max_rounds=40)
        if not r.extra["agreed"] and r.paths is not None:
            found = True
            assert r.status == "unknown" and "latest consistent plan" in r.message
            assert _valid(s, r) and "consistent" in r.extra
    assert found, "no seed gave an unagreed run with a consistent plan; lower max_rounds"


def test_rng_streams_are_per_agent():
    s = load_scenario(CROSSING)
    topo = topology(s)
    opts = Settings(
        max_iterations=1, update="synchronous", increment="constant", step=0.25,
        scope="both", avoid=0.0, jitter=1e-3, inertia=0.5, improve=True,
        max_improve_sweeps=1, seed=0, patience=1, start="independent", repair_avoid=10.0,
    )  # fmt: skip
    a = Agent(s, 0, 14, opts, topo, resend=4)
    b = Agent(s, 1, 14, opts, topo, resend=4)
    assert not np.array_equal(a.rng.random(4), b.rng.random(4))


def test_plot_protocol_history():
    import matplotlib.pyplot as plt

    from dpcopt.plotting.protocol import plot_protocol_history

    r = _distributed(PASSING)
    fig, ax = plt.subplots()
    try:
        assert plot_protocol_history(r, ax=ax) is ax
        line = ax.get_lines()[0]
        assert list(line.get_xdata()) == [h["round"] for h in r.extra["history"]]
        with pytest.raises(ValueError, match="no 'round'"):
            plot_protocol_history(dpcopt.solve(PASSING, method="dpc"), ax=ax)
    finally:
        plt.close(fig)


def test_disconnected_range_graph_falls_back_to_complete():
    s = Scenario(
        grid=GridMap.empty(9, 1),
        agents=(
            ScenarioAgent("a", (0, 0), (1, 0)),
            ScenarioAgent("b", (3, 0), (4, 0)),
            ScenarioAgent("c", (8, 0), (7, 0)),
        ),
        communication=(CommunicationWindow(0, None, ((0, 1),), 4.0),),  # c is out of range
    )
    topo = topology(s)
    assert topo.rule.startswith("complete") and topo.num_links == 3
