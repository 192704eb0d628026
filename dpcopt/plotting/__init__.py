"""Plots of dpcopt's results (the faces layer): one module per topic."""
