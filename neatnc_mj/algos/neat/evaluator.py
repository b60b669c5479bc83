"""A generation's evaluation: genomes spread over forked worker processes (or Ray), each agent
simulated alone, so the result does not depend on the number of workers."""

from __future__ import annotations

import multiprocessing as mp
import os
import random
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import neat
import numpy as np

from neatnc_mj.algos.neat import handoff
from neatnc_mj.algos.neat.config import _WORKER_CONFIGS, ALGOS, EvolveError, load_config, make_net
from neatnc_mj.algos.neat.handoff import TaskTime
from neatnc_mj.core.signals import default_sigterm_while_forking, worker_signals
from neatnc_mj.task.episode import EpisodeResult, concat, evaluate, with_perturb_seed
from neatnc_mj.world.maze import Maze


def _worker_config(algo: str, path: str) -> neat.Config:
    key = (algo, path)
    if key not in _WORKER_CONFIGS:
        _WORKER_CONFIGS[key] = load_config(algo, path)
    return _WORKER_CONFIGS[key]


def evaluate_genomes(
    maze: Maze,
    algo: str,
    config_path: str,
    genomes: Sequence[Any],
    phases: np.ndarray,
    record: Sequence[int] = (),
    options: dict[str, Any] | None = None,
) -> EpisodeResult:
    """One episode of ``genomes`` in ``maze`` (runs in a worker process or in-process);
    ``options``: the simulator's ``cells``, ``radar_range`` and ``motion`` (``RunSpec.options``)."""
    cfg = _worker_config(algo, config_path)
    return evaluate_nets(maze, algo, [make_net(g, cfg) for g in genomes], phases, record, options)


def _nets_of(algo: str, config_path: str, genomes: Sequence[Any]) -> tuple[list[Any], str]:
    """A worker's networks of ``genomes`` and their observation (``handoff.NetsOf``)."""
    cfg = _worker_config(algo, config_path)
    return [make_net(g, cfg) for g in genomes], ALGOS[algo].observation


def _eval_task(args: tuple) -> tuple[list[handoff.Piece], TaskTime]:
    """One chunk of a batch: in a local pool's worker with work sharing (``handoff``), else
    (in-process, on Ray) on its own."""
    task, maze, algo, config_path, genomes, phases, record, options = args
    if handoff.current() is not None and not record and not options.get("perturb"):
        return handoff.work(task, maze, algo, config_path, genomes, phases, options, _nets_of)
    t0 = time.perf_counter()
    r = evaluate_genomes(maze, algo, config_path, genomes, phases, record, options)
    t = TaskTime(os.getpid(), t0, time.perf_counter(), len(genomes), r.agent_steps)
    return [(task, np.arange(len(genomes)), r)], t


@dataclass(frozen=True)
class EvalTime:
    """One ``Evaluator.many`` call: the main process's wait and its chunks' times."""

    start: float
    end: float
    tasks: tuple[TaskTime, ...]


def _worker_init(coord: handoff.Coordination) -> None:
    """A local pool worker's start: its signals, and the pool's work sharing."""
    worker_signals()
    handoff.attach(coord)


BACKENDS = ("local", "ray")
CHUNKS_PER_WORKER = 1
"""How many chunks of a generation each of several workers gets (``scripts/bench_evolve.py
--chunks-per-worker`` measures the choice): more chunks wait less for the slowest at the
generation's end, but each chunk pays the per-step cost of a simulator for its longest episode.
Measured here (S maze, paper budget, two workers, before running robots were handed on): 1
chunk a worker 94% of twice one worker, 2 chunks 82%, 4 chunks 71%. The wait at the end is now
the work sharing's (``handoff``): a worker out of chunks takes half of a slower one's robots."""
WORKER_START = "fork" if sys.platform == "linux" else "spawn"
"""How the local workers start. Forked, they begin at once with everything the run has loaded
(spawned, each imports the package, MuJoCo and numba's kernels again: 0.6-0.9 s, a tenth of a
paper-budget run, ``scripts/bench_evolve.py``); they touch no OpenGL and no thread of the parent.
Elsewhere than Linux, spawn (fork is unsafe on macOS)."""


class Evaluator:
    """Evaluates a population in physics, split in ``workers`` chunks: over local processes, or
    over Ray (``backend="ray"``: tasks on the cluster at ``address``, or on a local instance),
    equal bit for bit (a genome's episode does not depend on where or beside whom it runs)."""

    def __init__(
        self,
        maze: Maze,
        algo: str,
        config_path: str,
        workers: int = 1,
        options: dict[str, Any] | None = None,
        backend: str = "local",
        address: str | None = None,
    ) -> None:
        if workers < 1:
            raise EvolveError(f"--workers must be at least 1, got {workers}")
        if backend not in BACKENDS:
            raise EvolveError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        if address is not None and backend != "ray":
            raise EvolveError("--address is for --backend ray")
        self.maze, self.algo, self.config_path, self.workers = maze, algo, config_path, workers
        self.options = options or {}
        self.timeline: list[EvalTime] = []
        """Every ``many`` call's times since the list was last cleared (the run clears it at
        each generation's start)."""
        self._pool = self._ray = self._coord = None
        if backend == "ray":
            from neatnc_mj.core.raysetup import ray_session

            state = random.getstate()  # Ray draws from Python's random; neat-python breeds with it
            self._ray_ctx = ray_session(address, workers)
            ray = self._ray_ctx.__enter__()
            self._ray = (ray, ray.remote(num_cpus=1)(_eval_task))
            random.setstate(state)
        elif workers > 1:
            ctx = mp.get_context(WORKER_START)
            self._coord = handoff.Coordination(ctx)
            with default_sigterm_while_forking():
                self._pool = ctx.Pool(workers, initializer=_worker_init, initargs=(self._coord,))

    def __call__(
        self, genomes: Sequence[Any], phases: np.ndarray, maze: Maze | None = None
    ) -> EpisodeResult:
        """One episode of every genome in ``maze`` (default: the evaluator's)."""
        return self.many(genomes, [(self.maze if maze is None else maze, phases)])[0]

    def many(
        self, genomes: Sequence[Any], episodes: Sequence[tuple[Maze, np.ndarray]]
    ) -> list[EpisodeResult]:
        """One episode of every genome in each (maze, phases) of ``episodes`` (or (maze, phases,
        perturb_seed) for a perturbed run's episodes): all mazes' chunks
        go to the workers as one batch (a worker that finishes a chunk takes the next), and the
        results are those of one maze at a time (they do not depend on the split)."""
        # round robin: a species' genomes are neighbours in the population and often drive
        # alike (long or short episodes), so contiguous halves would load one worker more; with
        # several workers, CHUNKS_PER_WORKER chunks each, taken by whichever worker is free
        n = self.workers if self.workers == 1 else self.workers * CHUNKS_PER_WORKER
        chunks = [list(range(len(genomes)))[w::n] for w in range(n)]
        chunks = [c for c in chunks if c]
        order = np.argsort(np.concatenate(chunks), kind="stable")  # back to the genomes' order
        tasks = [
            (maze, self.algo, self.config_path, [genomes[i] for i in c], ep[1], (), opts)
            for ep in episodes
            for maze, opts in [(ep[0], self._options(ep))]
            for c in chunks
        ]
        tasks = [(k, *t) for k, t in enumerate(tasks)]
        t0 = time.perf_counter()
        if self._ray is not None:
            ray, remote = self._ray
            state = random.getstate()
            timed = ray.get([remote.remote(t) for t in tasks])  # in the order of the tasks
            random.setstate(state)
        elif self._pool is None:
            timed = [_eval_task(t) for t in tasks]
        else:
            self._coord.start(len(tasks))
            timed = self._pool.map(_eval_task, tasks, chunksize=1)
        done = handoff.assemble([p for pieces, _ in timed for p in pieces], len(tasks))
        self.timeline.append(EvalTime(t0, time.perf_counter(), tuple(t for _, t in timed)))
        k = len(chunks)
        return [concat(done[i : i + k]).take(order) for i in range(0, len(done), k)]

    def _options(self, episode: tuple) -> dict[str, Any]:
        """The episode options of one (maze, phases[, perturb_seed]) episode (a run's
        ``step_limit`` rule made the maze's ``max_steps``)."""
        from neatnc_mj.task.limits import episode_options

        opts = with_perturb_seed(self.options, episode[2] if len(episode) > 2 else None)
        return episode_options(opts, episode[0])

    def close(self, wait: bool = False) -> None:
        """Stop the workers: with ``wait`` (the run is done) let them end on their own, else
        (an error, an interrupt) terminate them."""
        if self._pool is not None:
            if wait:
                self._pool.close()
            else:
                self._pool.terminate()
            self._pool.join()
            self._pool = None
        if self._ray is not None:
            self._ray = None
            self._ray_ctx.__exit__(None, None, None)


def evaluate_nets(
    maze: Maze,
    algo: str,
    nets: Sequence[Any],
    phases: np.ndarray,
    record: Sequence[int] = (),
    options: dict[str, Any] | None = None,
) -> EpisodeResult:
    """One episode of ready-made networks of ``algo`` (its observation) in ``maze``."""
    return evaluate(maze, nets, ALGOS[algo].observation, phases, record=record, **(options or {}))


def mean_result(parts: Sequence[EpisodeResult]) -> EpisodeResult:
    """Per agent, the mean of its episodes in several mazes (fitness, terms, path); it
    succeeded if it arrived in every one, collided if it collided in any."""
    if len(parts) == 1:
        return parts[0]

    def mean(xs: list[np.ndarray]) -> np.ndarray:
        return np.mean(np.stack(xs), axis=0)

    return EpisodeResult(
        fitness=mean([p.fitness for p in parts]),
        terms={k: mean([p.terms[k] for p in parts]) for k in parts[0].terms},
        path_length=mean([p.path_length for p in parts]),
        arrived=np.all([p.arrived for p in parts], axis=0),
        collided=np.any([p.collided for p in parts], axis=0),
        steps=np.sum([p.steps for p in parts], axis=0),
        agent_steps=sum(p.agent_steps for p in parts),
    )
