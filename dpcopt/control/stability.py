"""The stability of a scenario's controller in one call: :func:`analyze_scenario`.

:mod:`dpcopt.formation` analyses a topology; this module turns a scenario
into what it analyses, the way the controller reads it. It lives here, not
in :mod:`dpcopt.formation`, because the ``control:`` section is read by
:func:`dpcopt.control.config_from_scenario` and the model layer may not
import the methods layer. ``dpcopt stability SCENARIO`` calls it.

- with a ``control:`` section: its topology in any form (an adjacency, a
  schedule of modes, a range topology by its links at the start positions),
  its pinning and its ``gamma``. The pinning is the controller's for the run
  asked about: without a plan the leader's; with ``plan=`` (what
  ``dpcopt simulate --plan`` tracks) the one :func:`config_from_scenario`
  gives for that plan, so with ``plan.followers: paths`` every agent's;
- without one: the communication pairs (undirected), or the ``schedule`` of
  them as a switching topology; no pinning.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from dpcopt.control.links import RangeTopology
from dpcopt.control.parse import config_from_scenario
from dpcopt.errors import InputError
from dpcopt.formation.spectrum import NumericMethod
from dpcopt.formation.stability import StabilityReport, analyze
from dpcopt.formation.switching import SwitchingStabilityReport, analyze_switching
from dpcopt.formation.topology import (
    SwitchingTopology,
    Topology,
    switching_topology_from_scenario,
    topology_from_scenario,
)
from dpcopt.scenario import Scenario

__all__ = ["ScenarioLoop", "analyze_scenario", "scenario_loop"]


@dataclass(frozen=True)
class ScenarioLoop:
    """What a scenario's controller runs, ready for :func:`dpcopt.formation.analyze`.

    Attributes
    ----------
    topology : Topology or SwitchingTopology
        A fixed graph, or one per window of time.
    gamma : float or None
        The gain asked for, else ``control.gamma`` when the section sets it,
        else None (the analysis picks its default).
    pinning : numpy.ndarray or None
        Pinning gains ``b_k`` of the run analysed, None when no agent is pinned.
    source : str
        Where the topology came from, as ``dpcopt stability`` prints it.
    pinning_source : str, optional
        Who is pinned and why, as ``dpcopt stability`` prints it.
    note : str or None, optional
        A warning that the controller runs another pinned loop in another
        run (a scenario with ``plan.followers: paths`` analysed without a plan).

    Examples
    --------
    >>> from dpcopt.formation import Topology
    >>> loop = ScenarioLoop(Topology.complete(("a", "b")), 1.0, None, "given")
    >>> loop.analyze().stable
    True
    """

    topology: Topology | SwitchingTopology
    gamma: float | None
    pinning: np.ndarray | None
    source: str
    pinning_source: str = "none"
    note: str | None = None

    def analyze(
        self, *, beta: float = 0.0, numeric: NumericMethod = "auto"
    ) -> StabilityReport | SwitchingStabilityReport:
        """:func:`~dpcopt.formation.analyze`, or :func:`~dpcopt.formation.analyze_switching`
        for a switching topology, at this loop's gain and pinning.

        Parameters
        ----------
        beta : float, optional
            Absolute damping.
        numeric : {"auto", "gamma-matrix", "sigma-formula"}, optional
            How the numeric threshold is computed.

        Returns
        -------
        StabilityReport or SwitchingStabilityReport
        """
        options = {"gamma": self.gamma, "beta": beta, "pinning": self.pinning, "numeric": numeric}
        if isinstance(self.topology, SwitchingTopology):
            return analyze_switching(self.topology, **options)
        return analyze(self.topology, **options)


def _pinning_source(pinning: np.ndarray, leader: str, followers: str | None) -> str:
    """Who ``pinning`` pins; ``followers`` is ``plan.followers`` with a plan, else None."""
    if not np.any(pinning > 0):
        return "none (control.pinning is 0)"
    if followers == "paths":
        return "every agent, to its own planned path (a plan with control.plan.followers: paths)"
    return f"the leader {leader} only" + (
        "" if followers is None else " (a plan, followers: offsets)"
    )


def scenario_loop(
    scenario: Scenario,
    *,
    gamma: float | None = None,
    plan: Mapping[str, np.ndarray] | None = None,
) -> ScenarioLoop:
    """The topology, gain and pinning of ``scenario``'s controller (see the module).

    Parameters
    ----------
    scenario : Scenario
        With or without a ``control:`` section.
    gamma : float, optional
        The gain; default ``control.gamma`` when the section sets it, else None.
    plan : mapping of agent name to (tau + 1, 2) cells, optional
        From :func:`dpcopt.plan_io.read_plan`: analyse the loop
        ``dpcopt simulate --plan`` runs with it, pinned as
        :func:`dpcopt.control.config_from_scenario` pins it for that plan.
        Needs a ``control:`` section.

    Returns
    -------
    ScenarioLoop

    Raises
    ------
    dpcopt.errors.InputError
        A ``control:`` section the controller rejects (read by its own parser),
        a plan the controller rejects, or a plan for a scenario without one.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (3, 0), (2, 0))), communication=(CommunicationWindow(0, None, ((0, 1),), 3.0),))
    >>> loop = scenario_loop(s, gamma=2.0)
    >>> loop.source, loop.gamma, loop.pinning is None
    ('communication pairs', 2.0, True)
    """
    if scenario.control is None:
        if plan is not None:
            raise InputError(
                "a plan is tracked only by a control: section, and this scenario has none",
                file=scenario.source,
                key="control",
            )
        if scenario.is_scheduled:
            return ScenarioLoop(switching_topology_from_scenario(scenario), gamma, None, "schedule")
        return ScenarioLoop(topology_from_scenario(scenario), gamma, None, "communication pairs")
    cfg = config_from_scenario(scenario, plan=plan)
    topology = cfg.topology
    source = "control.topology"
    if isinstance(topology, RangeTopology):
        # a range topology has no fixed graph: analyse its links where the agents start
        topology = Topology(cfg.names, topology.adjacency(cfg.position))
        source = "control.topology range, links at the start positions"
    if gamma is None and "gamma" in scenario.control:
        gamma = float(cfg.gamma)
    pinning = np.asarray(cfg.pinning, dtype=float)
    leader = cfg.names[cfg.leader]
    followers = None if plan is None else cfg.parameters["plan"]["followers"]
    note = None
    # the section is valid by now (its parser accepted it), so its key can be read as written
    if plan is None and (scenario.control.get("plan") or {}).get("followers") == "paths":
        note = (
            "control.plan.followers is paths: with a plan (dpcopt simulate --plan) every agent "
            "is pinned to its own path, another loop; pass --plan PLAN.json to analyse that one"
        )
    return ScenarioLoop(
        topology,
        gamma,
        pinning if np.any(pinning > 0) else None,
        source,
        _pinning_source(pinning, leader, followers),
        note,
    )


def analyze_scenario(
    scenario: Scenario,
    *,
    gamma: float | None = None,
    beta: float = 0.0,
    numeric: NumericMethod = "auto",
    plan: Mapping[str, np.ndarray] | None = None,
) -> StabilityReport | SwitchingStabilityReport:
    """The stability report ``dpcopt stability SCENARIO`` prints, from Python.

    Parameters
    ----------
    scenario : Scenario
        With or without a ``control:`` section (see the module for what is read).
    gamma : float, optional
        The gain; default ``control.gamma``, else the analysis's default.
    beta : float, optional
        Absolute damping.
    numeric : {"auto", "gamma-matrix", "sigma-formula"}, optional
        How the numeric threshold is computed.
    plan : mapping of agent name to (tau + 1, 2) cells, optional
        Analyse the loop the controller runs with this plan (see :func:`scenario_loop`).

    Returns
    -------
    StabilityReport or SwitchingStabilityReport
        The latter for a scheduled topology; ``.plot()`` draws either.

    Raises
    ------
    dpcopt.errors.InputError
        A ``control:`` section or a plan the controller rejects.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (3, 0), (2, 0))), communication=(CommunicationWindow(0, None, ((0, 1),), 3.0),))
    >>> analyze_scenario(s, gamma=2.0).stable
    True
    """
    return scenario_loop(scenario, gamma=gamma, plan=plan).analyze(beta=beta, numeric=numeric)
