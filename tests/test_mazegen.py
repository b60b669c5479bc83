"""Generated mazes: deterministic, valid, solvable by the robot's footprint, 1 m corridors, movers
in open floor; maze-set specs; ``neatnc maze generate``; ``NeatNC/RandomMaze-v0``."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from neatnc_mj.cli.main import main
from neatnc_mj.world.maze import ROBOT_RADIUS, Maze, MazeError, Wall, load_maze
from neatnc_mj.world.mazegen import (
    MIN_CORRIDOR,
    Knobs,
    generate,
    maze_set,
    reachable,
    resolve_maze,
    same_maze,
)

KNOBS = [Knobs(), Knobs(cols=6, rows=4), Knobs(cols=2, rows=1), Knobs(loops=0.5, movers=3)]


def test_same_seed_same_maze_and_known_layouts() -> None:
    assert generate(5).to_dict() == generate(5).to_dict()
    assert not same_maze(generate(5), generate(6))
    # golden figures: a change to the generator (or to numpy's streams) shows here
    m0, m1 = generate(0), generate(1)
    assert (len(m0.walls), m0.start[:2], m0.goal) == (
        9,
        (4.95, 4.866666666666666),
        (6.85, 1.1333333333333333),
    )
    assert m0.walls[4] == Wall(3.9, 0.2, 4.1, 2.1666666666666665)
    assert (len(m1.walls), m1.goal, m1.start[2]) == (10, (1.15, 1.1333333333333333), np.pi / 2)


@pytest.mark.parametrize("knobs", KNOBS, ids=lambda k: k.suffix() or "default")
def test_every_generated_maze_is_valid_and_solvable(knobs: Knobs) -> None:
    phi = np.linspace(0.0, 2 * np.pi, 181)
    for seed in range(60):
        m = generate(seed, knobs)  # Maze.__post_init__ validates it
        assert reachable(m)
        # a disc 1 m across gets through: corridors of at least 1 m all the way
        assert reachable(m, step=0.02, radius=MIN_CORRIDOR / 2 - 0.03)
        assert np.hypot(m.goal[0] - m.start[0], m.goal[1] - m.start[1]) > 1.0
        assert len(m.movers) == knobs.movers
        for mv in m.movers:
            xs, ys = mv.cx + np.sin(phi) * mv.range_x, mv.cy + np.cos(phi) * mv.range_y
            for w in m.walls:  # the mover's whole sweep stays off the walls
                dx = np.maximum(np.maximum(w.x0 - xs, 0), xs - w.x1)
                dy = np.maximum(np.maximum(w.y0 - ys, 0), ys - w.y1)
                assert np.hypot(dx, dy).min() > mv.radius + 0.05
            gap = np.hypot(xs - m.start[0], ys - m.start[1]).min()
            assert gap > mv.radius + ROBOT_RADIUS  # and off the start


def test_reachability_check_sees_a_blocked_goal() -> None:
    m = generate(0)
    gx, gy = m.goal
    box = (
        Wall(gx - 0.5, gy - 0.5, gx + 0.5, gy - 0.3),
        Wall(gx - 0.5, gy + 0.3, gx + 0.5, gy + 0.5),
    )
    box += (
        Wall(gx - 0.5, gy - 0.3, gx - 0.3, gy + 0.3),
        Wall(gx + 0.3, gy - 0.3, gx + 0.5, gy + 0.3),
    )
    walled = Maze(**{**m.__dict__, "walls": m.walls + box})
    assert reachable(m) and not reachable(walled)


def test_movers_on_route_block_the_only_way() -> None:
    # without loops the start's route to the goal is the only way: a block across a mover's
    # cell (a wall box round its glide) cuts it with on_route=1; the default places movers
    # anywhere, and a route too short for the movers is one line
    blocked = 0
    for seed in range(15):
        for on_route in (0, 1):
            m = generate(seed, Knobs(movers=1, on_route=on_route))
            (mv,) = m.movers  # at the centre of its cell: fill the cell but 5 cm at its sides
            hx, hy = 1.9 / 2 - 0.05, 1.8667 / 2 - 0.05  # a 4 x 3 grid's cell: 1.9 x 1.87 m
            box = Wall(mv.cx - hx, mv.cy - hy, mv.cx + hx, mv.cy + hy)
            cut = not reachable(Maze(**{**m.__dict__, "walls": (*m.walls, box)}))
            if on_route:
                assert cut, m.name
            blocked += cut and not on_route
    assert blocked < 15  # anywhere: many movers are off the route
    assert generate(3, Knobs(movers=1, on_route=1)).name == "random@3:movers=1:on_route=1"
    with pytest.raises(MazeError, match="on a route of"):
        generate(1, Knobs(movers=9, on_route=1))


def test_mover_speed_scales_the_drawn_speeds_only() -> None:
    for seed in range(5):
        base = generate(seed, Knobs(movers=2))
        (slow,) = maze_set(f"random@{seed}:movers=2:mover_speed=0.25")
        assert slow.name == f"random@{seed}:movers=2:mover_speed=0.25"
        assert slow.walls == base.walls and slow.start == base.start and slow.goal == base.goal
        for a, b in zip(base.movers, slow.movers, strict=True):
            assert (b.cx, b.cy, b.range_x, b.range_y) == (a.cx, a.cy, a.range_x, a.range_y)
            assert b.speed == a.speed * 0.25 and 0.0075 <= b.speed <= 0.01


def test_maze_sets_and_generated_names() -> None:
    got = maze_set("smaze, random:3@10, random@5:cols=6:movers=1, zigzag")
    assert [m.name for m in got] == [
        "smaze",
        "random@10",
        "random@11",
        "random@12",
        "random@5:cols=6:movers=1",
        "zigzag",
    ]
    assert same_maze(resolve_maze("random@11"), generate(11))
    assert len(resolve_maze("random@5:cols=6:movers=1").movers) == 1


@pytest.mark.parametrize(
    ("spec", "says"),
    [
        ("random:0@1", "random:N@SEED with N >= 1"),
        ("random:x@1", "random:N@SEED"),
        ("random:3@1:cols=20", "corridors"),
        ("random:3@1:colour=2", "bad knob"),
        ("random@1:loops=2", "loops must be a fraction"),
        ("random@1:movers=1:mover_speed=0", "mover_speed must be a factor"),
        ("random@1:movers=1:mover_speed=nan", "mover_speed must be a factor"),
        ("random@1:movers=1:mover_speed=fast", "bad value 'fast' for mover_speed"),
        ("smaze,,zigzag", "empty part"),
        ("", "empty maze set"),
        ("moon", "unknown maze"),
        ("random@-3", "random@SEED"),
    ],
)
def test_bad_set_specs_get_one_line(spec: str, says: str) -> None:
    with pytest.raises(MazeError, match=says) as e:
        maze_set(spec)
    assert "\n" not in str(e.value)


def test_generate_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, png = tmp_path / "m.json", tmp_path / "m.png"
    args = [
        "maze",
        "generate",
        "--seed",
        "17",
        "--movers",
        "2",
        "--out",
        str(out),
        "--png",
        str(png),
    ]
    assert main(args) == 0
    assert same_maze(load_maze(out), generate(17, Knobs(movers=2)))
    assert json.loads(out.read_text())["name"] == "random@17:movers=2"
    assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    assert main(["maze", "generate", "--seed", "1", "--cols", "9", "--out", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "corridors" in err and len(err.splitlines()) == 1 and not bad.exists()
    assert main(["maze", "generate", "--seed", "1", "--out", str(tmp_path / "m.txt")]) == 2


def test_random_maze_env() -> None:
    env = gym.make("NeatNC/RandomMaze-v0", observation="cells", movers=1)
    check_env(env.unwrapped)
    o1, i1 = env.reset(seed=3)
    o2, i2 = env.reset(seed=3)
    assert i1["maze"] == i2["maze"] and np.array_equal(o1, o2)
    names = {env.reset(seed=s)[1]["maze"] for s in range(6)}
    assert len(names) == 6  # a new maze at every reset
    _, info = env.reset(seed=4, options={"maze": "zigzag"})
    assert info["maze"] == "zigzag" and env.unwrapped.maze.name == "zigzag"
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert np.isfinite(r) and info["maze"] == "zigzag"
    env.close()
    fixed = gym.make("NeatNC/RandomMaze-v0", mazes="random:3@100,smaze")
    assert {fixed.reset(seed=s)[1]["maze"] for s in range(20)} == {
        "random@100",
        "random@101",
        "random@102",
        "smaze",
    }
    fixed.close()
