"""A native Gymnasium vector env: ``gymnasium.make_vec("NeatNC/SMaze-v0", num_envs=16)``.

``MazeVectorEnv`` is registered as every id's ``vector_entry_point``. All robots step in one
simulator (``RobotBatch``, the stepping SB3's ``MazeVecEnv`` uses too), with Gymnasium's
next-step autoreset: the step after an episode ends resets that env, returns its first
observation with reward 0, and ignores its action. ``reset(seed=s)`` seeds env ``i`` with
``s + i``, so env ``i`` gives the episodes of ``MazeEnv`` seeded ``s + i`` under a ``TimeLimit``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from neatnc_mj.border import DEFAULT_CELLS
from neatnc_mj.envs.batch import ACTION_SPACE, RobotBatch, observation_space
from neatnc_mj.envs.registration import MAX_EPISODE_STEPS
from neatnc_mj.maze import Maze
from neatnc_mj.robot import RADAR_RANGE
from neatnc_mj.sim import State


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
        maze: str | Maze = "smaze",
        observation: str = "radar",
        max_episode_steps: int = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "top",
        cells: str = DEFAULT_CELLS,
        radar_range: float = RADAR_RANGE,
        fitness: str = "paper",
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.batch = RobotBatch(
            maze, num_envs, observation, max_episode_steps, cells, radar_range, fitness
        )
        self.maze = self.batch.maze
        self.num_envs = num_envs
        self.render_mode = render_mode
        self._render_opts = {"width": width, "height": height, "camera": camera}
        self._renderer: Any = None
        self.single_observation_space = observation_space(observation)
        self.single_action_space = ACTION_SPACE
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(ACTION_SPACE, num_envs)
        self._autoreset = np.zeros(num_envs, dtype=bool)

    def _infos(self, s: State) -> dict[str, Any]:
        every = np.ones(self.num_envs, dtype=bool)
        info: dict[str, Any] = {}
        for k, v in (
            ("arrived", s.arrived),
            ("collided", s.collided),
            ("path_length", s.path_length),
            ("episode_fitness", self.batch.returns.copy()),
        ):
            info[k], info[f"_{k}"] = v, every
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
        self._autoreset[:] = False
        return self.batch.obs(state), self._infos(state)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        out = self.batch.step(actions)  # envs due to reset step too; their step is discarded
        obs = self.batch.obs(out.state)
        reward, terminated, truncated = out.reward, out.terminated, out.truncated
        again = np.flatnonzero(self._autoreset)
        state = out.state
        if len(again):
            state = self.batch.reset(again)
            obs[again] = self.batch.obs(state)[again]
            reward[again] = 0.0
            terminated[again] = False
            truncated[again] = False
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, self._infos(state)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame per env (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        from neatnc_mj.render import MazeRenderer

        if self._renderer is None:
            w, h = self._render_opts["width"], self._render_opts["height"]
            self._renderer = MazeRenderer(self.maze, width=w, height=h)
        s = self.batch.state
        frames = []
        for i in range(self.num_envs):
            self._renderer.set_pose(s.pose[i], s.movers[i] if s.movers.ndim == 3 else s.movers)
            frames.append(self._renderer.render(camera=self._render_opts["camera"]))
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.batch.close()
