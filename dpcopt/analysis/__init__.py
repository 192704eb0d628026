"""Numerical kernels of :mod:`dpcopt.stability` (pure functions, no I/O)."""
