"""Gymnasium's vector API: ``make_vec`` gives a ``MazeVectorEnv`` equal to single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers import TimeLimit

from neatnc_mj.envs import MazeEnv
from neatnc_mj.envs.vector import MazeVectorEnv


def assert_same_info(got: dict, want: dict) -> None:
    """The same keys with equal arrays of the same dtypes (dicts compared the same way)."""
    assert sorted(got) == sorted(want)
    for k, v in want.items():
        if isinstance(v, dict):
            assert_same_info(got[k], v)
        elif np.asarray(v).dtype == object:  # e.g. final_obs: an array or None per env
            assert got[k].dtype == object and len(got[k]) == len(v), k
            for g, w in zip(got[k], v, strict=True):
                assert (g is None) == (w is None), k
                if w is not None:
                    np.testing.assert_array_equal(g, w, err_msg=k)
        else:
            np.testing.assert_array_equal(got[k], v, err_msg=k)
            assert np.asarray(got[k]).dtype == np.asarray(v).dtype, k


@pytest.mark.parametrize(
    ("env_id", "observation"), [("NeatNC/Dynamic-v0", "radar"), ("NeatNC/Zigzag-v0", "cells")]
)
def test_make_vec_of_4_equals_4_single_envs_step_for_step(env_id: str, observation: str) -> None:
    n, seed = 4, 7
    venv = gym.make_vec(env_id, num_envs=n, observation=observation)
    assert isinstance(venv.unwrapped, MazeVectorEnv)
    maze = gym.spec(env_id).kwargs["maze"]
    ref = SyncVectorEnv(
        [lambda: TimeLimit(MazeEnv(maze, observation), 1000) for _ in range(n)],
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )
    assert venv.single_observation_space == ref.single_observation_space
    assert venv.observation_space == ref.observation_space
    assert venv.action_space == ref.action_space
    obs, info = venv.reset(seed=seed)
    want, want_info = ref.reset(seed=seed)
    np.testing.assert_array_equal(obs, want)
    assert_same_info(info, want_info)
    rng = np.random.default_rng(1)
    resets = 0
    for _ in range(700):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        a[:, 1] = np.abs(a[:, 1])
        got = venv.step(a)
        exp = ref.step(a)
        for g, e in zip(got[:4], exp[:4], strict=True):
            np.testing.assert_array_equal(g, e)
        assert_same_info(got[4], exp[4])
        assert venv.observation_space.contains(got[0])
        resets += int((got[2] | got[3]).sum())
    assert resets >= n  # episodes ended and were reset along the way
    venv.close()
    ref.close()


def test_seeds_list_none_and_bad() -> None:
    venv = MazeVectorEnv(3, "dynamic")
    a, _ = venv.reset(seed=[5, None, 9])
    b, _ = venv.reset(seed=[5, 11, 9])
    np.testing.assert_array_equal(a[[0, 2]], b[[0, 2]])
    with pytest.raises(ValueError, match="3 values"):
        venv.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.full((3, 2), np.nan))
    venv.close()


def test_render_gives_a_frame_per_env() -> None:
    venv = MazeVectorEnv(2, "zigzag", render_mode="rgb_array", width=64, height=48)
    venv.reset(seed=0)
    venv.step(np.zeros((2, 2)))
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (48, 64, 3)
    venv.close()


def test_a_cleanrl_style_loop_collects_episode_returns() -> None:
    envs = gym.make_vec("NeatNC/SMaze-v0", num_envs=8)
    envs = gym.wrappers.vector.RecordEpisodeStatistics(envs)
    obs, _ = envs.reset(seed=0)
    returns = []
    for _ in range(300):
        obs, reward, term, trunc, info = envs.step(envs.action_space.sample())
        if "episode" in info:
            returns += list(info["episode"]["r"][info["_episode"]])
    assert returns and all(np.isfinite(returns))
    envs.close()


def test_make_vec_takes_the_same_step_autoreset_and_gives_sync_infos() -> None:
    """``gym.make_vec(id, n, autoreset_mode=SAME_STEP)`` (native) equals a same-step
    ``SyncVectorEnv`` of single envs: observations, rewards, ends and every info key, the final
    observations and infos included."""
    n = 3
    venv = gym.make_vec("NeatNC/Dynamic-v0", num_envs=n, autoreset_mode=AutoresetMode.SAME_STEP)
    assert isinstance(venv.unwrapped, MazeVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    ref = SyncVectorEnv(
        [lambda: TimeLimit(MazeEnv("dynamic"), 1000) for _ in range(n)],
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    obs, info = venv.reset(seed=3)
    want, want_info = ref.reset(seed=3)
    np.testing.assert_array_equal(obs, want)
    rng, finals = np.random.default_rng(2), 0
    for _ in range(300):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        got, exp = venv.step(a), ref.step(a)
        for g, e in zip(got[:4], exp[:4], strict=True):
            np.testing.assert_array_equal(g, e)
        finals += "final_obs" in exp[4]
        assert_same_info(got[4], exp[4])
    assert finals > 0
    with pytest.raises(ValueError, match="autoreset_mode must be"):
        gym.make_vec("NeatNC/Dynamic-v0", num_envs=2, autoreset_mode="disabled")
    venv.close()
    ref.close()


def test_wrappers_take_gymnasiums_sync_vectorization() -> None:
    """Gymnasium refuses ``wrappers`` for a ``vector_entry_point`` before our code runs; with
    ``vectorization_mode="sync"`` (the README's advice) they work on the same envs."""
    from gymnasium.wrappers import TransformReward

    with pytest.raises(gym.error.Error, match="wrappers"):
        gym.make_vec("NeatNC/SMaze-v0", num_envs=2, wrappers=[lambda e: e])
    venv = gym.make_vec(
        "NeatNC/SMaze-v0",
        num_envs=2,
        vectorization_mode="sync",
        wrappers=[lambda e: TransformReward(e, lambda r: 2.0 * r)],
    )
    native = gym.make_vec("NeatNC/SMaze-v0", num_envs=2)
    venv.reset(seed=0)
    native.reset(seed=0)
    a = np.array([[0.2, 0.5], [-0.3, 1.0]], dtype=np.float32)
    np.testing.assert_array_equal(venv.step(a)[1], 2.0 * native.step(a)[1])
    venv.close()
    native.close()
