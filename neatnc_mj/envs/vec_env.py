"""Many maze envs in one simulator, for Stable-Baselines3: one batched physics step for all.

``MazeVecEnv(maze, n)`` is the vectorised form of ``n`` ``MazeEnv`` under a 1,000-step
``TimeLimit``: each robot has its own episode and mover phases, and is reset on its own when its
episode ends (SB3's auto-reset: the last observation goes to ``info["terminal_observation"]``,
the episode's return, length and time to ``info["episode"]``, as SB3's ``Monitor`` gives them).
All robots step in one ``mujoco.rollout`` call with one pass of sensing and fitness
(``RobotBatch``, shared with Gymnasium's ``MazeVectorEnv``), so the per-step cost of Python and
numpy is shared instead of paid per env. Env ``i`` seeded with
``s + i`` draws the same phases as ``MazeEnv.reset(seed=s + i)``, so its episodes equal that env's
for the same actions.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from neatnc_mj.envs.batch import ACTION_SPACE, RobotBatch, observation_space
from neatnc_mj.envs.registration import MAX_EPISODE_STEPS
from neatnc_mj.envs.rendering import EnvRenderer
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.world.maze import Maze
from neatnc_mj.world.robot import RADAR_RANGE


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
        fitness: str = "paper",
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
        camera: str = "top",
        perturb: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.batch = RobotBatch(
            maze, n_envs, observation, max_episode_steps, cells, radar_range, fitness, perturb
        )
        self.maze, self.observation = self.batch.maze, observation
        self.max_episode_steps = max_episode_steps
        self.sim = self.batch.sim
        self._render = EnvRenderer(width, height, camera)
        self.render_mode = render_mode  # VecEnv.__init__ reads it through get_attr
        super().__init__(n_envs, observation_space(observation), ACTION_SPACE)
        self._actions: np.ndarray | None = None
        self._t0 = time.perf_counter()

    def reset(self) -> np.ndarray:
        for i, seed in enumerate(self._seeds):
            if seed is not None:
                self.batch.seed(i, seed)
        self._reset_seeds()
        return self.batch.obs(self.batch.reset(np.arange(self.num_envs)))

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if not self.batch.started or self._actions is None:
            raise RuntimeError("call reset() and step_async() before step_wait()")
        a, self._actions = self._actions, None
        b = self.batch
        out = b.step(a)
        s, obs, dones = out.live, out.obs, out.done
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if not out.ended:
            return obs, out.reward.astype(np.float32), dones, infos
        ended = np.flatnonzero(dones)
        for i in ended:
            infos[i] = {
                "terminal_observation": obs[i].copy(),
                "TimeLimit.truncated": bool(out.truncated[i]),
                "episode": {
                    "r": float(b.returns[i]),
                    "l": int(b.t[i]),
                    "t": round(time.perf_counter() - self._t0, 6),
                },
                "arrived": bool(s.arrived[i]),
                "collided": bool(s.collided[i]),
                "path_length": float(s.path_length[i]),
            }
        obs[ended] = b.obs(b.reset(ended))[ended]
        return obs, out.reward.astype(np.float32), dones, infos

    def get_images(self) -> list[np.ndarray | None]:
        """One RGB frame per robot (``render_mode="rgb_array"``), each with its own movers;
        SB3's ``render()`` tiles them and ``VecVideoRecorder`` records that."""
        if self.render_mode != "rgb_array":
            return [None for _ in range(self.num_envs)]
        if self.batch.state is None:
            raise RuntimeError("call reset() before render()")
        s = self.batch.state
        return self._render.frames(self.maze, s.pose, s.movers)

    def close(self) -> None:
        self._render.close()
        self.batch.close()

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
        """True for SB3's ``Monitor`` alone: each robot's ended episode is in its ``info`` as
        ``Monitor`` puts it (``"episode"``: ``r``, ``l``, ``t``), so ``evaluate_policy`` and
        ``EvalCallback`` count those episodes and do not warn of a missing ``Monitor``."""
        return [wrapper_class is Monitor for _ in self._indices(indices)]
