"""The README's picture: DPC's plan for the 8x8 crossing, and its gap against MILP and LP.

Run ``python examples/readme_figure.py --out docs/_static/plan-and-gap.png``
(``--force`` replaces an existing file).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # a script that writes a file (the library never picks a backend)
import matplotlib.pyplot as plt  # noqa: E402

import dpcopt  # noqa: E402
from dpcopt.compare import compare_methods  # noqa: E402
from dpcopt.plotting import plot_gaps, plot_plan  # noqa: E402

HERE = Path(__file__).resolve().parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="PNG file to write")
    ap.add_argument("--force", action="store_true", help="replace an existing file")
    args = ap.parse_args()
    if args.out.exists() and not args.force:
        raise SystemExit(f"{args.out} exists; pass --force to replace it")
    s = dpcopt.load_scenario(HERE / "scenarios" / "crossing-8x8.yaml")
    comparison = compare_methods(
        s, ["independent", "dpc", "lp", "milp"], time_limit=30, options={"dpc": {"seed": 1}}
    )
    plan = dpcopt.solve(s, method="dpc", seed=1)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    plot_plan(s, plan, ax=left)
    plot_gaps(comparison, ax=right)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}: dpc {plan.status}, cost {plan.cost:.3f}, gap {plan.gap:.2%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
