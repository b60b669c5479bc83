"""The README's "Use it from other RL libraries" snippets, run as written (small budgets)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")


@pytest.mark.slow  # 16 s: each forkserver child imports the package, MuJoCo and torch
def test_sb3_subproc_vec_env_and_vec_normalize_with_the_module_id_form() -> None:
    """``SubprocVecEnv`` children (SB3 starts them by forkserver) know the ids through the
    ``neatnc_mj:`` prefix, which imports the package in each child before ``gym.make``."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

    venv = make_vec_env(
        "neatnc_mj:NeatNC/SMaze-v0",
        n_envs=2,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        env_kwargs={"observation": "cells"},
    )
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    obs = venv.reset()
    assert obs.shape == (2, 21) and np.isfinite(obs).all()
    assert venv.obs_rms.count > 128  # VecNormalize saw the rollouts
    venv.close()


def test_recurrent_ppo_trains_on_the_sb3_vec_env() -> None:
    """sb3-contrib's ``RecurrentPPO`` (an LSTM policy: memory for the cells) on ``MazeVecEnv``."""
    sb3_contrib = pytest.importorskip("sb3_contrib")
    from neatnc_mj.envs.vec_env import MazeVecEnv

    venv = MazeVecEnv("smaze", 4, observation="cells")
    venv.seed(0)
    model = sb3_contrib.RecurrentPPO(
        "MlpLstmPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu"
    )
    model.learn(128)
    obs = venv.reset()
    action, state = model.predict(obs, state=None, episode_start=np.ones(4, dtype=bool))
    assert action.shape == (4, 2) and state is not None
    venv.close()
