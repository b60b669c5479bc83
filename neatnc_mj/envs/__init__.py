"""The Gymnasium door to the maze worlds: ``MazeEnv`` and its registered ids."""

from __future__ import annotations

from neatnc_mj.envs.maze_env import MazeEnv, RandomMazeEnv
from neatnc_mj.envs.registration import ENV_IDS, MAX_EPISODE_STEPS, register_envs

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS", "MazeEnv", "RandomMazeEnv", "register_envs"]
