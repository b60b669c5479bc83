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

import io
import json
import random
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.core.io import (
    UntrustedFile,
    atomic_path,
    new_run_folder,
    read_signed_pickle,
    write_json,
    write_signed_pickle,
)
from neatnc_mj.physics.perturb import parse_perturb
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS, check_sensing
from neatnc_mj.runs.runjson import read_run_json, write_run_json
from neatnc_mj.task.episode import Trace
from neatnc_mj.task.fitness import FITNESSES
from neatnc_mj.world.maze import Maze, maze_from_dict
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.robot import RADAR_RANGE

PAPER = {
    "gamma": 1.0,
    "gae_lambda": 1.0,
    "n_steps": 4096,
    "batch_size": 128,
    "learning_rate": 3e-4,
    "net_arch": [128, 128],
}


TRAIN_THREADS = 1
"""torch threads for PPO's update phase (acting always uses one). Measured on this project's
2-core machine (8 envs, two 4096-step updates, ``python scripts/bench_ppo.py --threads 1,2``):
one thread is as fast as two when the machine is quiet (4.8 s vs 4.9 s) and 3 times faster when
another process uses the other core (5.1 s vs 15.3 s); one thread also keeps a run's floats
independent of the machine's core count."""


class PPOError(NeatncError, ValueError):
    """A bad PPO request: bad budget, missing extra, an out folder in use."""


@dataclass(frozen=True)
class PPOSpec:
    """What defines a PPO run (stored in ``run.json``)."""

    maze: str
    steps: int = 500_000
    seed: int = 0
    observation: str = "radar"
    n_steps: int = PAPER["n_steps"]
    """Steps per rollout (one PPO update), all envs together."""
    batch_size: int = PAPER["batch_size"]
    envs: int = 1
    """Robots gathering each rollout (``n_steps / envs`` steps each), stepped together in one
    simulator (``MazeVecEnv``); 1 is the paper's single env."""
    cells: str = DEFAULT_CELLS
    """The border-cell model, where the observation is ``cells``."""
    radar_range: float = RADAR_RANGE
    """The radar's range (m), where the observation is ``radar``."""
    train_mazes: str | None = None
    """A maze set to train in instead of ``maze``: a new maze from it at every episode."""
    fitness: str = "paper"
    """The reward's displacement term: ``paper`` or ``geodesic`` (``fitness.FITNESSES``)."""
    perturb: str | None = None
    """Perturbations trained under (``neatnc_mj.physics.perturb``), drawn at every env reset."""
    recurrent: bool = False
    """sb3-contrib's ``RecurrentPPO`` (``MlpLstmPolicy``: an LSTM of ``LSTM_SIZE`` before the
    paper's MLP, its state carried through each episode) instead of ``PPO``."""

    @property
    def sensing(self) -> dict[str, Any]:
        """The env's options of this run: sensing, the fitness where it is not the paper's, the
        perturbations where there are some."""
        opts = {"cells": self.cells, "radar_range": self.radar_range}
        opts |= {"perturb": self.perturb} if self.perturb else {}
        return opts | ({"fitness": self.fitness} if self.fitness != "paper" else {})


LSTM_SIZE = 128
"""Hidden units of the recurrent policy's LSTM (as wide as the paper's MLP layers)."""


def _algo_class(recurrent: bool) -> Any:
    """SB3's ``PPO``, or sb3-contrib's ``RecurrentPPO`` (one line if it is not installed)."""
    if not recurrent:
        return _sb3().PPO
    _sb3()
    try:
        from sb3_contrib import RecurrentPPO
    except ImportError:
        raise PPOError(
            "--recurrent needs sb3-contrib: pip install sb3-contrib (or the test extra)"
        ) from None
    return RecurrentPPO


def _sb3() -> Any:
    try:
        import stable_baselines3
    except ImportError:
        raise PPOError(
            "PPO needs the 'ppo' extra: pip install -e \".[ppo]\" (torch==2.13.0 CPU build, "
            "stable-baselines3)"
        ) from None
    return stable_baselines3


def make_env(
    maze: Maze | list[Maze],
    observation: str,
    seed: int,
    sense: tuple[str, ...] | None = None,
    sensing: dict[str, Any] | None = None,
) -> Any:
    """The training env: the maze env (a list of mazes: ``RandomMazeEnv`` drawing one of them
    at every reset) under a 1,000-step ``TimeLimit``, with episode stats."""
    from gymnasium.wrappers import RecordEpisodeStatistics, TimeLimit

    from neatnc_mj.envs import MAX_EPISODE_STEPS, MazeEnv, RandomMazeEnv

    if isinstance(maze, list):
        inner = RandomMazeEnv(observation, mazes=maze, sense=sense, **(sensing or {}))
    else:
        inner = MazeEnv(maze, observation, sense=sense, **(sensing or {}))
    env = RecordEpisodeStatistics(TimeLimit(inner, MAX_EPISODE_STEPS))
    env.reset(seed=seed)
    env.action_space.seed(seed)
    return env


def run_policy(
    model: Any,
    maze: Maze,
    observation: str,
    seed: int,
    trace: Trace | None = None,
    sensing: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One episode of the deterministic policy; its return is the fitness (paper units).

    With a ``trace``, every step is recorded into it (cells included), for rendering."""
    sense = ("cells", "radar") if trace is not None else None
    env = make_env(maze, observation, seed, sense, sensing)
    obs, info = env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    terms = {k: 0.0 for k in info["terms"]}
    if trace is not None:
        trace.add(env.unwrapped.state, 0, 0.0)
    act = EpisodePolicy(model)  # a recurrent policy's memory carried from step to step
    while not done:
        action = act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        for k, v in info["terms"].items():
            terms[k] += v
        done = terminated or truncated
        if trace is not None:
            trace.add(env.unwrapped.state, 0, total)
    env.close()
    return {
        "fitness": total,
        "path_length": info["path_length"],
        "success": info["arrived"],
        "collided": info["collided"],
        "steps": steps,
        "terms": terms,
    }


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
    spec: PPOSpec | None,
    out: str | Path,
    *,
    resume: bool = False,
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
        if not (out / "run.json").is_file():
            raise PPOError(f"{out} holds no PPO run to resume (no run.json)")
        algo, stored, _ = read_run_json(out)
        if algo != "ppo":
            raise PPOError(f"{out} holds a {algo or 'non-PPO'} run, not a PPO run")
        try:
            spec = PPOSpec(**stored)
        except TypeError as e:
            why = " ".join(str(e).split())
            raise PPOError(f"{out / 'run.json'} does not describe a PPO run ({why})") from None
        if (out / "result.json").is_file():
            return json.loads((out / "result.json").read_text())
        maze = maze_from_dict(json.loads((out / "maze.json").read_text()), str(out / "maze.json"))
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
        if spec.fitness not in FITNESSES:
            raise PPOError(f"--fitness must be one of {', '.join(FITNESSES)}, got {spec.fitness!r}")
        _algo_class(spec.recurrent)  # the extra it needs is there
        spec = replace(spec, cells=check_sensing(spec.cells, spec.radar_range))
        pert = parse_perturb(spec.perturb)
        spec = replace(spec, perturb=pert.spec if pert is not None else None)
        train = None
        if spec.train_mazes:
            from neatnc_mj.world.mazegen import maze_set

            train = maze_set(spec.train_mazes)  # a MazeError names a bad part
            maze = train[0]
        else:
            maze = resolve_maze(spec.maze)
        problem = new_run_folder(out)
        if problem:
            raise PPOError(problem)
        write_json(out / "maze.json", maze.to_dict())
        if train is not None:
            write_json(out / "mazes.json", [m.to_dict() for m in train])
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
    ckpt, meta_path = out / "checkpoint.pkl", out / "checkpoint.json"
    old_ckpt = out / "checkpoint.zip"  # runs from before the exact resume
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
            torch.set_num_threads(TRAIN_THREADS)  # the update's minibatches of 128 use them

    cb = Checkpoint(int(model.num_timesteps))
    remaining = spec.steps - model.num_timesteps
    if remaining > 0:
        model.learn(
            total_timesteps=remaining, callback=cb, reset_num_timesteps=False, tb_log_name="ppo"
        )
    meta["wall_time_s"] += time.perf_counter() - cb.t0
    meta["timesteps"] = int(model.num_timesteps)
    _save_atomic(model, out / "model.zip")
    write_json(meta_path, meta)
    env.close()
    final = run_policy(model, maze, spec.observation, spec.seed, sensing=spec.sensing)
    write_json(out / "final_episode.json", final)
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
    write_json(out / "result.json", result)
    return result


def _train_set(out: Path) -> list[Maze]:
    data = json.loads((out / "mazes.json").read_text())
    return [maze_from_dict(d, f"{out / 'mazes.json'}[{i}]") for i, d in enumerate(data)]


def _data_objects(path: Path, observation: str, recurrent: bool = False) -> dict[str, Any]:
    """What to put in place of every cloudpickled entry of a ``model.zip``'s ``data``, so that
    SB3 unpickles none of them: the objects this program's PPO holds, rebuilt here (the spaces
    from the run's observation, the policy and buffer classes, constant schedules). An entry
    this program does not write is refused: the file was not made by ``train-ppo``."""
    import collections
    import zipfile

    from stable_baselines3.common.buffers import RolloutBuffer
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule

    from neatnc_mj.envs.batch import ACTION_SPACE, observation_space

    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, RuntimeError) as e:
        raise PPOError(f"{path} is not a model of this program ({e})") from None
    if not isinstance(data, dict):
        raise PPOError(f"{path} is not a model of this program (its data is not an object)")
    policy: Any = ActorCriticPolicy
    if recurrent:
        from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

        policy = RecurrentActorCriticPolicy
    known = {
        "policy_class": policy,
        "rollout_buffer_class": RolloutBuffer,
        "observation_space": observation_space(observation),
        "action_space": ACTION_SPACE,
        "lr_schedule": FloatSchedule(ConstantSchedule(float(PAPER["learning_rate"]))),
        "clip_range": FloatSchedule(ConstantSchedule(0.2)),  # SB3's default, which runs keep
        "_last_obs": None,
        "_last_episode_starts": None,
        "_last_original_obs": None,
        "ep_info_buffer": collections.deque(maxlen=100),
        "ep_success_buffer": collections.deque(maxlen=100),
    }
    pickled = [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]
    unknown = sorted(set(pickled) - set(known))
    if unknown:
        raise PPOError(
            f"{path} holds pickled entries this program does not write ({', '.join(unknown)}): "
            "refused, since reading them could run code"
        )
    return {k: v for k, v in known.items() if k in data}


def strip_pickles(model_zip: bytes) -> bytes:
    """A ``model.zip`` without the cloudpickled bytes of its ``data`` (their ``:type:`` kept):
    what ``load_model`` reads of it is then all there is (``export_results.py`` shares this)."""
    import zipfile

    src = zipfile.ZipFile(io.BytesIO(model_zip))
    data = json.loads(src.read("data"))
    for v in data.values():
        if isinstance(v, dict):
            v.pop(":serialized:", None)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as dst:
        for name in src.namelist():
            body = json.dumps(data, indent=4).encode() if name == "data" else src.read(name)
            dst.writestr(name, body)
    return buf.getvalue()


def load_model(run: str | Path) -> Any:
    """The trained model of a finished PPO run folder, read without unpickling anything: the
    cloudpickled entries of ``model.zip`` are replaced by this program's own objects
    (``_data_objects``) and its weights are read by torch's weights-only loader (SB3's)."""
    _sb3()
    path = Path(run) / "model.zip"
    if not path.is_file():
        raise PPOError(f"{run} is not a finished PPO run (no model.zip)")
    stored = read_run_json(Path(run))[1]
    observation = str(stored.get("observation", "radar"))
    if observation not in ("radar", "cells"):
        raise PPOError(f"{run}/run.json: unknown observation {observation!r}")
    recurrent = stored.get("recurrent", False)
    if not isinstance(recurrent, bool):
        raise PPOError(f"{run}/run.json: recurrent must be true or false, got {recurrent!r}")
    algo = _algo_class(recurrent)
    custom = _data_objects(path, observation, recurrent)
    try:
        model = algo.load(path, device="cpu", custom_objects=custom)
    except Exception as e:  # noqa: BLE001 (a hostile or damaged zip raises anything at all)
        why = " ".join(str(e).split())[:200] or type(e).__name__
        raise PPOError(f"{path} cannot be loaded as this program's model: {why}") from None
    want = tuple(custom["observation_space"].shape)
    if tuple(model.policy.observation_space.shape) != want:
        raise PPOError(f"{path}: its policy does not take {observation} observations")
    return model


class EpisodePolicy:
    """obs -> action of a loaded model, one episode at a time: a recurrent policy carries its
    LSTM state from step to step (``new_episode()`` clears it); PPO's carries nothing."""

    def __init__(self, model: Any) -> None:
        self.model = model
        self.new_episode()

    def new_episode(self) -> None:
        self._memory: Any = None
        self._start = np.ones(1, dtype=bool)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        batch = np.asarray(obs, dtype=np.float32)[None]
        action, self._memory = self.model.predict(
            batch, self._memory, self._start, deterministic=True
        )
        self._start[:] = False
        return np.asarray(action)[0]


def predict_actions(model: Any, observations: np.ndarray) -> np.ndarray:
    """Deterministic actions for a batch of observations."""
    actions, _ = model.predict(observations, deterministic=True)
    return np.asarray(actions)
