"""A :class:`dpcopt.compare.Comparison` reads well in a terminal and in a notebook."""

from __future__ import annotations

import html.parser

from dpcopt.compare import Comparison, ComparisonRow, compare_methods, comparison_table
from dpcopt.scenario import Agent, GridMap, Scenario

POCKET = Scenario(
    grid=GridMap.from_rows(["@.@", "..."]),
    agents=(Agent("a", (1, 1), (1, 1)), Agent("b", (0, 1), (2, 1))),
    moves=4,
    cost="time",
    horizon=4,
    separation=1.0,
    separation_check="steps",
    name="pocket",
)


class _Cells(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self.items: list[str] = []
        self.caption = ""
        self._tag = ""

    def handle_starttag(self, tag, attrs):
        self._tag = tag
        if tag == "tr":
            self.rows.append([])

    def handle_data(self, data):
        if self._tag in ("td", "th"):
            self.rows[-1].append(data)
        elif self._tag == "li":
            self.items.append(data)
        elif self._tag == "caption":
            self.caption += data

    def handle_endtag(self, tag):
        self._tag = ""


def test_repr_and_html_of_a_real_comparison_show_rows_bound_and_notes():
    c = compare_methods(POCKET, ["independent", "milp"])
    c = Comparison(**{**c.__dict__, "notes": (*c.notes, "x < y & z")})
    text = repr(c)
    assert text.splitlines()[0] == "Comparison of 'pocket' at horizon 4:"
    assert text.splitlines()[1:] == comparison_table(c).splitlines()
    milp = next(r for r in c.rows if r.method == "milp")
    assert f"best proved bound at horizon 4: {c.best_bound:.4f} ({c.best_bound_method})" in text
    assert c.best_bound_method == "milp" and milp.cost == c.best_bound  # milp proves optimality

    cells = _Cells()
    cells.feed(c._repr_html_())
    assert "pocket" in cells.caption
    assert cells.rows[0][:3] == ["method", "status", "cost"]
    assert [r[0] for r in cells.rows[1:]] == [r.method for r in c.rows]
    assert cells.rows[2][1] == milp.status
    assert f"best proved bound at horizon 4: {c.best_bound:.4f} (milp)" in cells.items
    assert "note: x < y & z" in cells.items  # escaped in the HTML, read back intact


def test_to_dict_is_unchanged_by_the_reprs():
    row = ComparisonRow("dpc", "feasible", 10.0, 9.0, 0.1, 0.05, 0.01, 8)
    c = Comparison("s", 8, (row,), 9.5, "milp", notes=("n",))
    assert c.to_dict() == {
        "scenario": "s",
        "horizon": 8,
        "best_bound": 9.5,
        "best_bound_method": "milp",
        "energy_bound": None,
        "rows": [row.to_dict()],
        "notes": ["n"],
    }
    assert "dpc" in repr(c) and "9.5000 (milp)" in repr(c)
