"""Held-out evaluation: a finished run's winner (evolution or PPO) in mazes it never trained in.

Every maze of the set is driven ``phases`` times, episode ``p`` with the mover phases that
``MazeEnv.reset(seed=seed + p)`` draws (the same for every algorithm). Mazes of the run's
training set are refused. The record gives, per maze and overall, the success rate (overall with
an exact 95% Clopper-Pearson interval), the mean fitness and the mean path of the successful
episodes (paper units: cm).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.runs.folder import RunFolder
from neatnc_mj.world.maze import Maze, MazeError, maze_from_dict, reset_phases
from neatnc_mj.world.mazegen import maze_set, same_maze


def training_mazes(run: Path | None, spec: dict[str, Any]) -> list[Maze]:
    """The mazes a run trained in: its training set (``mazes.json``), or its one maze (none for
    a classical controller, which is not trained)."""
    from neatnc_mj.algos import registry as algorithms

    if run is None or not algorithms.get(spec["algo"]).trains:
        return []
    if spec.get("train_mazes"):
        out = []
        for name in (
            RunFolder.MAZES,
            RunFolder.CURRICULUM,
        ):  # a curriculum's mazes were trained in too
            if (run / name).is_file():
                data = json.loads((run / name).read_text())
                out += [maze_from_dict(d, str(run / name)) for d in data]
        return out or maze_set(spec["train_mazes"])
    return [maze_from_dict(json.loads(RunFolder(run).maze.read_text()), str(RunFolder(run).maze))]


def refuse_training(mazes: Sequence[Maze], trained: Sequence[Maze]) -> None:
    """A one-line ``MazeError`` if any of ``mazes`` is one the run trained in."""
    seen = [m.name for m in mazes if any(same_maze(m, t) for t in trained)]
    if seen:
        names = ", ".join(seen[:5]) + (f" and {len(seen) - 5} more" if len(seen) > 5 else "")
        raise MazeError(
            f"{names}: in the run's training set; evaluation is on held-out mazes only, leave "
            "them out"
        )


def episode_phases(maze: Maze, seed: int) -> np.ndarray:
    """The mover phases of ``MazeEnv.reset(seed=seed)`` in ``maze``."""
    return reset_phases(maze, seed)


def success_interval(k: int, n: int) -> tuple[float, float]:
    """Exact (Clopper-Pearson) 95% interval of a success rate k / n."""
    from scipy import stats

    ci = stats.binomtest(k, n).proportion_ci(0.95, method="exact")
    return float(ci.low), float(ci.high)


def summarize(episodes: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Success rate, mean fitness and mean successful path of some episodes."""
    wins = [e for e in episodes if e["success"]]
    return {
        "episodes": len(episodes),
        "successes": len(wins),
        "success_rate": len(wins) / len(episodes) if episodes else float("nan"),
        "mean_fitness": float(np.mean([e["fitness"] for e in episodes])),
        "mean_path_success": float(np.mean([e["path_length"] for e in wins])) if wins else None,
    }


def evaluate_run(
    info: Any,
    mazes: Sequence[Maze],
    phases: int = 3,
    seed: int = 0,
    on_episode: Callable[[], None] | None = None,
    keep_paths: bool = False,
    perturb: str | None = None,
) -> dict[str, Any]:
    """The evaluation record of a loaded run (``runfolder.RunInfo``) in ``mazes``; with
    ``perturb``, episode ``seed + p`` draws its perturbations as ``MazeEnv.reset(seed=seed + p)``
    does (the same for every algorithm), whatever the run trained under."""
    from neatnc_mj.physics.perturb import parse_perturb

    pert = parse_perturb(perturb)
    perturb = pert.spec if pert is not None else None

    if phases < 1:
        raise MazeError(f"--phases must be at least 1, got {phases}")
    from neatnc_mj.algos import registry as algorithms

    spec, algo = info.spec, info.spec["algo"]
    player = algorithms.get(algo).driver.player(info)
    sensing = {"cells": spec["cells"], "radar_range": float(spec["radar_range"])}
    if spec.get("fitness", "paper") != "paper":
        sensing["fitness"] = spec["fitness"]
    if perturb is not None:
        sensing["perturb"] = perturb
    options = {**sensing, "motion": spec.get("motion", "physics")}
    per_maze, paths = [], {}
    for maze in mazes:
        eps = []
        for p in range(phases):
            s = seed + p
            ep, poses = player.play(maze, s, options, keep_paths)
            row = {k: ep[k] for k in ("fitness", "success", "path_length", "collided", "steps")}
            row["collision"] = ep.get("collision")  # "wall", "mover" or None
            eps.append({"seed": s, **row})
            if keep_paths:
                paths.setdefault(maze.name, []).append(np.asarray(poses)[:, :2])
            if on_episode is not None:
                on_episode()
        per_maze.append({"maze": maze.name, **summarize(eps), "runs": eps})
    everything = [e for m in per_maze for e in m["runs"]]
    overall = summarize(everything)
    overall["ci95"] = list(success_interval(overall["successes"], overall["episodes"]))
    record = {
        "run": str(info.path) if info.path is not None else algo,
        "algo": algo,
        "mazes": len(mazes),
        "phases": phases,
        "seed": seed,
        **({"perturb": perturb} if perturb is not None else {}),
        "overall": overall,
        "per_maze": per_maze,
    }
    if keep_paths:
        record["_paths"] = paths
    return record
