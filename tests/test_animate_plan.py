"""Plan animations: one frame per substep, written by the Pillow writer."""

from __future__ import annotations

from PIL import Image

from dpcopt.cli import main
from dpcopt.plotting import animate_plan
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario


def test_gif_has_a_frame_per_substep(tmp_path):
    s = Scenario(
        grid=GridMap.empty(4, 2),
        agents=(Agent("a", (0, 0), (3, 0)), Agent("b", (0, 1), (3, 1))),
        separation=1.0,
        communication=(CommunicationWindow(0, None, ((0, 1),), 1.5),),
    )
    paths = {"a": [(0, 0), (1, 0), (2, 0), (3, 0)], "b": [(0, 1), (1, 1), (2, 1), (3, 1)]}
    out = animate_plan(s, paths, tmp_path / "plan.gif", substeps=2)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 3 * 2 + 1


def test_cli_animate_refuses_other_suffixes_and_skips_without_a_plan(tmp_path, capsys):
    scen = tmp_path / "s.yaml"
    scen.write_text(
        "map: {size: [3, 1]}\nhorizon: 1\nagents: [{name: a, start: [0, 0], goal: [2, 0]}]\n"
    )
    assert (
        main(["solve", str(scen), "-m", "independent", "--animate", str(tmp_path / "a.mp4")]) == 2
    )
    assert ".gif" in capsys.readouterr().err
    assert (
        main(["solve", str(scen), "-m", "independent", "--animate", str(tmp_path / "a.gif")]) == 1
    )
    assert "no plan to animate" in capsys.readouterr().err
    assert not (tmp_path / "a.gif").exists()


def test_cli_animate_says_what_it_wrote_unless_quiet(tmp_path, capsys):
    scen = tmp_path / "s.yaml"
    scen.write_text("map: {size: [3, 1]}\nagents: [{name: a, start: [0, 0], goal: [2, 0]}]\n")
    gif = tmp_path / "a.gif"
    assert main(["solve", str(scen), "-m", "independent", "--animate", str(gif)]) == 0
    assert f"wrote {gif}" in capsys.readouterr().err and gif.exists()
    args = ["solve", str(scen), "-m", "independent", "--animate", str(gif), "--force", "--quiet"]
    assert main(args) == 0
    assert capsys.readouterr().err == ""
