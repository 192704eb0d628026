"""Reproduce the paper's section 5: Tables 1-2 and Figures 2-5, compared with the paper.

Runs ``examples/scenarios/paper-circle.yaml`` (inter-vehicle avoidance) and
``examples/scenarios/paper-circle-obstacles.yaml`` (plus static obstacles)
and writes into the output folder (default ``paper-output/``):

- ``table1.csv|md``: tracking error (desired - true position) per agent and
  axis at t = 0, 10, ..., 50 s, next to the paper's Table 1;
  ``table1_obstacles.csv|md``: the same for the obstacle case;
- ``table2.csv|md``: approach times and inter-vehicle distances, next to the
  paper's Table 2, with our definitions;
- ``fig2.png`` (paths in 3-D (x, y, t) and 2-D), ``fig3.png`` / ``fig4.png``
  (tracking error in x / y against time), ``fig5.png`` (as Fig. 2 with obstacles);
- ``parameters.json|md``: every parameter of both runs;
- ``comparison.md``: our numbers against the paper's, and the checks of the reproduction.

The folder is never overwritten blindly: an existing folder is reused only
when everything in it was written by this script (listed in its manifest
``.paper-reproduction.json``); otherwise the script stops (exit 2).

Usage::

    .venv/bin/python examples/paper_reproduction.py [--out DIR] [--quiet]
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from dpcopt.control import SimulationResult, config_from_scenario, run_metrics, simulate
from dpcopt.control.metrics import TRACKING_ERROR, jsonable
from dpcopt.loading import load_scenario
from dpcopt.plotting import plot_space_time, plot_tracking_error, plot_trajectories

HERE = Path(__file__).resolve().parent
SCENARIOS = {
    "circle": HERE / "scenarios" / "paper-circle.yaml",
    "obstacles": HERE / "scenarios" / "paper-circle-obstacles.yaml",
}
MANIFEST = ".paper-reproduction.json"
TIMES = (0, 10, 20, 30, 40, 50)
# the paper's Table 1 (m): {agent: [(x, y) at t = 0, 10, ..., 50]}
PAPER_TABLE1 = {
    "leader": [(21, 7), (15, 11), (-4, 8), (-3, -4), (-2, 0.1), (1.3, 1.5)],
    "f1": [(20, 28), (6, 27), (-16, 7), (-1, -9), (-2.5, -1.5), (1, 3)],
    "f2": [(-19, 27.7), (-22, 23), (-19, -4), (4, -10), (-2, -3), (-0.6, 3.5)],
    "f3": [(-20, 15), (-18, 7.5), (-10, -12.5), (7, -6), (-0.8, -3.5), (-2, 2.5)],
}
PAPER_NAMES = {"leader": "Leader AUV", "f1": "Follower 1", "f2": "Follower 2", "f3": "Follower 3"}
# the paper's Table 2: approach time (s), min and max distance between AUVs (m)
PAPER_TABLE2 = {"circle": (2.4, 1.584, 1.611), "obstacles": (1.2, 1.939, 1.978)}
CASES = {
    "circle": "inter-vehicle avoidance",
    "obstacles": "inter-vehicle and static obstacle avoidance",
}
SHORT = {"circle": "Fig. 3/4: no obstacles", "obstacles": "with static obstacles"}


class Output:
    """The output folder: refuses to touch files this script did not write."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.written: list[str] = []
        manifest = folder / MANIFEST
        if folder.exists():
            if not folder.is_dir():
                raise SystemExit(f"error: {folder} exists and is not a folder")
            ours = set(json.loads(manifest.read_text())["files"]) if manifest.exists() else set()
            foreign = sorted(p.name for p in folder.iterdir() if p.name not in ours | {MANIFEST})
            if foreign:
                sys.stderr.write(
                    f"error: {folder} holds files this script did not write ({', '.join(foreign[:5])}"
                    f"{'...' if len(foreign) > 5 else ''}); choose another folder with --out\n"
                )
                raise SystemExit(2)
        folder.mkdir(parents=True, exist_ok=True)

    def path(self, name: str) -> Path:
        self.written.append(name)
        self._save_manifest()  # before writing: an interrupted run can still be redone
        return self.folder / name

    def _save_manifest(self) -> None:
        (self.folder / MANIFEST).write_text(json.dumps({"files": sorted(set(self.written))}))

    def text(self, name: str, body: str) -> None:
        self.path(name).write_text(body, encoding="utf-8")


def _md_table(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        if v is None:
            return "-"
        return f"{v:.3f}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _csv(out: Output, name: str, header: list[str], rows: list[list[Any]]) -> None:
    with out.path(name).open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def table1(out: Output, case: str, metrics: dict[str, Any]) -> list[list[Any]]:
    with_paper = case == "circle"
    header = ["agent", "t (s)", "eps_x (m)", "eps_y (m)"]
    if with_paper:
        header += ["paper eps_x (m)", "paper eps_y (m)"]
    rows = []
    for name, samples in metrics["tracking_error"].items():
        for i, (t, ex, ey) in enumerate(samples):
            row = [name, t, ex, ey]
            if with_paper:
                row += list(PAPER_TABLE1[name][i])
            rows.append(row)
    suffix = "" if case == "circle" else "_obstacles"
    _csv(out, f"table1{suffix}.csv", header, rows)
    title = f"# Table 1 analogue: tracking error, {CASES[case]}\n\n{TRACKING_ERROR}.\n\n"
    out.text(f"table1{suffix}.md", title + _md_table(header, rows))
    return rows


def table2(out: Output, metrics: dict[str, dict[str, Any]]) -> list[list[Any]]:
    header = [
        "case",
        "approach time (s)",
        "first arrival (s)",
        "formation approach time (s)",
        "min distance settled (m)",
        "max distance settled (m)",
        "nearest-neighbour distance settled (m)",
        "min distance whole run (m)",
        "paper approach time (s)",
        "paper min (m)",
        "paper max (m)",
    ]
    rows = []
    for case, m in metrics.items():
        nn = m["neighbour_distance_settled"]
        rows.append(
            [
                CASES[case],
                m["approach_time"],
                m["first_arrival_time"],
                m["formation_approach_time"],
                m["min_distance_settled"],
                m["max_distance_settled"],
                f"{nn[0]:.3f} .. {nn[1]:.3f}",
                m["min_distance"],
                *PAPER_TABLE2[case],
            ]
        )
    _csv(out, "table2.csv", header, rows)
    notes = (
        "Approach time: first time after which every agent's tracking error stays <= "
        f"{metrics['circle']['approach_tolerance']:g} m; first arrival: the first time it is"
        " under that tolerance (obstacles beside the path push the formation out of it again"
        " while it passes them); formation approach time: as the approach time, for "
        "the shape error (each agent's error minus the leader's). Settled distances: over all "
        f"pairs from t = {metrics['circle']['settle_time']:g} s on (after Table 1's window). "
        "The paper does not define its quantities.\n\n"
    )
    out.text(
        "table2.md",
        "# Table 2 analogue: approach times and distances between vehicles\n\n"
        + notes
        + _md_table(header, rows),
    )
    return rows


def figure_paths(run: SimulationResult, title: str) -> Figure:
    fig = Figure(figsize=(12, 5.5), layout="constrained")
    plot_space_time(run, ax=fig.add_subplot(1, 2, 1, projection="3d"))
    plot_trajectories(run, ax=fig.add_subplot(1, 2, 2))
    fig.suptitle(title)
    return fig


def figure_error(runs: dict[str, SimulationResult], axis: int) -> Figure:
    fig = Figure(figsize=(12, 4.5), layout="constrained")
    for i, (case, run) in enumerate(runs.items()):
        ax = fig.add_subplot(1, 2, i + 1)
        plot_tracking_error(run, ax=ax, axis=axis)
        ax.set_title(f"tracking error, {'xy'[axis]} direction ({SHORT[case]})")
    return fig


def comparison(metrics: dict[str, dict[str, Any]], t1: list[list[Any]]) -> str:
    lines = ["# Comparison with the paper (section 5; PAPER_NOTES section 5)", ""]
    at50 = [abs(v) for row in t1 if row[1] == 50 for v in row[2:4]]
    paper50 = [abs(v) for xy in PAPER_TABLE1.values() for v in xy[-1]]
    lines += [
        "## Table 1 (tracking error, no obstacles)",
        "",
        "- t = 0: equal to the paper's row by construction (the scenario places the vehicles"
        " so that desired - true position is the paper's value).",
        f"- t = 50 s: largest |e| = {max(at50):.3f} m here; the paper's row lies within"
        f" [-2, 3.5] m (largest |e| = {max(paper50):g} m).",
        "",
        "## Table 2",
        "",
    ]
    for case, m in metrics.items():
        pa, pmin, pmax = PAPER_TABLE2[case]
        lines.append(
            f"- {CASES[case]}: approach time {m['approach_time']} s (paper {pa} s); settled distances "
            f"{m['min_distance_settled']:.3f} .. {m['max_distance_settled']:.3f} m over all pairs, "
            f"nearest neighbour {m['neighbour_distance_settled'][0]:.3f} .. "
            f"{m['neighbour_distance_settled'][1]:.3f} m (paper {pmin} .. {pmax} m)."
        )
    lines += [
        "",
        "The paper's parameters come from its refs [35], [36] and are not given, nor are its",
        "definitions of approach time and distance; ours are written in table2.md and every",
        "parameter is in parameters.md, so the numbers compare in kind, not digit by digit.",
        "",
        "## Checks",
        "",
    ]
    for case, m in metrics.items():
        errs = [
            abs(v)
            for rows in m["tracking_error"].values()
            for row in rows
            if row[0] == 50
            for v in row[1:]
        ]
        checks = [
            (f"|e(50 s)| <= 3.5 m (the paper's range): {max(errs):.3f}", max(errs) <= 3.5),
            (f"|e(50 s)| <= 0.5 m (the goal): {max(errs):.3f}", max(errs) <= 0.5),
            (
                f"min distance {m['min_distance']:.3f} m >= r = {m['separation']:g} m, "
                f"breaches {m['breaches']}",
                m["min_distance"] >= m["separation"] and m["breaches"] == 0,
            ),
            (
                f"obstacle entries {m['obstacle_entries']}, min clearance "
                f"{m['min_obstacle_clearance']}",
                m["obstacle_entries"] == 0,
            ),
        ]
        lines.append(f"### {CASES[case]}")
        lines += [f"- {'PASS' if ok else 'FAIL'}: {text}" for text, ok in checks]
        lines.append("")
    return "\n".join(lines)


def parameters_md(params: dict[str, Any]) -> str:
    lines = ["# Parameters of both runs", ""]
    for case, p in params.items():
        lines += [f"## {CASES[case]} (`{p['scenario']}`)", ""]
        for key, value in p["control"].items():
            lines.append(f"- `{key}`: {json.dumps(jsonable(value))}")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="paper-output", help="output folder (default: paper-output)")
    ap.add_argument("--quiet", action="store_true", help="no progress messages")
    args = ap.parse_args(argv)
    out = Output(Path(args.out))
    runs, metrics, params = {}, {}, {}
    for case, path in SCENARIOS.items():
        if not args.quiet:
            print(f"simulating {path.name} ...", file=sys.stderr)
        cfg = config_from_scenario(load_scenario(path))
        runs[case] = simulate(cfg)
        metrics[case] = jsonable(run_metrics(runs[case]))
        params[case] = {"scenario": str(path.relative_to(HERE.parent)), "control": cfg.describe()}
    t1 = table1(out, "circle", metrics["circle"])
    table1(out, "obstacles", metrics["obstacles"])
    table2(out, metrics)
    figure_paths(
        runs["circle"], "Fig. 2 analogue: leader and three followers, circular path"
    ).savefig(out.path("fig2.png"), dpi=110)
    figure_error(runs, 0).savefig(out.path("fig3.png"), dpi=110)
    figure_error(runs, 1).savefig(out.path("fig4.png"), dpi=110)
    figure_paths(runs["obstacles"], "Fig. 5 analogue: circular path with static obstacles").savefig(
        out.path("fig5.png"), dpi=110
    )
    out.text("parameters.json", json.dumps(jsonable(params), indent=2))
    out.text("parameters.md", parameters_md(params))
    out.text("metrics.json", json.dumps(metrics, indent=2))
    out.text("comparison.md", comparison(metrics, t1))
    if not args.quiet:
        print(f"wrote {len(set(out.written))} files to {out.folder}/", file=sys.stderr)
        print((out.folder / "comparison.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
