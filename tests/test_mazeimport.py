"""``neatnc maze import``: DeepMind Lab text mazes, made by labmaze itself, as maze files: every
character's cell is wall or floor as the text says, the robot can drive from start to goal, the
file loads everywhere a maze does, and bad text gets one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.cli.main import main
from neatnc_mj.world.maze import MazeError, load_maze
from neatnc_mj.world.mazegen import reachable
from neatnc_mj.world.mazeimport import import_text

labmaze = pytest.importorskip(
    "labmaze", reason="labmaze is a test dependency (pip install labmaze)"
)


def lab_text(seed: int, height: int = 11, width: int = 13) -> str:
    m = labmaze.RandomMaze(
        height=height, width=width, random_seed=seed, spawns_per_room=1, objects_per_room=1
    )
    return str(m.entity_layer)


def inside(maze, x: float, y: float) -> bool:  # noqa: ANN001
    return any(w.x0 < x < w.x1 and w.y0 < y < w.y1 for w in maze.walls)


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_labmaze_mazes_come_in_cell_for_cell(seed: int) -> None:
    text = lab_text(seed, 11 + 2 * (seed % 3), 13 + 2 * (seed % 2))
    rows = text.rstrip("\n").split("\n")
    maze = import_text(text, f"lab{seed}")
    s = maze.see_zone[2] - maze.see_zone[0]
    assert s == pytest.approx(1.0)  # 8 x 6 m would make corridors < 1 m: cells of 1 m
    assert maze.size == pytest.approx((len(rows[0]) * s, len(rows) * s))
    for r, line in enumerate(rows):
        for c, ch in enumerate(line):
            x, y = (c + 0.5) * s, maze.size[1] - (r + 0.5) * s
            assert inside(maze, x, y) == (ch == "*"), (r, c, ch)
    sr, sc = next((r, line.index("P")) for r, line in enumerate(rows) if "P" in line)
    assert maze.start[:2] == pytest.approx(((sc + 0.5) * s, maze.size[1] - (sr + 0.5) * s))
    gr, gc = round(maze.size[1] / s - maze.goal[1] / s - 0.5), round(maze.goal[0] / s - 0.5)
    assert rows[gr][gc] == "G"
    assert reachable(maze)


def test_a_small_grid_fills_the_papers_arena_and_faces_its_way() -> None:
    text = "\n".join(["*****", "*P  *", "*** *", "*G  *", "*****"])
    maze = import_text(text, "tiny")
    assert maze.size == pytest.approx((6.0, 6.0))  # 1.2 m cells: the largest that fit 8 x 6
    assert maze.start == pytest.approx((1.8, 4.2, 0.0))  # its first step is east
    assert maze.goal == pytest.approx((1.8, 1.8))
    assert len(maze.walls) == 6  # runs of wall cells, merged down the rows where they repeat
    wide = import_text(text, "wide", size=(40.0, 30.0))
    assert wide.size == pytest.approx((30.0, 30.0))


def test_import_writes_a_maze_file_that_drives_in_physics(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "lab7.txt"
    src.write_text(lab_text(7))
    out = tmp_path / "lab7.json"
    png = tmp_path / "m.png"
    assert main(["maze", "import", str(src), "--out", str(out), "--png", str(png)]) == 0
    assert "wrote" in capsys.readouterr().out and png.stat().st_size > 0
    maze = load_maze(out)
    assert maze == import_text(src.read_text(), "lab7")
    rec = tmp_path / "e.json"
    assert main(["evaluate", "--algo", "bug2", "--mazes", str(out), "--phases", "1",
                 "--out", str(rec), "--quiet"]) == 0  # fmt: skip
    ep = json.loads(rec.read_text())["per_maze"][0]["runs"][0]
    assert ep["steps"] >= 1 and np.isfinite(ep["fitness"])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "no maze in it"),
        ("*****\n*P X*\n*****", "line 2 holds 'X'"),
        ("*****\n*P  *\n*****", "no goal ('G')"),
        ("*****\n*P*G*\n*****", "no goal ('G') can be reached"),
        ("***\n" * 201, "at most 200 x 200"),
    ],
)
def test_bad_text_gets_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    with pytest.raises(MazeError):
        import_text(text, "bad")
    src = tmp_path / "bad.txt"
    src.write_text(text)
    out = tmp_path / "bad.json"
    assert main(["maze", "import", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_binary_or_missing_file_is_refused(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    src = tmp_path / "b.txt"
    src.write_bytes(b"\x89PNG\r\n\x1a\n")
    assert main(["maze", "import", str(src), "--out", str(tmp_path / "o.json")]) == 2
    assert "not ASCII" in capsys.readouterr().err
    assert (
        main(["maze", "import", str(tmp_path / "nope.txt"), "--out", str(tmp_path / "o.json")]) == 2
    )
    assert "cannot read" in capsys.readouterr().err


def test_a_corridor_narrower_than_the_robot_is_refused(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """Rooms the robot fits in, joined by a corridor of one 0.15 m cell: the grid is connected,
    but ``import_file`` refuses it, and the command prints that as one line."""
    from neatnc_mj.world.mazeimport import import_file

    full, room = "*" * 54, "*   " + "*" * 46 + "   *"
    src = tmp_path / "narrow.txt"
    src.write_text("\n".join([full, room, "* P " + " " * 46 + " G *", room, full]))
    import_text(src.read_text(), "narrow", min_corridor=0.1)  # the grid itself is fine
    with pytest.raises(MazeError, match="the robot cannot drive from the spawn point"):
        import_file(src, min_corridor=0.1)
    out = tmp_path / "n.json"
    assert main(["maze", "import", str(src), "--out", str(out), "--min-corridor", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"neatnc maze: error: {src}: the robot cannot drive from the spawn point to the goal"
    )
    assert not out.exists()
