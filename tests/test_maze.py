"""The paper mazes match reference.md to the millimetre; maze files load, save and are checked."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from neatnc_mj.world.maze import (
    Maze,
    MazeError,
    Mover,
    Wall,
    load_maze,
    paper_maze,
    save_maze,
)
from neatnc_mj.world.mazegen import resolve_maze

# reference.md, screen px: borders, inner walls (x0, x1, y0, y1), goal, see zone (x, y, w, h)
BORDERS = [(-10, 790, 0, 20), (-10, 790, 580, 600), (0, 20, -10, 590), (780, 800, -10, 590)]
REFERENCE = {
    "smaze": ([(0, 520, 210, 230), (260, 780, 410, 430)], (720, 505), (200, 430, 580, 150), []),
    "dynamic": (
        [],
        (720, 300),
        (630, 230, 150, 150),
        [
            (400, 80, 15, 60, 0, 0.04),
            (400, 520, 15, 60, 0, 0.04),
            (200, 250, 15, 60, 0, 0.04),
            (700, 180, 15, 60, 0, 0.04),
            (560, 300, 20, 0, 120, 0.03),
        ],
    ),
    "zigzag": (
        [(190, 210, 0, 440), (390, 410, 140, 580), (590, 610, 0, 440)],
        (720, 80),
        (610, 20, 170, 550),
        [(495, 350, 15, 60, 0, 0.03), (670, 470, 15, 80, 0, 0.03)],
    ),
}
MM = 1e-3


def to_m(px_x: float, px_y: float) -> tuple[float, float]:
    return px_x / 100, (600 - px_y) / 100


@pytest.mark.parametrize("name", list(REFERENCE))
def test_paper_maze_matches_reference(name: str) -> None:
    inner, goal, zone, movers = REFERENCE[name]
    m = paper_maze(name)
    assert m.size == (8.0, 6.0)
    assert len(m.walls) == len(BORDERS) + len(inner)
    for w, (x0, x1, y0, y1) in zip(m.walls, BORDERS + inner, strict=True):
        # y flips: the top of a screen box (small py) is the top of ours (large y)
        assert w.x0 == pytest.approx(x0 / 100, abs=MM)
        assert w.x1 == pytest.approx(x1 / 100, abs=MM)
        assert w.y0 == pytest.approx((600 - y1) / 100, abs=MM)
        assert w.y1 == pytest.approx((600 - y0) / 100, abs=MM)
    assert m.start == pytest.approx((0.80, 5.00, 0.0), abs=MM)
    assert m.goal == pytest.approx(to_m(*goal), abs=MM)
    assert m.goal_radius == pytest.approx(0.20, abs=MM)
    zx, zy, zw, zh = zone
    assert m.see_zone == pytest.approx(
        (zx / 100, (600 - zy - zh) / 100, (zx + zw) / 100, (600 - zy) / 100), abs=MM
    )
    assert len(m.movers) == len(movers)
    for mv, (x, y, r, rx, ry, s) in zip(m.movers, movers, strict=True):
        assert (mv.cx, mv.cy) == pytest.approx(to_m(x, y), abs=MM)
        assert (mv.radius, mv.range_x, mv.range_y) == pytest.approx(
            (r / 100, rx / 100, ry / 100), abs=MM
        )
        assert mv.speed == s


def test_aliases_and_hand_values() -> None:
    assert paper_maze(1) == paper_maze("smaze") == paper_maze("S")
    assert paper_maze("2").name == "dynamic"
    assert paper_maze(3).name == "zigzag"
    # the S maze's upper inner wall: px (0..520, 210..230) -> x 0..5.2 m, y 3.7..3.9 m
    assert paper_maze("smaze").walls[4] == Wall(0.0, 3.7, 5.2, 3.9)
    assert paper_maze("smaze").goal == (7.2, 0.95)


def test_unknown_maze_names_the_choices() -> None:
    with pytest.raises(MazeError, match="unknown maze 'nope'.*smaze, dynamic, zigzag"):
        paper_maze("nope")


def test_mover_formula() -> None:
    mv = Mover(4.0, 5.2, 0.15, 0.6, 0.0, 0.04)
    assert mv.position(0.0) == pytest.approx((4.0, 5.2))
    assert mv.position(1.5707963267948966) == pytest.approx((4.6, 5.2))
    v = Mover(5.6, 3.0, 0.2, 0.0, 1.2, 0.03)
    assert v.position(0.0) == pytest.approx((5.6, 4.2))
    assert v.position(3.141592653589793) == pytest.approx((5.6, 1.8))


@pytest.mark.parametrize("suffix", [".json", ".toml"])
@pytest.mark.parametrize("name", list(REFERENCE))
def test_save_load_round_trip(tmp_path: Path, name: str, suffix: str) -> None:
    m = paper_maze(name)
    path = tmp_path / f"{name}{suffix}"
    save_maze(m, path)
    assert load_maze(path) == m
    assert resolve_maze(str(path)) == m


def good() -> dict:
    return paper_maze("zigzag").to_dict()


def write(tmp_path: Path, d: dict | str, suffix: str = ".json") -> Path:
    p = tmp_path / f"maze{suffix}"
    p.write_text(d if isinstance(d, str) else json.dumps(d))
    return p


def _mod(**changes) -> dict:
    d = good()
    for k, v in changes.items():
        if "." in k:
            top, i, fld = k.split(".")
            d[top][int(i)][fld] = v
        elif v is None:
            del d[k]
        else:
            d[k] = v
    return d


BAD = [
    ("not json", "{walls: ", "not valid JSON"),
    ("top level", "[1, 2]", "top level must be a table"),
    ("missing", _mod(goal=None), "missing field.*goal"),
    ("unknown", _mod(colour="red"), "unknown field.*colour"),
    ("goal type", _mod(goal="here"), "goal must be a list of 2 numbers"),
    ("start len", _mod(start=[1, 2]), "start must be a list of 3 numbers"),
    ("wall key", _mod(walls=[{"x0": 0, "y0": 0, "x1": 1}]), r"walls\[0\] is missing key.*y1"),
    (
        "wall outside",
        _mod(walls=[{"x0": 9, "y0": 1, "x1": 10, "y1": 2}]),
        r"walls\[0\] lies outside",
    ),
    (
        "wall inverted",
        _mod(walls=[{"x0": 2, "y0": 1, "x1": 1, "y1": 2}]),
        r"walls\[0\] needs x1 > x0",
    ),
    ("start in wall", _mod(start=[2.0, 3.0, 0.0]), r"start .* inside walls\[4\]"),
    ("goal in wall", _mod(goal=[4.0, 3.0]), r"goal .* inside walls\[5\]"),
    ("goal outside", _mod(goal=[9.0, 3.0]), "goal .* outside the arena"),
    ("negative radius", _mod(**{"movers.0.radius": -0.1}), r"movers\[0\].radius must be positive"),
    ("negative range", _mod(**{"movers.1.range_x": -1}), r"movers\[1\] ranges must be >= 0"),
    ("goal radius", _mod(goal_radius=0), "goal_radius must be positive"),
    ("nan", _mod(goal=[float("nan"), 1.0]), "finite"),
    ("huge arena", _mod(size=[1e308, 1e308]), r"size must be two lengths in metres, each in"),
    (
        "start in a mover",
        _mod(**{"movers.0.cx": 0.9, "movers.0.cy": 5.0, "movers.0.range_x": 0.05}),
        r"movers\[0\] covers the start",
    ),
]


@pytest.mark.parametrize(("case", "content", "message"), BAD, ids=[b[0] for b in BAD])
def test_bad_maze_file_is_refused_naming_file_and_field(
    tmp_path: Path, case: str, content: dict | str, message: str
) -> None:
    path = write(tmp_path, content)
    with pytest.raises(MazeError, match=message) as err:
        load_maze(path)
    assert str(path) in str(err.value)


def test_bad_toml_and_suffix(tmp_path: Path) -> None:
    with pytest.raises(MazeError, match="not valid TOML"):
        load_maze(write(tmp_path, "name = [", ".toml"))
    with pytest.raises(MazeError, match=r"must end in \.json or \.toml"):
        load_maze(write(tmp_path, "{}", ".yaml"))
    with pytest.raises(MazeError, match="cannot read maze file"):
        load_maze(tmp_path / "absent.json")
    binary = tmp_path / "binary.json"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(MazeError, match="not a text file") as err:
        load_maze(binary)
    assert str(binary) in str(err.value) and "\n" not in str(err.value)


def test_hand_written_toml(tmp_path: Path) -> None:
    text = """
name = "corridor"
size = [4.0, 2.0]
start = [0.5, 1.0, 0.0]
goal = [3.5, 1.0]
goal_radius = 0.2
see_zone = [3.0, 0.5, 4.0, 1.5]

[[walls]]
x0 = 0.0
y0 = 0.0
x1 = 4.0
y1 = 0.1

[[movers]]
cx = 2.0
cy = 1.0
radius = 0.15
range_x = 0.0
range_y = 0.5
speed = 0.05
"""
    m = load_maze(write(tmp_path, text, ".toml"))
    assert isinstance(m, Maze)
    assert m.walls == (Wall(0.0, 0.0, 4.0, 0.1),)
    assert m.movers[0].range_y == 0.5


def test_atomic_writes_get_the_usual_file_mode(tmp_path: Path) -> None:
    import os

    path = tmp_path / "m.json"
    save_maze(paper_maze("smaze"), path)
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]  # no temporary file left


def test_atomic_writes_follow_another_umask_without_touching_it(tmp_path: Path) -> None:
    import subprocess
    import sys

    code = (
        "import os, sys; os.umask(0o027); from neatnc_mj.core.io import write_atomic; "
        "write_atomic(sys.argv[1], 'x'); print(oct(os.umask(0o027)))"
    )
    path = tmp_path / "f.txt"
    p = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "0o27"  # the umask was left as it was
    assert path.stat().st_mode & 0o777 == 0o640
