"""A Gymnasium env: one robot in the same MuJoCo maze world as evolution."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from neatnc_mj.envs.registration import env_maze
from neatnc_mj.envs.rendering import EnvRenderer
from neatnc_mj.physics.perturb import episode_seed
from neatnc_mj.physics.sensing import cells as cells_mod
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.physics.simulator import Live, Simulator, State
from neatnc_mj.task import fitness as fit
from neatnc_mj.world.maze import Maze, draw_phases
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.robot import RADAR_RANGE


def cells_space() -> spaces.Box:
    """Bounds of the 21 navigation cells: grids and speed in [0, 1], head direction in [-1, 1]."""
    low = np.zeros(cells_mod.N_CELLS, dtype=np.float32)
    low[cells_mod.HEAD] = -1.0
    return spaces.Box(low, np.ones(cells_mod.N_CELLS, dtype=np.float32), dtype=np.float32)


def step_info(
    s: State | Live, i: int, terms: dict[str, float] | None, episode_fitness: float
) -> dict[str, Any]:
    """The ``info`` of a step of robot ``i`` of state ``s``: the step's fitness ``terms`` (zeros
    after a reset), its pose, speed, path, whether it collided or arrived, the return so far."""
    return {
        "terms": terms if terms is not None else {k: 0.0 for k in fit.TERMS},
        "pose": s.pose[i].copy(),
        "speed": float(s.speed[i]),
        "path_length": float(s.path_length[i]),
        "collided": bool(s.collided[i]),
        "arrived": bool(s.arrived[i]),
        "episode_fitness": episode_fitness,
    }


class MazeEnv(gym.Env):
    """Drive the robot to the goal. The reward of a step is the sum of the paper's five fitness
    terms for that step (``info["terms"]``), so an episode's return is the genome-style fitness.

    Observation: the 8 radar readings in [0, 1] (the paper's baseline input), or with
    ``observation="cells"`` the 21 navigation cells. Action: (angular, linear) in [-1, 1],
    mapped exactly as the networks' outputs. An episode terminates when the robot collides or
    arrives; truncation at 1,000 steps is left to ``TimeLimit`` (``max_episode_steps``).
    ``cells`` names the border-cell model and ``radar_range`` the radar's range (m), as
    everywhere (``neatnc_mj.physics.sensing.border``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        maze: str | Maze | None = "smaze",
        observation: str = "radar",
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "top",
        sense: tuple[str, ...] | None = None,
        cells: str = DEFAULT_CELLS,
        radar_range: float = RADAR_RANGE,
        fitness: str = "paper",
        perturb: str | None = None,
    ) -> None:
        if observation not in ("radar", "cells"):
            raise ValueError(f"observation must be 'radar' or 'cells', got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.maze = env_maze(maze)
        self.observation = observation
        self.render_mode = render_mode
        self._render = EnvRenderer(width, height, camera)
        # what the simulator measures: the observation, or more (cells for a video's panel)
        sense = (observation,) if sense is None else tuple(sense)
        if observation not in sense:
            raise ValueError(f"sense {sense!r} must include the observation {observation!r}")
        self._sim_opts = {
            "observe": sense,
            "cells": cells,
            "radar_range": radar_range,
            "perturb": perturb,
        }
        self.sim = Simulator(self.maze, 1, **self._sim_opts)
        self.observation_space = (
            spaces.Box(0.0, 1.0, (8,), dtype=np.float32)
            if observation == "radar"
            else cells_space()
        )
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._goal = np.asarray(self.maze.goal, dtype=np.float64)
        self._zone = np.asarray(self.maze.see_zone, dtype=np.float64)
        self.fitness = fitness
        self._distance = fit.distance_for(self.maze, fitness)
        self._state: State | None = None
        self._live: Live | None = None  # the simulator's arrays while an episode runs
        self._prev = np.zeros((1, 3))  # the pose before the step
        self._terms = np.zeros((len(fit.TERMS), 1))
        self._phases = np.zeros(len(self.maze.movers))
        self._t = 0
        self._return = 0.0

    def use_maze(self, maze: Maze) -> None:
        """Drive in ``maze`` from the next reset on (a new simulator; the spaces stay)."""
        if maze is self.maze:
            return
        self.sim.close()
        self.maze = maze
        self.sim = Simulator(maze, 1, **self._sim_opts)
        self._goal = np.asarray(maze.goal, dtype=np.float64)
        self._zone = np.asarray(maze.see_zone, dtype=np.float64)
        self._distance = fit.distance_for(maze, self.fitness)
        self._state = None
        self._live = None
        self._render.close()

    @property
    def state(self) -> State:
        """The simulator's state of the robot after the last reset or step."""
        if self._state is None and self._live is not None:
            self._state = self.sim.state()  # built when asked, not at every step
        return self._state

    @property
    def phases(self) -> np.ndarray:
        """The movers' phases drawn at the last reset."""
        return self._phases.copy()

    def _obs(self) -> np.ndarray:
        return getattr(self._live, self.observation)[0].astype(np.float32)

    def _info(self, terms: dict[str, float] | None = None) -> dict[str, Any]:
        return step_info(self._live, 0, terms, self._return)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self._start()

    def _start(self) -> tuple[np.ndarray, dict[str, Any]]:
        """Draw the movers' phases, put the robot on the start, and observe."""
        self._phases = draw_phases(self.np_random, len(self.maze.movers))
        ps = episode_seed(self.np_random) if self.sim.perturb is not None else None
        self._state = self.sim.reset(phases=self._phases, perturb_seed=ps)
        self._live = self.sim.live
        self._t = 0
        self._return = 0.0
        return self._obs(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        live = self._live
        if live is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,):
            raise ValueError(f"action must hold 2 numbers (angular, linear), got shape {a.shape}")
        a0, a1 = a.tolist()
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(f"action must be finite, got {[a0, a1]}: refusing to pass it on")
        if live.collided[0] or live.arrived[0]:
            raise RuntimeError("the episode has ended (collided or arrived): call reset()")
        prev = self._prev
        prev[:] = live.pose
        self.sim.advance(a[None])
        self._state = None
        self._t += 1
        terms = fit.one_step_terms(
            prev,
            live.pose,
            a,
            self._t,
            live.collided,
            live.arrived,
            self._goal,
            self._zone,
            self._distance,
            self._terms,
        )
        named = dict(zip(fit.TERMS, terms.tolist(), strict=True))
        reward = sum(named.values())
        self._return += reward
        terminated = bool(live.collided[0] or live.arrived[0])
        return self._obs(), reward, terminated, False, self._info(named)

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        s = self.state
        return self._render.frame(self.maze, s.pose[0], s.movers)

    def close(self) -> None:
        self._render.close()
        self.sim.close()


class RandomMazeEnv(MazeEnv):
    """``MazeEnv`` in a new maze at every reset (``NeatNC/RandomMaze-v0``).

    Without ``mazes``, each reset generates a maze (``neatnc_mj.world.mazegen``, knobs ``cols``,
    ``rows``, ``loops``, ``movers``) from a seed drawn from the env's generator, so the reset seed
    fixes the maze and its movers' phases; with ``mazes`` (a set spec such as
    ``"random:50@0,smaze"``, or a list of mazes) each reset draws one of them.
    ``reset(options={"maze": name_or_maze})`` pins one maze for that episode.
    ``info["maze"]`` names the episode's maze."""

    def __init__(
        self,
        observation: str = "radar",
        mazes: str | list[Maze] | None = None,
        cols: int = 4,
        rows: int = 3,
        loops: float = 0.0,
        movers: int = 0,
        **kwargs: Any,
    ) -> None:
        from neatnc_mj.world.mazegen import Knobs, generate, maze_set

        self.knobs = Knobs(cols, rows, loops, movers).check()
        self.mazes = maze_set(mazes) if isinstance(mazes, str) else (list(mazes) if mazes else None)
        if self.mazes is not None and not self.mazes:
            raise ValueError("mazes must name at least one maze")
        first = self.mazes[0] if self.mazes else generate(0, self.knobs)
        super().__init__(first, observation, **kwargs)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        from neatnc_mj.world.mazegen import generate

        gym.Env.reset(self, seed=seed)
        pinned = (options or {}).get("maze")
        if pinned is not None:
            maze = pinned if isinstance(pinned, Maze) else resolve_maze(pinned)
        elif self.mazes is not None:
            maze = self.mazes[int(self.np_random.integers(len(self.mazes)))]
        else:
            maze = generate(int(self.np_random.integers(2**31)), self.knobs)
        self.use_maze(maze)
        return self._start()

    def _info(self, terms: dict[str, float] | None = None) -> dict[str, Any]:
        return {**super()._info(terms), "maze": self.maze.name}
