"""The NEAT family's driver: evolved networks, their run folders, episodes and populations."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from neatnc_mj.algos.driver import Driver, Player, Replayed, perturbed, sensing_budget
from neatnc_mj.runs.folder import RunFolder, RunInfo, maze_of, require
from neatnc_mj.task.spec import TaskSpec


class NeatPlayer(Player):
    """An evolved network, each episode started from the network's fresh state."""

    def __init__(self, info: RunInfo) -> None:
        self.algo, self.net = info.spec["algo"], info.winner["net"]

    def play(self, maze, seed, options, record):
        from neatnc_mj.algos.neat.evaluator import evaluate_nets
        from neatnc_mj.physics.perturb import reset_seed
        from neatnc_mj.world.maze import reset_phases

        if "perturb" in options:  # drawn as MazeEnv.reset(seed=seed) draws them
            options = {**options, "perturb_seed": reset_seed(len(maze.movers), seed)}
        rec = (0,) if record else ()
        net = copy.deepcopy(self.net)
        res = evaluate_nets(maze, self.algo, [net], reset_phases(maze, seed), rec, options)
        return res.summary(0), (res.traces[0].poses if record else [])


class NeatDriver(Driver):
    how = "neatnc evolve"
    family = "neat"
    has_population = True

    def load(self, folder: Path, spec: dict[str, Any]) -> RunInfo:
        from neatnc_mj.algos.neat.replay import load_winner

        require(
            folder,
            (RunFolder.MAZE, RunFolder.CONFIG, RunFolder.WINNER_JSON, RunFolder.STATS),
            "run",
        )
        winner = load_winner(folder)
        maze = maze_of(folder)
        if "mazes" in winner:  # a multi-maze run: its first maze is the one a single view shows
            maze = winner["mazes"][0]
        return RunInfo(folder, spec, maze, winner)

    def player(self, info: RunInfo) -> Player:
        return NeatPlayer(info)

    def replay(self, info: RunInfo) -> Replayed:
        from neatnc_mj.algos.neat.evaluator import evaluate_nets
        from neatnc_mj.task.episode import with_perturb_seed

        w = info.winner
        task = TaskSpec.of(info.spec).options
        opts = with_perturb_seed(task, w.get("perturb_seeds", [None])[0])
        res = evaluate_nets(info.maze, info.spec["algo"], [w["net"]], w["phases"], [0], opts)
        got, want = float(res.fitness[0]), float(w["fitness"])
        return Replayed(res.traces[0], got, want, "the re-simulated winner")

    def population_traces(self, info: RunInfo, trust: bool) -> list:
        from neatnc_mj.algos.neat.population import final_population_traces

        return final_population_traces(info, trust)

    def policy(self, info: RunInfo):
        net = info.winner["net"]
        return lambda obs: np.asarray(net.activate(obs.tolist()), dtype=np.float64)

    def budget(self, algo, budget) -> dict[str, Any]:
        out = perturbed(budget) | {"generations": budget.generations, "pop": budget.pop}
        return out | sensing_budget(algo, budget)

    def resumable(self, folder: Path) -> bool:
        return RunFolder(folder).checkpoint.is_file()

    def start(self, algo, maze, seed, budget, folder, tensorboard):
        from neatnc_mj.algos.neat.evolve import evolve
        from neatnc_mj.algos.neat.spec import RunSpec

        b = budget
        spec = RunSpec(
            maze, algo, b.generations, b.pop, seed, b.cells, b.radar_range, b.motion,
            perturb=b.perturb,
        )  # fmt: skip
        return evolve(spec, folder, workers=1, tensorboard=tensorboard)

    def resume(self, folder, tensorboard, trust):
        from neatnc_mj.algos.neat.evolve import evolve

        return evolve(
            None, folder, workers=1, resume=True, tensorboard=tensorboard, trust_checkpoint=trust
        )

    def convergence(self, folder: Path):
        from neatnc_mj.runs.folder import read_json_or_none

        stats = read_json_or_none(RunFolder(folder).stats)
        return ("generations", stats) if stats is not None else None
