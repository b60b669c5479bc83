"""Registers the maze envs with Gymnasium by entry-point string (imports no simulator)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import gymnasium as gym

if TYPE_CHECKING:
    from neatnc_mj.world.maze import Maze

ENV_IDS = {
    "NeatNC/SMaze-v0": "smaze",
    "NeatNC/Dynamic-v0": "dynamic",
    "NeatNC/Zigzag-v0": "zigzag",
}
MAX_EPISODE_STEPS = 1000
ENTRY_POINT = "neatnc_mj.envs.maze_env:MazeEnv"
VECTOR_ENTRY_POINT = "neatnc_mj.envs.vector:MazeVectorEnv"
MAZE_ID = "NeatNC/Maze-v0"
"""The id for a maze of your own: ``gym.make(MAZE_ID, maze=name_or_file)``; no maze by default."""


def env_maze(maze: str | Maze | None) -> Maze:
    """The maze an env drives in: ``maze`` itself, or the one it names (a paper maze, a
    generated one, a file). ``None``, what ``NeatNC/Maze-v0`` passes without ``maze=``, is
    refused with what to pass."""
    from neatnc_mj.world.maze import Maze
    from neatnc_mj.world.mazegen import resolve_maze

    if maze is None:
        raise ValueError(
            f"{MAZE_ID} needs maze=: a paper maze ({', '.join(ENV_IDS.values())}), a generated "
            "maze ('random@SEED'), or a maze file (.toml or .json)"
        )
    return maze if isinstance(maze, Maze) else resolve_maze(maze)


def register_envs() -> None:
    """Register the three paper mazes and ``NeatNC/Maze-v0`` (``maze=`` a name or file, asked
    for: no default), each with ``MazeEnv`` and, for ``gymnasium.make_vec``, ``MazeVectorEnv``; and
    ``NeatNC/RandomMaze-v0`` (``RandomMazeEnv``: a new generated maze at every reset)."""
    if "NeatNC/RandomMaze-v0" not in gym.registry:
        gym.register(
            "NeatNC/RandomMaze-v0",
            entry_point="neatnc_mj.envs.maze_env:RandomMazeEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )
    for env_id, maze in [*ENV_IDS.items(), (MAZE_ID, None)]:
        if env_id not in gym.registry:
            gym.register(
                env_id,
                entry_point=ENTRY_POINT,
                vector_entry_point=VECTOR_ENTRY_POINT,
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs={"maze": maze},
            )
