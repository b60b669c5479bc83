"""What a collision hit: a wall or a mover, told apart by the robot's clearances at the touch.

The simulator says only that the chassis touched something (its contact sensor). At the state
where it fired, the robot's body (a 0.10 m disc) is within a few millimetres of what it touched;
the wall it touched is the nearest wall box, a mover it touched the nearest mover disc, taken at
its centre before and after the step (it glides between them). The smaller gap names the kind.
"""

from __future__ import annotations

import numpy as np

from neatnc_mj.world.maze import ROBOT_RADIUS, Maze

NONE, WALL, MOVER = 0, 1, 2
KINDS = {NONE: None, WALL: "wall", MOVER: "mover"}
"""The codes of ``EpisodeResult.hit`` and their names in episode summaries."""


def wall_gap(maze: Maze, xy: np.ndarray) -> float:
    """The distance (m) from the robot's body at centre ``xy`` to the nearest wall (negative
    inside one, or outside the arena)."""
    x, y = float(xy[0]), float(xy[1])
    w, h = maze.size
    outside = min(x, y, w - x, h - y) - ROBOT_RADIUS
    if not maze.walls:
        return outside
    b = np.array([(wl.x0, wl.y0, wl.x1, wl.y1) for wl in maze.walls])
    dx = np.maximum(np.maximum(b[:, 0] - x, 0.0), x - b[:, 2])
    dy = np.maximum(np.maximum(b[:, 1] - y, 0.0), y - b[:, 3])
    return min(float(np.hypot(dx, dy).min()) - ROBOT_RADIUS, outside)


def mover_gap(maze: Maze, xy: np.ndarray, *centres: np.ndarray) -> float:
    """The distance (m) from the robot's body at ``xy`` to the nearest mover disc at any of the
    ``centres`` (each (n_movers, 2)); inf without movers."""
    if not maze.movers or not centres:
        return float("inf")
    radii = np.array([m.radius for m in maze.movers])
    gaps = [np.hypot(*(np.asarray(c) - np.asarray(xy)[:2]).T) - radii for c in centres]
    return float(np.min(gaps)) - ROBOT_RADIUS


def hit_kind(maze: Maze, xy: np.ndarray, *centres: np.ndarray) -> int:
    """``WALL`` or ``MOVER``: what a robot that collided at ``xy`` touched, the movers at
    ``centres`` (before and after the step)."""
    return MOVER if mover_gap(maze, xy, *centres) < wall_gap(maze, xy) else WALL
