"""Top-down pictures of mazes (matplotlib): walls, see zone, goal, start, movers, paths."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.viz.plots import new_figure, save_png
from neatnc_mj.world.maze import ROBOT_RADIUS, Maze, mover_centres


def draw_maze(
    ax: Any, maze: Maze, paths: Sequence[np.ndarray] = (), title: str | None = None
) -> None:
    """Draw ``maze`` on ``ax`` (metres, x right, y up) with optional paths ((T, 2) arrays)."""
    from matplotlib.patches import Circle, FancyArrow, Rectangle

    W, H = maze.size
    zx0, zy0, zx1, zy1 = maze.see_zone
    ax.add_patch(Rectangle((zx0, zy0), zx1 - zx0, zy1 - zy0, color="#d8f0d8", lw=0))
    for w in maze.walls:
        ax.add_patch(Rectangle((w.x0, w.y0), w.x1 - w.x0, w.y1 - w.y0, color="#444444", lw=0))
    phi = np.linspace(0, 2 * np.pi, 73)
    for m in maze.movers:
        ax.plot(*mover_centres(m.cx, m.cy, m.range_x, m.range_y, phi), color="#d08030", lw=1)
        ax.add_patch(Circle((m.cx, m.cy), m.radius, color="#d08030", alpha=0.6, lw=0))
    ax.add_patch(Circle(maze.goal, maze.goal_radius, color="#2a9d2a", lw=0))
    sx, sy, th = maze.start
    ax.add_patch(Circle((sx, sy), ROBOT_RADIUS, color="#3060c0", lw=0))
    ax.add_patch(
        FancyArrow(sx, sy, 0.35 * math.cos(th), 0.35 * math.sin(th), width=0.04, color="#3060c0")
    )
    for p in paths:
        p = np.asarray(p)
        if len(p):
            ax.plot(p[:, 0], p[:, 1], color="#e05a1a", lw=1.2)
    ax.set_xlim(0, W)
    ax.set_ylim(0, H)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=8)


def maze_png(maze: Maze, path: str | Path, paths: Sequence[np.ndarray] = ()) -> Path:
    """A picture of one maze, written atomically."""
    fig = new_figure(6.4, 4.8)
    draw_maze(fig.add_subplot(), maze, paths, title=maze.name)
    return save_png(fig, path)


def grid_png(
    items: Sequence[tuple[Maze, Sequence[np.ndarray], str]], path: str | Path, cols: int = 6
) -> Path:
    """Small maps of many (maze, paths, title) in a grid, written atomically."""
    n = max(len(items), 1)
    cols = min(cols, n)
    rows = math.ceil(n / cols)
    fig = new_figure(2.2 * cols, 1.75 * rows)
    for i, (maze, paths, title) in enumerate(items):
        draw_maze(fig.add_subplot(rows, cols, i + 1), maze, paths, title)
    return save_png(fig, path, dpi=100)
