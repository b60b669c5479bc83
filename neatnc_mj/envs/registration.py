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
VECTOR_ENTRY_POINT = "neatnc_mj.envs.vector:MazeVectorEnv"


def register_envs() -> None:
    """Register the three paper mazes and ``NeatNC/Maze-v0`` (pass ``maze=`` a name or file),
    each with ``MazeEnv`` and, for ``gymnasium.make_vec``, ``MazeVectorEnv``; and
    ``NeatNC/RandomMaze-v0`` (``RandomMazeEnv``: a new generated maze at every reset)."""
    if "NeatNC/RandomMaze-v0" not in gym.registry:
        gym.register(
            "NeatNC/RandomMaze-v0",
            entry_point="neatnc_mj.envs.maze_env:RandomMazeEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )
    for env_id, maze in [*ENV_IDS.items(), ("NeatNC/Maze-v0", None)]:
        if env_id not in gym.registry:
            gym.register(
                env_id,
                entry_point=ENTRY_POINT,
                vector_entry_point=VECTOR_ENTRY_POINT,
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs={} if maze is None else {"maze": maze},
            )
