"""Registers the maze envs with Gymnasium by entry-point string (imports no simulator)."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = {
    "NeatNC/SMaze-v0": "smaze",
    "NeatNC/Dynamic-v0": "dynamic",
    "NeatNC/Zigzag-v0": "zigzag",
}
MAX_EPISODE_STEPS = 1000
ENTRY_POINT = "neatnc_mj.envs.maze_env:MazeEnv"


def register_envs() -> None:
    """Register the three paper mazes and ``NeatNC/Maze-v0`` (pass ``maze=`` a name or file)."""
    for env_id, maze in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                env_id,
                entry_point=ENTRY_POINT,
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs={"maze": maze},
            )
    if "NeatNC/Maze-v0" not in gym.registry:
        gym.register("NeatNC/Maze-v0", entry_point=ENTRY_POINT, max_episode_steps=MAX_EPISODE_STEPS)
