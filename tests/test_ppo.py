"""PPO baseline: a tiny run trains, saves, loads, predicts the same, resumes, refuses bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos.ppo.policy import load_model, predict_actions
from neatnc_mj.algos.ppo.spec import PAPER, PPOError, PPOSpec
from neatnc_mj.algos.ppo.train import train_ppo
from neatnc_mj.cli.main import main
from neatnc_mj.core.io import read_signed_pickle


def test_paper_settings() -> None:
    assert PAPER == {
        "gamma": 1.0,
        "gae_lambda": 1.0,
        "n_steps": 4096,
        "batch_size": 128,
        "learning_rate": 3e-4,
        "net_arch": [128, 128],
    }


def test_tiny_training_run(tmp_path: Path) -> None:
    spec = PPOSpec("dynamic", steps=512, seed=0, n_steps=256, batch_size=128)
    r = train_ppo(spec, tmp_path / "run")
    assert r["algo"] == "ppo" and r["agent_steps"] == 512
    for key in ("best_fitness", "path_length", "success", "wall_time_s", "seed", "versions"):
        assert key in r
    final = json.loads((tmp_path / "run" / "final_episode.json").read_text())
    assert final["fitness"] == pytest.approx(sum(final["terms"].values()))
    assert final["fitness"] == r["best_fitness"]
    model = load_model(tmp_path / "run")
    assert model.policy.net_arch == [128, 128] or model.policy.net_arch == {
        "pi": [128, 128],
        "vf": [128, 128],
    }
    assert (model.gamma, model.gae_lambda, model.learning_rate) == (1.0, 1.0, 3e-4)
    obs = np.random.default_rng(0).uniform(0, 1, (16, 8)).astype(np.float32)
    again = load_model(tmp_path / "run")
    np.testing.assert_array_equal(predict_actions(model, obs), predict_actions(again, obs))
    # training changed the policy: the saved model is not the initial one
    fresh = train_ppo(PPOSpec("dynamic", steps=1, seed=0, n_steps=256), tmp_path / "fresh")
    assert fresh["agent_steps"] == 256
    assert not np.array_equal(
        predict_actions(load_model(tmp_path / "fresh"), obs), predict_actions(model, obs)
    )
    # a finished run resumes to its result
    assert train_ppo(None, tmp_path / "run", resume=True) == r
    # and renders: the deterministic episode re-run, one frame per step plus the start
    import imageio.v2 as iio

    mp4 = tmp_path / "ppo.mp4"
    args = ["render", str(tmp_path / "run"), "--out", str(mp4), "--width", "160", "--height", "96"]
    assert main([*args, "--quiet"]) == 0
    assert iio.get_reader(mp4).count_frames() == final["steps"] + 1


def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(PPOError, match="--steps"):
        train_ppo(PPOSpec("smaze", steps=0), tmp_path / "a")
    with pytest.raises(PPOError, match="batch_size"):
        train_ppo(PPOSpec("smaze", n_steps=64, batch_size=128), tmp_path / "b")
    assert main(["train-ppo", "--maze", "moon", "--out", str(tmp_path / "c")]) == 2
    assert "unknown maze 'moon'" in capsys.readouterr().err
    assert main(["train-ppo", "--resume", str(tmp_path / "nothing")]) == 2
    assert "no PPO run" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "c").exists()


@pytest.mark.parametrize(
    ("envs", "train"),
    [
        (1, None),
        pytest.param(8, None, marks=pytest.mark.slow),
        pytest.param(2, "random:3@0,dynamic", marks=pytest.mark.slow),
    ],
)
def test_killed_training_resumes_exactly(tmp_path: Path, envs: int, train: str | None) -> None:
    """SIGKILLed after a checkpoint (taken mid-episode) and resumed, a run ends with the same
    parameters, episodes and result as one never stopped: the envs, SB3's last observations and
    the RNGs are all restored."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from stable_baselines3 import PPO

    args = ["--maze", "dynamic", "--steps", "1536", "--seed", "1", "--n-steps", "256"]
    args += ["--envs", str(envs), "--quiet"]
    if train is not None:  # many mazes, a new one at every episode, each env its own simulator
        args += ["--train-mazes", train]
    assert main(["train-ppo", *args, "--out", str(tmp_path / "ref")]) == 0
    run = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "neatnc_mj", "train-ppo", *args, "--out", str(run)],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not (run / "checkpoint.json").is_file() and time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before it could be killed"
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (run / "result.json").exists()
    state = read_signed_pickle(run / "checkpoint.pkl")
    assert 256 <= state["meta"]["timesteps"] < 1536
    vec = state["env"]
    sims = [e.unwrapped.sim for e in vec.envs] if hasattr(vec, "envs") else [vec.sim]
    assert any(s.t > 0 for s in sims)  # mid-episode: resuming from a reset would differ
    assert main(["train-ppo", "--resume", str(run), "--quiet"]) == 0
    a = PPO.load(tmp_path / "ref" / "model.zip", device="cpu").policy.state_dict()
    b = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
    assert a.keys() == b.keys() and all(bool((a[k] == b[k]).all()) for k in a)
    logs = [json.loads((d / "checkpoint.json").read_text()) for d in (tmp_path / "ref", run)]
    assert logs[0]["episodes"] == logs[1]["episodes"] and logs[0]["episodes"]
    r, ref = (json.loads((d / "result.json").read_text()) for d in (run, tmp_path / "ref"))
    keep = ("best_fitness", "path_length", "success", "agent_steps", "episodes")
    assert {k: r[k] for k in keep} == {k: ref[k] for k in keep}
    if train is not None:
        assert r["per_maze"] == ref["per_maze"] and len(r["per_maze"]) == 4


def test_a_corrupt_ppo_checkpoint_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    def stop(done: int, total: int) -> None:
        if done > 300:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train_ppo(
            PPOSpec("smaze", steps=768, seed=1, n_steps=256), tmp_path / "run", on_progress=stop
        )
    ck = tmp_path / "run" / "checkpoint.pkl"
    ck.write_bytes(ck.read_bytes()[:100])
    assert main(["train-ppo", "--resume", str(tmp_path / "run")]) != 0
    err = capsys.readouterr().err
    assert "checkpoint.pkl does not match its signature" in err
    assert len(err.strip().splitlines()) == 1


def test_the_checkpoint_holds_the_rollouts_update(tmp_path: Path) -> None:
    """The checkpoint after the first rollout is taken after its update: it equals the policy
    of a run that stops after exactly that one rollout and update (same seed)."""
    import io

    from stable_baselines3 import PPO

    def stop(done: int, total: int) -> None:
        if done > 300:  # in the second rollout
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train_ppo(
            PPOSpec("smaze", steps=768, seed=1, n_steps=256), tmp_path / "a", on_progress=stop
        )
    train_ppo(PPOSpec("smaze", steps=256, seed=1, n_steps=256), tmp_path / "b")
    state = read_signed_pickle(tmp_path / "a" / "checkpoint.pkl")
    a = PPO.load(io.BytesIO(state["model"]), device="cpu").policy.state_dict()
    b = PPO.load(tmp_path / "b" / "model.zip", device="cpu").policy.state_dict()
    assert a.keys() == b.keys() and all(bool((a[k] == b[k]).all()) for k in a)


@pytest.mark.slow  # two short RecurrentPPO trainings and three LSTM episodes: 10-25 s
def test_a_recurrent_run_trains_loads_and_keeps_its_memory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--recurrent trains sb3-contrib's RecurrentPPO; the run loads without unpickling, its
    evaluation episode carries the LSTM state from step to step (the same episode as stepping
    the policy by hand with its state, not as one that forgets it), and a resume after a
    stop equals the run never stopped."""
    from sb3_contrib import RecurrentPPO

    from neatnc_mj.algos.ppo.policy import EpisodePolicy, run_policy
    from neatnc_mj.algos.ppo.spec import make_env
    from neatnc_mj.world.maze import paper_maze

    args = ["--maze", "dynamic", "--steps", "256", "--seed", "2", "--n-steps", "128"]
    args += ["--observation", "cells", "--recurrent", "--quiet"]
    run = tmp_path / "run"
    assert main(["train-ppo", *args, "--out", str(run)]) == 0
    assert json.loads((run / "run.json").read_text())["spec"]["recurrent"] is True
    model = load_model(run)
    assert isinstance(model, RecurrentPPO) and model.policy.lstm_actor.hidden_size == 128
    maze = paper_maze("dynamic")
    ep = run_policy(model, maze, "cells", 5)

    def episode(forget: bool) -> float:
        env, act = make_env(maze, "cells", 5), EpisodePolicy(model)
        obs, _ = env.reset(seed=5)
        total, done = 0.0, False
        while not done:
            if forget:
                act.new_episode()
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            total, done = total + float(reward), terminated or truncated
        return total

    assert ep["fitness"] == episode(forget=False) != episode(forget=True)
    # the live viewer's controller is the same policy, memory and all, new at each episode
    from neatnc_mj.algos import load_run
    from neatnc_mj.studies.viewer import _policy

    act, obs = _policy(load_run(run)), np.linspace(0, 1, 21)
    first = act(obs)
    assert isinstance(act, EpisodePolicy) and not np.array_equal(act(obs), first)
    act.new_episode()
    np.testing.assert_array_equal(act(obs), first)
    # evaluate takes it
    out = tmp_path / "eval.json"
    assert (
        main(["evaluate", str(run), "--mazes", "zigzag", "--phases", "1", "--out", str(out)]) == 0
    )
    assert json.loads(out.read_text())["overall"]["episodes"] == 1

    # stopped after its first update and resumed: the same weights as the run never stopped
    def stop(done: int, total: int) -> None:
        if done > 130:
            raise KeyboardInterrupt

    spec = PPOSpec("dynamic", steps=256, seed=2, n_steps=128, observation="cells", recurrent=True)
    with pytest.raises(KeyboardInterrupt):
        train_ppo(spec, tmp_path / "again", on_progress=stop)
    train_ppo(None, tmp_path / "again", resume=True)
    a, b = (load_model(d).policy.state_dict() for d in (run, tmp_path / "again"))
    assert a.keys() == b.keys() and all(bool((a[k] == b[k]).all()) for k in a)
