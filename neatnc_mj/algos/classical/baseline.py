"""Classical controllers in physics: one episode, and the run folder a sweep and a render read.

A classical algorithm (``neatnc_mj.algos.registry``, family ``classical``) needs no training, so its
"run" in a maze is one episode: the controller drives the robot with the mover phases that
``MazeEnv.reset(seed=seed)`` draws (``maze.reset_phases``), the paper's fitness and the
sensing options of the run. The folder holds ``run.json``, ``maze.json`` and ``result.json``
with the fields an evolution run's have, so ``report``, ``evaluate``, ``render`` and ``view``
read it the same way.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.core.io import write_json
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.runs.folder import RunFolder
from neatnc_mj.runs.runjson import write_run_json
from neatnc_mj.task.episode import EpisodeResult, evaluate
from neatnc_mj.task.spec import TaskSpec
from neatnc_mj.world.maze import Maze, reset_phases
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.robot import RADAR_RANGE


class BaselineError(NeatncError, ValueError):
    """A bad request for a classical controller's run (sensing, motion or fitness option)."""


def drive(
    algo: str,
    maze: Maze,
    seed: int,
    *,
    record: bool = False,
    cells: str = DEFAULT_CELLS,
    radar_range: float = RADAR_RANGE,
    motion: str = "physics",
    fitness: str = "paper",
    perturb: str | None = None,
) -> EpisodeResult:
    """One episode of the classical controller ``algo`` in ``maze``, movers (and
    perturbations) drawn from ``seed`` as ``MazeEnv.reset(seed=seed)`` draws them (its trace
    kept with ``record``)."""
    from neatnc_mj.physics.perturb import reset_seed

    a = algorithms.get(algo, algorithms.families(trains=False), "classical controller")
    return evaluate(
        maze,
        [a.make_controller(maze)],
        a.observation,
        reset_phases(maze, seed),
        record=(0,) if record else (),
        cells=cells,
        radar_range=radar_range,
        motion=motion,
        fitness=fitness,
        perturb=perturb,
        perturb_seed=reset_seed(len(maze.movers), seed) if perturb else None,
    )


def run_classical(
    algo: str,
    maze_name: str,
    seed: int,
    out: str | Path,
    *,
    cells: str = DEFAULT_CELLS,
    motion: str = "physics",
    fitness: str = "paper",
    perturb: str | None = None,
) -> dict[str, Any]:
    """Drive ``algo`` once in ``maze_name`` and write its run folder ``out``; its result."""
    from neatnc_mj.runs.provenance import versions

    algorithms.get(algo, algorithms.families(trains=False), "classical controller")
    task = TaskSpec(cells, RADAR_RANGE, fitness, perturb, motion).checked()
    cells, perturb = task.cells, task.perturb
    maze = resolve_maze(maze_name)
    spec = {
        "maze": maze_name,
        "algo": algo,
        "seed": seed,
        "cells": cells,
        "radar_range": RADAR_RANGE,
        "motion": motion,
        **({"fitness": fitness} if fitness != "paper" else {}),
        **({"perturb": perturb} if perturb else {}),
    }
    t0 = time.perf_counter()
    res = drive(algo, maze, seed, cells=cells, motion=motion, fitness=fitness, perturb=perturb)
    ep = res.summary(0)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_run_json(out, algo, spec, versions())
    write_json(RunFolder(out).maze, maze.to_dict())
    keys = ("fitness", "path_length", "success", "collided", "steps")
    result = {
        **spec,
        "best_fitness": ep["fitness"],
        "path_length": ep["path_length"],
        "success": ep["success"],
        "winner": {k: ep[k] for k in keys},
        "final_best": {k: ep[k] for k in keys},  # its one episode is also its last
        "terms": ep["terms"],
        "wall_time_s": time.perf_counter() - t0,
        "generations": None,
        "agent_steps": res.agent_steps,
        "versions": versions(),
    }
    write_json(RunFolder(out).result, result)  # last: a folder with it is finished
    return result
