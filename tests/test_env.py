"""The Gymnasium env: checkers, determinism, reward = fitness, registration, bad input."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import neatnc_mj  # noqa: F401  (registers the envs)
from neatnc_mj.envs import ENV_IDS, MazeEnv
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.task.episode import run_episode
from neatnc_mj.world.maze import paper_maze


@pytest.mark.parametrize("env_id", list(ENV_IDS))
@pytest.mark.parametrize("observation", ["radar", "cells"])
def test_both_checkers_pass_without_warnings(env_id: str, observation: str) -> None:
    env = gym.make(env_id, observation=observation)
    assert env.spec.max_episode_steps == 1000
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    assert env.observation_space.shape == ((8,) if observation == "radar" else (21,))
    env.close()


def test_maze_file_env(tmp_path) -> None:  # noqa: ANN001
    from neatnc_mj.world.maze import save_maze

    path = tmp_path / "z.toml"
    save_maze(paper_maze("zigzag"), path)
    env = gym.make("NeatNC/Maze-v0", maze=str(path))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8,) and obs.dtype == np.float32
    env.close()


def test_the_any_maze_id_asks_for_its_maze() -> None:
    """``NeatNC/Maze-v0`` has no maze of its own: without ``maze=`` it says what to pass
    (single env, its vector env and a sync vector of single envs alike), never a silent SMaze."""
    for make in (
        lambda: gym.make("NeatNC/Maze-v0"),
        lambda: gym.make_vec("NeatNC/Maze-v0", 2),
        lambda: gym.make_vec("NeatNC/Maze-v0", 2, vectorization_mode="sync"),
    ):
        with pytest.raises(ValueError, match=r"NeatNC/Maze-v0 needs maze=: a paper maze \(smaze"):
            make()
    assert gym.make("NeatNC/Maze-v0", maze="zigzag").unwrapped.maze.name == "zigzag"
    assert MazeEnv().maze.name == "smaze"  # the class itself keeps its default


def rollout(env: gym.Env, actions: np.ndarray, seed: int) -> tuple[list, list, list]:
    obs, info = env.reset(seed=seed)
    out_obs, rewards, infos = [obs], [], [info]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out_obs.append(obs)
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            break
    return out_obs, rewards, infos


def test_same_seed_identical_rollouts() -> None:
    actions = np.random.default_rng(0).uniform(-1, 1, (150, 2)).astype(np.float32)
    a = rollout(gym.make("NeatNC/Dynamic-v0"), actions, seed=4)
    b = rollout(gym.make("NeatNC/Dynamic-v0"), actions, seed=4)
    np.testing.assert_array_equal(np.array(a[0]), np.array(b[0]))
    assert a[1] == b[1]
    env = gym.make("NeatNC/Dynamic-v0")
    env.reset(seed=4)
    p4 = env.unwrapped.phases
    env.reset(seed=5)
    assert not np.array_equal(p4, env.unwrapped.phases)  # the seed draws the movers' phases


class Replay:
    """A policy that plays a fixed action sequence."""

    def __init__(self, actions: np.ndarray) -> None:
        self.actions, self.t = actions, 0

    def activate(self, inputs):  # noqa: ANN001, ANN201
        a = self.actions[self.t]
        self.t += 1
        return a


@pytest.mark.parametrize("maze", ["smaze", "dynamic"])
def test_return_equals_the_evolution_fitness(maze: str) -> None:
    rng = np.random.default_rng(1)
    actions = np.column_stack([rng.uniform(-0.3, 0.3, 400), rng.uniform(0.2, 1.0, 400)])
    env = MazeEnv(maze)
    _, rewards, infos = rollout(env, actions.astype(np.float32), seed=2)
    phases = env.phases
    sim = Simulator(paper_maze(maze), 1)
    res = run_episode(sim, [Replay(actions.astype(np.float32).astype(np.float64))], "radar", phases)
    assert len(rewards) == res.steps[0]
    assert sum(rewards) == pytest.approx(res.fitness[0], abs=1e-9)
    for k in res.terms:
        assert sum(i["terms"][k] for i in infos[1:]) == pytest.approx(res.terms[k][0], abs=1e-9)
    assert infos[-1]["path_length"] == pytest.approx(res.path_length[0])
    assert infos[-1]["collided"] == bool(res.collided[0])


def test_info_carries_state_and_terms() -> None:
    env = MazeEnv("smaze")
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert set(info["terms"]) == {"displacement", "see_zone", "smoothness", "goal", "collision"}
    assert r == pytest.approx(sum(info["terms"].values()))
    assert info["pose"].shape == (3,) and info["speed"] > 0 and not term and not trunc


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [1.0, 2.0, 3.0]])
def test_bad_actions_are_refused(bad: list) -> None:
    env = MazeEnv("smaze")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array(bad, dtype=np.float32))


def test_bad_options() -> None:
    with pytest.raises(ValueError, match="observation"):
        MazeEnv("smaze", observation="lidar")
    with pytest.raises(ValueError, match="render_mode"):
        MazeEnv("smaze", render_mode="human")
    with pytest.raises(ValueError, match="unknown maze"):
        MazeEnv("moon")


def test_rgb_array_rendering_passes_the_checker() -> None:
    env = gym.make("NeatNC/Zigzag-v0", render_mode="rgb_array", width=160, height=120)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8 and frame.std() > 10
    env.close()
