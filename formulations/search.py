"""The search of the ``milp`` method: which models to solve, and what they prove.

:class:`Search` keeps the incumbent (best plan) and the best proved lower
bound, and runs one of two strategies:

- ``direct``: one model on the horizon-pruned graphs.
- ``budget``: the possible total costs (:mod:`formulations.levels`) in
  increasing order. At a level, each *allocation* of extra cost to the
  agents gives a model in which every agent costs exactly its bound plus its
  extra (:mod:`formulations.budget` caps, and a total row); allocations that
  a pair of agents cannot meet are ruled out by two-agent models
  (:mod:`formulations.pairs`). Every plan's total is some level, so the first
  level with a plan is the optimum, and each level found empty raises the
  proved bound. When a level has too many allocations, one model capping
  every agent at a higher level covers all levels up to it at once.

Before any MILP, for up to :data:`formulations.search_steps.MAX_DP_AGENTS` agents, the joint DP of
the team (:mod:`formulations.joint_dp`) runs under growing budgets: it finds
the optimum, or proves every level up to its budget empty, and hands over
to the levels past its state cap. Each allocation is first put to the joint
feasibility search (:mod:`formulations.joint`). Both are exact; the steps
that need no full-team MILP live in :mod:`formulations.search_steps`, the
outcome in :mod:`formulations.search_report`.
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.deadline import TimeLimitReached
from dpcopt.graph import time_expanded_graphs
from formulations.highs import SolverRun, run_highs
from formulations.levels import Levels
from formulations.linear import LinearModel
from formulations.model import build_model
from formulations.pairs import MAX_PAIR_AGENTS, PairCache, interacting_pairs
from formulations.search_report import SearchReport
from formulations.search_steps import MAX_DP_AGENTS, SearchSteps

__all__ = ["Search", "MAX_SPLIT", "MAX_SPLIT_LEVELS"]

MAX_SPLIT = 16  # allocations of one level solved one by one; more: one model for the level
MAX_SPLIT_LEVELS = 6  # levels split into allocations before whole-level models take over
MAX_SPLIT_PAIRED = 400  # the same, when two-agent models prune the allocations (3-8 agents)
MAX_ENUMERATE = 20000  # allocations of one level worth listing at all


class Search(SearchSteps, SearchReport):
    """State of one ``milp`` call: the best plan, the best proved bound, the models solved.

    Run one strategy (:meth:`direct` or :meth:`budget`) once, then read :meth:`outcome`.
    ``state`` is ``"running"`` until the strategy ends it as ``"optimal"``, ``"gap"``,
    ``"infeasible"``, ``"limit"`` or ``"error"``.

    Parameters
    ----------
    scenario : Scenario
        The scenario to solve.
    tau : int
        The horizon in steps.
    alone : numpy.ndarray
        Shape ``(K,)``: each agent's cheapest cost alone at horizon ``tau`` (as
        :func:`dpcopt.single.independent_paths` gives it); their sum is the independent
        bound, proved from the start.
    deadline : Deadline
        The time limit of the whole search; every model gets only what remains.
    gap : float
        Relative gap ``(cost - bound) / |cost|`` at which the search stops (state
        ``"gap"``); also HiGHS' ``mip_gap`` for models that must be solved to optimality.
    interface : {"auto", "cvxpy", "highspy"}
        How HiGHS is called; ``"auto"`` is highspy. Under ``"cvxpy"`` no MIP start is
        passed.
    progress : bool
        A progress bar on stderr for each model.
    verbose : bool, default False
        HiGHS' raw log on stderr instead of the bar.

    Examples
    --------
    Two agents swapping ends of a 3-by-2 grid at separation 1: one must step aside, so the
    optimum is 6, not the independent bound 4.

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.deadline import Deadline
    >>> from dpcopt.graph import time_expanded_graphs
    >>> from dpcopt.single import independent_paths
    >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
    >>> paths, alone = independent_paths(s, time_expanded_graphs(s, 4))
    >>> search = Search(s, 4, alone, Deadline(None), 1e-7, "auto", False)
    >>> search.floor, search.offer(paths)  # the independent plan collides
    (4.0, False)
    >>> search.budget()
    >>> search.state, search.best_cost, search.lower
    ('optimal', 6.0, 6.0)
    """

    def __init__(
        self, scenario, tau, alone, deadline, gap, interface, progress, verbose=False
    ) -> None:
        self.scenario, self.tau, self.alone, self.deadline = scenario, tau, alone, deadline
        self.gap, self.interface, self.progress, self.verbose = gap, interface, progress, verbose
        self.timed = scenario.cost == "time"
        self.floor = float(alone.sum())  # the independent bound: always proved
        self.lower = self.floor
        self.best_paths: np.ndarray | None = None
        self.best_cost = math.inf
        self.records: list[dict] = []
        self.last_model: LinearModel | None = None
        self.solver_time = 0.0
        self.state = "running"  # -> optimal | gap | infeasible | limit | error
        self.raw = ""
        self.pair_cache: PairCache | None = None
        self.pair_bounds: dict[tuple[int, int], float] = {}
        self.dp_pairs: dict[str, int] = {}
        self.last_build = 0.0  # seconds the last model took to build
        self.use_joint = True  # allocations tried by the joint search before a MILP
        self.joint_stats = {"empty": 0, "plans": 0, "undecided": 0, "rejected": 0}
        self.joint_stats.update(time=0.0, peak_states=0, dp=[])
        self.graphs = None

    def offer(self, paths: np.ndarray) -> bool:
        """A start plan: kept as the incumbent if the project's validator accepts it.

        Parameters
        ----------
        paths : numpy.ndarray
            Shape ``(K, tau + 1, 2)``: cells ``(x, y)`` per agent and step, in the
            scenario's agent order.

        Returns
        -------
        bool
            Whether :func:`dpcopt.validate.validate_plan` accepts the plan at horizon
            ``tau``. An accepted plan becomes the incumbent only if it costs less than
            the current one.

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from dpcopt.deadline import Deadline
        >>> from dpcopt.graph import time_expanded_graphs
        >>> from dpcopt.single import independent_paths
        >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
        >>> paths, alone = independent_paths(s, time_expanded_graphs(s, 4))
        >>> search = Search(s, 4, alone, Deadline(None), 1e-7, "auto", False)
        >>> detour = paths.copy()
        >>> detour[1] = [(2, 0), (2, 1), (1, 1), (0, 1), (0, 0)]  # b goes round a
        >>> search.offer(paths), search.offer(detour), search.best_cost
        (False, True, 6.0)
        """
        from dpcopt.validate import validate_plan

        names = self.scenario.agent_names
        check = validate_plan(
            self.scenario, {n: paths[k].tolist() for k, n in enumerate(names)}, horizon=self.tau
        )
        if not check.valid:
            return False
        if check.cost < self.best_cost:
            self.best_cost, self.best_paths = float(check.cost), np.asarray(paths)
        return True

    def _outside(self, target: float) -> float:
        """A bound on every plan outside a model capped at ``target`` (they cost more)."""
        return math.floor(target + 1e-6) + 1.0 if self.timed else target

    def _round(self, bound: float) -> float:
        return float(math.ceil(bound - 1e-6)) if self.timed else bound

    def _solve(
        self, model: LinearModel, slack: float | None, *, any_plan: bool = False
    ) -> SolverRun:
        """Solve one model; with ``any_plan`` the first plan found is enough (it is optimal)."""
        start_x = None
        if self.best_paths is not None and self.interface != "cvxpy":
            try:
                start_x = model.start_vector(self.best_paths)
            except ValueError:  # the incumbent lies outside this capped model
                start_x = None
        # highspy unless cvxpy is asked for: it can be interrupted at the deadline
        interface = "highspy" if self.interface == "auto" else self.interface
        run = run_highs(
            model,
            integral=True,
            deadline=self.deadline,
            mip_gap=1.0 if any_plan else self.gap,
            start=start_x,
            interface=interface,
            progress=self.progress,
            verbose=self.verbose,
            label=f"milp {len(self.records) + 1}",
        )
        self.last_model, self.raw = model, run.raw_status
        self.solver_time += run.solve_time
        self.records.append(
            {
                "slack": slack,
                "interface": run.interface,
                "raw_status": run.raw_status,
                "objective": run.objective,
                "bound": run.bound,
                "solve_time": round(run.solve_time, 6),
                "nodes": run.nodes,
                "start": start_x is not None,
                **model.sizes(),
            }
        )
        if (
            run.x is not None
            and run.objective is not None
            and run.objective < self.best_cost - 1e-9
        ):
            self.best_cost, self.best_paths = run.objective, model.invert(run.x)
        return run

    def _settle(self, run: SolverRun, model: LinearModel, target: float) -> bool:
        """Fold one run into the bound; True when the search is over."""
        outside = self._outside(target) if model.binding else math.inf
        if run.kind == "infeasible":
            if not model.binding:
                self.state = "infeasible"
                return True
            self.lower = max(self.lower, outside)
        elif run.bound is not None and math.isfinite(run.bound):
            self.lower = max(self.lower, self._round(min(run.bound, outside)))
        if self.best_paths is not None:
            if self.best_cost <= self.lower + 1e-6 * max(1.0, abs(self.best_cost)):
                self.lower = min(self.lower, self.best_cost)
                self.state = "optimal"
                return True
            if (self.best_cost - self.lower) / max(abs(self.best_cost), 1e-12) <= self.gap:
                self.state = "gap"
                return True
        if run.kind in ("limit", "error"):
            self.state = run.kind
            return True
        if run.kind == "optimal" and not model.binding:
            self.state = "gap"  # optimal to HiGHS' tolerance on the full model
            return True
        return False

    def direct(self) -> None:
        """Solve one model on the horizon-pruned graphs (the ``direct`` strategy).

        Updates the incumbent, the bound and ``state``; when the deadline has already
        expired, no model is built and ``state`` becomes ``"limit"``.

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from dpcopt.deadline import Deadline
        >>> from dpcopt.graph import time_expanded_graphs
        >>> from dpcopt.single import independent_paths
        >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
        >>> paths, alone = independent_paths(s, time_expanded_graphs(s, 4))
        >>> search = Search(s, 4, alone, Deadline(None), 1e-7, "auto", False)
        >>> search.direct()
        >>> search.state, search.best_cost, len(search.records)
        ('optimal', 6.0, 1)
        """
        if self.deadline.expired():
            self.state = "limit"
            return
        model = self._build()
        if model is not None:
            self._settle(self._solve(model, None), model, math.inf)

    def _build(
        self, caps: np.ndarray | None = None, total: float | None = None
    ) -> LinearModel | None:
        """:func:`build_model` held to the deadline; None (state ``limit``) when it runs out."""
        try:
            model = build_model(
                self.scenario, self.tau, caps=caps, total=total, deadline=self.deadline
            )
        except TimeLimitReached:
            self.state = "limit"
            return None
        self.last_build = model.build_time
        return model

    def budget(self) -> None:
        """Visit the possible total costs in increasing order (see the module docstring).

        Updates the incumbent, the bound and ``state`` (never left ``"running"``). With 3 to
        :data:`~formulations.pairs.MAX_PAIR_AGENTS` agents, two-agent models prune the
        allocations (``pair_cache``).

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from dpcopt.deadline import Deadline
        >>> from dpcopt.graph import time_expanded_graphs
        >>> from dpcopt.single import independent_paths
        >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
        >>> paths, alone = independent_paths(s, time_expanded_graphs(s, 4))
        >>> search = Search(s, 4, alone, Deadline(None), 1e-7, "auto", False)
        >>> search.budget()
        >>> search.state, search.lower, search.dp_pairs
        ('optimal', 6.0, {'computed': 1, 'skipped': 0})
        """
        extras = self._extras()
        levels = Levels(extras)
        split_levels, max_split, max_levels = 0, MAX_SPLIT, MAX_SPLIT_LEVELS
        k_count = self.scenario.num_agents
        if 3 <= k_count <= MAX_PAIR_AGENTS:
            graphs = time_expanded_graphs(self.scenario, self.tau)
            self.pair_cache = PairCache(
                self.scenario, self.tau, self.alone, interacting_pairs(self.scenario, graphs)
            )
            # Pair models rule allocations out cheaply: split far more before giving up.
            max_levels = math.inf
        level = levels.after(-1.0)  # 0: the independent bound itself
        team = self._dp_pair_bounds()
        if math.isinf(team):  # some pair has no joint plan: nor has the team (no HiGHS)
            self.state = "infeasible"
            return
        if self.pair_bounds:
            if self.pair_cache is not None:
                max_split = MAX_SPLIT_PAIRED
            if team > 1e-7:  # start at the strongest bound: lower levels are proved empty
                level = levels.after(team - 1e-6)
        if self.use_joint and 2 <= k_count <= MAX_DP_AGENTS:
            proved = self._joint_budget(max(team, 0.0))
            if proved is None:  # the joint DP settled it (or the time ran out)
                return
            if level is not None and proved >= level - 1e-9:
                level = levels.after(proved)
        while level is not None:
            # Every plan costs at least floor + level: lower levels are settled.
            self.lower = max(self.lower, self._round(self.floor + level))
            if self.best_paths is not None and self.floor + level >= self.best_cost - 1e-7:
                self.lower = max(self.lower, self.best_cost)
                self.state = "optimal"  # no plan costs less than the incumbent
                return
            count = levels.count(level)
            if count > max_split and self.pair_cache is not None and not self.pair_bounds:
                # Many allocations: each pair's own optimum filters them, and may skip levels.
                team = self._pair_bounds(extras)
                if math.isinf(team):  # some pair has no plan at all: nor has the team
                    self.state = "infeasible"
                    return
                max_split = MAX_SPLIT_PAIRED
                if team > level + 1e-7:
                    level = levels.after(team - 1e-9)
                    continue
            allocations = None
            if split_levels < max_levels and count <= MAX_ENUMERATE:
                allocations = [e for e in levels.allocations(level) if self._meets_pairs(e)]
            if allocations is not None and len(allocations) <= max_split:
                split_levels += 1
                done = self._split(allocations, level)
                reached = level
            else:
                reached = self._whole_level(levels, level)
                done = reached is None
            if done or self.state != "running":
                return
            level = levels.after(reached)
        # every level is infeasible: there is no plan at this horizon
        self.state = "infeasible" if self.best_paths is None else "optimal"

    def _no_time_to_build(self) -> bool:
        """Model building cannot be interrupted: do not start one the deadline cannot hold."""
        left = self.deadline.remaining()
        return left is not None and left < self.last_build

    def _split(self, allocations: list[tuple[float, ...]], level: float) -> bool:
        """One model per allocation of ``level``; True when a plan (then optimal) is found."""
        for extra in allocations:
            if self.deadline.expired():
                self.state = "limit"
                return True
            if len(allocations) > 1 and self.pair_cache is not None:
                if self.pair_cache.rules_out(extra, self.deadline):
                    continue
            if self._no_time_to_build():
                self.state = "limit"
                return True
            caps = self.alone + np.array(extra)
            verdict = self._joint(caps)
            if verdict is False:  # no plan at these costs: the allocation is empty
                continue
            if verdict is True:  # a validated plan at floor + level, and lower levels are empty
                self.lower = max(self.lower, min(self.best_cost, self.floor + level))
                self.state = "optimal" if self.best_cost <= self.lower + 1e-6 else "gap"
                return True
            model = self._build(caps, self.floor + level)
            if model is None:
                return True
            run = self._solve(model, level, any_plan=True)
            if run.kind == "optimal" and run.x is not None:
                # Lower levels are empty, so this plan costs exactly floor + level.
                self.lower = max(self.lower, min(self.best_cost, self.floor + level))
                self.state = "optimal" if self.best_cost <= self.lower + 1e-6 else "gap"
                return True
            if run.kind != "infeasible":
                self.state = "limit" if run.kind == "limit" else "error"
                return True
        return False

    def _whole_level(self, levels: Levels, level: float) -> float | None:
        """One model holding every plan up to a level at least twice ``level``.

        Returns the level covered (all plans up to it are absent), or ``None``
        when the search is over.
        """
        if self.deadline.expired() or self._no_time_to_build():
            self.state = "limit"
            return None
        top = max(level * 2.0, level + (1.0 if self.timed else 2.0))
        if self.best_paths is not None:
            top = min(top, self.best_cost - self.floor)
        top = max(top, level)
        caps = self.alone + top
        model = self._build(caps)
        if model is not None and model.binding:
            model = self._build(caps, self.floor + top)
        if model is None:
            return None
        run = self._solve(model, top)  # without caps that bind, this is the full model
        if run.kind == "optimal" and run.x is not None:
            bound = run.bound if run.bound is not None else run.objective
            self.lower = max(self.lower, self._round(bound))
            self.state = (
                "optimal" if self.best_cost <= self.lower + 1e-6 * max(1, self.best_cost) else "gap"
            )
            return None
        if run.kind == "infeasible":
            if not model.binding:
                self.state = "infeasible"
                return None
            self.lower = max(self.lower, self._outside(self.floor + top))
            return top
        if run.bound is not None and math.isfinite(run.bound):
            self.lower = max(
                self.lower, self._round(min(run.bound, self._outside(self.floor + top)))
            )
        self.state = "limit" if run.kind == "limit" else "error"
        return None
