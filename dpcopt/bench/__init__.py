"""Benchmark sweeps on Dask distributed (orchestration layer; SUITE.md is the contract).

- :mod:`~dpcopt.bench.suite`: read and check a suite file, list its tasks;
- :mod:`~dpcopt.bench.payload`: a scenario as a value a task carries to its worker;
- :mod:`~dpcopt.bench.tasks`: run one task on a worker (solve, validate, measure);
- :mod:`~dpcopt.bench.runner`: the Dask sweep (local or remote cluster), resumable;
- :mod:`~dpcopt.bench.results`: the Parquet results table;
- :mod:`~dpcopt.bench.analysis`: the report's numbers (the report itself, text and
  figures, is a face: :func:`dpcopt.report.write_report`);
- :mod:`~dpcopt.bench.peers`: pymapf's CBS and external MAPF binaries as method labels.
"""

from dpcopt.bench.results import read_results
from dpcopt.bench.suite import load_suite

__all__ = ["load_suite", "read_results", "run_suite"]


def __getattr__(name: str):
    # Dask loads only when a sweep is asked for.
    if name == "run_suite":
        from dpcopt.bench.runner import run_suite

        return run_suite
    raise AttributeError(f"module 'dpcopt.bench' has no attribute {name!r}")
