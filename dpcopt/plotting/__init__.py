"""Plotting: every function is ``plot_x(obj, *, ax=None, **kw) -> Axes``.

When ``ax`` is None the figure is created through :mod:`matplotlib.pyplot`, so
Jupyter shows it inline; no module here calls ``matplotlib.use`` (only the CLI
picks a backend, when it writes files).
"""
