"""The README's "Use it from other RL libraries" snippets, run as written (small budgets)."""

from __future__ import annotations

import sys
from pathlib import Path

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


def test_sb3_evaluation_counts_the_vec_envs_episodes_as_a_monitor_would() -> None:
    """``evaluate_policy`` and ``EvalCallback`` see ``MazeVecEnv``'s own ``info["episode"]`` as a
    ``Monitor``'s: no warning, and the episodes a ``Monitor``-wrapped ``DummyVecEnv`` of
    ``MazeEnv``s gives (same seeds, same policy)."""
    import warnings

    from gymnasium.wrappers import TimeLimit
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from neatnc_mj.envs import MazeEnv
    from neatnc_mj.envs.vec_env import MazeVecEnv

    steps = 40  # short episodes: the policy is untrained
    venv = MazeVecEnv("dynamic", 2, max_episode_steps=steps)
    singles = DummyVecEnv([lambda: Monitor(TimeLimit(MazeEnv("dynamic"), steps))] * 2)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluating = MazeVecEnv("dynamic", 2, max_episode_steps=steps)
        model.learn(64, callback=EvalCallback(evaluating, n_eval_episodes=2, eval_freq=32))
        results = []
        for env in (venv, singles):
            env.seed(5)
            results.append(
                evaluate_policy(model, env, n_eval_episodes=4, return_episode_rewards=True)
            )
    (r_vec, l_vec), (r_one, l_one) = results
    assert l_vec == l_one and len(l_vec) == 4
    assert r_vec == pytest.approx(r_one, abs=1e-6)  # Monitor rounds to 6 decimals
    assert venv.env_is_wrapped(Monitor) == [True, True]
    assert venv.env_is_wrapped(TimeLimit) == [False, False]


def test_the_rl_zoo3_helpers_are_part_of_the_package(capsys: pytest.CaptureFixture) -> None:
    """``neatnc_mj.zoo`` ships the hyperparameters (package data, one entry per paper id) and
    adds them to PPO's ``train`` unless given others; rl-zoo3's ``logs/`` is git-ignored."""
    import neatnc_mj
    from neatnc_mj.envs import ENV_IDS
    from neatnc_mj.zoo import HYPERPARAMS, main, zoo_args

    assert HYPERPARAMS.is_file() and HYPERPARAMS.parent.parent == Path(neatnc_mj.__file__).parent
    conf = ["--conf-file", str(HYPERPARAMS)]
    train = ["--algo", "ppo", "--env", "NeatNC/SMaze-v0"]
    assert zoo_args("train", train) == [*train, *conf]
    assert zoo_args("train", ["--env", "NeatNC/SMaze-v0"])[-2:] == conf  # ppo: rl-zoo3's default
    assert zoo_args("train", [*train, "-conf", "mine.yml"]) == [*train, "-conf", "mine.yml"]
    assert zoo_args("train", ["--algo=sac"]) == ["--algo=sac"]  # the shipped file is PPO's
    assert zoo_args("enjoy", train) == train
    with pytest.raises(ValueError, match="unknown rl-zoo3 tool 'plot'"):
        zoo_args("plot", [])
    assert main(["hyperparams"]) == 0 and capsys.readouterr().out.strip() == str(HYPERPARAMS)
    assert main([]) == 2 and main(["plot"]) == 2
    assert "/logs/" in (Path(__file__).resolve().parent.parent / ".gitignore").read_text().split()
    yaml = pytest.importorskip("yaml")
    table = yaml.safe_load(HYPERPARAMS.read_text())
    assert set(table) == set(ENV_IDS) and table["NeatNC/SMaze-v0"]["gamma"] == 1.0


def test_the_zoo_says_when_rl_zoo3_is_missing(monkeypatch, capsys) -> None:  # noqa: ANN001
    from neatnc_mj.zoo import main

    monkeypatch.setitem(sys.modules, "rl_zoo3", None)  # importing it raises ImportError
    assert main(["train", "--env", "NeatNC/SMaze-v0"]) == 2
    assert "rl-zoo3 is not installed" in capsys.readouterr().err
