"""The PPO family's driver: a trained Stable-Baselines3 policy, its run folder and episodes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from neatnc_mj.algos.driver import Driver, Player, Replayed, perturbed
from neatnc_mj.runs.folder import RunFolder, RunFolderError, RunInfo, fitness_of, maze_of, require
from neatnc_mj.task.spec import TaskSpec

POLICY_RTOL = 1e-7
"""How far a re-simulated PPO episode's fitness may be from the stored one, relative: its
float32 network goes through torch's CPU kernels, which round in other ways on other CPUs (1e-8
relative seen between two x86-64 machines)."""


class PPOPlayer(Player):
    """A run's deterministic policy (its memory, for a recurrent one, reset every episode)."""

    def __init__(self, info: RunInfo) -> None:
        from neatnc_mj.algos.ppo.policy import load_model

        self.model, self.observation = load_model(info.path), info.spec["observation"]

    def play(self, maze, seed, options, record):
        from neatnc_mj.algos.ppo.policy import run_policy
        from neatnc_mj.task.episode import Trace

        sensing = {k: v for k, v in options.items() if k != "motion"}
        trace = Trace() if record else None
        ep = run_policy(self.model, maze, self.observation, seed, trace, sensing=sensing)
        return ep, (trace.poses if trace is not None else [])


class PPODriver(Driver):
    how = "neatnc train-ppo"
    family = "ppo"

    def load(self, folder: Path, spec: dict[str, Any]) -> RunInfo:
        import json

        require(folder, (RunFolder.MAZE, RunFolder.MODEL, RunFolder.FINAL_EPISODE), "PPO run")
        maze = maze_of(folder)
        try:
            final = json.loads(RunFolder(folder).final_episode.read_text())
        except (OSError, ValueError) as e:
            raise RunFolderError(f"{folder}: cannot read the run's files: {e}") from None
        fitness = fitness_of(folder, RunFolder.FINAL_EPISODE, final, "fitness")
        return RunInfo(folder, spec, maze, {"fitness": fitness})

    def player(self, info: RunInfo) -> Player:
        return PPOPlayer(info)

    def replay(self, info: RunInfo) -> Replayed:
        from neatnc_mj.algos.ppo.policy import load_model, run_policy
        from neatnc_mj.task.episode import Trace

        trace, spec = Trace(), info.spec
        model = load_model(info.path)
        sensing = TaskSpec.of(spec).sensing
        ep = run_policy(model, info.maze, spec["observation"], spec["seed"], trace, sensing=sensing)
        got, want = float(ep["fitness"]), float(info.winner["fitness"])
        return Replayed(trace, got, want, "the deterministic policy", POLICY_RTOL)

    def policy(self, info: RunInfo):
        from neatnc_mj.algos.ppo.policy import EpisodePolicy, load_model

        return EpisodePolicy(load_model(info.path))  # a recurrent policy's memory included

    def budget(self, algo, budget) -> dict[str, Any]:
        b = budget
        return {"steps": b.steps, "envs": b.envs, "radar_range": b.radar_range} | perturbed(b)

    def resumable(self, folder: Path) -> bool:
        return RunFolder(folder).run.is_file()

    def start(self, algo, maze, seed, budget, folder, tensorboard):
        from neatnc_mj.algos.ppo.spec import PPOSpec
        from neatnc_mj.algos.ppo.train import train_ppo

        b = budget
        spec = PPOSpec(
            maze, b.steps, seed, envs=b.envs, radar_range=b.radar_range, perturb=b.perturb
        )
        return train_ppo(spec, folder, tensorboard=tensorboard)

    def resume(self, folder, tensorboard, trust):
        from neatnc_mj.algos.ppo.train import train_ppo

        return train_ppo(None, folder, resume=True, tensorboard=tensorboard, trust_checkpoint=trust)

    def convergence(self, folder: Path):
        from neatnc_mj.runs.folder import read_json_or_none

        ck = read_json_or_none(RunFolder(folder).ppo_progress)
        return ("episodes", ck) if ck is not None else None
