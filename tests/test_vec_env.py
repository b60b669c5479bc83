"""MazeVecEnv: n robots in one simulator give the episodes of n MazeEnvs; PPO trains on it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

from neatnc_mj.algos.ppo.policy import load_model
from neatnc_mj.algos.ppo.spec import PPOError, PPOSpec
from neatnc_mj.algos.ppo.train import train_ppo
from neatnc_mj.envs import MazeEnv
from neatnc_mj.envs.vec_env import MazeVecEnv


@pytest.mark.parametrize(("maze", "observation"), [("dynamic", "radar"), ("zigzag", "cells")])
def test_vec_env_equals_separate_envs(maze: str, observation: str) -> None:
    n, seed = 3, 10
    venv = MazeVecEnv(maze, n, observation)
    venv.seed(seed)
    envs = [TimeLimit(MazeEnv(maze, observation), 1000) for _ in range(n)]
    obs = venv.reset()
    np.testing.assert_array_equal(obs, [e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(800):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        a[:, 1] = np.abs(a[:, 1])  # mostly forward, so episodes both collide and time out
        obs, rewards, dones, infos = venv.step(a)
        for i, e in enumerate(envs):
            o, r, term, trunc, info = e.step(a[i])
            assert dones[i] == (term or trunc)
            assert rewards[i] == np.float32(r)
            if term or trunc:
                ended += 1
                np.testing.assert_array_equal(infos[i]["terminal_observation"], o)
                assert infos[i]["TimeLimit.truncated"] == trunc
                assert infos[i]["episode"]["r"] == pytest.approx(info["episode_fitness"], abs=1e-9)
                assert infos[i]["arrived"] == info["arrived"]
                o, _ = e.reset()  # as the vec env does on its own
            np.testing.assert_array_equal(obs[i], o)
    assert ended >= n  # every env went through at least one reset
    venv.close()


def test_vec_env_refuses_bad_actions() -> None:
    venv = MazeVecEnv("smaze", 2)
    venv.reset()
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="number of envs"):
        MazeVecEnv("smaze", 0)


def test_ppo_trains_on_many_envs(tmp_path: Path) -> None:
    spec = PPOSpec("dynamic", steps=1024, seed=0, n_steps=512, envs=4)
    r = train_ppo(spec, tmp_path / "run")
    assert r["agent_steps"] == 1024
    model = load_model(tmp_path / "run")
    assert model.n_steps == 128 and model.n_envs == 4  # 4 x 128 = the 512-step rollout
    meta = json.loads((tmp_path / "run" / "checkpoint.json").read_text())
    assert meta["timesteps"] == 1024
    assert json.loads((tmp_path / "run" / "run.json").read_text())["spec"]["envs"] == 4
    with pytest.raises(PPOError, match="--envs must be >= 1 and divide"):
        train_ppo(PPOSpec("dynamic", envs=3), tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_vec_env_renders_every_robot_as_its_own_env_does(tmp_path: Path) -> None:
    n, seed, size = 2, 4, {"width": 64, "height": 48}
    venv = MazeVecEnv("dynamic", n, render_mode="rgb_array", **size)
    envs = [MazeEnv("dynamic", render_mode="rgb_array", **size) for _ in range(n)]
    venv.seed(seed)
    venv.reset()
    for i, e in enumerate(envs):
        e.reset(seed=seed + i)
    a = np.array([[1.0, 1.0], [-1.0, 0.5]])  # the two robots part ways
    for _ in range(5):
        venv.step(a)
        for i, e in enumerate(envs):
            e.step(a[i])
    frames = venv.get_images()
    assert [f.shape for f in frames] == [(48, 64, 3)] * n
    for f, e in zip(frames, envs, strict=True):
        np.testing.assert_array_equal(f, e.render())
    assert not np.array_equal(frames[0], frames[1])
    tiled = venv.render()  # SB3 tiles the robots' frames
    assert tiled.shape == (96, 64, 3)  # one column of two
    with pytest.raises(ValueError, match="render_mode"):
        MazeVecEnv("dynamic", 1, render_mode="human")
    pytest.importorskip("moviepy", reason="SB3's VecVideoRecorder needs moviepy")
    from stable_baselines3.common.vec_env import VecVideoRecorder

    rec = VecVideoRecorder(venv, str(tmp_path), lambda step: step == 0, video_length=3)
    rec.reset()
    for _ in range(4):
        rec.step(a)
    rec.close()
    assert list(tmp_path.glob("*.mp4"))
