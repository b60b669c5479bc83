"""A finished run folder, read: its spec (older formats mapped here), its maze and its winner.

Every command that reads a run someone made (``evaluate``, ``render``, ``view``, the study
scripts) loads it here, whatever made it: evolution (``winner.json``, never the pickles), PPO
(``model.zip``, loaded by ``ppo.load_model`` with its pickled entries refused) or a classical
controller (``result.json``; ``neatnc_mj.algos.classical.baseline``). Errors are one line.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.runs.runjson import read_run_json

if TYPE_CHECKING:  # the command line starts without importing mujoco
    from neatnc_mj.world.maze import Maze


class RunFolderError(NeatncError, ValueError):
    """A folder that is not a (finished) run, or whose files cannot be read."""


@dataclass
class RunInfo:
    """What ``evaluate``, ``render`` and ``view`` need of a run."""

    path: Path | None
    """The run folder (None for a classical controller asked for by name)."""
    spec: dict[str, Any]
    maze: Maze | None
    winner: dict[str, Any]


def read_spec(p: Path) -> tuple[str, dict[str, Any]]:
    """The algorithm and the spec of the run in ``p`` (``run.json``, older formats mapped)."""
    algo, spec, _ = read_run_json(p)
    if algo is None or algo not in algorithms.REGISTRY:
        raise RunFolderError(
            f"{p}: runs of algorithm {algo!r} cannot be read (known: "
            f"{', '.join(algorithms.names())}); a backend that yields a Trace can use "
            "neatnc_mj.viz.render"
        )
    return algo, {**spec, "algo": algo}


def load_run(run: str | Path) -> RunInfo:
    """Read a finished run (run.json, maze.json and the winner of its algorithm), or raise a
    one-line ``RunFolderError``. Nothing of a run folder is unpickled here."""
    p = Path(run)
    if not p.is_dir():
        raise RunFolderError(f"run folder {p} does not exist")
    if not (p / "run.json").is_file():
        raise RunFolderError(f"{p} is not a run folder (no run.json)")
    algo, spec = read_spec(p)
    family = algorithms.REGISTRY[algo].family
    if family == "ppo":
        return _load_ppo_run(p, spec)
    if family == "classical":
        return _load_classical_run(p, spec)
    return _load_neat_run(p, spec)


def controller_info(algo: str, cells: str | None = None) -> RunInfo:
    """A classical controller asked for by name, as a run without a folder."""
    from neatnc_mj.physics.sensing.border import DEFAULT_CELLS, check_sensing
    from neatnc_mj.world.robot import RADAR_RANGE

    a = algorithms.get(algo, ("classical",), "classical controller")
    cells = check_sensing(cells or DEFAULT_CELLS, RADAR_RANGE)
    spec = {"algo": a.name, "cells": cells, "radar_range": RADAR_RANGE}
    return RunInfo(None, spec, None, {})


def _maze(p: Path) -> Maze:
    from neatnc_mj.world.maze import maze_from_dict

    try:
        data = json.loads((p / "maze.json").read_text())
    except (OSError, ValueError) as e:
        raise RunFolderError(f"{p}/maze.json cannot be read: {e}") from None
    return maze_from_dict(data, str(p / "maze.json"))


def _missing(p: Path, names: tuple[str, ...], what: str) -> None:
    missing = [n for n in names if not (p / n).is_file()]
    if missing:
        raise RunFolderError(f"{p} is not a finished {what} (missing {', '.join(missing)})")


def _load_neat_run(p: Path, spec: dict[str, Any]) -> RunInfo:
    from neatnc_mj.algos.neat.replay import load_winner

    _missing(p, ("maze.json", "config.ini", "winner.json", "stats.json"), "run")
    winner = load_winner(p)
    maze = _maze(p)
    if "mazes" in winner:  # a multi-maze run: its first maze is the one a single view shows
        maze = winner["mazes"][0]
    return RunInfo(p, spec, maze, winner)


def _fitness_of(p: Path, name: str, record: Any, key: str) -> float:
    fit = record.get(key) if isinstance(record, dict) else None
    if isinstance(fit, bool) or not isinstance(fit, (int, float)):
        raise RunFolderError(f"{p}/{name} does not say the episode's fitness")
    return float(fit)


def _load_ppo_run(p: Path, spec: dict[str, Any]) -> RunInfo:
    _missing(p, ("maze.json", "model.zip", "final_episode.json"), "PPO run")
    maze = _maze(p)
    try:
        final = json.loads((p / "final_episode.json").read_text())
    except (OSError, ValueError) as e:
        raise RunFolderError(f"{p}: cannot read the run's files: {e}") from None
    return RunInfo(
        p, spec, maze, {"fitness": _fitness_of(p, "final_episode.json", final, "fitness")}
    )


def _load_classical_run(p: Path, spec: dict[str, Any]) -> RunInfo:
    _missing(p, ("maze.json", "result.json"), "classical run")
    maze = _maze(p)
    try:
        result = json.loads((p / "result.json").read_text())
    except (OSError, ValueError) as e:
        raise RunFolderError(f"{p}/result.json cannot be read: {e}") from None
    seed = spec.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise RunFolderError(f"{p}/run.json does not say the run's seed")
    return RunInfo(
        p, spec, maze, {"fitness": _fitness_of(p, "result.json", result, "best_fitness")}
    )
