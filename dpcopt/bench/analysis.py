"""The numbers of a sweep's report, computed from its results table (pandas only, no plotting).

Definitions (docs/bench.md):

- a row is *solved* when its status is ``optimal`` or ``feasible`` and the
  validator accepted its plan (``valid``);
- methods are compared on the same instances only: the scenarios that have a
  row for every method label in the table;
- the *virtual best bound* of a scenario is the largest ``lower_bound`` any row
  proved for it (any method, any seed); a solved row's ``gap_vbb`` is
  ``(cost - vbb) / cost`` (0 when the cost is 0);
- the performance profile (Dolan and More, 2002) of a method on a measure
  (``cost`` or ``solve_time``) is, for each ratio tau >= 1, the fraction of
  instances on which its measure is within tau of the best method's; an
  instance it did not solve counts as infinitely far. Per (scenario, method),
  the measure is the best cost, and the median solve time, of its solved seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = [
    "prepare",
    "headline",
    "per_map",
    "success_by_agents",
    "runtime_by_agents",
    "profile",
    "baseline_ratios",
]

SUCCESS = ("optimal", "feasible")


def prepare(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of the common instances, with ``solved``, ``vbb`` and ``gap_vbb`` columns.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table (:func:`dpcopt.bench.results.read_results`); it needs at
        least the columns ``scenario``, ``method``, ``status``, ``valid``,
        ``cost`` and ``lower_bound``. It is not modified.

    Returns
    -------
    pandas.DataFrame
        A copy holding only the rows of the scenarios that have a row for every
        method label, with three more columns: ``solved`` (bool), ``vbb`` (the
        largest ``lower_bound`` of the scenario, NaN when none was proved) and
        ``gap_vbb`` (``(cost - vbb) / cost`` for solved rows, 0 when the cost
        is 0, NaN otherwise).

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> raw = pd.concat([raw, raw.iloc[[0]].assign(scenario="s3")])  # only method a ran s3
    >>> df = prepare(raw)
    >>> sorted(df["scenario"].unique())
    ['s1', 's2']
    >>> df["solved"].tolist()
    [True, True, True, False]
    >>> [round(g, 3) for g in df["gap_vbb"].dropna()]
    [0.0, 0.167, 0.0]
    """
    df = df.copy()
    methods = df["method"].unique()
    present = df.groupby("scenario")["method"].nunique()
    common = present[present == len(methods)].index
    df = df[df["scenario"].isin(common)].copy()
    df["solved"] = df["status"].isin(SUCCESS) & (df["valid"] == True)  # noqa: E712 (nullable)
    df["vbb"] = df.groupby("scenario")["lower_bound"].transform("max")
    cost = df["cost"].where(df["solved"])
    gap = (cost - df["vbb"]) / cost
    gap = gap.mask(gap.abs() < 1e-12, 0.0)  # the same number summed in another order
    df["gap_vbb"] = gap.where(cost != 0, 0.0).where(df["solved"] & df["vbb"].notna())
    return df


def headline(df: pd.DataFrame) -> pd.DataFrame:
    """One line per method: tasks, solved, success rate, optimal, gaps to the virtual best bound, time.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`prepare` (it needs the ``solved`` and
        ``gap_vbb`` columns).

    Returns
    -------
    pandas.DataFrame
        Indexed by method label, with the columns ``tasks``, ``solved``,
        ``success_rate``, ``optimal``, ``errors`` (rows ``error`` or
        ``timeout``), ``median_gap_vbb``, ``mean_gap_vbb``,
        ``median_solve_time`` and ``best_cost_share`` (the cost profile at
        tau = 1, see :func:`profile`).

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> h = headline(prepare(raw))
    >>> h["solved"].to_dict(), h["errors"].to_dict()
    ({'a': 2, 'b': 1}, {'a': 0, 'b': 1})
    >>> h["best_cost_share"].to_dict()
    {'a': 1.0, 'b': 0.0}
    """
    g = df.groupby("method")
    out = pd.DataFrame(
        {
            "tasks": g.size(),
            "solved": g["solved"].sum().astype(int),
            "success_rate": g["solved"].mean(),
            "optimal": g["status"].apply(lambda s: int((s == "optimal").sum())),
            "errors": g["status"].apply(lambda s: int(s.isin(["error", "timeout"]).sum())),
            "median_gap_vbb": g["gap_vbb"].median(),
            "mean_gap_vbb": g["gap_vbb"].mean(),
            "median_solve_time": g["solve_time"].median(),
        }
    )
    best = profile(df, "cost")
    out["best_cost_share"] = best.loc[best["tau"] == 1.0].set_index("method")["fraction"]
    return out


def per_map(df: pd.DataFrame) -> pd.DataFrame:
    """Per (map, method): tasks, success rate, median gap to the virtual best bound, median time.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`prepare` (it needs the ``solved`` and
        ``gap_vbb`` columns).

    Returns
    -------
    pandas.DataFrame
        Indexed by (``map``, ``method``), with the columns ``tasks``,
        ``success_rate``, ``median_gap_vbb`` and ``median_solve_time`` (over
        all its rows, solved or not).

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> per_map(prepare(raw))["success_rate"].to_dict()
    {('m', 'a'): 1.0, ('m', 'b'): 0.5}
    """
    g = df.groupby(["map", "method"])
    return pd.DataFrame(
        {
            "tasks": g.size(),
            "success_rate": g["solved"].mean(),
            "median_gap_vbb": g["gap_vbb"].median(),
            "median_solve_time": g["solve_time"].median(),
        }
    )


def success_by_agents(df: pd.DataFrame) -> pd.DataFrame:
    """Success rate per (map, method, agents).

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`prepare` (it needs the ``solved`` and
        ``gap_vbb`` columns).

    Returns
    -------
    pandas.DataFrame
        The columns ``map``, ``method``, ``agents`` and ``success_rate`` (the
        fraction of solved rows), one row per group.

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> success_by_agents(prepare(raw))["success_rate"].tolist()
    [1.0, 1.0, 1.0, 0.0]
    """
    return (
        df.groupby(["map", "method", "agents"])["solved"]
        .mean()
        .rename("success_rate")
        .reset_index()
    )


def runtime_by_agents(df: pd.DataFrame) -> pd.DataFrame:
    """Median solve time of the solved rows per (method, agents).

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`prepare` (it needs the ``solved`` and
        ``gap_vbb`` columns).

    Returns
    -------
    pandas.DataFrame
        The columns ``method``, ``agents`` and ``median_solve_time``; a group
        without a solved row has no line.

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> runtime_by_agents(prepare(raw)).values.tolist()
    [['a', 2, 1.0], ['a', 3, 2.0], ['b', 2, 0.5]]
    """
    s = df[df["solved"]]
    return (
        s.groupby(["method", "agents"])["solve_time"]
        .median()
        .rename("median_solve_time")
        .reset_index()
    )


def _per_instance(df: pd.DataFrame, measure: str) -> pd.DataFrame:
    solved = df[df["solved"]]
    agg = "min" if measure == "cost" else "median"
    table = solved.groupby(["scenario", "method"])[measure].agg(agg).unstack("method")
    scenarios = df["scenario"].unique()
    methods = sorted(df["method"].unique())
    return table.reindex(index=scenarios, columns=methods)


def profile(
    df: pd.DataFrame, measure: str = "cost", taus: np.ndarray | None = None
) -> pd.DataFrame:
    """The Dolan-More profile: columns method, tau, fraction (of the common instances).

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`prepare` (it needs the ``solved`` and
        ``gap_vbb`` columns).
    measure : {"cost", "solve_time"}
        The column compared. Per (scenario, method) it is the best cost, or the
        median solve time, of the solved seeds.
    taus : numpy.ndarray, optional
        The ratios tau at which to evaluate the profile. Default: 1, every
        finite ratio that occurs and 50 points from 1 to a little beyond the
        largest finite ratio (at least 2).

    Returns
    -------
    pandas.DataFrame
        The columns ``method``, ``tau`` and ``fraction``: for each method and
        tau, the fraction of instances on which the method's measure is within
        a factor tau of the best method's (an instance it did not solve never
        counts).

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> prof = profile(prepare(raw), "cost", taus=[1.0, 1.2])
    >>> prof.values.tolist()
    [['a', 1.0, 1.0], ['a', 1.2, 1.0], ['b', 1.0, 0.0], ['b', 1.2, 0.5]]
    """
    table = _per_instance(df, measure)
    best = table.min(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = table.div(best.where(best > 0), axis=0)
    # A best measure of 0: the methods that reach it have ratio 1, the others infinity.
    zero = best == 0
    ratio.loc[zero] = np.where(table.loc[zero] == 0, 1.0, np.inf)
    ratio = ratio.fillna(np.inf)
    finite = ratio.to_numpy()[np.isfinite(ratio.to_numpy())]
    top = max(2.0, float(finite.max()) * 1.05) if finite.size else 2.0
    if taus is None:
        taus = np.unique(np.concatenate([[1.0], np.sort(finite), np.linspace(1.0, top, 50)]))
    n = max(1, len(ratio))
    rows = []
    for m in ratio.columns:
        r = ratio[m].to_numpy()
        for tau in taus:
            rows.append((m, float(tau), float((r <= tau * (1 + 1e-12)).sum()) / n))
    return pd.DataFrame(rows, columns=["method", "tau", "fraction"])


def baseline_ratios(df: pd.DataFrame, baseline: str) -> pd.DataFrame:
    """Per method: on the instances both it and ``baseline`` solved, median cost and time ratios.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`prepare` (it needs the ``solved`` and
        ``gap_vbb`` columns).
    baseline : str
        The method label the others are divided by.

    Returns
    -------
    pandas.DataFrame
        Indexed by method label (the baseline included), with the columns
        ``instances`` (solved by both), ``median_cost_ratio`` and
        ``median_time_ratio`` (NaN when there is no such instance).

    Raises
    ------
    KeyError
        ``baseline`` is not a method label of the table.

    Examples
    --------
    >>> import pandas as pd
    >>> raw = pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]})
    >>> baseline_ratios(prepare(raw), "a").values.tolist()
    [[2.0, 1.0, 1.0], [1.0, 1.2, 0.5]]
    """
    cost = _per_instance(df, "cost")
    time = _per_instance(df, "solve_time")
    if baseline not in cost.columns:
        raise KeyError(baseline)
    rows = []
    for m in cost.columns:
        both = cost[m].notna() & cost[baseline].notna()
        c = (cost[m][both] / cost[baseline][both]).replace([np.inf], np.nan)
        t = (time[m][both] / time[baseline][both]).replace([np.inf], np.nan)
        rows.append((m, int(both.sum()), _median(c), _median(t)))
    return pd.DataFrame(
        rows, columns=["method", "instances", "median_cost_ratio", "median_time_ratio"]
    ).set_index("method")


def _median(s: pd.Series) -> float:
    s = s.dropna()
    return float(s.median()) if len(s) else math.nan
