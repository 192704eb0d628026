"""examples/paper_reproduction.py: its output folder never overwrites files it did not write."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "paper_reproduction.py"


def _module():
    spec = importlib.util.spec_from_file_location("paper_reproduction", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_refuses_a_folder_with_foreign_files_and_reuses_its_own(tmp_path: Path) -> None:
    mod = _module()
    out = mod.Output(tmp_path / "fresh")
    out.text("table2.md", "ours")
    again = mod.Output(tmp_path / "fresh")  # only our files: reused
    again.text("table2.md", "ours, again")
    assert (tmp_path / "fresh" / "table2.md").read_text() == "ours, again"
    (tmp_path / "fresh" / "notes.txt").write_text("the user's")
    with pytest.raises(SystemExit) as info:
        mod.Output(tmp_path / "fresh")
    assert info.value.code == 2
    assert (tmp_path / "fresh" / "notes.txt").read_text() == "the user's"


def test_paper_tables_have_the_papers_numbers() -> None:
    mod = _module()
    assert mod.PAPER_TABLE1["f2"][0] == (-19, 27.7) and mod.PAPER_TABLE1["f3"][-1] == (-2, 2.5)
    assert mod.PAPER_TABLE2 == {"circle": (2.4, 1.584, 1.611), "obstacles": (1.2, 1.939, 1.978)}
