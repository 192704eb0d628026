"""The documentation agrees with the code: examples load, references resolve, links stay inside.

Every fenced block after an ``<!-- example: KIND -->`` marker in docs/formats/ is
loaded by the project's own reader for that kind, so a documented key that the
loader rejects fails here. Every ``{func}``/``{class}``/``{meth}``/``{mod}``
reference in the Markdown pages must name an object that exists (Sphinx only
warns about those in nitpicky mode), and neither the README nor the docs may point
at files outside the repository.
"""

from __future__ import annotations

import importlib
import json
import re

import pytest
import yaml
from conftest import REPO

import dpcopt

DOCS = REPO / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "_build" not in p.parts and "tour" not in p.parts)
EXAMPLE = re.compile(r"<!-- example: (\w+) -->\s*```(\w+)\n(.*?)```", re.S)
ROLE = re.compile(r"\{(func|class|meth|mod|attr|data)\}`~?([\w.]+)`")
LINK = re.compile(r"\]\(([^)#\s]+)")


def examples():
    for page in sorted((DOCS / "formats").glob("*.md")):
        for i, m in enumerate(EXAMPLE.finditer(page.read_text())):
            yield pytest.param(m.group(1), m.group(2), m.group(3), id=f"{page.stem}-{i}")


def test_the_format_pages_have_examples():
    kinds = {p.values[0] for p in examples()}
    assert {"scenario", "plan", "topology"} <= kinds


@pytest.mark.parametrize(("kind", "language", "text"), list(examples()))
def test_documented_example_loads(kind, language, text, tmp_path):
    data = json.loads(text) if language == "json" else yaml.safe_load(text)
    if kind == "scenario":
        s = dpcopt.scenario_from_mapping(data)
        assert len(s.agents) >= 1
    elif kind == "plan":
        assert {"status", "method", "cost", "lower_bound", "gap", "paths", "violations"} <= set(
            data
        )
        assert data["status"] in dpcopt.result.STATUSES
    elif kind == "topology":
        from dpcopt.formation import topology_from_mapping

        topology_from_mapping(data)
    elif kind == "suite":
        suites = pytest.importorskip("dpcopt.bench.suite", reason="the sweep engine is not built")
        path = tmp_path / "suite.yaml"
        path.write_text(text)
        (tmp_path / "examples").symlink_to(REPO / "examples", target_is_directory=True)
        suites.load_suite(path)
    else:  # pragma: no cover - a new kind must get a reader here
        pytest.fail(f"no reader for example kind {kind!r}")


def _resolve(target: str) -> object:
    parts = target.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(target)


def references():
    for page in PAGES:
        for m in ROLE.finditer(page.read_text()):
            yield pytest.param(m.group(2), id=f"{page.relative_to(DOCS)}:{m.group(2)}")


@pytest.mark.parametrize("target", list(references()))
def test_reference_names_an_object(target):
    assert _resolve(target) is not None


@pytest.mark.parametrize("page", [REPO / "README.md", *PAGES], ids=lambda p: p.name)
def test_no_link_leaves_the_repository(page):
    text = page.read_text()
    assert "../shared" not in text and "shared/spec" not in text, "points outside the repository"
    for target in LINK.findall(text):
        if re.match(r"[a-z]+://", target):
            continue  # a public URL
        resolved = (page.parent / target).resolve()
        assert resolved.is_relative_to(REPO), f"{target} leaves the repository"
        assert resolved.exists(), f"{target} does not exist"
