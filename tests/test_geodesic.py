"""The distance along the maze: exact on hand-made mazes, the straight line in an open arena."""

from __future__ import annotations

import math

import numpy as np
import pytest

from neatnc_mj.world.geodesic import GROWTH, RESOLUTION, GeodesicField
from neatnc_mj.world.maze import Maze, Wall, paper_maze

BORDER = (
    Wall(0.0, 0.0, 4.0, 0.05),
    Wall(0.0, 1.95, 4.0, 2.0),
    Wall(0.0, 0.0, 0.05, 2.0),
    Wall(3.95, 0.0, 4.0, 2.0),
)


def corridor(*inner: Wall) -> Maze:
    return Maze("corridor", (4.0, 2.0), BORDER + inner, (0.5, 1.0, 0.0), (3.5, 1.0), 0.2,
                (3.0, 0.5, 4.0, 1.5))  # fmt: skip


def test_an_open_arena_is_the_straight_line_to_the_grids_resolution() -> None:
    f = GeodesicField(corridor())
    rng = np.random.default_rng(0)
    pts = rng.uniform([0.2, 0.2], [3.8, 1.8], (2000, 2))
    straight = np.hypot(*(pts - [3.5, 1.0]).T)
    assert np.abs(f(pts) - straight).max() < RESOLUTION / 2
    nodes = np.array([[0.5, 1.0], [1.0, 0.5], [3.0, 1.5]])  # on grid nodes: exact
    np.testing.assert_allclose(f(nodes), np.hypot(*(nodes - [3.5, 1.0]).T), atol=1e-12)


def test_a_wall_between_is_gone_round_at_its_grown_corners() -> None:
    f = GeodesicField(corridor(Wall(1.9, 0.0, 2.1, 1.5)))  # a gap at the top
    g = GROWTH
    c1, c2 = np.array([1.9 - g, 1.5 + g]), np.array([2.1 + g, 1.5 + g])
    start, goal = np.array([0.5, 1.0]), np.array([3.5, 1.0])
    want = np.hypot(*(c1 - start)) + (c2[0] - c1[0]) + np.hypot(*(goal - c2))
    assert f(start[None])[0] == pytest.approx(want, abs=1e-5)
    # beyond the wall, in sight of the goal: the straight line
    assert f(np.array([[3.0, 0.5]]))[0] == pytest.approx(math.hypot(0.5, 0.5), abs=1e-9)
    # two walls in a zigzag: round the first's top corners, then the second's bottom ones
    f2 = GeodesicField(corridor(Wall(1.4, 0.0, 1.6, 1.5), Wall(2.4, 0.5, 2.6, 2.0)))
    a, b = np.array([1.4 - g, 1.5 + g]), np.array([1.6 + g, 1.5 + g])
    c, d = np.array([2.4 - g, 0.5 - g]), np.array([2.6 + g, 0.5 - g])
    want2 = (np.hypot(*(a - start)) + (b[0] - a[0]) + np.hypot(*(c - b)) + (d[0] - c[0])
             + np.hypot(*(goal - d)))  # fmt: skip
    assert f2(start[None])[0] == pytest.approx(want2, abs=1e-5)


def test_the_paper_mazes_are_longer_along_the_maze_and_finite_everywhere() -> None:
    for name in ("smaze", "dynamic", "zigzag"):
        m = paper_maze(name)
        f = GeodesicField(m)
        start = np.array(m.start[:2])
        assert f(start[None])[0] >= np.hypot(*(start - m.goal)) - 1e-9
        assert np.isfinite(f.grid).all()
    # the S maze's way round its two walls is far longer than the straight line
    m = paper_maze("smaze")
    s = np.array(m.start[:2])
    assert GeodesicField(m)(s[None])[0] > 1.5 * np.hypot(*(s - m.goal))


def test_the_geodesic_fitness_pays_the_way_round_not_the_push_into_the_wall() -> None:
    from neatnc_mj.task import fitness as fit

    m = Maze("behind", (4.0, 2.0), BORDER + (Wall(1.9, 0.0, 2.1, 1.5),), (1.0, 0.3, 0.0),
             (2.5, 0.3), 0.2, (2.3, 0.1, 2.7, 0.5))  # fmt: skip
    f = GeodesicField(m)
    prev = np.array([[1.5, 0.3, 0.0], [1.5, 0.3, 0.0]])
    cur = np.array([[1.6, 0.3, 0.0], [1.5, 0.4, 0.0]])  # into the wall; up, towards the gap
    args = (np.zeros(2), 1, np.zeros(2, bool), np.zeros(2, bool), np.array(m.goal), m.see_zone)
    paper, geo = fit.Fitness(2), fit.Fitness(2, f)
    for total in (paper, geo):
        total.add_step(np.arange(2), prev, cur, *args)
    p, g = paper.sums["displacement"], geo.sums["displacement"]
    assert p[0] == pytest.approx(10.0) and abs(p[1]) < 1e-9  # straight line: push into the wall
    assert g[1] > 5.0 and g[0] < 0.3 * p[0]  # along the maze: the way round pays
    want = 100 * (f(prev[:, :2]) - f(cur[:, :2]))
    np.testing.assert_allclose(g, want)
    for k in ("see_zone", "smoothness", "goal", "collision"):  # every other term as the paper's
        np.testing.assert_array_equal(geo.sums[k], paper.sums[k])


def test_an_evolution_run_with_the_geodesic_fitness_records_and_replays_it(tmp_path) -> None:
    import json

    from neatnc_mj.algos.neat.evolve import evolve
    from neatnc_mj.algos.neat.replay import replay
    from neatnc_mj.algos.neat.spec import RunSpec

    r = evolve(RunSpec("zigzag", "neat-nc", 1, 6, seed=3, fitness="geodesic"), tmp_path / "g",
               workers=1)  # fmt: skip
    assert json.loads((tmp_path / "g" / "run.json").read_text())["spec"]["fitness"] == "geodesic"
    again = replay(tmp_path / "g")
    assert again["reproduces"] and again["fitness"] == r["best_fitness"]
    paper = evolve(RunSpec("zigzag", "neat-nc", 1, 6, seed=3), tmp_path / "p", workers=1)
    assert paper["best_fitness"] != r["best_fitness"]


def test_the_envs_reward_with_the_geodesic_fitness() -> None:
    from gymnasium.utils.env_checker import check_env

    from neatnc_mj.envs import MazeEnv
    from neatnc_mj.envs.batch import RobotBatch
    from neatnc_mj.world.geodesic import field_for

    env = MazeEnv("zigzag", "cells", fitness="geodesic")
    check_env(env, skip_render_check=True)
    f = field_for(env.maze)
    env.reset(seed=1)
    batch = RobotBatch("zigzag", 1, "cells", fitness="geodesic")
    batch.seed(0, 1)
    batch.reset([0])
    rng = np.random.default_rng(0)
    moved = 0.0
    for _ in range(30):
        a = rng.uniform(-1, 1, 2)
        before = env.state.pose[0, :2].copy()
        obs, reward, done, _, info = env.step(a)
        step = batch.step(a[None])
        want = 100 * (f(before[None]) - f(env.state.pose[:1, :2]))[0]
        assert info["terms"]["displacement"] == pytest.approx(want, abs=1e-9)
        assert step.reward[0] == reward  # the vector envs' reward is the same code
        assert {k: float(v[0]) for k, v in step.terms.items()} == info["terms"]
        assert np.array_equal(step.obs[0], obs) and step.done[0] == done == (step.ended == 1)
        moved += abs(want)
        if done:
            break
    assert moved > 1.0
    with pytest.raises(ValueError, match="fitness must be one of paper, geodesic"):
        MazeEnv("zigzag", fitness="straight")


def test_a_ppo_run_with_the_geodesic_reward_records_it_and_renders_its_episode(tmp_path) -> None:
    pytest.importorskip("stable_baselines3")
    import json

    from neatnc_mj.algos import load_run
    from neatnc_mj.algos.ppo.spec import PPOSpec
    from neatnc_mj.algos.ppo.train import train_ppo
    from neatnc_mj.studies.traces import winner_trace

    spec = PPOSpec("dynamic", steps=256, seed=2, n_steps=128, batch_size=64, envs=2,
                   fitness="geodesic")  # fmt: skip
    train_ppo(spec, tmp_path / "p")
    assert json.loads((tmp_path / "p" / "run.json").read_text())["spec"]["fitness"] == "geodesic"
    info = load_run(tmp_path / "p")
    winner_trace(info)  # re-scores the stored episode with the same reward, or raises
