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

from neatnc_mj import fitness as fit
from neatnc_mj.border import DEFAULT_CELLS
from neatnc_mj.envs.batch import ACTION_SPACE, RobotBatch, observation_space
from neatnc_mj.envs.maze_env import step_info
from neatnc_mj.envs.registration import MAX_EPISODE_STEPS
from neatnc_mj.maze import Maze
from neatnc_mj.robot import RADAR_RANGE
from neatnc_mj.sim import Live, State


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
        self._render_opts = {"width": width, "height": height, "camera": camera}
        self._renderer: Any = None
        self.single_observation_space = observation_space(observation)
        self.single_action_space = ACTION_SPACE
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(ACTION_SPACE, num_envs)
        self._autoreset = np.zeros(num_envs, dtype=bool)

    def _infos(self, s: State | Live, terms: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
        """The info a ``SyncVectorEnv`` of ``MazeEnv``s gives: each key with its ``_key``
        mask (its arrays copies of ``s``'s), the terms as a dict of arrays (zero for envs that
        have just reset)."""
        every = np.ones(self.num_envs, dtype=bool)
        n = self.num_envs
        step_terms = {k: np.zeros(n) for k in fit.TERMS} if terms is None else terms
        info: dict[str, Any] = {"terms": {}, "_terms": every}
        for k in fit.TERMS:  # each its own array (the step's are rows of a fresh table)
            info["terms"][k], info["terms"][f"_{k}"] = step_terms[k], every
        for k, v in (
            ("pose", s.pose),
            ("speed", s.speed),
            ("path_length", s.path_length),
            ("collided", s.collided),
            ("arrived", s.arrived),
            ("episode_fitness", self.batch.returns),
        ):
            info[k], info[f"_{k}"] = v.copy(), every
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
        obs, reward, terminated, truncated = out.obs, out.reward, out.terminated, out.truncated
        # the simulator's own arrays (``_infos`` copies what it keeps), and this step's terms:
        # changed in place below
        state, terms = out.live, out.terms
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            return self._same_step(obs, reward, terminated, truncated, state, terms)
        if self._autoreset.any():
            again = np.flatnonzero(self._autoreset)
            for v in terms.values():
                v[again] = 0.0
            state = self.batch.reset(again)
            obs[again] = self.batch.obs(state)[again]
            reward[again] = 0.0
            terminated[again] = False
            truncated[again] = False
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, self._infos(state, terms)

    def _same_step(
        self,
        obs: np.ndarray,
        reward: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        state: State | Live,
        terms: dict[str, np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Gymnasium's same-step autoreset: an env whose episode ended this step resets now;
        its last observation and info go in ``info["final_obs"]`` and ``info["final_info"]``
        (built by Gymnasium's own ``_add_info``, as ``SyncVectorEnv`` builds them)."""
        ended = np.flatnonzero(terminated | truncated)
        infos: dict[str, Any] = {}
        for i in ended:
            named = {k: float(terms[k][i]) for k in fit.TERMS}
            last = step_info(state, i, named, float(self.batch.returns[i]))
            infos = self._add_info(infos, {"final_obs": obs[i].copy(), "final_info": last}, i)
        if len(ended):
            for v in terms.values():
                v[ended] = 0.0
            state = self.batch.reset(ended)
            obs[ended] = self.batch.obs(state)[ended]
        return obs, reward, terminated, truncated, {**infos, **self._infos(state, terms)}

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame per env (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        from neatnc_mj.renderproc import make_renderer

        if self._renderer is None:
            w, h = self._render_opts["width"], self._render_opts["height"]
            self._renderer = make_renderer(self.maze, width=w, height=h)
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
