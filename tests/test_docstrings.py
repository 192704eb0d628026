"""Every public callable documents each of its parameters (after python-control's docstrings_test).

The census (``python tools/docstring_census.py --missing``) walks every public module
of dpcopt and formulations (the CLI modules aside: their interface is argv, documented
by ``--help``) and every public function, class and method defined there.
"""

from __future__ import annotations

import importlib.util

import pytest
from conftest import REPO

_spec = importlib.util.spec_from_file_location("census", REPO / "tools" / "docstring_census.py")
census = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(census)

CALLABLES = sorted(census.callables(), key=lambda item: item[0])


def test_the_census_finds_the_public_api():
    names = {key for key, _ in CALLABLES}
    assert {"dpcopt.solve.solve", "dpcopt.result.Result", "dpcopt.validate.validate_plan"} <= names


@pytest.mark.parametrize("obj", [obj for _, obj in CALLABLES], ids=[key for key, _ in CALLABLES])
def test_every_parameter_is_documented(obj):
    lacks = [x for x in census.missing(obj) if not x.startswith(("Returns", "Examples"))]
    assert not lacks, "; ".join(lacks)
