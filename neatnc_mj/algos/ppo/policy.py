"""A trained PPO policy: read from its ``model.zip`` with the pickled entries refused, and
played, one deterministic episode at a time (a recurrent policy's memory carried through it)."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.algos.ppo.spec import PAPER, PPOError, _algo_class, _sb3, make_env
from neatnc_mj.runs.folder import RunFolder
from neatnc_mj.runs.runjson import read_run_json
from neatnc_mj.task.episode import Trace
from neatnc_mj.world.maze import Maze


def run_policy(
    model: Any,
    maze: Maze,
    observation: str,
    seed: int,
    trace: Trace | None = None,
    sensing: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One episode of the deterministic policy, as long as the maze's step limit
    (``task.limits``); its return is the fitness (paper units).

    With a ``trace``, every step is recorded into it (cells included), for rendering."""
    from neatnc_mj.task import contact
    from neatnc_mj.task.limits import step_limit

    sense = ("cells", "radar") if trace is not None else None
    env = make_env(maze, observation, seed, sense, sensing, step_limit(maze))
    obs, info = env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    terms = {k: 0.0 for k in info["terms"]}
    if trace is not None:
        trace.add(env.unwrapped.state, 0, 0.0)
    act = EpisodePolicy(model)  # a recurrent policy's memory carried from step to step
    while not done:
        action = act(obs)
        before = env.unwrapped.state.movers
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        for k, v in info["terms"].items():
            terms[k] += v
        done = terminated or truncated
        if trace is not None:
            trace.add(env.unwrapped.state, 0, total)
    end = env.unwrapped.state
    hit = contact.hit_kind(maze, end.pose[0], before, end.movers) if info["collided"] else 0
    env.close()
    return {
        "fitness": total,
        "path_length": info["path_length"],
        "success": info["arrived"],
        "collided": info["collided"],
        "collision": contact.KINDS[hit],
        "steps": steps,
        "terms": terms,
    }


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
    path = RunFolder(Path(run)).model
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
