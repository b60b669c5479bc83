"""scripts/mover_bound.py: the reachability bound never beats a real episode, and fails where
the goal cannot be reached."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np

from neatnc_mj.algos.classical.baseline import drive
from neatnc_mj.world.maze import Mover, reset_phases
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.robot import RADIUS

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "mover_bound.py"


def _bound():
    spec = importlib.util.spec_from_file_location("mover_bound", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.reach_steps


def test_the_bound_is_never_later_than_a_physics_episode_that_arrives() -> None:
    reach_steps = _bound()
    maze = resolve_maze("random@1003:movers=1")
    res = drive("wall-follower", maze, 0).summary(0)  # the evaluation episode of seed 0
    assert res["success"]
    t = reach_steps(maze, reset_phases(maze, 0), 0.02)
    assert t is not None and t <= res["steps"]
    # and it is not trivially small: at least the straight line at full speed
    gap = np.hypot(*(np.subtract(maze.start[:2], maze.goal))) - maze.goal_radius - RADIUS
    assert t >= gap / 0.03 * 0.8


def test_a_mover_standing_on_the_goal_makes_it_unreachable() -> None:
    reach_steps = _bound()
    maze = resolve_maze("random@1003")
    gx, gy = maze.goal
    parked = dataclasses.replace(maze, movers=(Mover(gx, gy, 0.5, 0.0, 0.0, 0.0),))
    assert reach_steps(maze, None, 0.02) is not None
    assert reach_steps(parked, np.zeros(1), 0.02) is None
