"""Many robots in one simulator, each its own episode: the stepping both vector envs share.

``RobotBatch`` holds the simulator, one generator per robot (env ``i`` seeded ``s`` draws its
mover phases as ``MazeEnv.reset(seed=s)`` does), the step counts and returns. It steps every
robot at once (one ``mujoco.rollout`` call, one pass of sensing and fitness) and resets the robots
it is told to; what to do when an episode ends is the wrapper's: SB3's ``MazeVecEnv`` resets at
once (same-step), Gymnasium's ``MazeVectorEnv`` on the next step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from gymnasium import spaces

from neatnc_mj.envs.maze_env import cells_space
from neatnc_mj.envs.registration import env_maze
from neatnc_mj.physics.perturb import episode_seed
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.physics.simulator import Live, Simulator, State
from neatnc_mj.task import fitness as fit
from neatnc_mj.world.maze import Maze, draw_phases
from neatnc_mj.world.robot import RADAR_RANGE


class BatchStep(NamedTuple):
    """What one step of every robot gave (arrays of n, fresh every step)."""

    live: Live
    """The simulator's own arrays after the step (read now; ``RobotBatch.state`` is a copy)."""
    obs: np.ndarray
    """(n, d) float32 observations after the step."""
    reward: np.ndarray
    """float64, the terms summed in ``MazeEnv``'s order (so the floats are the same)."""
    terminated: np.ndarray
    truncated: np.ndarray
    done: np.ndarray
    """Terminated or truncated."""
    ended: int
    """How many robots are done."""
    table: np.ndarray
    """(5, n) the step's five fitness terms, in ``fitness.TERMS`` order."""

    @property
    def terms(self) -> dict[str, np.ndarray]:
        """The step's terms by name (``MazeEnv``'s ``info["terms"]``): the rows of ``table``."""
        return dict(zip(fit.TERMS, self.table, strict=True))


def observation_space(observation: str) -> spaces.Box:
    """The space of one robot's observation."""
    if observation == "radar":
        return spaces.Box(0.0, 1.0, (8,), dtype=np.float32)
    return cells_space()


ACTION_SPACE = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)


class RobotBatch:
    """``n`` robots in ``maze``, each with its own episode and movers."""

    def __init__(
        self,
        maze: str | Maze | None,
        n: int,
        observation: str = "radar",
        max_episode_steps: int = fit.EPISODE_STEPS,
        cells: str = DEFAULT_CELLS,
        radar_range: float = RADAR_RANGE,
        fitness: str = "paper",
        perturb: str | None = None,
    ) -> None:
        if observation not in ("radar", "cells"):
            raise ValueError(f"observation must be 'radar' or 'cells', got {observation!r}")
        if n < 1:
            raise ValueError(f"the number of envs must be >= 1, got {n}")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        self.maze = env_maze(maze)
        self.n = n
        self.observation = observation
        self.max_episode_steps = max_episode_steps
        self.sim = Simulator(
            self.maze,
            n,
            observe=(observation,),
            cells=cells,
            radar_range=radar_range,
            perturb=perturb,
        )
        self.rngs = [np.random.default_rng() for _ in range(n)]
        self.t = np.zeros(n, dtype=np.int64)
        self.returns = np.zeros(n)
        self._state: State | None = None
        self.started = False
        """Whether a reset has run (``step`` refuses to before)."""
        self._prev = np.empty((n, 3))
        self._goal = np.asarray(self.maze.goal, dtype=np.float64)
        self._zone = np.asarray(self.maze.see_zone, dtype=np.float64)
        self._distance = fit.distance_for(self.maze, fitness)
        self._n_movers = len(self.maze.movers)

    def seed(self, i: int, seed: int | None) -> None:
        """Reseed robot ``i``'s generator (its next episodes' mover phases)."""
        self.rngs[i] = np.random.default_rng(seed)

    @property
    def state(self) -> State | None:
        """Every robot's state now (a copy, made when first asked after a step); None before
        the first reset."""
        if self._state is None and self.started:
            self._state = self.sim.state()
        return self._state

    def obs(self, state: State | Live | None = None) -> np.ndarray:
        """(n, d) float32 observations of ``state`` (default: the current one)."""
        s = self.sim.live if state is None else state
        return getattr(s, self.observation).astype(np.float32)

    def reset(self, idx: Sequence[int] | np.ndarray) -> State:
        """New episodes for robots ``idx`` (phases drawn from their generators)."""
        idx = np.asarray(idx, dtype=np.intp)
        phases, seeds = [], []
        for i in idx:  # as MazeEnv.reset draws them: the phases, then the perturbations' seed
            phases.append(draw_phases(self.rngs[i], self._n_movers))
            if self.sim.perturb is not None:
                seeds.append(episode_seed(self.rngs[i]))
        ph = np.array(phases).reshape(len(idx), self._n_movers)
        self._state = self.sim.reset_agents(idx, ph, seeds if seeds else None)
        self.started = True
        self.t[idx] = 0
        self.returns[idx] = 0.0
        return self._state

    def step(self, actions: np.ndarray) -> BatchStep:
        """Step every robot (an ended one stays frozen) with (n, 2) actions."""
        if not self.started:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=np.float64).reshape(self.n, 2)
        live, prev = self.sim.live, self._prev
        prev[:] = live.pose
        self.sim.advance(a)  # which refuses actions that are not finite
        self._state = None
        n, k = self.n, len(fit.TERMS)
        out = np.empty((k + 1, n))  # the terms' rows, then the reward
        table, reward = out[:k], out[k]
        terminated, truncated, done = np.empty((3, n), dtype=bool)
        src = getattr(live, self.observation)
        obs = np.empty(src.shape, dtype=np.float32)
        if self._distance is None:  # the paper's fitness: the whole step's end in one kernel
            ended = fit.batch_step_end(
                prev, live.pose, a[:, 0], self.t, live.collided, live.arrived, self._goal,
                self._zone, self.max_episode_steps, table, reward, self.returns,
                terminated, truncated, done, src, obs,
            )  # fmt: skip
            return BatchStep(live, obs, reward, terminated, truncated, done, ended, table)
        self.t += 1
        terms = fit.batch_step_terms(
            prev,
            live.pose,
            np.ascontiguousarray(a[:, 0]),
            self.t,
            live.collided,
            live.arrived,
            self._goal,
            self._zone,
            self._distance,
            total=reward,  # the terms summed in MazeEnv's order: the same floats
        )
        for row, name in zip(table, fit.TERMS, strict=True):
            row[:] = terms[name]
        self.returns += reward
        np.logical_or(live.collided, live.arrived, out=terminated)
        np.logical_and(self.t >= self.max_episode_steps, ~terminated, out=truncated)
        np.logical_or(terminated, truncated, out=done)
        obs[:] = src
        return BatchStep(live, obs, reward, terminated, truncated, done, int(done.sum()), table)

    def close(self) -> None:
        self.sim.close()
