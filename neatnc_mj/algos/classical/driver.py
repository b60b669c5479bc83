"""The classical family's driver: written controllers, which need no training."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.algos.driver import Driver, Player, Replayed, perturbed, sensing_budget
from neatnc_mj.runs.folder import RunFolder, RunFolderError, RunInfo, fitness_of, maze_of, require
from neatnc_mj.task.spec import TaskSpec


class ClassicalPlayer(Player):
    """A written controller, made afresh for every episode."""

    def __init__(self, algo: str) -> None:
        self.algo = algo

    def play(self, maze, seed, options, record):
        from neatnc_mj.algos.classical.baseline import drive

        res = drive(self.algo, maze, seed, record=record, **options)
        return res.summary(0), (res.traces[0].poses if record else [])


class ClassicalDriver(Driver):
    how = "no training"
    family = "classical"
    trains = False

    def load(self, folder: Path, spec: dict[str, Any]) -> RunInfo:
        import json

        require(folder, (RunFolder.MAZE, RunFolder.RESULT), "classical run")
        maze = maze_of(folder)
        try:
            result = json.loads(RunFolder(folder).result.read_text())
        except (OSError, ValueError) as e:
            raise RunFolderError(f"{folder}/result.json cannot be read: {e}") from None
        seed = spec.get("seed")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise RunFolderError(f"{folder}/run.json does not say the run's seed")
        fitness = fitness_of(folder, RunFolder.RESULT, result, "best_fitness")
        return RunInfo(folder, spec, maze, {"fitness": fitness})

    def player(self, info: RunInfo) -> Player:
        return ClassicalPlayer(info.spec["algo"])

    def replay(self, info: RunInfo) -> Replayed:
        from neatnc_mj.algos.classical.baseline import drive

        algo, seed = info.spec["algo"], int(info.spec["seed"])
        res = drive(algo, info.maze, seed, record=True, **TaskSpec.of(info.spec).options)
        got, want = float(res.fitness[0]), float(info.winner["fitness"])
        return Replayed(res.traces[0], got, want, "the controller")

    def policy(self, info: RunInfo):
        from neatnc_mj.algos import registry

        ctrl = registry.get(info.spec["algo"]).make_controller(info.maze)
        return lambda obs: np.asarray(ctrl.activate(obs.tolist()), dtype=np.float64)

    def budget(self, algo, budget) -> dict[str, Any]:
        return perturbed(budget) | sensing_budget(algo, budget)

    def start(self, algo, maze, seed, budget, folder, tensorboard):
        from neatnc_mj.algos.classical.baseline import run_classical

        b = budget
        return run_classical(
            algo, maze, seed, folder, cells=b.cells, motion=b.motion, perturb=b.perturb
        )
