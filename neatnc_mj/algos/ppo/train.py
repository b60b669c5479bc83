"""The paper's deep-RL baseline: Stable-Baselines3 PPO on the radar observation.

Settings from the paper's Table 1: MLP [128, 128] actor-critic, gamma 1.0, GAE lambda 1.0,
n_steps 4096, batch 128, learning rate 3e-4, 500,000 steps, truncation at 1,000 steps. A run
folder holds the model (``model.zip``), a checkpoint after every rollout's update
(``checkpoint.pkl``: the model, the envs exactly as they are, mid-episode, and the torch, numpy
and Python RNG states, so that a resumed run equals an uninterrupted one; ``checkpoint.json``: the
episode log), both written atomically, and the same ``result.json`` record as an evolution run:
the deterministic policy is run once at the end and its return is the run's fitness.
"""

from __future__ import annotations

import contextlib
import io
import json
import random
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.algos.ppo import spec as ppo_spec
from neatnc_mj.algos.ppo.policy import run_policy
from neatnc_mj.algos.ppo.spec import (
    LSTM_SIZE,
    PAPER,
    PPOError,
    PPOSpec,
    _algo_class,
    _sb3,
    make_env,
)
from neatnc_mj.core.io import (
    UntrustedFile,
    atomic_path,
    read_signed_pickle,
    write_json,
    write_signed_pickle,
)
from neatnc_mj.runs.folder import RunFolder
from neatnc_mj.runs.runjson import read_run_json, write_run_json
from neatnc_mj.world.maze import Maze, maze_from_dict
from neatnc_mj.world.mazegen import resolve_maze


def _save_atomic(model: Any, path: Path) -> None:
    with atomic_path(path, suffix=".tmp.zip") as tmp:
        model.save(tmp)


def _rng_state() -> dict[str, Any]:
    import torch

    return {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),  # noqa: NPY002 (SB3 draws minibatches from it)
        "random": random.getstate(),
    }


def _set_rng(state: dict[str, Any]) -> None:
    import torch

    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    random.setstate(state["random"])


def _save_checkpoint(model: Any, meta: dict[str, Any], path: Path) -> None:
    """The whole training state after an update, in one file (written atomically): SB3's model
    (its last observations and episode starts included; a recurrent one's LSTM states), the envs,
    the RNGs, the episode log."""
    buf = io.BytesIO()
    model.save(buf)
    state = {"model": buf.getvalue(), "env": model.get_env(), "rng": _rng_state(), "meta": meta}
    lstm = getattr(model, "_last_lstm_states", None)  # RecurrentPPO's memory, which save leaves
    if lstm is not None:
        state["lstm"] = lstm
    write_signed_pickle(path, state)


def _read_checkpoint(path: Path, trust: bool = False) -> dict[str, Any]:
    """A PPO checkpoint signed by this user's key (or any, with ``trust``), or a one-line
    ``PPOError``."""
    try:
        state = read_signed_pickle(path, trust)
    except UntrustedFile:
        raise  # as it is: its message names the file and --trust-checkpoint
    except Exception as e:  # noqa: BLE001 (unpickling raises anything at all)
        why = " ".join(str(e).split()) or type(e).__name__
        raise PPOError(f"{path} is unreadable (truncated or corrupt: {why})") from None
    if not isinstance(state, dict) or not {"model", "env", "rng", "meta"} <= set(state):
        raise PPOError(f"{path} is not a PPO checkpoint of this program")
    return state


def train_ppo(
    spec: PPOSpec | None, out: str | Path, *, resume: bool = False, **kwargs: Any
) -> dict[str, Any]:
    """Train (or resume) PPO in folder ``out`` and return its result record (see ``_train``
    for the options). A new run and a resume hold the folder's lock while they write it: a
    second process starting or resuming a run in the same folder is refused in one line."""
    out = Path(out)
    with contextlib.ExitStack() as hold:
        if resume and out.is_dir():
            busy = f"{out} is being resumed by another process (or still runs): wait for it to end"
            hold.enter_context(RunFolder(out).lock(busy))
        return _train(spec, out, resume=resume, hold=hold, **kwargs)


def _train(
    spec: PPOSpec | None,
    out: str | Path,
    *,
    resume: bool = False,
    hold: contextlib.ExitStack,
    on_progress: Callable[[int, int], None] | None = None,
    tensorboard: str | Path | None = None,
    trust_checkpoint: bool = False,
) -> dict[str, Any]:
    """Train (or resume) PPO in folder ``out`` and return its result record; with
    ``tensorboard``, SB3's logger writes its scalars there (subfolder ``ppo_0``)."""
    sb3 = _sb3()
    from stable_baselines3.common.callbacks import BaseCallback

    from neatnc_mj.runs.provenance import versions

    out = Path(out)
    if resume:
        if not RunFolder(out).run.is_file():
            raise PPOError(f"{out} holds no PPO run to resume (no run.json)")
        algo, stored, _ = read_run_json(out)
        if algo != "ppo":
            raise PPOError(f"{out} holds a {algo or 'non-PPO'} run, not a PPO run")
        try:
            spec = PPOSpec(**stored)
        except TypeError as e:
            why = " ".join(str(e).split())
            raise PPOError(f"{RunFolder(out).run} does not describe a PPO run ({why})") from None
        if RunFolder(out).result.is_file():
            return json.loads(RunFolder(out).result.read_text())
        maze = maze_from_dict(json.loads(RunFolder(out).maze.read_text()), str(RunFolder(out).maze))
    else:
        assert spec is not None
        if spec.steps < 1:
            raise PPOError(f"--steps must be at least 1, got {spec.steps}")
        if spec.n_steps < 2 or spec.batch_size < 2 or spec.batch_size > spec.n_steps:
            raise PPOError(
                f"need 2 <= batch_size <= n_steps, got batch {spec.batch_size}, n_steps "
                f"{spec.n_steps}"
            )
        if spec.envs < 1 or spec.n_steps % spec.envs:
            raise PPOError(
                f"--envs must be >= 1 and divide the rollout of {spec.n_steps} steps, got "
                f"{spec.envs} (try 8 or 16)"
            )
        if spec.observation not in ("radar", "cells"):
            raise PPOError(f"--observation must be radar or cells, got {spec.observation!r}")
        task = spec.task.checked()  # one line naming a bad option; canonical cells, perturb
        _algo_class(spec.recurrent)  # the extra it needs is there
        spec = replace(spec, cells=task.cells, perturb=task.perturb)
        train = None
        if spec.train_mazes:
            from neatnc_mj.world.mazegen import maze_set

            train = maze_set(spec.train_mazes)  # a MazeError names a bad part
            maze = train[0]
        else:
            maze = resolve_maze(spec.maze)
        hold.enter_context(RunFolder(out).claim(PPOError))
        write_json(RunFolder(out).maze, maze.to_dict())
        if train is not None:
            write_json(RunFolder(out).mazes, [m.to_dict() for m in train])
        stored = asdict(spec)
        if not spec.perturb:  # a nominal run's run.json as before the option existed
            del stored["perturb"]
        if not spec.recurrent:
            del stored["recurrent"]
        write_run_json(out, "ppo", stored, versions())

    import torch

    if tensorboard is not None:
        try:
            import tensorboard as _  # noqa: F401  (SB3 needs it for its TensorBoard output)
        except ImportError:
            raise PPOError('--tensorboard needs tensorboard: pip install -e ".[ppo]"') from None
    tb = str(tensorboard) if tensorboard is not None else None
    torch.set_num_threads(1)  # acting on a few observations: threads cost more than they give
    train = _train_set(out) if spec.train_mazes else None
    if train is not None and spec.envs > 1:  # every env its own maze: one simulator each
        from stable_baselines3.common.vec_env import DummyVecEnv

        env = DummyVecEnv(
            [
                (lambda i=i: make_env(train, spec.observation, spec.seed + i, sensing=spec.sensing))
                for i in range(spec.envs)
            ]
        )
    elif train is not None:
        env = make_env(train, spec.observation, spec.seed, sensing=spec.sensing)
    elif spec.envs == 1:
        env = make_env(maze, spec.observation, spec.seed, sensing=spec.sensing)
    else:
        from neatnc_mj.envs.vec_env import MazeVecEnv

        env = MazeVecEnv(maze, spec.envs, spec.observation, **spec.sensing)
    algo = _algo_class(spec.recurrent)
    ckpt, meta_path = RunFolder(out).checkpoint, RunFolder(out).ppo_progress
    old_ckpt = RunFolder(out).ppo_checkpoint  # runs from before the exact resume
    if ckpt.is_file():
        state = _read_checkpoint(ckpt, trust_checkpoint)
        env.close()
        env = state["env"]  # the envs as they were, mid-episode
        model = algo.load(
            io.BytesIO(state["model"]), env=env, device="cpu", tensorboard_log=tb, force_reset=False
        )
        _set_rng(state["rng"])  # after load, which seeds them again from the run's seed
        if "lstm" in state:  # the recurrent policy's memory of the episodes under way
            model._last_lstm_states = state["lstm"]
        meta = state["meta"]
    elif old_ckpt.is_file():
        if not trust_checkpoint:  # SB3 unpickles parts of it
            raise PPOError(
                f"{old_ckpt} (a checkpoint of an older version) is not signed: reading it could "
                "run code; if you trust where it came from, pass --trust-checkpoint"
            )
        model = sb3.PPO.load(old_ckpt, env=env, device="cpu", tensorboard_log=tb)
        meta = json.loads(meta_path.read_text())
    else:
        lstm = {"lstm_hidden_size": LSTM_SIZE} if spec.recurrent else {}
        model = algo(
            "MlpLstmPolicy" if spec.recurrent else "MlpPolicy",
            env,
            gamma=PAPER["gamma"],
            gae_lambda=PAPER["gae_lambda"],
            n_steps=spec.n_steps // spec.envs,
            batch_size=spec.batch_size,
            learning_rate=PAPER["learning_rate"],
            policy_kwargs={"net_arch": list(PAPER["net_arch"]), **lstm},
            seed=spec.seed,
            device="cpu",
            verbose=0,
            tensorboard_log=tb,
        )
        meta = {"timesteps": 0, "wall_time_s": 0.0, "episodes": []}

    class Checkpoint(BaseCallback):
        """Progress after every step; a checkpoint after every rollout's update (SB3 calls
        ``_on_rollout_end`` before ``train()``: a checkpoint there would lose that update)."""

        def __init__(self, saved: int) -> None:
            super().__init__()
            self.t0 = time.perf_counter()
            self.saved = saved

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", []):
                if "episode" in info:
                    meta["episodes"].append(
                        [
                            int(self.num_timesteps),
                            float(info["episode"]["r"]),
                            bool(info["arrived"]),
                        ]
                    )
            if on_progress is not None:
                on_progress(int(self.num_timesteps), spec.steps)
            return True

        def _on_rollout_start(self) -> None:
            torch.set_num_threads(1)
            if self.num_timesteps > self.saved:  # a rollout and its update are done
                now = time.perf_counter()
                meta["wall_time_s"] += now - self.t0
                self.t0 = now
                meta["timesteps"] = self.saved = int(self.num_timesteps)
                _save_checkpoint(self.model, meta, ckpt)
                write_json(meta_path, meta)

        def _on_rollout_end(self) -> None:
            # the update's minibatches of 128 use them
            torch.set_num_threads(ppo_spec.TRAIN_THREADS)

    cb = Checkpoint(int(model.num_timesteps))
    remaining = spec.steps - model.num_timesteps
    if remaining > 0:
        model.learn(
            total_timesteps=remaining, callback=cb, reset_num_timesteps=False, tb_log_name="ppo"
        )
    meta["wall_time_s"] += time.perf_counter() - cb.t0
    meta["timesteps"] = int(model.num_timesteps)
    _save_atomic(model, RunFolder(out).model)
    write_json(meta_path, meta)
    env.close()
    final = run_policy(model, maze, spec.observation, spec.seed, sensing=spec.sensing)
    write_json(RunFolder(out).final_episode, final)
    extra: dict[str, Any] = {}
    if train is not None:  # the final policy once in every training maze
        eps = [final] + [
            run_policy(model, m, spec.observation, spec.seed, sensing=spec.sensing)
            for m in train[1:]
        ]
        keys = ("fitness", "path_length", "success", "collided", "steps")
        extra = {
            "train_mazes": spec.train_mazes,
            "train_success_rate": float(np.mean([e["success"] for e in eps])),
            "per_maze": [
                {"maze": m.name, **{k: e[k] for k in keys}} for m, e in zip(train, eps, strict=True)
            ],
        }
    result = {
        "algo": "ppo",
        "maze": spec.maze,
        "seed": spec.seed,
        "best_fitness": final["fitness"],
        "path_length": final["path_length"],
        "success": final["success"],
        # one policy: the winner and the paper's "final best" are the same episode
        "winner": {k: final[k] for k in ("fitness", "path_length", "success", "collided", "steps")},
        "final_best": {
            k: final[k] for k in ("fitness", "path_length", "success", "collided", "steps")
        },
        "wall_time_s": meta["wall_time_s"],
        "generations": None,
        "agent_steps": int(model.num_timesteps),
        "episodes": len(meta["episodes"]),
        **extra,
        **({"perturb": spec.perturb} if spec.perturb else {}),
        "versions": versions(),
    }
    write_json(RunFolder(out).result, result)
    return result


def _train_set(out: Path) -> list[Maze]:
    data = json.loads(RunFolder(out).mazes.read_text())
    return [maze_from_dict(d, f"{RunFolder(out).mazes}[{i}]") for i, d in enumerate(data)]
