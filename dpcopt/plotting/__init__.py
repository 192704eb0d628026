"""Plots of dpcopt's results (faces layer): ``plot_x(obj, *, ax=None) -> Axes``."""
