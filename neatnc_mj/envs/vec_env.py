"""Many maze envs in one simulator, for Stable-Baselines3: one batched physics step for all.

``MazeVecEnv(maze, n)`` is the vectorised form of ``n`` ``MazeEnv`` under a 1,000-step
``TimeLimit``: each robot has its own episode and mover phases, and is reset on its own when its
episode ends (SB3's auto-reset: the last observation goes to ``info["terminal_observation"]``).
All robots step in one ``mujoco.rollout`` call with one pass of sensing and fitness, so the
per-step cost of Python and numpy is shared instead of paid per env. Env ``i`` seeded with
``s + i`` draws the same phases as ``MazeEnv.reset(seed=s + i)``, so its episodes equal that env's
for the same actions.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from neatnc_mj import fitness as fit
from neatnc_mj.border import DEFAULT_CELLS
from neatnc_mj.envs.maze_env import cells_space
from neatnc_mj.envs.registration import MAX_EPISODE_STEPS
from neatnc_mj.maze import Maze, resolve_maze
from neatnc_mj.robot import RADAR_RANGE
from neatnc_mj.sim import Simulator


class MazeVecEnv(VecEnv):
    """``n_envs`` robots in one maze, each its own episode; rewards as ``MazeEnv``."""

    def __init__(
        self,
        maze: str | Maze,
        n_envs: int,
        observation: str = "radar",
        max_episode_steps: int = MAX_EPISODE_STEPS,
        cells: str = DEFAULT_CELLS,
        radar_range: float = RADAR_RANGE,
    ) -> None:
        if observation not in ("radar", "cells"):
            raise ValueError(f"observation must be 'radar' or 'cells', got {observation!r}")
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self.maze = maze if isinstance(maze, Maze) else resolve_maze(maze)
        self.observation = observation
        self.max_episode_steps = max_episode_steps
        self.sim = Simulator(
            self.maze, n_envs, observe=(observation,), cells=cells, radar_range=radar_range
        )
        self.render_mode = None
        radar = spaces.Box(0.0, 1.0, (8,), dtype=np.float32)
        obs_space = radar if observation == "radar" else cells_space()
        super().__init__(n_envs, obs_space, spaces.Box(-1.0, 1.0, (2,), dtype=np.float32))
        self._n_movers = len(self.maze.movers)
        self._rngs = [np.random.default_rng() for _ in range(n_envs)]
        self._goal = np.asarray(self.maze.goal)
        self._t = np.zeros(n_envs, dtype=np.int64)
        self._return = np.zeros(n_envs)
        self._pose = np.zeros((n_envs, 3))
        self._actions: np.ndarray | None = None
        self._t0 = time.perf_counter()
        self._started = False

    def _obs(self, state: Any) -> np.ndarray:
        return getattr(state, self.observation).astype(np.float32)

    def _phases(self, idx: Sequence[int]) -> np.ndarray:
        return np.array([self._rngs[i].uniform(0.0, 2 * np.pi, self._n_movers) for i in idx])

    def reset(self) -> np.ndarray:
        for i, seed in enumerate(self._seeds):
            if seed is not None:
                self._rngs[i] = np.random.default_rng(seed)
        self._reset_seeds()
        everyone = np.arange(self.num_envs)
        state = self.sim.reset_agents(everyone, self._phases(everyone))
        self._t[:] = 0
        self._return[:] = 0.0
        self._pose = state.pose
        self._started = True
        return self._obs(state)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if not self._started or self._actions is None:
            raise RuntimeError("call reset() and step_async() before step_wait()")
        a, self._actions = self._actions, None
        if not np.isfinite(a).all():
            raise ValueError("actions must be finite (got NaN or inf): refusing to pass them on")
        prev = self._pose
        s = self.sim.step(a)
        self._t += 1
        terms = fit.step_terms(
            prev[:, :2],
            s.pose[:, :2],
            a[:, 0],
            self._t,
            s.collided,
            s.arrived,
            self._goal,
            self.maze.see_zone,
        )
        reward = np.zeros(self.num_envs)
        for k in fit.TERMS:  # summed in MazeEnv's order, so the floats are the same
            reward = reward + terms[k]
        self._return += reward
        terminated = s.done
        truncated = (self._t >= self.max_episode_steps) & ~terminated
        dones = terminated | truncated
        obs = self._obs(s)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(dones)
        for i in ended:
            infos[i] = {
                "terminal_observation": obs[i].copy(),
                "TimeLimit.truncated": bool(truncated[i]),
                "episode": {
                    "r": float(self._return[i]),
                    "l": int(self._t[i]),
                    "t": round(time.perf_counter() - self._t0, 6),
                },
                "arrived": bool(s.arrived[i]),
                "collided": bool(s.collided[i]),
                "path_length": float(s.path_length[i]),
            }
        if len(ended):
            s = self.sim.reset_agents(ended, self._phases(ended))
            obs[ended] = self._obs(s)[ended]
            self._t[ended] = 0
            self._return[ended] = 0.0
        self._pose = s.pose
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.sim.close()

    # SB3's VecEnv interface over attributes: one object holds every env.
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"MazeVecEnv envs share their attributes; cannot set {attr_name!r}")

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        raise AttributeError(f"MazeVecEnv has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]
