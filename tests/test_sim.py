"""The simulator in physics: driving, turning, collisions, arrival, movers, determinism."""

from __future__ import annotations

import io
import pickle
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.physics import kernels
from neatnc_mj.physics.simulator import TOUCH_SLACK, SimulationError, Simulator
from neatnc_mj.world.maze import Maze, Mover, Wall, paper_maze
from neatnc_mj.world.robot import RADIUS

FULL_AHEAD = np.array([[0.0, 1.0]])
STAND = np.array([[0.0, -1.0]])

BOX = (Wall(0, 0, 6, 0.1), Wall(0, 3.9, 6, 4), Wall(0, 0, 0.1, 4), Wall(5.9, 0, 6, 4))


def arena(start=(1.0, 2.0, 0.0), goal=(5.0, 3.5), walls=(), movers=()) -> Maze:
    return Maze(
        name="test",
        size=(6.0, 4.0),
        walls=BOX + tuple(walls),
        start=start,
        goal=goal,
        goal_radius=0.2,
        see_zone=(4.0, 3.0, 5.9, 3.9),
        movers=tuple(movers),
    )


def test_reset_state_shapes() -> None:
    sim = Simulator(paper_maze("dynamic"), 3, seed=1)
    s = sim.reset()
    assert s.t == 0
    assert s.pose.shape == (3, 3) and s.speed.shape == (3,) and s.path_length.shape == (3,)
    assert s.cells.shape == (3, 21) and s.radar.shape == (3, 8) and s.movers.shape == (5, 2)
    np.testing.assert_allclose(s.pose, [[0.8, 5.0, 0.0]] * 3, atol=1e-3)
    assert not s.collided.any() and not s.arrived.any()


def test_straight_full_command_for_5s() -> None:
    sim = Simulator(arena(start=(0.5, 2.0, 0.0)), 1, seed=0)
    sim.reset()
    xs = [sim.step(FULL_AHEAD).pose[0, 0] for _ in range(50)]
    s = sim.state()
    dist = s.pose[0, 0] - 0.5
    # from first principles: at v_max = 0.3 m/s once up to speed (0.55 s), 0.9 m in the last 3 s,
    # to the README's 0.1%
    assert xs[-1] - xs[-31] == pytest.approx(0.9, rel=1e-3)
    assert s.speed[0] == pytest.approx(0.30, rel=1e-3)
    assert 1.5 - 0.3 * 0.55 < dist < 1.5  # the start-up costs less than its 0.55 s
    assert abs(np.degrees(s.pose[0, 2])) < 0.5
    assert abs(s.pose[0, 1] - 2.0) < 0.005
    assert s.path_length[0] == pytest.approx(100 * dist, rel=1e-3)  # cm


def test_turn_on_the_spot_at_full_command() -> None:
    sim = Simulator(arena(), 1, seed=0)
    sim.reset()
    headings = []
    for _ in range(30):
        s = sim.step(np.array([[1.0, -1.0]]))
        headings.append(s.pose[0, 2])
    rate = np.diff(np.unwrap(headings))[-10:].mean() / 0.1
    assert rate == pytest.approx(1.2, rel=1e-3)  # the command's yaw rate, to the README's 0.1%
    assert np.hypot(*(s.pose[0, :2] - [1.0, 2.0])) < 0.02  # on the spot
    # and the other way, clockwise
    sim.reset()
    for _ in range(20):
        s = sim.step(np.array([[-1.0, -1.0]]))
    assert s.pose[0, 2] < -1.5


def test_collision_with_a_wall_on_the_step_it_touches() -> None:
    wall_x = 2.0
    sim = Simulator(arena(walls=[Wall(wall_x, 1.0, 2.2, 3.0)]), 1, seed=0)
    s = sim.reset()
    gaps = []
    for _ in range(60):
        s = sim.step(FULL_AHEAD)
        gaps.append(wall_x - s.pose[0, 0] - RADIUS)  # chassis to wall face, m
        if s.collided[0]:
            break
    assert s.collided[0] and not s.arrived[0]
    assert gaps[-2] > 0  # the step before: not yet touching
    assert gaps[-1] < 0.004  # at most one 10 ms substep (<= 3 mm) before the touch
    frozen = s.pose.copy()
    for _ in range(3):
        s = sim.step(FULL_AHEAD)
    np.testing.assert_array_equal(s.pose, frozen)  # stays put, costs no physics
    assert s.collided[0]


def test_arrival_on_the_step_it_reaches_the_goal() -> None:
    sim = Simulator(arena(start=(3.0, 3.5, 0.0), goal=(5.0, 3.5)), 1, seed=0)
    sim.reset()
    dists = []
    for _ in range(100):
        s = sim.step(FULL_AHEAD)
        dists.append(np.hypot(*(s.pose[0, :2] - [5.0, 3.5])))
        if s.arrived[0]:
            break
    assert s.arrived[0] and not s.collided[0]
    assert dists[-1] < 0.30 <= dists[-2]
    frozen = s.pose.copy()
    s = sim.step(FULL_AHEAD)
    assert s.arrived[0]
    np.testing.assert_array_equal(s.pose, frozen)


def test_movers_follow_the_formula() -> None:
    maze = paper_maze("dynamic")
    sim = Simulator(maze, 2, seed=7)
    sim.reset()
    phase0 = np.random.default_rng(7).uniform(0, 2 * np.pi, len(maze.movers))
    for t in range(1, 6):
        s = sim.step(np.zeros((2, 2)))
        for i, mv in enumerate(maze.movers):
            phi = phase0[i] + t * mv.speed
            want = (mv.cx + np.sin(phi) * mv.range_x, mv.cy + np.cos(phi) * mv.range_y)
            np.testing.assert_allclose(s.movers[i], want, atol=1e-12)
            # and the world the sensors see has the mover there
            np.testing.assert_allclose(sim._scratch.mocap_pos[i, :2], want, atol=1e-12)


def test_a_mover_that_hits_the_robot_is_a_collision() -> None:
    # a mover sweeping along x through the standing robot at (2, 2)
    mv = Mover(cx=2.0, cy=2.0, radius=0.15, range_x=1.0, range_y=0.0, speed=0.05)
    sim = Simulator(arena(start=(2.0, 2.0, 0.0), movers=[mv]), 1, seed=3)
    sim.reset()
    phase = sim._phase.copy()
    expect = None
    for t in range(1, 200):
        # the mover glides over 10 substeps; contact when centres are closer than 0.25 m
        sub = phase + mv.speed * ((t - 1) + np.arange(1, 11) / 10)
        x = mv.cx + np.sin(sub) * mv.range_x
        if expect is None and (np.abs(x - 2.0) < 0.25 - 1e-3).any():
            expect = t
        s = sim.step(STAND)
        if s.collided[0]:
            break
    assert s.collided[0]
    assert s.t == expect


def test_same_seed_same_trajectory() -> None:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (80, 4, 2))
    runs = []
    for _ in range(2):
        sim = Simulator(paper_maze("dynamic"), 4, seed=11)
        states = [sim.reset()] + [sim.step(a) for a in actions]
        runs.append(states)
    for a, b in zip(*runs, strict=True):
        for f in (
            "pose",
            "speed",
            "path_length",
            "collided",
            "arrived",
            "cells",
            "radar",
            "movers",
        ):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    other = Simulator(paper_maze("dynamic"), 4, seed=12).reset()
    assert not np.array_equal(other.movers, runs[0][0].movers)


@pytest.mark.parametrize("n", [1, 3])
def test_advance_is_step_without_the_copy(n: int) -> None:
    # advance + state() gives step's states bit for bit (the one-robot path and the general
    # one); live holds the simulator's own arrays, current after every advance
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (120, n, 2))
    stepped, advanced = (
        Simulator(paper_maze("zigzag"), n, seed=4),
        Simulator(paper_maze("zigzag"), n, seed=4),
    )
    stepped.reset(), advanced.reset()
    for a in actions:
        want = stepped.step(a)
        assert advanced.advance(a) is None
        got = advanced.state()
        for f in ("pose", "speed", "path_length", "collided", "arrived", "cells", "radar"):
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f))
            np.testing.assert_array_equal(getattr(advanced.live, f), getattr(want, f))
        np.testing.assert_array_equal(got.movers, want.movers)
    assert want.collided.any() or want.arrived.any()  # the episodes ended on the way


def test_threads_give_the_same_trajectory() -> None:
    actions = np.random.default_rng(1).uniform(-1, 1, (40, 6, 2))
    out = []
    for threads in (1, 2):
        with Simulator(paper_maze("zigzag"), 6, seed=5, threads=threads) as sim:
            sim.reset()
            for a in actions:
                s = sim.step(a)
            out.append(s)
    np.testing.assert_array_equal(out[0].pose, out[1].pose)
    np.testing.assert_array_equal(out[0].cells, out[1].cells)


def test_agents_do_not_interact() -> None:
    acts = np.random.default_rng(2).uniform(-1, 1, (40, 2))
    solo = Simulator(paper_maze("dynamic"), 1, seed=4)
    solo.reset()
    pair = Simulator(paper_maze("dynamic"), 2, seed=4)
    pair.reset()
    for a in acts:
        s1 = solo.step(a[None])
        # agent 1 copies agent 0: same place, same commands, they would collide if they could
        s2 = pair.step(np.stack([a, a]))
    np.testing.assert_array_equal(s1.pose[0], s2.pose[0])
    np.testing.assert_array_equal(s2.pose[0], s2.pose[1])


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        (np.zeros((2, 2)), r"shape \(1, 2\)"),
        (np.array([[np.nan, 0.0]]), "finite"),
        (np.array([[0.0, np.inf]]), "finite"),
    ],
)
def test_bad_actions(actions: np.ndarray, message: str) -> None:
    sim = Simulator(arena(), 1)
    sim.reset()
    with pytest.raises(ValueError, match=message):
        sim.step(actions)


def test_divergence_is_reported_not_reset() -> None:
    sim = Simulator(arena(), 2, seed=0)
    sim.reset()
    sim._state[1, sim._qvel + 6] = np.nan  # a wheel speed gone bad
    with pytest.raises(SimulationError, match=r"diverged .*agent\(s\) \[1\] at control step 1"):
        sim.step(np.zeros((2, 2)))


def test_bad_parameters() -> None:
    with pytest.raises(ValueError, match="n_agents"):
        Simulator(arena(), 0)
    with pytest.raises(ValueError, match="timestep must divide"):
        Simulator(arena(), 1, timestep=0.03)


@pytest.mark.parametrize("maze_name", ["zigzag", "dynamic"])
def test_touch_broadphase_never_misses_a_mujoco_contact(maze_name: str) -> None:
    """The cheap 2D test that picks agents for the final-state contact check is conservative:
    every chassis contact MuJoCo finds at random poses hugging walls and movers is flagged."""
    import mujoco

    maze = paper_maze(maze_name)
    sim = Simulator(maze, 1, seed=0)
    sim.reset()
    m = sim.model
    d = mujoco.MjData(m)
    chassis = m.geom("robot/chassis").id
    rng = np.random.default_rng(1)
    movers = sim.mover_positions()
    d.mocap_pos[:, :2] = movers
    d.mocap_pos[:, 2] = 0.15
    found = flagged = 0
    for _ in range(1500):
        if rng.random() < 0.5 or not len(movers):
            w = maze.walls[rng.integers(len(maze.walls))]
            x, y = rng.uniform(w.x0 - 0.12, w.x1 + 0.12), rng.uniform(w.y0 - 0.12, w.y1 + 0.12)
        else:
            cx, cy = movers[rng.integers(len(movers))]
            a, r = rng.uniform(0, 2 * np.pi), rng.uniform(0.2, 0.32)
            x, y = cx + r * np.cos(a), cy + r * np.sin(a)
        h = rng.uniform(-np.pi, np.pi)
        mujoco.mj_resetData(m, d)
        d.mocap_pos[:, :2] = movers
        d.mocap_pos[:, 2] = 0.15
        d.qpos[:2] = x, y
        d.qpos[3:7] = np.cos(h / 2), 0, 0, np.sin(h / 2)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        touch = any(chassis in (c.geom1, c.geom2) for c in d.contact[: d.ncon])
        # the broadphase the simulator's sensing runs (inside kernels.sense_poses)
        near = np.array([[x, y]]), sim._walls, np.asarray(movers)[None], sim._mv[:, 2]
        may = kernels.may_touch(*near, RADIUS + TOUCH_SLACK)[0]
        found += touch
        flagged += may
        assert may or not touch, f"contact at ({x:.3f}, {y:.3f}) missed by the broadphase"
    assert found > 100 and flagged < 1500  # both cases occur


def test_kinematic_motion_is_the_papers_toy_step_for_step() -> None:
    """``motion="kinematic"``: heading += 0.12 clip(out0); v <- 0.9 v + 0.1 target (0.3 m/s x
    clip((out1 + 1) / 2)); a move of v x 0.1 s along the new heading (the authors' Agent.move)."""
    sim = Simulator(arena(start=(1.0, 2.0, 0.0)), 1, seed=0, motion="kinematic")
    (x, y, th), v = sim.reset().pose[0], 0.0  # the settled start (within a micron of the maze's)
    rng = np.random.default_rng(2)
    for _ in range(40):
        a = rng.uniform(-1, 1, 2)
        s = sim.step(a[None])
        th += 0.12 * np.clip(a[0], -1, 1)
        v = 0.9 * v + 0.1 * 3.0 * np.clip((a[1] + 1) / 2, 0, 1) / 10
        x, y = x + np.cos(th) * v * 0.1, y + np.sin(th) * v * 0.1
        np.testing.assert_allclose(s.pose[0, :2], [x, y], atol=1e-12)
        assert np.cos(s.pose[0, 2] - th) == pytest.approx(1.0, abs=1e-12)
        assert s.speed[0] == pytest.approx(v, abs=1e-12)
    # driving straight at the right wall (inner face x = 5.9) ends in a collision at its face
    sim = Simulator(arena(start=(5.0, 2.0, 0.0)), 1, seed=0, motion="kinematic")
    sim.reset()
    for _ in range(200):
        s = sim.step(np.array([[0.0, 1.0]]))
        if s.collided[0]:
            break
    # the first pose (steps of at most 3 cm) where the chassis overlaps the wall
    assert s.collided[0] and 5.9 - 0.1 < s.pose[0, 0] <= 5.9 - 0.1 + 0.03
    with pytest.raises(ValueError, match="motion"):
        Simulator(arena(), 1, motion="teleport")


def _one_robot_run(maze: str, observation: str, cells: str, one_path: bool, perturb=None):
    """Four episodes of a one-robot env (two of the wall follower, two of random actions): per
    step the reward, pose, cells, radar, movers, speed, path and full physics state; each end."""
    from neatnc_mj.algos.classical.controllers import WallFollower
    from neatnc_mj.envs import MazeEnv

    env = MazeEnv(
        maze, observation=observation, sense=("cells", "radar"), cells=cells, perturb=perturb
    )
    env.sim.one_robot_path = one_path
    rng = np.random.default_rng(0)
    rows, ends, clear = [], [], 0
    for episode in range(4):
        env.reset(seed=episode)
        follower = WallFollower()
        for _ in range(1000):
            s = env.state
            wall = episode < 2
            a = np.array(follower.activate(s.cells[0])) if wall else rng.uniform(-1, 1, 2)
            _, reward, terminated, _, info = env.step(a)
            s, clear = env.state, clear + env.sim._clear[0]
            rows.append(
                np.concatenate([[reward], s.pose[0], s.cells[0], s.radar[0], s.movers.ravel()])
            )
            rows[-1] = np.concatenate([rows[-1], s.speed, s.path_length, env.sim._state[0]])
            if terminated:
                break
        ends.append((info["arrived"], info["collided"]))
    env.close()
    return np.array(rows), ends, clear


@pytest.mark.parametrize(
    ("maze", "observation", "cells", "perturb"),
    [
        ("dynamic", "cells", "spine", None),
        ("dynamic", "cells", "spine:ahead=1", None),
        ("random@3:movers=2", "radar", "spine", None),
        ("smaze", "cells", "geometry", None),
        ("smaze", "cells", "rays", None),
        ("random@2:movers=1", "cells", "paper", None),
        ("dynamic", "cells", "spine", "default,delay=0:2,mover_speed=1:2"),
        ("random@3:movers=2", "radar", "spine", "default"),
    ],
)
def test_the_one_robot_path_is_the_general_path_bit_for_bit(
    maze, observation, cells, perturb
) -> None:
    """A one-robot simulator (the Gymnasium env's) steps in its own loop of ``mj_step1`` and
    ``mj_step2``, or one ``mj_step`` call far from everything, with its sensing in three
    compiled calls: every number equals the n-agent path's, touches, movers and arrivals
    included, perturbed or not."""
    fast, fast_ends, clear = _one_robot_run(maze, observation, cells, True, perturb)
    general, general_ends, _ = _one_robot_run(maze, observation, cells, False, perturb)
    assert fast_ends == general_ends
    assert fast.shape == general.shape
    assert (fast.view(np.uint64) == general.view(np.uint64)).all()
    assert any(c for _, c in fast_ends)
    assert perturb is not None or any(a for a, _ in fast_ends)
    assert 0 < clear < len(fast)  # both ways of stepping ran


def _tail_run(maze: str, one_path: bool) -> tuple[np.ndarray, int, int]:
    """Five robots of one simulator until all have ended, four driving at random (they end
    early) and one following the wall: per step every robot's pose, cells, radar, path, ends and
    full state; how many steps had one robot left and how many of those it was clear of
    everything."""
    from neatnc_mj.algos.classical.controllers import WallFollower
    from neatnc_mj.world.mazegen import resolve_maze

    sim = Simulator(resolve_maze(maze), 5, seed=1)
    sim.one_robot_path = one_path
    s = sim.reset()
    follower, rng = WallFollower(), np.random.default_rng(0)
    rows, lone, clear = [], 0, 0
    for _ in range(1000):
        if s.done.all():
            break
        a = np.vstack([rng.uniform(-1, 1, (4, 2)), follower.activate(s.cells[4])])
        if (~s.done).sum() == 1:
            lone += 1
            clear += bool(sim._clear[np.flatnonzero(~s.done)[0]])
        s = sim.step(a)
        rows.append(np.concatenate([s.pose.ravel(), s.cells.ravel(), s.radar.ravel()]))
        rows[-1] = np.concatenate([rows[-1], s.path_length, s.collided, s.arrived])
        rows[-1] = np.concatenate([rows[-1], sim._state.ravel(), s.movers.ravel()])
    return np.array(rows), lone, clear


@pytest.mark.parametrize(
    ("maze", "near_walls"), [("random@3:movers=2", True), ("dynamic", True), ("smaze", False)]
)
def test_the_last_running_robot_steps_as_rollout_bit_for_bit(maze: str, near_walls: bool) -> None:
    """With one robot left among several (a chunk's tail in evolution) the simulator steps it
    as the one-robot path does: every number equals stepping it through ``rollout``."""
    fast, lone, clear = _tail_run(maze, True)
    general, lone_g, _ = _tail_run(maze, False)
    assert lone == lone_g and lone > 0
    assert fast.shape == general.shape
    assert (fast.view(np.uint64) == general.view(np.uint64)).all()
    assert 0 < clear <= lone  # the one-call way ran
    assert (clear < lone) == near_walls  # and the substep loop where the robot came near a wall


def test_one_robot_divergence_is_reported() -> None:
    sim = Simulator(arena(), 1, seed=0)
    sim.reset()
    sim._state[0, sim._qvel + 6] = np.nan
    with pytest.raises(SimulationError, match=r"diverged .*agent\(s\) \[0\] at control step 1"):
        sim.step(np.zeros((1, 2)))


def test_a_pickled_one_robot_simulator_goes_on_exactly() -> None:
    import pickle

    maze = paper_maze("dynamic")
    sim = Simulator(maze, 1, seed=3)
    sim.reset()
    rng = np.random.default_rng(1)
    acts = np.column_stack([rng.uniform(-0.3, 0.3, 40), np.full(40, 0.6)])
    for a in acts[:20]:
        sim.step(a[None])
    copy = pickle.loads(pickle.dumps(sim))
    for a in acts[20:]:
        want, got = sim.step(a[None]), copy.step(a[None])
        assert (want.pose == got.pose).all() and (want.cells == got.cells).all()
        assert (sim._state == copy._state).all()


@pytest.mark.parametrize("n", [1, 3])
def test_the_profile_times_physics_and_sensing_of_every_running_agent(n: int) -> None:
    sim = Simulator(arena(), n, seed=0, profile=True)
    sim.reset()
    running = 0
    for _ in range(5):
        running += int((~sim.state().done).sum())
        sim.step(np.tile(FULL_AHEAD, (n, 1)))
    t = sim.timings
    assert t["physics_agents"] == t["sensed"] == running == 5 * n
    assert t["physics_s"] > 0 and t["sensing_s"] > 0
    assert Simulator(arena(), n).timings["physics_s"] == 0.0  # off by default


def _old_package(tmp: Path, rev: str) -> str:
    """``rev``'s package under another name in ``tmp`` (as ``scripts/bench_against.py``)."""
    root = Path(__file__).resolve().parent.parent
    tar = subprocess.run(["git", "-C", str(root), "archive", rev, "neatnc_mj"], capture_output=True)
    if tar.returncode:
        pytest.skip(f"{rev} is not in this checkout's history")
    subprocess.run(["tar", "-x", "-C", str(tmp)], input=tar.stdout, check=True)
    (tmp / "neatnc_mj").rename(tmp / "neatnc_old")
    for f in (tmp / "neatnc_old").rglob("*.py"):
        f.write_text(re.sub(r"\bneatnc_mj\b", "neatnc_old", f.read_text()))
    (tmp / "assets").symlink_to(root / "assets")
    sys.path.insert(0, str(tmp))
    return "neatnc_old"


class _Renamed(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> object:
        return super().find_class(module.replace("neatnc_old", "neatnc_mj"), name)


@pytest.mark.slow
def test_a_simulator_pickled_before_the_split_goes_on_exactly(tmp_path: Path) -> None:
    """A simulator pickled by the flat simulator of f0e8653 (a PPO checkpoint's env) goes on
    under this one as it would have there: one robot, and three with their own movers."""
    import importlib

    pkg = _old_package(tmp_path, "f0e8653")
    old = importlib.import_module(f"{pkg}.physics.simulator")
    maze = importlib.import_module(f"{pkg}.world.maze").paper_maze("dynamic")
    rng = np.random.default_rng(5)
    try:
        for n, cells in ((1, "spine"), (3, "spine"), (2, "rays")):
            sim = old.Simulator(maze, n, seed=2, cells=cells)
            sim.reset()
            if n == 3:
                sim.reset_agents(np.array([1]), rng.uniform(0, 6, (1, len(maze.movers))))
            acts = np.column_stack([rng.uniform(-0.5, 0.5, (60, n)), np.full((60, n), 0.7)])
            acts = acts.reshape(60, 2, n).transpose(0, 2, 1)
            for a in acts[:20]:
                sim.step(a)
            new = _Renamed(io.BytesIO(pickle.dumps(sim))).load()
            assert type(new) is Simulator
            for a in acts[20:]:
                want, got = sim.step(a), new.step(a)
                for f in ("pose", "cells", "radar", "movers", "collided", "path_length"):
                    assert getattr(want, f).tobytes() == getattr(got, f).tobytes(), f
                assert sim._state.tobytes() == new._state.tobytes()
            assert want.t == got.t == 60
    finally:
        sys.path.remove(str(tmp_path))


def _full_everywhere(sim: Simulator) -> Simulator:
    """``sim`` stepping every agent on the full model (today's world in every collision pass):
    the reference the clear model must equal."""
    st = sim._stepper
    st.clear_model = st.model
    pt = sim._perturber
    if pt is not None:  # every episode's clear model its full one
        physics = pt._physics
        pt._physics = lambda values: (lambda m, _, s0: (m, m, s0))(*physics(values))
        pt.clear_models = list(pt.models)
    return sim


def _drive(sim: Simulator, actions: np.ndarray) -> np.ndarray:
    """Every agent's full state and sensing after each step of ``actions`` (steps, n, 2)."""
    sim.reset()
    rows = []
    for a in actions:
        s = sim.step(a)
        rows.append(np.concatenate([sim._state.ravel(), s.cells.ravel(), s.radar.ravel()]))
        rows[-1] = np.concatenate([rows[-1], s.collided, s.path_length])
    return np.array(rows)


@pytest.mark.parametrize(
    ("maze", "n", "perturb"),
    [
        ("dynamic", 1, None),
        ("dynamic", 6, None),
        ("zigzag", 4, "default"),
        ("random@3:movers=2", 1, "friction=0.5:2,mass=0.5:2,motor=0.5:2,wheel_radius=0.8:1.2"),
    ],
)
def test_the_clear_model_steps_as_the_full_model_bit_for_bit(maze, n, perturb) -> None:
    """Agents clear of every wall and mover step in the world without them in the collision
    pass: every number equals stepping them in the full world, perturbed or not, one robot or
    many, up to and through their touches."""
    from neatnc_mj.world.mazegen import resolve_maze

    m = resolve_maze(maze)
    rng = np.random.default_rng(4)
    acts = np.stack([rng.uniform(-0.6, 0.6, (300, n)), rng.uniform(0.2, 1.0, (300, n))], -1)
    fast = Simulator(m, n, seed=2, perturb=perturb)
    got = _drive(fast, acts)
    want = _drive(_full_everywhere(Simulator(m, n, seed=2, perturb=perturb)), acts)
    assert (got.view(np.uint64) == want.view(np.uint64)).all()
    counts = fast.clear_counts
    assert counts["clear"] > 30 and counts["rerun"] == 0  # the guard never guessed wrong
    assert want[-1, -2 * n : -n].any()  # some touched a wall or mover on the way


def _at_the_wall(
    mode: str, n: int, speed: float = 0.0, mover: bool = False
) -> tuple[np.ndarray, dict[str, int]]:
    """Robot 0's full state and touch per step, and the clear model's counts: it drives at full
    speed at a wall from 1 m (``speed``: it starts that fast), or stands while a mover sweeps
    into it (``mover``); the others stand far off. ``mode``: ``guarded`` (the simulator as it
    is), ``full`` (every step on the full model: the reference), ``prior`` (the guess loosened:
    clear whenever the chassis is not within reach right now, whatever its speed and the movers'
    glide) or ``loose`` (that, and no check of what a step on the clear model met)."""
    mv = [Mover(cx=2.5, cy=3.4, radius=0.15, range_x=1.0, range_y=0.0, speed=0.08)] if mover else []
    sim = Simulator(arena(start=(1.015, 2.0, 0.0), walls=[Wall(2.3, 1.0, 2.5, 3.0)], movers=mv), n)
    if mode == "full":
        _full_everywhere(sim)
    elif mode in ("prior", "loose"):
        sim._senses.far = RADIUS + TOUCH_SLACK
        sim._movers.reach = sim._movers.radii
    if mode == "loose":
        sim._stepper.reach, sim._stepper.lever = 0.0, 0.0
    sim.reset(phases=[-1.2] if mover else None)
    for i in range(1, n):
        sim.place(i, 1.0, 0.6 + 0.1 * i, 0.0)
    if mover:
        sim.place(0, 2.5, 3.4, 0.0)
    if speed:
        sim._state[0, 1 + sim.model.nq] = speed  # qvel x: already moving that fast
        sim.place(0, 1.015, 2.0, 0.0)
    act = np.tile([0.0, -1.0], (n, 1))
    if not mover:
        act[0] = [0.0, 1.0]
    rows = []
    for _ in range(80):
        s = sim.step(act)
        rows.append(np.concatenate([sim._state[0], s.collided[:1]]))
        if s.collided[0]:
            break
    return np.array(rows), sim.clear_counts


@pytest.mark.parametrize(
    ("n", "speed", "mover"), [(1, 0.0, False), (3, 0.0, False), (3, 1.5, False), (2, 0.0, True)]
)
def test_the_guard_keeps_a_robot_that_reaches_a_wall_on_the_full_model(
    n: int, speed: float, mover: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A robot that reaches a wall or mover within a step (driving at the wall; already fast;
    a mover sweeping into it) touches it as in the full world, bit for bit; with the guard
    loosened it does not (so the first check fails when the guard is loosened)."""
    from neatnc_mj.physics import stepping

    def same(a: np.ndarray, b: np.ndarray) -> bool:
        return a.shape == b.shape and bool((a.view(np.uint64) == b.view(np.uint64)).all())

    ref, _ = _at_the_wall("full", n, speed, mover)
    assert ref[-1, -1] and len(ref) > 3  # it touched, some steps on
    guarded, counts = _at_the_wall("guarded", n, speed, mover)
    assert same(guarded, ref) and counts["clear"] > 0
    monkeypatch.setattr(stepping, "CLEAR_SPEED", np.inf)
    # a wrong guess is caught: the step runs again on the full model
    prior, counts = _at_the_wall("prior", n, speed, mover)
    assert same(prior, ref) and counts["rerun"] > 0
    loose, _ = _at_the_wall("loose", n, speed, mover)
    assert not same(loose, ref)
