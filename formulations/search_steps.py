"""The steps of the ``budget`` search that need no full-team MILP (a mixin of ``Search``).

- pair bounds: each conflicting pair's exact extra cost by the pair DP
  (:mod:`dpcopt.bounds.pair`) or by two-agent models
  (:mod:`formulations.pairs`), and the team bound they imply;
- the joint DP of the team under growing budgets (:mod:`formulations.joint_dp`):
  for a few tightly coupled agents it finds the optimum, or proves levels
  empty, long before a MILP would;
- the joint feasibility search of one allocation (:mod:`formulations.joint`).

They read and update the state of :class:`formulations.search.Search`
(``lower``, the incumbent, ``state``), which inherits them.
"""

from __future__ import annotations

import math
import time

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import time_expanded_graphs
from dpcopt.paths import cheapest_path
from formulations.joint import joint_feasible
from formulations.joint_dp import joint_optimum
from formulations.levels import agent_extras
from formulations.pairs import team_bound

__all__ = ["SearchSteps", "DP_SHARE", "MAX_DP_AGENTS"]

MAX_DP_AGENTS = 6  # the joint searches up to this many agents (past their state caps: MILPs)
DP_SHARE = 0.75  # of the time left, at most, for one run of the joint DP
JOINT_STRIKES = 2  # undecided joint feasibility searches before the MILPs alone go on
INCUMBENT_MARGIN = 1e-6  # below the incumbent's cost: what the DP must beat (costs exact to 1e-9)


class SearchSteps:
    """Pair bounds and joint searches of :class:`formulations.search.Search` (a mixin).

    Examples
    --------
    >>> from formulations.search import Search
    >>> issubclass(Search, SearchSteps)
    True
    """

    def _pair_bounds(self, extras: list[np.ndarray]) -> float:
        """Each interacting pair's own optimum, and the team bound they imply (a level)."""
        cache = self.pair_cache
        top = (self.best_cost - self.floor) if self.best_paths is not None else math.inf
        for k, l in cache.pairs:
            if self.deadline.expired():
                break
            self.pair_bounds[k, l] = cache.pair_bound(
                k, l, (extras[k], extras[l]), top, self.deadline
            )
        if any(math.isinf(b) for b in self.pair_bounds.values()):
            return math.inf
        return team_bound(len(extras), self.pair_bounds)

    def _dp_pair_bounds(self) -> float:
        """Each conflicting pair's exact extra cost by the pair DP, and the team bound they imply.

        Pairs whose own cheapest paths do not conflict have extra 0 exactly,
        so this is every pair's optimum (skipped pairs bound nothing).
        """
        from dpcopt.bounds import pair_bounds

        graphs = time_expanded_graphs(self.scenario, self.tau)
        cells = np.stack(
            [g.graph.cells[cheapest_path(g, self.scenario.cost).nodes] for g in graphs]
        )
        deltas, skipped = pair_bounds(
            self.scenario, graphs, self.alone, cells, deadline=self.deadline
        )
        self.dp_pairs = {"computed": len(deltas), "skipped": skipped}
        if any(math.isinf(d) for d in deltas.values()):
            return math.inf
        self.pair_bounds.update({p: d for p, d in deltas.items() if d > 1e-9})
        team = team_bound(self.scenario.num_agents, self.pair_bounds)
        self.lower = max(self.lower, self._round(self.floor + team))
        return team

    def _meets_pairs(self, extra: tuple[float, ...]) -> bool:
        return all(extra[k] + extra[l] >= b - 1e-7 for (k, l), b in self.pair_bounds.items())

    def _joint(self, caps: np.ndarray) -> bool | None:
        """The joint search on one allocation (:mod:`formulations.joint`); None: undecided.

        A plan it finds becomes the incumbent only through :meth:`offer` (the
        validator); a plan the validator rejects leaves the question to the MILP.
        Only for up to ``MAX_DP_AGENTS`` agents, and no more once it has been
        undecided :data:`JOINT_STRIKES` times (its states outgrow it on this scenario).
        """
        stats = self.joint_stats
        if (
            not self.use_joint
            or self.scenario.num_agents > MAX_DP_AGENTS
            or stats["undecided"] >= JOINT_STRIKES
        ):
            return None
        started = time.perf_counter()
        out = joint_feasible(self.scenario, self._graphs(), caps, deadline=self.deadline)
        stats["time"] = stats["time"] + time.perf_counter() - started
        stats["peak_states"] = max(stats["peak_states"], out.states)
        if out.verdict is None:
            stats["undecided"] += 1
            return None
        if out.verdict is False:
            stats["empty"] += 1
            return False
        if not self.offer(out.paths):
            stats["rejected"] += 1
            return None
        stats["plans"] += 1
        return True

    def _joint_budget(self, team: float) -> float | None:
        """The joint DP (:mod:`formulations.joint_dp`) under growing budgets.

        Starts one step above the pair bound ``team`` (a level) and grows by half each
        time nothing is found, up to the incumbent's cost; each run gets at most
        :data:`DP_SHARE` of the time left. Returns the largest level
        proved empty (the search goes on above it), or None when the search is over:
        the DP found the optimum (``state`` ``"optimal"``) or the time ran out.
        """
        step = 1.0 if self.timed else 2.0 - math.sqrt(2.0)
        lam, proved = team + max(step, 0.5 * team), team
        while True:
            budget = self.floor + lam
            if self.best_paths is not None and budget >= self.best_cost - INCUMBENT_MARGIN:
                # Only plans cheaper than the incumbent matter: states that tie it are dropped
                # (often most of them), and nothing found proves the incumbent optimal.
                lam = self.best_cost - self.floor
                budget = self.best_cost - INCUMBENT_MARGIN
            started = time.perf_counter()
            left = self.deadline.remaining()
            # A share of what is left, so that the level search still has time if the DP stalls.
            share = Deadline(None if left is None else DP_SHARE * left)
            out = joint_optimum(self.scenario, self._graphs(), self.alone, budget, deadline=share)
            self.joint_stats["dp"].append(
                {
                    "budget": round(budget, 6),
                    "cost": out.cost,
                    "states": out.states,
                    "seconds": round(time.perf_counter() - started, 3),
                }
            )
            if out.cost is None:
                if self.deadline.expired():  # (the DP's own share running out is not the end)
                    self.state = "limit"
                    return None
                return proved  # too many joint states: the level search takes over
            if math.isfinite(out.cost) and self.offer(out.paths):
                self.lower = max(self.lower, min(self.best_cost, out.cost))
                self.state = "optimal"  # the least cost of every plan within the budget
                return None
            if math.isfinite(out.cost):  # the validator rejected the plan: trust the MILP
                return proved
            if self.best_paths is not None and budget >= self.best_cost - 2 * INCUMBENT_MARGIN:
                self.lower = max(self.lower, self.best_cost)
                self.state = "optimal"  # no plan is cheaper than the incumbent
                return None
            if lam >= self._largest_extra():  # the budget held every plan: there is none
                self.state = "infeasible"
                return None
            proved = lam  # every plan costs more than floor + lam
            self.lower = max(self.lower, self._outside(self.floor + lam))
            lam = lam + max(step, 0.5 * lam)

    def _largest_extra(self) -> float:
        """An extra over the independent bound that no plan exceeds (every agent moves always)."""
        per_step = 1.0 if self.timed else math.sqrt(2.0)
        return self.tau * per_step * self.scenario.num_agents - self.floor

    def _graphs(self) -> tuple:
        if self.graphs is None:
            self.graphs = time_expanded_graphs(self.scenario, self.tau)
        return self.graphs

    def _extras(self) -> list[np.ndarray]:
        s = self.scenario
        limit = (self.best_cost - self.floor) if self.best_paths is not None else math.inf
        top = self.tau * (math.sqrt(2.0) if s.cost == "distance" else 1.0)
        return [
            agent_extras(
                s.cost,
                s.moves,
                (a.goal[0] - a.start[0], a.goal[1] - a.start[1]),
                bound=float(self.alone[k]),
                horizon=self.tau,
                limit=min(limit, top),
            )
            for k, a in enumerate(s.agents)
        ]
