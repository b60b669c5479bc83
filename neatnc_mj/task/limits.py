"""An episode's step limit: the paper's 1,000 control steps, or more where a maze's route needs it.

The limit is the time the maze's shortest route (``neatnc_mj.world.geodesic.route_length``, the
robot's centre from the start to the goal's centre past the walls grown by its body) takes at
``ROUTE_SPEED`` of the robot's top speed, never less than the paper's ``PAPER_STEPS``:

    limit = max(1000, ceil(route / (ROUTE_SPEED * V_MAX * CONTROL_DT)))

At 0.55 x 0.30 m/s a control step covers 1.65 cm, so a maze gets more than 1,000 steps only where
its route is longer than 16.5 m. The paper's three mazes keep 1,000 (routes of 13.3, 6.7 and
15.7 m: the zigzag would need 954 steps), and so does every maze of the generator's default 4 x 3
grid (at most about 13 m); some of the larger grids' mazes get more. The rule changes nothing
for a maze whose route fits 1,000 steps. The fitness's goal term keeps the paper's formula,
5000 + 5 x (1000 - t), so an arrival after step 1,000 earns a little less than 5,000.
"""

from __future__ import annotations

import math
from functools import lru_cache

from neatnc_mj.world.maze import Maze
from neatnc_mj.world.mjcf import CONTROL_DT
from neatnc_mj.world.robot import V_MAX

PAPER_STEPS = 1000
"""The paper's episode: 1,000 control steps (100 s)."""
ROUTE_SPEED = 0.55
"""The fraction of top speed at which the route must fit the limit (the smallest multiple of 0.05
at which the paper's zigzag, 15.7 m, keeps its 1,000 steps)."""


def steps_for(route: float, fraction: float = ROUTE_SPEED) -> int:
    """The step limit of a route of ``route`` metres driven at ``fraction`` of top speed."""
    if not (math.isfinite(route) and route >= 0):
        raise ValueError(f"a route length must be a finite distance >= 0 (m), got {route}")
    if not 0 < fraction <= 1:
        raise ValueError(f"the route speed must be a fraction in (0, 1], got {fraction}")
    per_step = fraction * V_MAX * CONTROL_DT
    return max(PAPER_STEPS, math.ceil(route / per_step - 1e-9))


@lru_cache(maxsize=4096)
def step_limit(maze: Maze) -> int:
    """The step limit of an episode in ``maze`` (see the module's docstring)."""
    from neatnc_mj.world.geodesic import route_length

    route = route_length(maze)
    if not math.isfinite(route):  # no way to the goal: nothing to scale, the paper's limit
        return PAPER_STEPS
    return steps_for(route)


STEP_LIMITS = ("route", "paper")
"""An evolution run's step-limit rule (``evolve --step-limit``): ``route``, the maze's
``step_limit`` (every episode's default), or ``paper``: 1,000 steps in every maze."""


def max_steps_for(maze: Maze, rule: str | None) -> int:
    """The step limit of ``maze`` under ``rule`` (``STEP_LIMITS``; None is ``route``)."""
    if rule in (None, "route"):
        return step_limit(maze)
    if rule == "paper":
        return PAPER_STEPS
    raise ValueError(f"--step-limit must be one of {', '.join(STEP_LIMITS)}, got {rule!r}")


def episode_options(options: dict, maze: Maze) -> dict:
    """A run's episode ``options`` for one episode in ``maze``: its ``step_limit`` rule (where
    it has one) made that maze's ``max_steps``, which ``task.episode.evaluate`` takes."""
    if "step_limit" not in options:
        return options
    out = {k: v for k, v in options.items() if k != "step_limit"}
    out["max_steps"] = max_steps_for(maze, options["step_limit"])
    return out
