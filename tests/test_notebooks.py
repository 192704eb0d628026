"""Every notebook runs top to bottom under a real Jupyter kernel and shows its figures.

The kernel is started by nbclient (``jupyter_client`` runs it with this
interpreter), with this checkout first on ``PYTHONPATH`` and without
``MPLBACKEND``, so matplotlib uses the kernel's inline backend exactly as in
Jupyter: a figure that does not display there fails here. A code cell makes a
figure when it calls a plot function (``plot_x(...)``, ``x.plot(...)``,
``plt.x(...)``) or is tagged ``figure``; each such cell must produce an
``image/png`` output, and each notebook at least one.

The notebooks are committed with their outputs. To refresh them after a
change, run ``python tests/test_notebooks.py`` (executes each one and writes
it back).
"""

from __future__ import annotations

import json
import os
import re

import nbformat
import pytest
from conftest import REPO
from nbclient import NotebookClient

NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
FIGURE_CALL = re.compile(
    r"\b(plot_\w+|\w+\.plot|plt\.(?:subplots|figure|plot|imshow|scatter))\s*\("
)


def makes_figure(cell) -> bool:
    if cell.cell_type != "code":
        return False
    return "figure" in cell.metadata.get("tags", []) or bool(FIGURE_CALL.search(cell.source))


def has_png(cell) -> bool:
    return any("image/png" in out.get("data", {}) for out in cell.get("outputs", []))


def kernel_environment(env) -> None:
    """This checkout first on the kernel's path; no MPLBACKEND, so it picks its inline backend."""
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p)
    env.pop("MPLBACKEND", None)


def run_notebook(path) -> nbformat.NotebookNode:
    """Run the notebook in a fresh kernel, in its own directory; returns it with outputs."""
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    return nb


def test_figure_cells_are_recognised():
    code = nbformat.v4.new_code_cell
    assert makes_figure(code("ax = plot_plan(s, r)")) and makes_figure(code("panels = r.plot()"))
    assert makes_figure(code("fig, ax = plt.subplots()"))
    tagged = code("show(x)", metadata={"tags": ["figure"]})
    assert makes_figure(tagged) and not makes_figure(code("plotted = 3"))


def execute(path, monkeypatch) -> nbformat.NotebookNode:
    env = dict(os.environ)
    kernel_environment(env)
    for key in ("PYTHONPATH", "MPLBACKEND"):
        if key in env:
            monkeypatch.setenv(key, env[key])
        else:
            monkeypatch.delenv(key, raising=False)
    return run_notebook(path)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_in_a_kernel_and_shows_its_figures(path, monkeypatch):
    nb = execute(path, monkeypatch)
    figures = [i for i, cell in enumerate(nb.cells) if makes_figure(cell)]
    assert figures, f"{path.name} makes no figure"
    blank = [i for i in figures if not has_png(nb.cells[i])]
    assert not blank, f"{path.name}: figure cells {blank} show no image/png"
    # outputs are committed: they must not carry this machine's paths
    leaked = [
        i for i, cell in enumerate(nb.cells) if str(REPO) in json.dumps(cell.get("outputs", []))
    ]
    assert not leaked, f"{path.name}: cells {leaked} print an absolute path of this checkout"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_carries_its_figures(path):
    # a reader who opens the file (on GitHub, say) sees the figures without running it
    nb = nbformat.read(path, as_version=4)
    figures = [cell for cell in nb.cells if makes_figure(cell)]
    assert figures and all(has_png(cell) for cell in figures), path.name


if __name__ == "__main__":  # refresh the committed outputs
    kernel_environment(os.environ)
    for notebook in NOTEBOOKS:
        executed = run_notebook(notebook)
        nbformat.write(executed, notebook)
        print(f"wrote {notebook.relative_to(REPO)}")
