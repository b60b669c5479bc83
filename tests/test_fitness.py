"""Each fitness term against hand-computed cases; the terms add up to the fitness."""

from __future__ import annotations

import numpy as np
import pytest

from neatnc_mj.task import fitness as f
from neatnc_mj.task.episode import evaluate
from neatnc_mj.world.maze import Maze, Wall

ZONE = (2.0, 0.2, 7.8, 1.7)


def test_displacement_hand_cases() -> None:
    goal = np.array([3.0, 4.0])
    p0 = np.array([[0.0, 0.0]])
    # straight at the goal: all of a 0.05 m step counts, in cm
    assert f.displacement(p0, np.array([[0.03, 0.04]]), goal)[0] == pytest.approx(5.0)
    # sideways (perpendicular to the goal direction): nothing
    assert f.displacement(p0, np.array([[0.04, -0.03]]), goal)[0] == pytest.approx(0.0)
    # away from the goal: negative
    assert f.displacement(p0, np.array([[-0.03, -0.04]]), goal)[0] == pytest.approx(-5.0)
    # along x only: projection 0.1 * 3/5 m = 6 cm
    assert f.displacement(p0, np.array([[0.1, 0.0]]), goal)[0] == pytest.approx(6.0)
    # standing on the goal centre: defined as 0, not NaN
    assert f.displacement(goal[None], goal[None] + 0.01, goal)[0] == 0.0


def test_see_zone_box_overlap() -> None:
    pos = np.array([[3.0, 1.0], [3.0, 1.74], [3.0, 1.76], [1.96, 1.0], [1.94, 1.0], [9, 9]])
    # the 10 x 10 px box (half side 5 cm) overlaps the zone up to 5 cm outside its edges
    np.testing.assert_array_equal(f.see_zone(pos, ZONE), [10, 10, 0, 10, 0, 0])


def test_smoothness_goal_collision() -> None:
    np.testing.assert_allclose(
        f.smoothness(np.array([0.0, 1.0, -0.5, 2.0])), [0, -0.05, -0.025, -0.1]
    )
    assert f.goal(1) == pytest.approx(5000 + 5 * 999)
    assert f.goal(1000) == pytest.approx(5000.0)
    assert f.goal(400) == pytest.approx(8000.0)
    assert f.collision() == -100.0


def test_step_terms_and_accumulator() -> None:
    goal = np.array([1.0, 0.0])
    prev = np.array([[0.0, 0.0], [0.0, 0.0]])
    cur = np.array([[0.02, 0.0], [0.0, 0.02]])
    terms = f.step_terms(
        prev,
        cur,
        np.array([0.4, -1.0]),
        10,
        np.array([False, True]),
        np.array([True, False]),
        goal,
        (-1.0, -1.0, 1.0, 1.0),
    )
    np.testing.assert_allclose(terms["displacement"], [2.0, 0.0])
    np.testing.assert_allclose(terms["see_zone"], [10.0, 10.0])
    np.testing.assert_allclose(terms["smoothness"], [-0.02, -0.05])
    np.testing.assert_allclose(terms["goal"], [5000 + 5 * 990, 0.0])
    np.testing.assert_allclose(terms["collision"], [0.0, -100.0])
    acc = f.Fitness(3)
    acc.add(np.array([0, 2]), terms)
    acc.add(np.array([0]), {k: v[:1] for k, v in terms.items()})
    np.testing.assert_allclose(acc.total, [2 * (2 + 10 - 0.02 + 9950), 0.0, -0.05 + 10 - 100])


class Constant:
    """A policy that always outputs the same (angular, linear)."""

    def __init__(self, out0: float, out1: float) -> None:
        self.out = [out0, out1]

    def activate(self, inputs):  # noqa: ANN001, ANN201
        return self.out


def corridor() -> Maze:
    walls = (Wall(0, 0, 4, 0.1), Wall(0, 1.9, 4, 2), Wall(0, 0, 0.1, 2), Wall(3.9, 0, 4, 2))
    return Maze(
        "corridor", (4.0, 2.0), walls, (0.5, 1.0, 0.0), (3.0, 1.0), 0.2, (2.0, 0.5, 2.5, 1.5)
    )


def test_episode_terms_add_up_and_match_hand_values() -> None:
    res = evaluate(
        corridor(), [Constant(0.0, 1.0), Constant(0.5, 1.0), Constant(0.0, -1.0)], "cells", None
    )
    total = sum(res.terms[k] for k in f.TERMS)
    np.testing.assert_allclose(res.fitness, total)
    # agent 0 drives straight onto the goal: progress ~ 2.2 m minus the 0.3 m arrival radius
    assert res.arrived[0] and not res.collided[0]
    t = res.steps[0]
    assert res.terms["goal"][0] == pytest.approx(5000 + 5 * (1000 - t))
    assert res.terms["displacement"][0] == pytest.approx(100 * (3.0 - 0.5 - 0.3), abs=3.0)
    assert res.terms["smoothness"][0] == 0.0
    # see zone x 2.0..2.5 (+-5 cm box) at 0.3 m/s and 3 cm a step: about 20 steps of +10
    assert 150 <= res.terms["see_zone"][0] <= 220
    assert res.path_length[0] == pytest.approx(100 * (res.terms["displacement"][0] / 100), rel=0.01)
    # agent 1 curves into a wall: collision once, smoothness -0.025 on every step
    assert res.collided[1] and res.terms["collision"][1] == -100.0
    assert res.terms["smoothness"][1] == pytest.approx(-0.025 * res.steps[1])
    # agent 2 stands still for the whole episode
    assert res.steps[2] == 1000 and abs(res.fitness[2]) < 1.0


def test_non_finite_network_outputs_do_not_crash_an_episode() -> None:
    res = evaluate(
        corridor(),
        [
            Constant(float("nan"), float("inf")),
            Constant(0.0, float("nan")),
            Constant(float("-inf"), 1.0),
        ],
        "cells",
        None,
        max_steps=30,
    )
    assert np.isfinite(res.fitness).all()
    # inf saturates like any output beyond 1 (full speed); nan counts as 0 (half speed)
    assert res.path_length[0] == pytest.approx(2 * res.path_length[1], rel=0.1)
    assert res.terms["smoothness"][0] == 0.0
    assert res.terms["smoothness"][2] == pytest.approx(-0.05 * res.steps[2])  # |-inf| -> 1


def test_the_envs_terms_are_evolutions_kernel_and_equal_the_numpy_terms() -> None:
    """``one_step_terms`` (one env) and ``batch_step_terms`` (the vector envs, each robot at its
    own step) come from evolution's compiled kernel and equal ``step_terms`` value for value,
    arrivals at their own step, collisions, the see zone and the geodesic fitness included."""
    from neatnc_mj.world.geodesic import field_for
    from neatnc_mj.world.maze import paper_maze

    rng = np.random.default_rng(5)
    n = 64
    prev = np.column_stack([rng.uniform(0, 8, n), rng.uniform(0, 6, n), rng.uniform(-3, 3, n)])
    cur = prev + rng.normal(0, 0.03, (n, 3))
    cur[:4] = prev[:4]  # standing still
    out0 = rng.uniform(-1.5, 1.5, n)
    out0[4] = 0.0
    t = rng.integers(1, 1000, n)
    collided, arrived = rng.random(n) < 0.2, rng.random(n) < 0.2
    arrived &= ~collided
    maze = paper_maze("smaze")
    goal, zone = np.asarray(maze.goal), np.asarray(maze.see_zone, dtype=np.float64)
    for distance in (None, field_for(maze)):
        got = f.batch_step_terms(prev, cur, out0, t, collided, arrived, goal, zone, distance)
        for i in range(n):
            want = f.step_terms(
                prev[i : i + 1, :2],
                cur[i : i + 1, :2],
                out0[i : i + 1],
                int(t[i]),
                collided[i : i + 1],
                arrived[i : i + 1],
                goal,
                maze.see_zone,
                distance,
            )
            one = f.one_step_terms(
                prev[i : i + 1],
                cur[i : i + 1],
                out0[i : i + 1],
                int(t[i]),
                collided[i : i + 1],
                arrived[i : i + 1],
                goal,
                zone,
                distance,
            )
            for k, name in enumerate(f.TERMS):
                assert got[name][i] == want[name][0] == one[k], (name, i)
    assert arrived.any() and collided.any()
    # the vector envs' step end in one kernel (paper fitness): the same terms, their sum as
    # numpy adds the rows in turn, the returns, the step count on by one, the episode's end
    t[5], collided[5], arrived[5] = 900, False, False  # the last step of a 900-step episode
    got = f.batch_step_terms(prev, cur, out0, t, collided, arrived, goal, zone)
    steps, returns = t - 1, rng.uniform(-50, 50, n)
    start_returns = returns.copy()
    table, reward = np.empty((len(f.TERMS), n)), np.empty(n)
    terminated, truncated, done = np.empty(n, bool), np.empty(n, bool), np.empty(n, bool)
    src = rng.uniform(-1, 1, (n, 21)) / 3.0  # the observations as float64 (thirds: not exact)
    obs = np.empty((n, 21), np.float32)
    ended = f.batch_step_end(prev, cur, out0, steps, collided, arrived, goal, zone, 900, table,
                             reward, returns, terminated, truncated, done, src, obs)  # fmt: skip
    want_reward = np.zeros(n)
    for k, name in enumerate(f.TERMS):
        np.testing.assert_array_equal(table[k], got[name])
        np.add(want_reward, got[name], out=want_reward)
    np.testing.assert_array_equal(reward, want_reward)
    np.testing.assert_array_equal(returns, start_returns + want_reward)
    np.testing.assert_array_equal(steps, t)
    np.testing.assert_array_equal(terminated, collided | arrived)
    np.testing.assert_array_equal(truncated, (t >= 900) & ~(collided | arrived))
    assert truncated[5]
    np.testing.assert_array_equal(done, terminated | truncated)
    assert ended == done.sum() > 0
    np.testing.assert_array_equal(obs, src.astype(np.float32))


def test_a_step_hook_adds_a_term_and_is_gone_when_taken_out() -> None:
    """``episode.STEP_HOOKS``: a study's extra term, charged for every step an agent ran."""
    from neatnc_mj.algos.classical.controllers import WallFollower
    from neatnc_mj.task import episode as ep_mod
    from neatnc_mj.world.maze import reset_phases
    from neatnc_mj.world.mazegen import resolve_maze

    maze = resolve_maze("dynamic")

    def run() -> ep_mod.EpisodeResult:
        return ep_mod.evaluate(
            maze, [WallFollower(), WallFollower()], "cells", reset_phases(maze, 3)
        )

    base = run()

    def toll(e: ep_mod.Episode, ran: np.ndarray) -> None:
        e.total.sums["collision"][ran] -= 1.0

    ep_mod.STEP_HOOKS.append(toll)
    try:
        charged = run()
    finally:
        ep_mod.STEP_HOOKS.remove(toll)
    np.testing.assert_array_equal(charged.steps, base.steps)  # the robots drove the same
    np.testing.assert_allclose(charged.fitness, base.fitness - base.steps, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(run().fitness, base.fitness)
