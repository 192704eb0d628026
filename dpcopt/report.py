"""Write a sweep's report: ``report.md``, ``report.html`` and PNG figures (a face).

The numbers come from :mod:`dpcopt.bench.analysis`, the figures from
:mod:`dpcopt.plotting.report`; matplotlib's backend is the caller's business
(the CLI selects Agg).
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import pandas as pd

from dpcopt.bench.analysis import baseline_ratios, headline, per_map, prepare
from dpcopt.bench.results import read_results
from dpcopt.errors import InputError

__all__ = ["write_report", "FIGURES"]

FIGURES = {
    "success.png": ("plot_success", {}),
    "gaps.png": ("plot_gap_distribution", {}),
    "runtime.png": ("plot_runtime", {}),
    "profile-cost.png": ("plot_profile", {"measure": "cost"}),
    "profile-time.png": ("plot_profile", {"measure": "solve_time"}),
}


def write_report(
    sweep_dir: str | Path, out_dir: str | Path, *, baseline: str | None = None
) -> dict:
    """Read ``sweep_dir/results``, write the report into ``out_dir``; return its tables.

    Parameters
    ----------
    sweep_dir : path
        The sweep's folder (or its ``results`` folder), as :func:`dpcopt.bench.read_results` reads it.
    out_dir : path
        Where ``report.md``, ``report.html`` and the PNG figures of
        :data:`FIGURES` go (created if missing; files of the same names are
        replaced).
    baseline : str, optional
        A method label: adds the table of cost and time ratios to it
        (:func:`dpcopt.bench.analysis.baseline_ratios`).

    Returns
    -------
    dict of str to pandas.DataFrame
        ``headline`` and ``per_map`` (:mod:`dpcopt.bench.analysis`), and
        ``baseline`` when one was given; computed on the common instances.

    Raises
    ------
    InputError
        No results, or a ``baseline`` that is not a method of the table.

    Examples
    --------
    >>> import tempfile
    >>> write_report(tempfile.mkdtemp(), tempfile.mkdtemp())
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: DIR: no results to report (run dpcopt bench first) (got '...')
    """
    import matplotlib.pyplot as plt

    from dpcopt.plotting import report as figures

    raw = read_results(sweep_dir)
    if raw.empty:
        raise InputError(
            "no results to report (run dpcopt bench first)", key="DIR", value=str(sweep_dir)
        )
    df = prepare(raw)
    if baseline is not None and baseline not in set(raw["method"]):
        raise InputError(
            f"not a method of these results (expected one of {', '.join(sorted(set(raw['method'])))})",
            key="--baseline",
            value=baseline,
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables = {"headline": headline(df), "per_map": per_map(df)}
    if baseline is not None:
        tables["baseline"] = baseline_ratios(df, baseline)
    for name, (func, kw) in FIGURES.items():
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        getattr(figures, func)(df, ax=ax, **kw)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
    suites = ", ".join(sorted(raw["suite"].unique()))
    intro = (
        f"{len(raw)} rows ({len(df)} on the {df['scenario'].nunique()} scenarios every method ran),"
        f" {raw['method'].nunique()} methods, {raw['map'].nunique()} maps; suite {suites}."
    )
    (out / "report.md").write_text(_markdown(tables, intro, baseline), encoding="utf-8")
    (out / "report.html").write_text(_html(tables, intro, baseline), encoding="utf-8")
    return tables


_TITLES = {
    "headline": "Headline (per method)",
    "per_map": "Per map",
    "baseline": "Ratios to the baseline {b} (instances both solved)",
}
_NOTE = (
    "Solved: status optimal or feasible and a valid plan. vbb: the best lower bound any task proved"
    " for the scenario; gap_vbb = (cost - vbb) / cost. best_cost_share: the fraction of instances on"
    " which the method has the best cost (the cost profile at tau = 1)."
)


def _fmt(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "–"
        return f"{v:.4g}"
    return str(v)


def _md_table(t: pd.DataFrame) -> str:
    t = t.reset_index()
    head = "| " + " | ".join(map(str, t.columns)) + " |"
    sep = "|" + "---|" * len(t.columns)
    body = ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in t.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def _markdown(tables: dict, intro: str, baseline: str | None) -> str:
    parts = ["# Benchmark report", "", intro, "", _NOTE, ""]
    for name, t in tables.items():
        parts += [f"## {_TITLES[name].format(b=baseline)}", "", _md_table(t), ""]
    parts += ["## Figures", ""]
    parts += [f"![{name}]({name})" for name in FIGURES]
    return "\n".join(parts) + "\n"


def _html(tables: dict, intro: str, baseline: str | None) -> str:
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>Benchmark report</title>",
        "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}</style>",
        "</head><body><h1>Benchmark report</h1>",
        f"<p>{html.escape(intro)}</p><p>{html.escape(_NOTE)}</p>",
    ]
    for name, t in tables.items():
        parts.append(f"<h2>{html.escape(_TITLES[name].format(b=baseline))}</h2>")
        parts.append(
            t.reset_index().to_html(index=False, float_format=lambda v: f"{v:.4g}", na_rep="–")
        )
    parts.append("<h2>Figures</h2>")
    parts += [f"<p><img src='{name}' alt='{name}'></p>" for name in FIGURES]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
