"""Benchmark sweeps on Dask distributed (orchestration layer; SUITE.md is the contract).

- :mod:`~dpcopt.bench.suite`: read and check a suite file, list its tasks;
- :mod:`~dpcopt.bench.payload`: a scenario as a value a task carries to its worker;
- :mod:`~dpcopt.bench.tasks`: run one task on a worker (solve, validate, measure);
- :mod:`~dpcopt.bench.runner`: the Dask sweep (local or remote cluster), resumable;
- :mod:`~dpcopt.bench.results`: the Parquet results table;
- :mod:`~dpcopt.bench.analysis` and :mod:`~dpcopt.bench.report`: the report;
- :mod:`~dpcopt.bench.peers`: pymapf's CBS and external MAPF binaries as method labels.
"""

from dpcopt.bench.results import read_results
from dpcopt.bench.suite import load_suite

__all__ = ["load_suite", "read_results", "run_suite", "write_report"]


def __getattr__(name: str):
    # Dask and matplotlib load only when a sweep or a report is asked for.
    if name == "run_suite":
        from dpcopt.bench.runner import run_suite

        return run_suite
    if name == "write_report":
        from dpcopt.bench.report import write_report

        return write_report
    raise AttributeError(f"module 'dpcopt.bench' has no attribute {name!r}")
