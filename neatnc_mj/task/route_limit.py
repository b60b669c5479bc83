"""The step limit that scales with the maze (issue 39, item 1's rule), for ``evolve --step-limit
route`` and the family evaluations, until the benchmark's own rule is on main (then this module
should call it instead: the same formula, written here so training can use it now).

    limit = max(1000, ceil(route / (ROUTE_SPEED * V_MAX * CONTROL_DT)))

``route``: the geodesic distance from the start to the goal (``world.geodesic``, walls grown by
the robot's body). At 0.55 of 0.30 m/s a step covers 1.65 cm: a maze gets more than the paper's
1,000 steps only where its route is longer than 16.5 m (none of the paper's mazes, none of the
default 4 x 3 family; some of the 5 x 4 and 6 x 4 mazes).
"""

from __future__ import annotations

import math
from functools import lru_cache

from neatnc_mj.task.fitness import EPISODE_STEPS
from neatnc_mj.world.maze import Maze
from neatnc_mj.world.mjcf import CONTROL_DT
from neatnc_mj.world.robot import V_MAX

ROUTE_SPEED = 0.55
"""The fraction of top speed at which the route must fit (the benchmark's choice)."""
STEP_LIMITS = ("paper", "route")
"""``paper``: 1,000 steps in every maze; ``route``: ``route_step_limit``."""


@lru_cache(maxsize=4096)
def route_step_limit(maze: Maze) -> int:
    """The step limit of an episode in ``maze`` (module docstring)."""
    from neatnc_mj.world.geodesic import field_for

    route = float(field_for(maze)(maze.start[:2]))
    if not math.isfinite(route):
        return EPISODE_STEPS
    per_step = ROUTE_SPEED * V_MAX * CONTROL_DT
    return max(EPISODE_STEPS, math.ceil(route / per_step - 1e-9))


def max_steps_for(maze: Maze, rule: str | None) -> int:
    """The step limit of ``maze`` under ``rule`` (``STEP_LIMITS``; None is ``paper``)."""
    if rule in (None, "paper"):
        return EPISODE_STEPS
    if rule == "route":
        return route_step_limit(maze)
    raise ValueError(f"--step-limit must be one of {', '.join(STEP_LIMITS)}, got {rule!r}")


def episode_options(options: dict, maze: Maze) -> dict:
    """A run's episode ``options`` for one episode in ``maze``: its ``step_limit`` rule (if
    any) made that maze's ``max_steps``, which ``task.episode.evaluate`` takes."""
    if "step_limit" not in options:
        return options
    out = {k: v for k, v in options.items() if k != "step_limit"}
    out["max_steps"] = max_steps_for(maze, options["step_limit"])
    return out
