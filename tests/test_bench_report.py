"""`dpcopt report`: its numbers agree with a table computed here, independently, from the Parquet rows."""

from __future__ import annotations

import math
import statistics

import matplotlib
import pandas as pd
import pytest
import yaml

from dpcopt.bench.results import write_row
from dpcopt.bench.suite import load_suite
from dpcopt.bench.tasks import row_for_failure, run_task
from dpcopt.cli import main
from dpcopt.report import FIGURES

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    suite = {
        "name": "report-test",
        "time_limit": 20,
        "seeds": [1, 2],
        "scenarios": [
            {
                "generate": {
                    "family": "formation",
                    "agents": [2, 3],
                    "size": [7, 7],
                    "count": 2,
                    "seed": 4,
                }
            },
            {"generate": {"family": "chain", "agents": 3, "size": [8, 6], "count": 2, "seed": 9}},
        ],
        "methods": ["dpc", "independent"],
    }
    path = tmp / "suite.yaml"
    path.write_text(yaml.safe_dump(suite))
    s = load_suite(path)
    # The rows of a real sweep, run here one by one (the Dask runner is tested elsewhere).
    for t in s.tasks():
        write_row(tmp / "out" / "results", run_task(t))
    # A failed row (as a lost worker leaves), and a scenario only one method ran:
    task = s.tasks()[0]
    write_row(
        tmp / "out" / "results",
        {**row_for_failure(task, "error", "lost"), "task": "x" * 20, "seed": 99},
    )
    lone = {
        **row_for_failure(task, "feasible", ""),
        "scenario": "lonely",
        "task": "y" * 20,
        "cost": 1.0,
        "valid": True,
    }
    write_row(tmp / "out" / "results", lone)
    # A third method with a worse plan and a stronger bound on each scenario, so that the
    # virtual best bound and the profile are not all ties:
    dpc = pd.read_parquet(tmp / "out" / "results").query("method == 'dpc' and seed == 1")
    for k, r in enumerate(dpc.itertuples()):
        if not math.isfinite(r.cost):
            continue
        row = {
            **row_for_failure(task, "feasible", ""),
            "scenario": r.scenario,
            "map": r.map,
            "agents": r.agents,
        }
        row.update(
            method="synthetic", task=f"{k:020d}", valid=True, cost=r.cost * (1.0 + 0.1 * (k % 3))
        )
        row.update(lower_bound=r.cost * 0.97 if k % 2 else None, solve_time=0.01 * (k + 1))
        write_row(tmp / "out" / "results", row)
    return tmp / "out"


def _independent_tables(rows: pd.DataFrame, baseline: str):
    recs = rows.to_dict("records")
    methods = sorted({r["method"] for r in recs})
    by_scen: dict[str, set] = {}
    for r in recs:
        by_scen.setdefault(r["scenario"], set()).add(r["method"])
    common = {s for s, ms in by_scen.items() if ms == set(methods)}
    recs = [r for r in recs if r["scenario"] in common]
    vbb = {}
    for r in recs:
        lb = r["lower_bound"]
        if lb is not None and not (isinstance(lb, float) and math.isnan(lb)):
            vbb[r["scenario"]] = max(vbb.get(r["scenario"], -math.inf), lb)

    def solved(r):
        return r["status"] in ("optimal", "feasible") and r["valid"] is True

    out = {}
    for m in methods:
        mine = [r for r in recs if r["method"] == m]
        gaps = []
        for r in mine:
            if solved(r) and r["scenario"] in vbb:
                gaps.append(0.0 if r["cost"] == 0 else (r["cost"] - vbb[r["scenario"]]) / r["cost"])
        best = {}
        for r in recs:
            if solved(r):
                key = (r["scenario"], r["method"])
                best[key] = min(best.get(key, math.inf), r["cost"])
        wins = 0
        for s in common:
            costs = [best.get((s, k), math.inf) for k in methods]
            mine_cost = best.get((s, m), math.inf)
            if math.isfinite(mine_cost) and mine_cost <= min(costs) * (1 + 1e-12):
                wins += 1
        ratios = []
        for s in common:
            a, b = best.get((s, m)), best.get((s, baseline))
            if a is not None and b is not None:
                ratios.append(a / b)
        out[m] = {
            "tasks": len(mine),
            "success_rate": sum(map(solved, mine)) / len(mine),
            "median_gap_vbb": statistics.median(gaps) if gaps else math.nan,
            "best_cost_share": wins / len(common),
            "median_cost_ratio": statistics.median(ratios) if ratios else math.nan,
        }
    return out, common


def _close(a, b):
    return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def test_report_numbers_match_an_independent_table(sweep, tmp_path, capsys):
    rows = pd.read_parquet(sweep / "results")
    rows["valid"] = rows["valid"].map(lambda v: None if v is None or v is pd.NA else bool(v))
    rows["lower_bound"] = (
        rows["lower_bound"].astype(object).where(rows["lower_bound"].notna(), None)
    )
    expected, common = _independent_tables(rows, "dpc")
    assert "lonely" not in common  # only one method ran it: not a common instance
    out = tmp_path / "rep"
    assert main(["report", str(sweep), "--out", str(out), "--baseline", "dpc", "--quiet"]) == 0
    # a second report into the same folder is refused, unless --force
    md = (out / "report.md").read_text()
    assert main(["report", str(sweep), "--out", str(out), "--quiet"]) == 2
    assert (out / "report.md").read_text() == md
    assert main(["report", str(sweep), "--out", str(out), "--quiet", "--force"]) == 0
    from dpcopt.bench.analysis import baseline_ratios, headline, prepare

    # The report's tables, recomputed by its code from the same files the CLI read:
    df = prepare(pd.read_parquet(sweep / "results"))
    head, base = headline(df), baseline_ratios(df, "dpc")
    assert set(head.index) == set(expected)
    assert set(df["scenario"]) == common
    for m, e in expected.items():
        for col in ("tasks", "success_rate", "median_gap_vbb", "best_cost_share"):
            assert _close(float(head.loc[m, col]), float(e[col])), (
                m,
                col,
                head.loc[m, col],
                e[col],
            )
        assert _close(float(base.loc[m, "median_cost_ratio"]), e["median_cost_ratio"]), m
    # The written report carries the same numbers.
    md = (out / "report.md").read_text()
    for m, e in expected.items():
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {m} | {e['tasks']} |"))
        assert f"{e['success_rate']:.4g}" in line
    for name in FIGURES:
        assert (out / name).stat().st_size > 1000
    assert "<img src='success.png'" in (out / "report.html").read_text()


def test_gaps_are_never_negative_and_lp_is_the_bound(sweep):
    from dpcopt.bench.analysis import prepare

    df = prepare(pd.read_parquet(sweep / "results"))
    assert (df["gap_vbb"].dropna() >= 0).all()  # no plan beats a proved bound
    assert df["solved"].any()


def test_report_bad_input(sweep, tmp_path, capsys):
    assert main(["report", str(sweep), "--out", str(tmp_path / "r"), "--baseline", "nosuch"]) == 2
    assert "--baseline" in capsys.readouterr().err
    assert main(["report", str(tmp_path)]) == 2
