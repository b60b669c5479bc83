"""How many mazes of a set any controller of our robot could complete: a reachability bound.

For each maze (and the mover phases its evaluation episode meets, ``MazeEnv.reset(seed)``), the
set of places the robot's centre can be at after each 0.1 s control step, for a robot that knows
the movers' law, turns on the spot and accelerates without limit: from the start, each step grows
the set by the farthest the robot drives in a step (``V_MAX`` x 0.1 s) and removes what touches
a wall or, at that step, a mover. A maze counts if the set reaches the goal (``goal_radius`` +
the body radius, as the simulator's arrival) within the episode's 1,000 steps. The set is kept on
a grid, rounded so that it never loses a reachable point (every bound grows by the grid's
rounding): the count is an upper bound on the success of *any* controller of this robot,
learned or written, with the same movers. With ``--no-movers`` the movers are left out.

    python scripts/mover_bound.py [--mazes random:100@1000:movers=1] [--seed 0] [--grid 0.02]
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
from scipy import ndimage

from neatnc_mj.task.fitness import EPISODE_STEPS
from neatnc_mj.world.maze import Maze, mover_centres, reset_phases
from neatnc_mj.world.mazegen import maze_set
from neatnc_mj.world.mjcf import CONTROL_DT
from neatnc_mj.world.robot import RADIUS, V_MAX


def reach_steps(maze: Maze, phases: np.ndarray | None, grid: float) -> int | None:
    """The first control step at which the reachable set meets the goal (None: not within
    the episode); ``phases`` None leaves the movers out."""
    w, h = maze.size
    xs = (np.arange(math.ceil(w / grid)) + 0.5) * grid
    ys = (np.arange(math.ceil(h / grid)) + 0.5) * grid
    x, y = np.meshgrid(xs, ys, indexing="ij")
    slack = grid / math.sqrt(2)  # a cell holds points up to this far from its centre
    free = (x > RADIUS - slack) & (x < w - RADIUS + slack)
    free &= (y > RADIUS - slack) & (y < h - RADIUS + slack)
    for wall in maze.walls:
        dx = np.maximum(np.maximum(wall.x0 - x, 0.0), x - wall.x1)
        dy = np.maximum(np.maximum(wall.y0 - y, 0.0), y - wall.y1)
        free &= np.hypot(dx, dy) > RADIUS - slack
    gx, gy = maze.goal
    goal = np.hypot(x - gx, y - gy) <= maze.goal_radius + RADIUS + slack
    step = V_MAX * CONTROL_DT + 2 * slack  # a move between points of two cells' centres
    r = math.ceil(step / grid)
    ox, oy = np.mgrid[-r : r + 1, -r : r + 1]
    disk = np.hypot(ox, oy) * grid <= step
    sx, sy, _ = maze.start
    now = np.zeros_like(free)
    now[min(int(sx / grid), len(xs) - 1), min(int(sy / grid), len(ys) - 1)] = True
    movers = maze.movers if phases is not None else ()
    for t in range(1, EPISODE_STEPS + 1):
        now = ndimage.binary_dilation(now, disk) & free
        for k, mv in enumerate(movers):
            cx, cy = mover_centres(mv.cx, mv.cy, mv.range_x, mv.range_y, phases[k] + t * mv.speed)
            now &= np.hypot(x - cx, y - cy) >= RADIUS + mv.radius - slack
        if (now & goal).any():
            return t
        if not now.any():
            return None
    return None


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mazes", default="random:100@1000:movers=1")
    p.add_argument("--seed", type=int, default=0, help="the evaluation episode's reset seed")
    p.add_argument("--grid", type=float, default=0.02, help="grid cell (m)")
    p.add_argument("--no-movers", action="store_true")
    p.add_argument("--out", help="write the per-maze steps as JSON")
    a = p.parse_args()
    rows = {}
    for maze in maze_set(a.mazes):
        ph = None if a.no_movers else reset_phases(maze, a.seed)
        rows[maze.name] = reach_steps(maze, ph, a.grid)
    ok = [t for t in rows.values() if t is not None]
    print(
        f"{a.mazes}{' without movers' if a.no_movers else f', episode seed {a.seed}'}: "
        f"reachable within {EPISODE_STEPS} steps in {len(ok)} of {len(rows)} mazes "
        f"(grid {a.grid} m); earliest arrival median {np.median(ok) if ok else float('nan'):.0f}"
        " steps"
    )
    missed = [k for k, t in rows.items() if t is None]
    if missed:
        print("not reachable:", ", ".join(missed))
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"mazes": a.mazes, "seed": a.seed, "grid": a.grid, "steps": rows}, f)


if __name__ == "__main__":
    main()
