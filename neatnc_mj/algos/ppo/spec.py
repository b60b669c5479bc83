"""What a PPO run is asked for (``PPOSpec``, the paper's hyperparameters), the algorithm class it
trains, and the env it trains in."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.task.spec import TaskSpec
from neatnc_mj.world.maze import Maze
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
    def task(self) -> TaskSpec:
        """The run's task options (``neatnc_mj.task.spec``): PPO's robot moves in physics."""
        return TaskSpec(self.cells, self.radar_range, self.fitness, self.perturb)

    @property
    def sensing(self) -> dict[str, Any]:
        """The env's options of this run: sensing, the fitness where it is not the paper's, the
        perturbations where there are some."""
        return self.task.sensing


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
    max_steps: int | None = None,
) -> Any:
    """The training env: the maze env (a list of mazes: ``RandomMazeEnv`` drawing one of them
    at every reset) under a ``TimeLimit`` of ``max_steps`` (1,000 by default), with episode
    stats."""
    from gymnasium.wrappers import RecordEpisodeStatistics, TimeLimit

    from neatnc_mj.envs import MAX_EPISODE_STEPS, MazeEnv, RandomMazeEnv

    if isinstance(maze, list):
        inner = RandomMazeEnv(observation, mazes=maze, sense=sense, **(sensing or {}))
    else:
        inner = MazeEnv(maze, observation, sense=sense, **(sensing or {}))
    env = RecordEpisodeStatistics(TimeLimit(inner, max_steps or MAX_EPISODE_STEPS))
    env.reset(seed=seed)
    env.action_space.seed(seed)
    return env
