"""A native Gymnasium vector env: ``gymnasium.make_vec("NeatNC/SMaze-v0", num_envs=16)``.

``MazeVectorEnv`` is registered as every id's ``vector_entry_point``. All robots step in one
simulator (``RobotBatch``, the stepping SB3's ``MazeVecEnv`` uses too), with Gymnasium's
next-step autoreset: the step after an episode ends resets that env, returns its first
observation with reward 0, and ignores its action. ``reset(seed=s)`` seeds env ``i`` with
``s + i``, so env ``i`` gives the episodes of ``MazeEnv`` seeded ``s + i`` under a ``TimeLimit``.
``autoreset_mode=AutoresetMode.SAME_STEP`` (``gymnasium.make_vec(id, n, autoreset_mode=...)``)
resets in the step that ended the episode instead, with ``info["final_obs"]`` and
``info["final_info"]``; every ``info`` is the one a ``SyncVectorEnv`` of ``MazeEnv`` gives.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from neatnc_mj.envs.batch import ACTION_SPACE, BatchStep, RobotBatch, observation_space
from neatnc_mj.envs.maze_env import step_info
from neatnc_mj.envs.registration import MAX_EPISODE_STEPS
from neatnc_mj.envs.rendering import EnvRenderer
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.physics.simulator import Live, State
from neatnc_mj.task import fitness as fit
from neatnc_mj.world.maze import Maze
from neatnc_mj.world.robot import RADAR_RANGE

_TERM_KEYS = tuple((k, f"_{k}") for k in fit.TERMS)
_INFO_KEYS = tuple(
    (k, f"_{k}") for k in ("pose", "speed", "path_length", "collided", "arrived", "episode_fitness")
)
"""The info's keys with their masks' (``SyncVectorEnv``'s), in its order."""


class MazeVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` robots in ``maze``, each its own episode; observations, actions and rewards
    as ``MazeEnv``'s, batched."""

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        maze: str | Maze | None = "smaze",
        observation: str = "radar",
        max_episode_steps: int = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "top",
        cells: str = DEFAULT_CELLS,
        radar_range: float = RADAR_RANGE,
        fitness: str = "paper",
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        perturb: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in modes:
            raise ValueError(
                f"autoreset_mode must be {' or '.join(m.value for m in modes)}, got "
                f"{autoreset_mode!r} (for a disabled autoreset use vectorization_mode='sync')"
            )
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.batch = RobotBatch(
            maze, num_envs, observation, max_episode_steps, cells, radar_range, fitness, perturb
        )
        self.maze = self.batch.maze
        self.num_envs = num_envs
        self.render_mode = render_mode
        self._render = EnvRenderer(width, height, camera)
        self.single_observation_space = observation_space(observation)
        self.single_action_space = ACTION_SPACE
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(ACTION_SPACE, num_envs)
        self._autoreset = np.zeros(num_envs, dtype=bool)
        """The envs whose episode ended last step (reset in this one, next-step mode)."""
        self._due = 0
        """How many they are."""

    def _infos(self, s: State | Live, table: np.ndarray | None = None) -> dict[str, Any]:
        """The info a ``SyncVectorEnv`` of ``MazeEnv``s gives: each key with its ``_key``
        mask (its arrays copies of ``s``'s), the terms (``table``'s rows; zero for envs that
        have just reset) as a dict of arrays."""
        every = np.ones(self.num_envs, dtype=bool)
        rows = np.zeros((len(fit.TERMS), self.num_envs)) if table is None else table
        terms: dict[str, np.ndarray] = {}
        for (k, mask), row in zip(_TERM_KEYS, rows, strict=True):  # rows of a fresh table
            terms[k], terms[mask] = row, every
        info: dict[str, Any] = {"terms": terms, "_terms": every}
        arrays = (s.pose, s.speed, s.path_length, s.collided, s.arrived, self.batch.returns)
        for (k, mask), v in zip(_INFO_KEYS, arrays, strict=True):
            info[k], info[mask] = v.copy(), every
        return info

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if isinstance(seed, int):
            seeds: list[int | None] = [seed + i for i in range(self.num_envs)]
        elif seed is None:
            seeds = [None] * self.num_envs
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must hold {self.num_envs} values, got {len(seeds)}")
        super().reset(seed=seed if isinstance(seed, int) else None)
        for i, s in enumerate(seeds):
            if s is not None:
                self.batch.seed(i, s)
        state = self.batch.reset(np.arange(self.num_envs))
        self._autoreset, self._due = np.zeros(self.num_envs, dtype=bool), 0
        return self.batch.obs(state), self._infos(state)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        out = self.batch.step(actions)  # envs due to reset step too; their step is discarded
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            return self._same_step(out)
        obs, reward, terminated, truncated = out.obs, out.reward, out.terminated, out.truncated
        # the simulator's own arrays (``_infos`` copies what it keeps), this step's terms
        state, table, done = out.live, out.table, out.done
        due = out.ended
        if self._due:
            again = np.flatnonzero(self._autoreset)
            table[:, again] = 0.0
            state = self.batch.reset(again)
            obs[again] = self.batch.obs(state)[again]
            reward[again] = 0.0
            terminated[again] = truncated[again] = done[again] = False
            due = int(np.count_nonzero(done))
        self._autoreset, self._due = done, due
        return obs, reward, terminated, truncated, self._infos(state, table)

    def _same_step(
        self, out: BatchStep
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Gymnasium's same-step autoreset: an env whose episode ended this step resets now;
        its last observation and info go in ``info["final_obs"]`` and ``info["final_info"]``
        (built by Gymnasium's own ``_add_info``, as ``SyncVectorEnv`` builds them)."""
        obs, state, table = out.obs, out.live, out.table
        ended = np.flatnonzero(out.done) if out.ended else ()
        infos: dict[str, Any] = {}
        for i in ended:
            named = {k: float(table[j, i]) for j, k in enumerate(fit.TERMS)}
            last = step_info(state, i, named, float(self.batch.returns[i]))
            infos = self._add_info(infos, {"final_obs": obs[i].copy(), "final_info": last}, i)
        if len(ended):
            table[:, ended] = 0.0
            state = self.batch.reset(ended)
            obs[ended] = self.batch.obs(state)[ended]
        info = {**infos, **self._infos(state, table)}
        return obs, out.reward, out.terminated, out.truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame per env (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        s = self.batch.state
        return tuple(self._render.frames(self.maze, s.pose, s.movers))

    def close_extras(self, **kwargs: Any) -> None:
        self._render.close()
        self.batch.close()
