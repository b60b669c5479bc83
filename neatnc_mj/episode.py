"""One episode in physics: networks drive robots, the fitness terms are summed, a trace is kept."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from neatnc_mj import fitness as fit
from neatnc_mj.border import DEFAULT_CELLS
from neatnc_mj.maze import Maze
from neatnc_mj.popnet import PopulationNet, supported
from neatnc_mj.robot import RADAR_RANGE
from neatnc_mj.sim import Simulator, State

OBSERVATIONS = ("cells", "radar")


class Policy(Protocol):
    """Anything that maps one observation to two outputs (angular, linear)."""

    def activate(self, inputs: Sequence[float]) -> Sequence[float]: ...


@dataclass
class Trace:
    """What one agent did, step by step: enough to render the exact episode."""

    poses: list[np.ndarray] = field(default_factory=list)
    movers: list[np.ndarray] = field(default_factory=list)
    cells: list[np.ndarray] = field(default_factory=list)
    radar: list[np.ndarray] = field(default_factory=list)
    fitness: list[float] = field(default_factory=list)

    def add(self, s: State, i: int, fitness_so_far: float) -> None:
        self.poses.append(s.pose[i].copy())
        self.movers.append(s.movers.copy())
        self.cells.append(s.cells[i].copy())
        self.radar.append(s.radar[i].copy())
        self.fitness.append(float(fitness_so_far))


@dataclass
class EpisodeResult:
    """Per-agent outcome of one episode (arrays of n), fitness in paper units."""

    fitness: np.ndarray
    terms: dict[str, np.ndarray]
    path_length: np.ndarray
    arrived: np.ndarray
    collided: np.ndarray
    steps: np.ndarray
    """Control steps each agent ran."""
    agent_steps: int
    traces: dict[int, Trace] = field(default_factory=dict)
    end: np.ndarray | None = None
    """(n, 2) where each agent ended (m)."""
    passed: np.ndarray | None = None
    """(n, cells) bool: the arena cells (``novelty.cell_index``) each agent passed, with
    ``passed_cells``; None otherwise."""

    def summary(self, i: int) -> dict[str, Any]:
        """Metrics of agent ``i`` as plain numbers."""
        return {
            "fitness": float(self.fitness[i]),
            "path_length": float(self.path_length[i]),
            "success": bool(self.arrived[i]),
            "collided": bool(self.collided[i]),
            "steps": int(self.steps[i]),
            "terms": {k: float(v[i]) for k, v in self.terms.items()},
        }


def run_episode(
    sim: Simulator,
    policies: Sequence[Policy],
    observation: str,
    phases: np.ndarray | None = None,
    *,
    max_steps: int = fit.EPISODE_STEPS,
    record: Sequence[int] = (),
    fitness: str = "paper",
    passed_cells: bool = False,
    perturb_seed: int | None = None,
) -> EpisodeResult:
    """Drive ``sim``'s agents with ``policies`` (one each, reset by the caller) for one episode;
    ``fitness`` names the displacement term (``fitness.FITNESSES``); ``passed_cells`` records
    the arena cells each agent passed (novelty search's behaviour); ``perturb_seed`` seeds a
    perturbed simulator's episode (``Simulator.reset``)."""
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
    n = sim.n_agents
    if len(policies) != n:
        raise ValueError(f"need {n} policies, one per agent, got {len(policies)}")
    maze = sim.maze
    goal = np.asarray(maze.goal, dtype=np.float64)
    zone = np.asarray(maze.see_zone, dtype=np.float64)
    state = sim.reset(phases=phases, perturb_seed=perturb_seed)
    total = fit.Fitness(n, fit.distance_for(maze, fitness))
    steps = np.zeros(n, dtype=np.int64)
    traces = {i: Trace() for i in record}
    for i, tr in traces.items():
        tr.add(state, i, 0.0)
    actions = np.zeros((n, 2))
    passed = None
    if passed_cells:
        from neatnc_mj.novelty import cell_index, grid_shape

        cols, rows = grid_shape(maze.size)
        passed = np.zeros((n, cols * rows), dtype=bool)
        passed[np.arange(n), cell_index(state.pose[:, :2], maze.size)] = True
    # neat-python networks step together (same outputs bit for bit); anything else one by one
    batch = PopulationNet(policies) if supported(policies) else None
    for t in range(1, max_steps + 1):
        idx = np.flatnonzero(~state.done)
        if not len(idx):
            break
        obs = getattr(state, observation)
        actions[:] = 0.0
        if batch is not None:
            actions[idx] = batch.activate(obs)[idx]
        else:
            for i in idx:
                actions[i] = policies[i].activate(obs[i].tolist())
        # an evolved net can overflow (relu, product aggregation): an infinite output saturates
        # like any output beyond +-1, and NaN (inf * 0) counts as 0 = no command
        np.nan_to_num(actions, copy=False, nan=0.0, posinf=1.0, neginf=-1.0)
        new = sim.step(actions)
        total.add_step(
            idx, state.pose, new.pose, actions[:, 0], t, new.collided, new.arrived, goal, zone
        )
        steps[idx] += 1
        state = new
        if passed is not None:
            passed[idx, cell_index(state.pose[idx, :2], maze.size)] = True
        if traces:
            tot = total.total
            for i, tr in traces.items():
                if steps[i] == t:
                    tr.add(state, i, tot[i])
    return EpisodeResult(
        fitness=total.total,
        terms=total.sums,
        path_length=state.path_length,
        arrived=state.arrived,
        collided=state.collided,
        steps=steps,
        agent_steps=int(steps.sum()),
        traces=traces,
        end=state.pose[:, :2].copy(),
        passed=passed,
    )


def with_perturb_seed(options: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """``evaluate``'s ``options`` for one episode whose perturbations are drawn from ``seed``
    (the options themselves for a nominal run or no seed)."""
    if seed is None or not options.get("perturb"):
        return options
    return {**options, "perturb_seed": int(seed)}


def evaluate(
    maze: Maze,
    policies: Sequence[Policy],
    observation: str,
    phases: np.ndarray | None,
    *,
    max_steps: int = fit.EPISODE_STEPS,
    record: Sequence[int] = (),
    cells: str = DEFAULT_CELLS,
    radar_range: float = RADAR_RANGE,
    motion: str = "physics",
    fitness: str = "paper",
    passed_cells: bool = False,
    perturb: str | None = None,
    perturb_seed: int | None = None,
) -> EpisodeResult:
    """One episode of ``policies`` in a fresh simulator of ``maze`` (``cells``,
    ``radar_range``, ``motion`` and ``perturb`` as ``Simulator``'s; ``perturb_seed`` seeds the
    episode's perturbations, by default 0)."""
    options = {"cells": cells, "radar_range": radar_range, "motion": motion, "perturb": perturb}
    with Simulator(maze, len(policies), observe=(observation,), **options) as sim:
        return run_episode(
            sim,
            policies,
            observation,
            phases,
            max_steps=max_steps,
            record=record,
            fitness=fitness,
            passed_cells=passed_cells,
            perturb_seed=perturb_seed if perturb_seed is not None or perturb is None else 0,
        )
