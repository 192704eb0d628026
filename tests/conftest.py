"""Shared fixtures: scenario files written on the fly, and the read-only shared data."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples" / "scenarios"
# CI lays shared/ beside the clone; a developer's checkout has it at ../shared too.
SHARED = REPO.parent / "shared"
MOVINGAI = SHARED / "benchmarks" / "movingai"


def movingai_or_skip() -> Path:
    if not MOVINGAI.is_dir():
        pytest.skip(
            f"MovingAI benchmark data not found at {MOVINGAI} (shared/ lies beside the clone in CI)"
        )
    return MOVINGAI


@pytest.fixture
def write(tmp_path):
    """Write a text file into a temporary folder and return its path."""

    def _write(name: str, text: str) -> Path:
        p = tmp_path / name
        p.write_text(text, encoding="utf-8")
        return p

    return _write
