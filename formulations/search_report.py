"""What a ``milp`` search proved, as the front door's Outcome (a mixin of ``Search``)."""

from __future__ import annotations

from dpcopt.result import Outcome
from formulations.status import kind_of

__all__ = ["SearchReport"]


class SearchReport:
    """The outcome of :class:`formulations.search.Search` and its summary (a mixin).

    Examples
    --------
    >>> from formulations.search import Search
    >>> issubclass(Search, SearchReport)
    True
    """

    def _summary(self) -> str | None:
        """What the models did, in words that agree with the status (no raw status alone)."""
        n = len(self.records)
        if not n:
            if self.state == "optimal" and self.best_paths is not None:
                return "the start plan meets the proved bound: no model needed"
            return None
        kinds: dict[str, int] = {}
        for r in self.records:
            kind = kind_of(r["raw_status"])
            kinds[kind] = kinds.get(kind, 0) + 1
        parts = []
        if kinds.get("optimal"):
            parts.append(f"{kinds['optimal']} with a plan")
        if kinds.get("infeasible"):
            what = "empty" if self.state != "infeasible" else "infeasible"
            parts.append(f"{kinds['infeasible']} proved {what}")
        if kinds.get("limit"):
            parts.append(f"{kinds['limit']} stopped at the time limit")
        if kinds.get("error"):
            parts.append(f"{kinds['error']} with a solver error")
        text = f"{_plural(n, 'model')} solved ({', '.join(parts)})"
        if self.state == "optimal" and self.best_paths is not None:
            text += "; no plan costs less than this one"
        return text

    def outcome(self) -> Outcome:
        """The result of the search so far, as the front door expects it.

        Returns
        -------
        Outcome
            ``infeasible`` when a model without binding caps (or the pair bounds) proved
            that no plan exists; ``optimal`` with the incumbent when the search proved it;
            else ``feasible`` (a plan) or ``unknown`` (none), with the best proved bound
            and a message saying why the search stopped. ``extra`` holds the independent
            bound, one record per model solved, the solver time, and the pair data.

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from dpcopt.deadline import Deadline
        >>> from formulations.search import Search
        >>> from dpcopt.graph import time_expanded_graphs
        >>> from dpcopt.single import independent_paths
        >>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 0)),
        ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=4, separation=1.0)
        >>> paths, alone = independent_paths(s, time_expanded_graphs(s, 4))
        >>> search = Search(s, 4, alone, Deadline(None), 1e-7, "auto", False)
        >>> search.outcome().status  # before any strategy ran: no plan, no proof
        'unknown'
        >>> search.budget()
        >>> out = search.outcome()
        >>> out.status, out.lower_bound, out.extra["independent_bound"]
        ('optimal', 6.0, 4.0)
        """
        extra = {
            "independent_bound": self.floor,
            "models": self.records,
            "solve_time": round(self.solver_time, 6),
            **(
                {
                    "pair_models": self.pair_cache.solved,
                    "pair_time": round(self.pair_cache.solve_time, 6),
                    "pair_bounds": {f"{k}-{l}": b for (k, l), b in self.pair_bounds.items()},
                }
                if self.pair_cache is not None
                else {}
            ),
            **({"pair_dp": self.dp_pairs} if self.dp_pairs else {}),
            "joint": {**self.joint_stats, "time": round(self.joint_stats["time"], 6)},
            **({"model": self.last_model.sizes()} if self.last_model is not None else {}),
        }
        message = self._summary()
        if self.state == "infeasible":
            return Outcome(
                "infeasible", horizon=self.tau, message=_why_infeasible(message), extra=extra
            )
        has_plan = self.best_paths is not None
        lower = min(self.lower, self.best_cost) if has_plan else self.lower
        if self.state == "optimal" and has_plan:
            return Outcome("optimal", self.best_paths, self.best_cost, self.tau, message, extra)
        status = "feasible" if has_plan else "unknown"
        note = {"gap": "stopped at mip_gap", "limit": "time limit reached"}.get(
            self.state, "solver error"
        )
        message = f"{note}; {message}" if message else note
        return Outcome(status, self.best_paths, lower, self.tau, message, extra)


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'s' if n != 1 else ''}"


def _why_infeasible(raw: str | None) -> str:
    text = "no plan satisfies the separation and communication constraints at this horizon"
    return f"{text} ({raw})" if raw else text
