"""Benchmark: the full stability analysis of a 1000-agent random digraph (target <= 2 s).

"Full" is what ``dpcopt stability --json`` computes: the SCC blocks and the
spanning-tree verdict, the Laplacian's eigenvalues, the paper's and the exact
thresholds, the numeric threshold by bisection, and Gamma's 2K eigenvalues at
the gain. Also timed: the networkx spanning-tree check of
:meth:`Topology.has_spanning_tree` and, for scale, :func:`dpcopt.formation.lq.lq_summary`
on a synthetic 20-agent, 5001-sample run.

Usage::

    .venv/bin/python benchmarks/bench_stability.py [--agents 1000] [--repeat 5] [--seed 0]
        [--blas-threads N]

The cost is one dense nonsymmetric eigenvalue problem (LAPACK ``dgeev``) on the
largest strongly connected component. On a machine whose cores are shared with
other jobs, OpenBLAS's worker threads can slow it down tenfold; ``--blas-threads
1`` sets ``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS`` before numpy loads.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from types import SimpleNamespace

if "--blas-threads" in sys.argv:  # must happen before numpy is imported
    _n = sys.argv[sys.argv.index("--blas-threads") + 1]
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[_var] = _n

import numpy as np  # noqa: E402

from dpcopt.formation.lq import lq_summary  # noqa: E402
from dpcopt.formation.stability import analyze  # noqa: E402
from dpcopt.formation.topology import Topology  # noqa: E402


def random_digraph(k: int, seed: int, *, out_degree: float = 3.0) -> Topology:
    """A planted random spanning tree plus about ``out_degree * k`` random weighted edges."""
    rng = np.random.default_rng(seed)
    a = np.zeros((k, k))
    order = rng.permutation(k)
    parents = [int(order[rng.integers(0, i)]) for i in range(1, k)]
    a[order[1:], parents] = rng.uniform(0.2, 3.0, k - 1)
    m = int(out_degree * k)
    ks, ls = rng.integers(0, k, m), rng.integers(0, k, m)
    keep = ks != ls
    a[ks[keep], ls[keep]] = rng.uniform(0.2, 3.0, keep.sum())
    return Topology(tuple(f"v{i}" for i in range(k)), a)


def timed(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", type=int, default=1000)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--blas-threads", help="BLAS threads (default: the library's choice)")
    args = p.parse_args()
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"BLAS threads: {threads}, cores: {os.cpu_count()}")

    topology = random_digraph(args.agents, args.seed)
    edges = int(np.count_nonzero(topology.adjacency))
    median, report = timed(lambda: analyze(topology, gamma=1.0), args.repeat)
    print(f"analyze: {args.agents} agents, {edges} edges, median of {args.repeat}: {median:.3f} s")
    print(
        f"  gamma_paper={report.gamma_paper:.6g} gamma_exact={report.gamma_exact:.6g}"
        f" gamma_numeric={report.gamma_numeric:.6g} ({report.numeric_method})"
        f" |exact - numeric|={abs(report.gamma_exact - report.gamma_numeric):.2e}"
        f" stable={report.stable} spanning_tree={report.spanning_tree}"
    )
    to_json = timed(lambda: report.to_dict(), args.repeat)[0]
    print(f"  to_dict: {to_json:.3f} s")
    nx_median, tree = timed(topology.has_spanning_tree, args.repeat)
    agrees = tree == report.spanning_tree
    print(f"networkx spanning-tree check: median {nx_median:.3f} s (agrees: {agrees})")
    verdict = "within" if median <= 2.0 else "OVER"
    print(f"target 2 s: {verdict} ({median / 2.0:.2f} of the budget)")

    n, k, d = 5001, 20, 2
    t = np.linspace(0.0, 50.0, n)
    rng = np.random.default_rng(args.seed)
    phase = rng.uniform(0, 2 * np.pi, size=(k, d))
    sim = SimpleNamespace(
        t=t,
        estimate=np.zeros((n, k, d)),
        desired=np.exp(-t / 10)[:, None, None] * np.cos(t[:, None, None] + phase),
        control=np.exp(-t / 5)[:, None, None] * np.sin(2 * t[:, None, None] + phase),
    )
    lq_median, summary = timed(lambda: lq_summary(sim), max(1, args.repeat // 2))
    print(
        f"lq_summary: {k} agents x {n} samples, median {lq_median:.3f} s,"
        f" J/J* = {summary['lq_ratio']:.4f}"
    )


if __name__ == "__main__":
    main()
