"""NEAT-NC and vanilla NEAT on neat-python, every genome evaluated in MuJoCo physics.

A generation: every genome drives its own robot for up to 1,000 control steps, all facing the
same mover trajectories (phases drawn per generation from the run's world generator). The
evaluation is split over worker processes; each agent is simulated alone, so the result does not
depend on the number of workers. After every generation the whole evolutionary state (the
population, species, innovation tracker, Python's and the world's RNG states, statistics) is
checkpointed atomically, so a resumed run ends exactly as an uninterrupted one.
"""

from __future__ import annotations

import contextlib
import copy
import json
import multiprocessing as mp
import os
import platform
import random
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, replace
from importlib import metadata, resources
from pathlib import Path
from typing import Any

import mujoco
import neat
import numpy as np

from neatnc_mj import __version__
from neatnc_mj.algos import registry as algorithms
from neatnc_mj.algos.neat import handoff, novelty
from neatnc_mj.algos.neat.handoff import TaskTime
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.core.io import (
    UntrustedFile,
    folder_lock,
    new_run_folder,
    read_signed_pickle,
    write_atomic,
    write_json,
    write_pickle,
    write_signed_pickle,
)
from neatnc_mj.physics.perturb import PerturbError, episode_seed, parse_perturb, reset_seed
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS, check_sensing
from neatnc_mj.physics.simulator import MOTIONS
from neatnc_mj.task.episode import EpisodeResult, concat, evaluate, with_perturb_seed
from neatnc_mj.task.fitness import FITNESSES
from neatnc_mj.world.maze import Maze, draw_phases, maze_from_dict, reset_phases
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.robot import RADAR_RANGE


class EvolveError(NeatncError, ValueError):
    """A bad evolution request: unknown algorithm, bad config, an out folder in use."""


ALGOS = {n: algorithms.REGISTRY[n] for n in algorithms.names("neat")}
"""The evolved algorithms (the ``neat`` family of ``neatnc_mj.algos.registry``)."""


def default_config_path(algo: str) -> Path:
    """The shipped neat-python INI of ``algo``."""
    return Path(str(resources.files("neatnc_mj") / "configs" / check_algo(algo).config))


def check_algo(algo: str) -> algorithms.Algorithm:
    """The registry entry of an evolved algorithm, or a one-line ``AlgorithmError``."""
    return algorithms.get(algo, ("neat",), "evolved algorithm")


def load_config(algo: str, path: str | Path | None = None, pop: int | None = None) -> neat.Config:
    """Load and check a neat-python config for ``algo`` (the shipped one if ``path`` is None)."""
    spec = check_algo(algo)
    p = Path(path) if path is not None else default_config_path(algo)
    if not p.is_file():
        raise EvolveError(f"config file {p} does not exist")
    try:
        cfg = neat.Config(
            neat.DefaultGenome,
            neat.DefaultReproduction,
            neat.DefaultSpeciesSet,
            neat.DefaultStagnation,
            str(p),
        )
    except Exception as e:  # neat-python raises bare Exception, RuntimeError, NameError, ...
        msg = " ".join(str(e).split()) or type(e).__name__
        raise EvolveError(f"config {p} is rejected by neat-python: {msg}") from None
    g = cfg.genome_config
    if g.num_inputs != spec.n_inputs:
        raise EvolveError(
            f"config {p} has num_inputs = {g.num_inputs}, but {algo} feeds {spec.n_inputs} "
            f"inputs ({spec.observation}); set num_inputs = {spec.n_inputs}"
        )
    if g.num_outputs != 2:
        raise EvolveError(
            f"config {p} has num_outputs = {g.num_outputs}; the robot needs 2 (angular, linear)"
        )
    if pop is not None:
        if pop < 2:
            raise EvolveError(f"--pop must be at least 2, got {pop}")
        cfg.pop_size = pop
    _check_later_errors(cfg, p)
    return cfg


MAX_HIDDEN = 200
"""The most hidden nodes a config may start genomes with."""


def _check_later_errors(cfg: neat.Config, p: Path) -> None:
    """What neat-python accepts when it reads a config but fails on (or runs forever with) only
    later, in the first generation: refused now, before a run folder is made."""
    g = cfg.genome_config
    for kind, default, options, defs in (
        ("activation", g.activation_default, g.activation_options, g.activation_defs),
        ("aggregation", g.aggregation_default, g.aggregation_options, g.aggregation_function_defs),
    ):
        names = options if isinstance(options, list) else str(options).split()
        for name in [default, *names]:
            if name != "random" and not defs.is_valid(name):
                raise EvolveError(
                    f"config {p}: unknown {kind} function {name!r} (in {kind}_default or "
                    f"{kind}_options)"
                )
    if cfg.reproduction_config.elitism < 0:
        raise EvolveError(f"config {p}: elitism must be >= 0")
    if not 0 < cfg.reproduction_config.survival_threshold <= 1:
        raise EvolveError(f"config {p}: survival_threshold must be in (0, 1]")
    if not cfg.species_set_config.compatibility_threshold > 0:
        raise EvolveError(
            f"config {p}: compatibility_threshold = "
            f"{cfg.species_set_config.compatibility_threshold} must be > 0"
        )
    if not 0 <= g.num_hidden <= MAX_HIDDEN:
        raise EvolveError(
            f"config {p}: num_hidden = {g.num_hidden} must be between 0 and {MAX_HIDDEN}"
        )


def make_net(genome: Any, config: neat.Config) -> Any:
    """The phenotype: recurrent (NEAT-NC) or feed-forward (vanilla NEAT), as the config says."""
    if config.genome_config.feed_forward:
        return neat.nn.FeedForwardNetwork.create(genome, config)
    return neat.nn.RecurrentNetwork.create(genome, config)


# ---------------------------------------------------------------- evaluation

_WORKER_CONFIGS: dict[tuple[str, str], neat.Config] = {}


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
    _worker_signals()
    handoff.attach(coord)


@contextlib.contextmanager
def _forked_with_default_sigterm() -> Iterator[None]:
    """SIGTERM at the system's default while the pool forks its workers (main thread only), so
    that none starts with a Python handler: a SIGTERM that reached a worker between its fork and
    its initializer was run by the inherited handler (the CLI's, which raises KeyboardInterrupt
    wherever the worker was) or dropped by CPython once the initializer had reset it (bpo-43406),
    and ``Pool.terminate`` then waited for ever on a worker that lived on (reproduced: 1 pool in
    63 made and terminated at once under load)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def _worker_signals() -> None:
    """A forked worker leaves SIGTERM to the system and Ctrl-C to the main process. Forked
    from the CLI it inherits the handler that turns SIGTERM into KeyboardInterrupt; once (CI,
    `neatnc evolve --workers 2` in a test) ``Pool.terminate`` then waited for ever on a worker
    still waiting for its next task, so a terminated worker now simply ends."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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
            with _forked_with_default_sigterm():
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
        """The episode options of one (maze, phases[, perturb_seed]) episode."""
        return with_perturb_seed(self.options, episode[2] if len(episode) > 2 else None)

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


# ---------------------------------------------------------------- the run


@dataclass(frozen=True)
class RunSpec:
    """What defines a run (stored in ``run.json``)."""

    maze: str
    algo: str = "neat-nc"
    generations: int = 10
    pop: int = 50
    seed: int = 0
    cells: str = DEFAULT_CELLS
    """The border-cell model (``neatnc_mj.physics.sensing.border``); NEAT-NC's input."""
    radar_range: float = RADAR_RANGE
    """Range (m) of the radar, vanilla NEAT's input."""
    motion: str = "physics"
    """``physics`` (MuJoCo), or ``kinematic``: the paper's 2D kinematics (a study factor)."""
    train_mazes: str | None = None
    """A maze set (``neatnc_mj.world.mazegen.maze_set``) to train in instead of ``maze``: every
    generation each genome drives in the same ``mazes_per_generation`` mazes drawn from it."""
    mazes_per_generation: int = 1
    fitness: str = "paper"
    """``paper`` or ``geodesic`` (``neatnc_mj.task.fitness.FITNESSES``)."""
    curriculum_mazes: str | None = None
    """With ``train_mazes``: a set (smaller mazes, say) that the first ``curriculum_generations``
    generations draw their mazes from instead."""
    curriculum_generations: int = 0
    validation_mazes: str | None = None
    """A maze set that picks the winner: every generation its ``VALIDATE_TOP`` best genomes drive
    in each of these mazes (one fixed mover draw each), and the winner is the genome with the
    best mean fitness there over the run, not the luckiest on its own training draw."""
    novelty: bool = False
    """Novelty search (``neatnc_mj.algos.neat.novelty``): genomes are bred for the novelty of their
    behaviour (where they end, which cells they pass); the fitness still picks the winner."""
    perturb: str | None = None
    """Perturbations trained under (``neatnc_mj.physics.perturb``; domain randomisation): each
    generation's episodes draw theirs from a seed of the run's own generator."""
    episodes_per_generation: int = 1
    """Episodes each genome drives in ``maze`` every generation (each its own movers and
    perturbations), its fitness their mean: a less noisy fitness under randomisation."""

    @property
    def options(self) -> dict[str, Any]:
        """The episode's options of this run (simulator and fitness)."""
        opts = {"cells": self.cells, "radar_range": self.radar_range, "motion": self.motion}
        opts |= {"fitness": self.fitness} if self.fitness != "paper" else {}
        opts |= {"perturb": self.perturb} if self.perturb else {}
        return opts | ({"passed_cells": True} if self.novelty else {})

    def stored(self) -> dict[str, Any]:
        """What ``run.json`` holds of the spec (without ``perturb`` and
        ``episodes_per_generation`` where they are the default, as before they existed)."""
        d = asdict(self)
        if not self.perturb:
            del d["perturb"]
        if self.episodes_per_generation == 1:
            del d["episodes_per_generation"]
        return d


VALIDATE_TOP = 5
"""Genomes of each generation (its best on the training draw) that drive in the validation set."""


def validation_episodes(
    mazes: Sequence[Maze], perturbed: bool = False
) -> list[tuple[Maze, np.ndarray]]:
    """The fixed validation episodes: each maze once, movers (and, ``perturbed``, the
    perturbations) as ``MazeEnv.reset(seed=0)``."""
    if perturbed:
        return [(m, reset_phases(m, 0), reset_seed(len(m.movers), 0)) for m in mazes]
    return [(m, reset_phases(m, 0)) for m in mazes]


def versions() -> dict[str, str]:
    """Versions of what produced a result."""
    return {
        "neatnc_mj": __version__,
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "neat-python": metadata.version("neat-python"),
        "numpy": np.__version__,
    }


def version_changes(recorded: Any) -> list[str]:
    """What differs between the versions a run recorded (``run.json``'s ``versions``) and the
    installed ones, as ``"mujoco 4.0.1 -> 4.1.0"`` (empty if nothing, or nothing recorded)."""
    if not isinstance(recorded, dict):
        return []
    now = versions()
    return [
        f"{k} {recorded[k]} -> {now[k]}"
        for k in ("mujoco", "numpy", "neat-python", "python", "neatnc_mj")
        if k in recorded and str(recorded[k]) != now[k]
    ]


def version_note(run: str | Path) -> str:
    """`` (versions differ from the run's: mujoco 4.0.1 -> 4.1.0, ...)`` where the run's recorded
    versions differ from the installed ones (they can round a run otherwise), else ``""``."""
    from neatnc_mj.runs.runjson import read_run_json

    try:
        recorded = read_run_json(Path(run))[2].get("versions")
    except NeatncError:
        return ""
    changes = version_changes(recorded)
    return f" (versions differ from the run's: {', '.join(changes)})" if changes else ""


def _run_files(out: Path) -> dict[str, Path]:
    names = ("run.json", "maze.json", "config.ini", "checkpoint.pkl", "stats.json", "result.json")
    names += ("mazes.json", "validation.json", "curriculum.json")
    return {n: out / n for n in names}


@dataclass
class Progress:
    """What a progress display gets after each generation."""

    generation: int
    """Generations done."""
    generations: int
    stats: dict[str, Any] | None
    """Statistics of the generation just done (None before the first)."""
    timing: GenerationTime | None = None
    """Where the generation's wall time went (None before the first)."""


@dataclass(frozen=True)
class GenerationTime:
    """A generation's wall time (evaluation, breeding, checkpoint) and its evaluations' times."""

    start: float
    end: float
    evaluations: tuple[EvalTime, ...]


def evolve(
    spec: RunSpec | None,
    out: str | Path,
    *,
    resume: bool = False,
    **kwargs: Any,
) -> dict[str, Any]:
    """Run (or resume) an evolution in folder ``out`` and return its result record (see
    ``_evolve`` for the options). A resume holds the folder's lock: a second process resuming the
    same run is refused in one line."""
    out = Path(out)
    if not resume or not out.is_dir():
        return _evolve(spec, out, resume=resume, **kwargs)
    busy = f"{out} is being resumed by another process: wait for it to end"
    with folder_lock(out, busy):
        return _evolve(spec, out, resume=resume, **kwargs)


def _evolve(
    spec: RunSpec | None,
    out: str | Path,
    *,
    config: str | Path | None = None,
    workers: int | None = None,
    resume: bool = False,
    on_generation: Callable[[Progress], None] | None = None,
    tensorboard: str | Path | None = None,
    trust_checkpoint: bool = False,
    backend: str = "local",
    address: str | None = None,
) -> dict[str, Any]:
    """Run (or resume) an evolution in folder ``out`` and return its result record; with
    ``tensorboard``, per-generation scalars go to event files in that folder. A resume reads
    ``checkpoint.pkl`` only if this user's key signed it, or with ``trust_checkpoint``.
    ``backend="ray"`` evaluates each generation's ``workers`` chunks as Ray tasks (on the
    cluster at ``address``, whose nodes must see the run folder, or a local instance)."""
    out = Path(out)
    files = _run_files(out)
    if workers is not None and workers < 1:
        raise EvolveError(f"--workers must be at least 1, got {workers}")
    if backend not in BACKENDS:
        raise EvolveError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if address is not None and backend != "ray":
        raise EvolveError("--address is for --backend ray")
    workers = workers or os.cpu_count() or 1
    if resume:
        if not files["run.json"].is_file():
            raise EvolveError(f"{out} holds no run to resume (no run.json)")
        spec, maze = _read_run(out)
        if files["result.json"].is_file():
            return _read(files["result.json"], "json")
        ckpt = _read(files["checkpoint.pkl"], "pickle", trust_checkpoint)
        if not isinstance(ckpt, dict) or not {"population", "generation", "world"} <= set(ckpt):
            raise EvolveError(f"{files['checkpoint.pkl']} is not a checkpoint of this program")
    else:
        assert spec is not None
        if spec.generations < 1:
            raise EvolveError(f"--generations must be at least 1, got {spec.generations}")
        try:
            spec = replace(spec, cells=check_sensing(spec.cells, spec.radar_range))
        except ValueError as e:
            raise EvolveError(str(e)) from None
        if spec.fitness not in FITNESSES:
            raise EvolveError(
                f"--fitness must be one of {', '.join(FITNESSES)}, got {spec.fitness!r}"
            )
        if spec.motion not in MOTIONS:
            raise EvolveError(f"--motion must be one of {', '.join(MOTIONS)}, got {spec.motion!r}")
        try:
            pert = parse_perturb(spec.perturb)
        except PerturbError as e:
            raise EvolveError(f"--perturb: {e}") from None
        spec = replace(spec, perturb=pert.spec if pert is not None else None)
        if pert is not None and spec.motion != "physics" and pert.moves_robot:
            raise EvolveError("--perturb: actuator and physics perturbations need --motion physics")
        train = None
        if spec.train_mazes:
            from neatnc_mj.world.mazegen import maze_set

            train = maze_set(spec.train_mazes)  # a MazeError names a bad part
            k = spec.mazes_per_generation
            if not 1 <= k <= len(train):
                raise EvolveError(
                    f"--mazes-per-generation must be between 1 and the {len(train)} mazes of "
                    f"--train-mazes, got {k}"
                )
            maze = train[0]
        elif spec.mazes_per_generation != 1:
            raise EvolveError("--mazes-per-generation needs --train-mazes")
        else:
            maze = resolve_maze(spec.maze)
        if spec.episodes_per_generation < 1:
            raise EvolveError(
                f"--episodes-per-generation must be at least 1, got {spec.episodes_per_generation}"
            )
        if spec.episodes_per_generation > 1 and spec.train_mazes:
            raise EvolveError(
                "--episodes-per-generation is for one maze; with --train-mazes give "
                "--mazes-per-generation"
            )
        cur = None
        if spec.curriculum_mazes or spec.curriculum_generations:
            from neatnc_mj.world.mazegen import maze_set

            if not (spec.curriculum_mazes and train is not None):
                raise EvolveError("--curriculum-mazes needs --train-mazes and the other way round")
            if not 1 <= spec.curriculum_generations < spec.generations:
                raise EvolveError(
                    "--curriculum-generations must be between 1 and --generations - 1 (then "
                    f"--train-mazes), got {spec.curriculum_generations}"
                )
            cur = maze_set(spec.curriculum_mazes)
            if spec.mazes_per_generation > len(cur):
                raise EvolveError(
                    f"--mazes-per-generation {spec.mazes_per_generation} is more than the "
                    f"{len(cur)} mazes of --curriculum-mazes"
                )
        val = None
        if spec.validation_mazes:
            from neatnc_mj.world.mazegen import maze_set, same_maze

            val = maze_set(spec.validation_mazes)
            trained = [*(train or [maze]), *(cur or [])]
            seen = [v.name for v in val if any(same_maze(v, t) for t in trained)]
            if seen:
                raise EvolveError(
                    f"--validation-mazes: {', '.join(seen[:3])}{' ...' if len(seen) > 3 else ''} "
                    "also in training; a validation set must hold mazes the run does not train in"
                )
        cfg = load_config(spec.algo, config, spec.pop)  # check before touching the disk
        rc = cfg.reproduction_config
        keep = max(rc.elitism, rc.min_species_size)
        if spec.generations > 1 and spec.pop < keep:
            raise EvolveError(
                f"--pop {spec.pop} is below what each species keeps (elitism {rc.elitism}, "
                f"min_species_size {rc.min_species_size} in the config): neat-python could not "
                f"breed a second generation; give --pop {keep} or more, or lower elitism"
            )
        problem = new_run_folder(out)
        if problem:
            raise EvolveError(problem)
        src = Path(config) if config is not None else default_config_path(spec.algo)
        text = src.read_text()
        write_atomic(files["config.ini"], text)
        write_json(files["maze.json"], maze.to_dict())
        if train is not None:  # the set as it was: files may change, generated mazes not
            write_json(files["mazes.json"], [m.to_dict() for m in train])
        if val is not None:
            write_json(files["validation.json"], [m.to_dict() for m in val])
        if cur is not None:
            write_json(files["curriculum.json"], [m.to_dict() for m in cur])
        ckpt = None
    cfg = load_config(spec.algo, files["config.ini"], spec.pop)
    if ckpt is None:
        population = neat.Population(cfg, seed=spec.seed)  # seeds Python's random
        world = world_rng(spec.seed)
        ckpt = {
            "generation": 0,
            "population": population,
            "random": random.getstate(),
            "world": world.bit_generator.state,
            "history": [],
            "agent_steps": 0,
            "wall_time_s": 0.0,
            "best": None,
            "done": False,
        }
        if spec.train_mazes:
            ckpt["maze_rng"] = maze_rng(spec.seed).bit_generator.state
        if spec.perturb:
            ckpt["perturb_rng"] = perturb_rng(spec.seed).bit_generator.state
        _save_checkpoint(files, spec, ckpt)
    writer = None
    if tensorboard is not None:
        from neatnc_mj.core.tb import TensorBoardMissing, scalar_writer

        try:
            writer = scalar_writer(tensorboard, purge_step=ckpt["generation"])
        except TensorBoardMissing as e:
            raise EvolveError(str(e)) from None
    try:
        return _loop(spec, maze, cfg, files, ckpt, workers, on_generation, writer, backend, address)
    finally:
        if writer is not None:
            writer.close()


def world_rng(seed: int) -> np.random.Generator:
    """The generator that draws a run's mover phases, one draw per generation."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x6E63]))


def perturb_rng(seed: int) -> np.random.Generator:
    """The generator of a perturbed run's episode seeds, one per episode (apart from the
    world's, so a run whose perturbations are all nominal is the nominal run, bit for bit)."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x7072]))


def maze_rng(seed: int) -> np.random.Generator:
    """The generator that draws a multi-maze run's mazes, one draw per generation."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0x6D7A]))


def train_set(out: Path, name: str = "mazes.json") -> list[Maze]:
    """The training mazes of a multi-maze run folder (``mazes.json``; or its validation set,
    ``validation.json``)."""
    data = _read(out / name, "json")
    if not isinstance(data, list) or not data:
        raise EvolveError(f"{out / name} does not hold a list of mazes")
    return [maze_from_dict(d, f"{out / name}[{i}]") for i, d in enumerate(data)]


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


def generation_phases(seed: int, n_movers: int, generation: int) -> np.ndarray:
    """The mover phases that generation ``generation`` of a run with ``seed`` faced."""
    rng = world_rng(seed)
    for _ in range(generation):
        draw_phases(rng, n_movers)
    return draw_phases(rng, n_movers)


def _novelty_scores(ckpt: dict[str, Any], parts: Sequence[EpisodeResult]) -> np.ndarray:
    """The genomes' novelty (``neatnc_mj.algos.neat.novelty``) in this generation's episodes,
    against the
    run's archive, which the generation's most novel behaviours then join."""
    beh = novelty.behaviour([p.end for p in parts], [p.passed for p in parts])
    archive = np.array(ckpt.get("archive") or [], dtype=np.float64).reshape(-1, beh.shape[1])
    scores = novelty.novelty(beh, archive)
    ckpt["archive"] = novelty.grow_archive(archive, beh, scores).tolist()
    return scores


def _save_checkpoint(files: dict[str, Path], spec: RunSpec, ckpt: dict[str, Any]) -> None:
    from neatnc_mj.runs.runjson import write_run_json

    write_run_json(files["run.json"].parent, spec.algo, spec.stored(), versions())
    write_signed_pickle(files["checkpoint.pkl"], ckpt)
    write_json(files["stats.json"], ckpt["history"])


def _loop(
    spec: RunSpec,
    maze: Maze,
    cfg: neat.Config,
    files: dict[str, Path],
    ckpt: dict[str, Any],
    workers: int,
    on_generation: Callable[[Progress], None] | None,
    writer: Any = None,
    backend: str = "local",
    address: str | None = None,
) -> dict[str, Any]:
    pop: neat.Population = ckpt["population"]
    pop.config = cfg
    random.setstate(ckpt["random"])
    world = np.random.default_rng()
    world.bit_generator.state = ckpt["world"]
    evaluator = Evaluator(
        maze, spec.algo, str(files["config.ini"]), workers, spec.options, backend, address
    )
    train = train_set(files["mazes.json"].parent) if spec.train_mazes else None
    cur = None
    if spec.curriculum_mazes:
        cur = train_set(files["curriculum.json"].parent, "curriculum.json")
    val = None
    if spec.validation_mazes:
        vset = train_set(files["validation.json"].parent, "validation.json")
        val = validation_episodes(vset, perturbed=bool(spec.perturb))
    mrng = prng = None
    if train is not None:
        mrng = np.random.default_rng()
        mrng.bit_generator.state = ckpt["maze_rng"]
    if spec.perturb:
        prng = np.random.default_rng()
        prng.bit_generator.state = ckpt["perturb_rng"]
    if on_generation is not None:
        on_generation(Progress(ckpt["generation"], spec.generations, ckpt.get("last")))
    try:
        while not ckpt["done"]:
            t0 = time.perf_counter()
            evaluator.timeline.clear()
            gen = ckpt["generation"]
            items = list(pop.population.items())
            genomes = [g for _, g in items]
            if train is None and spec.episodes_per_generation == 1:
                phases = draw_phases(world, len(maze.movers))
                pseeds = [episode_seed(prng)] if prng is not None else [None]
                res = evaluator.many(genomes, [(maze, phases, pseeds[0])])[0]
                chosen, per_maze = None, None
            else:  # the same K episodes for every genome, its fitness the mean of them
                if train is None:  # K episodes in the one maze, each its own draws
                    chosen = [maze] * spec.episodes_per_generation
                else:  # K mazes of the set
                    now = cur if cur is not None and gen < spec.curriculum_generations else train
                    pick = mrng.choice(len(now), spec.mazes_per_generation, replace=False)
                    chosen = [now[int(i)] for i in pick]
                phases = [draw_phases(world, len(m.movers)) for m in chosen]
                pseeds = [episode_seed(prng) if prng is not None else None for _ in chosen]
                per_maze = evaluator.many(genomes, list(zip(chosen, phases, pseeds, strict=True)))
                res = mean_result(per_maze)
            plist = phases.tolist() if chosen is None else [ph.tolist() for ph in phases]
            best_i = 0
            for i, (_, g) in enumerate(items):
                g.fitness = float(res.fitness[i])
                if g.fitness > items[best_i][1].fitness:
                    best_i = i
            cand, validated = best_i, None
            if val is not None:  # the generation's best few drive in the validation set
                top = sorted(range(len(items)), key=lambda i: -items[i][1].fitness)[:VALIDATE_TOP]
                vparts = evaluator.many([items[i][1] for i in top], val)
                vres = mean_result(vparts)
                j = int(np.argmax(vres.fitness))  # the first of equals: the better on training
                cand = top[j]
                validated = {
                    "fitness": float(vres.fitness[j]),
                    "success_rate": float(np.mean([p.arrived[j] for p in vparts])),
                    "genomes": len(top),
                    "agent_steps": vres.agent_steps,
                }
                ckpt["agent_steps"] += vres.agent_steps
            g_c = items[cand][1]
            if val is None:
                better = ckpt["best"] is None or g_c.fitness > ckpt["best"]["fitness"]
            else:
                better = ckpt["best"] is None or (
                    validated["fitness"] > ckpt["best"]["validation"]["fitness"]
                )
            if better:
                ckpt["best"] = {
                    "genome": copy.deepcopy(g_c),
                    "fitness": g_c.fitness,
                    "phases": plist,
                    **({"perturb_seeds": pseeds} if prng is not None else {}),
                    "generation": gen,
                    **{k: v for k, v in res.summary(cand).items() if k != "fitness"},
                }
                if chosen is not None:
                    ckpt["best"]["mazes"] = [m.name for m in chosen]
                    ckpt["best"]["per_maze"] = [r.summary(cand) for r in per_maze]
                if validated is not None:
                    ckpt["best"]["validation"] = validated
            ckpt["agent_steps"] += res.agent_steps
            # neat-python's termination: fitness_criterion over the population vs the threshold
            solved = (
                not cfg.no_fitness_termination
                and pop.fitness_criterion(g.fitness for _, g in items) >= cfg.fitness_threshold
            )
            last = solved or gen + 1 >= spec.generations
            novel = None
            if spec.novelty:  # breed for novelty: the fitness has picked the best above
                novel = _novelty_scores(ckpt, per_maze if per_maze is not None else [res])
                for i, (_, g) in enumerate(items):
                    g.fitness = float(novel[i])
            if not last:
                try:
                    pop.population = pop.reproduction.reproduce(
                        cfg, pop.species, cfg.pop_size, pop.generation
                    )
                except RuntimeError as e:  # neat-python: the species' minima exceed the pop
                    raise EvolveError(
                        f"neat-python cannot breed generation {gen + 1}: {e} Give a larger "
                        "--pop, or a smaller min_species_size or compatibility_threshold in "
                        "the config"
                    ) from None
                if not pop.species.species:
                    if not cfg.reset_on_extinction:
                        raise EvolveError(
                            f"complete extinction at generation {gen}: raise max_stagnation or "
                            "set reset_on_extinction = True in the config"
                        )
                    # as neat-python does: a new random population
                    pop.population = pop.reproduction.create_new(
                        cfg.genome_type, cfg.genome_config, cfg.pop_size
                    )
                pop.species.speciate(cfg, pop.population, pop.generation)
                pop.generation += 1
            ckpt["wall_time_s"] += time.perf_counter() - t0
            stats = {
                "generation": gen,
                "best_fitness": float(res.fitness[best_i]),
                "mean_fitness": float(np.mean(res.fitness)),
                "species": len(pop.species.species),
                "arrived": int(res.arrived.sum()),
                "collided": int(res.collided.sum()),
                "best": res.summary(best_i),
                "agent_steps": res.agent_steps,
                "wall_time_s": ckpt["wall_time_s"],
                "phases": plist,
            }
            if prng is not None:
                stats["perturb_seeds"] = pseeds
                ckpt["perturb_rng"] = prng.bit_generator.state
            if chosen is not None:
                stats["mazes"] = [m.name for m in chosen]
                stats["per_maze"] = [r.summary(best_i) for r in per_maze]
                if mrng is not None:
                    ckpt["maze_rng"] = mrng.bit_generator.state
            if validated is not None:
                stats["validation"] = validated
            if novel is not None:
                stats["novelty"] = {
                    "mean": float(np.mean(novel)),
                    "max": float(np.max(novel)),
                    "archive": len(ckpt["archive"]),
                }
            ckpt["history"].append(stats)
            ckpt["last"] = stats
            ckpt["generation"] = gen + 1
            ckpt["random"] = random.getstate()
            ckpt["world"] = world.bit_generator.state
            ckpt["done"] = last
            ckpt["solved"] = solved
            _save_checkpoint(files, spec, ckpt)
            if writer is not None:
                took = time.perf_counter() - t0
                for tag in ("best_fitness", "mean_fitness", "species", "arrived", "collided"):
                    writer.add_scalar(f"evolve/{tag}", stats[tag], gen)
                writer.add_scalar("evolve/agent_steps_per_s", res.agent_steps / took, gen)
                writer.flush()
            if on_generation is not None:
                timing = GenerationTime(t0, time.perf_counter(), tuple(evaluator.timeline))
                on_generation(Progress(gen + 1, spec.generations, stats, timing))
        evaluator.close(wait=True)
    finally:
        evaluator.close()
    return _finish(spec, cfg, files, ckpt)


def _finish(
    spec: RunSpec, cfg: neat.Config, files: dict[str, Path], ckpt: dict[str, Any]
) -> dict[str, Any]:
    from neat.export import export_network_json

    out = files["run.json"].parent
    best = ckpt["best"]
    winner = {k: v for k, v in best.items()}
    write_pickle(out / "winner.pkl", winner)
    net = make_net(best["genome"], cfg)
    write_atomic(
        out / "winner.json",
        export_network_json(
            net, metadata={"fitness": best["fitness"], "generation": best["generation"]}
        ),
    )
    last = ckpt["last"]["best"]
    keys = ("fitness", "path_length", "success", "collided", "steps")
    result = {
        "algo": spec.algo,
        "maze": spec.maze,
        "seed": spec.seed,
        "pop": cfg.pop_size,
        "cells": spec.cells,
        "radar_range": spec.radar_range,
        "motion": spec.motion,
        **({"perturb": spec.perturb} if spec.perturb else {}),
        **(
            {
                "train_mazes": spec.train_mazes,
                "mazes_per_generation": spec.mazes_per_generation,
                **(
                    {
                        "curriculum_mazes": spec.curriculum_mazes,
                        "curriculum_generations": spec.curriculum_generations,
                    }
                    if spec.curriculum_mazes
                    else {}
                ),
                "winner_mazes": best.get("mazes"),
                "winner_per_maze": best.get("per_maze"),
            }
            if spec.train_mazes
            else {}
        ),
        **(
            {"validation_mazes": spec.validation_mazes, "winner_validation": best["validation"]}
            if spec.validation_mazes
            else {}
        ),
        # the winner: the best genome ever, in its own episode (the movers it was scored with)
        "best_fitness": best["fitness"],
        "path_length": best["path_length"],
        "success": best["success"],
        "winner": {**{k: best[k] for k in keys}, "generation": best["generation"]},
        # the paper's convention: the best agent of the final generation
        "final_best": {k: last[k] for k in keys},
        "final_best_fitness": last["fitness"],
        "wall_time_s": ckpt["wall_time_s"],
        "generations": ckpt["generation"],
        "agent_steps": ckpt["agent_steps"],
        "solved": ckpt.get("solved", best["fitness"] >= cfg.fitness_threshold),
        "versions": versions(),
    }
    write_json(files["result.json"], result)
    return result


def _read(path: Path, kind: str, trust: bool = False) -> Any:
    """A run file's content (``json``, or ``pickle``: a checkpoint signed by this user's key, or
    any with ``trust``), or an ``EvolveError`` that names the file when it is missing, unsigned,
    truncated or corrupt."""
    try:
        if kind == "json":
            return json.loads(path.read_bytes())
        return read_signed_pickle(path, trust)
    except UntrustedFile as e:
        raise EvolveError(str(e)) from None
    except FileNotFoundError:
        raise EvolveError(f"{path} is missing: the run folder is incomplete") from None
    except Exception as e:  # noqa: BLE001 (unpickling raises anything at all)
        why = " ".join(str(e).split()) or type(e).__name__
        raise EvolveError(f"{path} is unreadable (truncated or corrupt: {why})") from None


def _read_run(out: Path) -> tuple[RunSpec, Maze]:
    """The spec and the maze of the run in folder ``out``."""
    from neatnc_mj.runs.runjson import read_run_json

    files = _run_files(out)
    _, stored, _ = read_run_json(out)
    try:
        spec = RunSpec(**stored)
    except TypeError as e:
        raise EvolveError(f"{files['run.json']} does not describe a run ({e})") from None
    return spec, maze_from_dict(_read(files["maze.json"], "json"), str(files["maze.json"]))


def load_winner(run: str | Path) -> dict[str, Any]:
    """A finished run's winner without unpickling anything: its network from ``winner.json``,
    its fitness and generation, and the mover phases it was scored with (``stats.json``)."""
    from neatnc_mj.algos.neat.netjson import NetJSONError, load_net

    out = Path(run)
    spec, maze = _read_run(out)
    try:
        net, meta = load_net(out / "winner.json")
    except NetJSONError as e:
        raise EvolveError(str(e)) from None
    if "generation" not in meta or "fitness" not in meta:
        raise EvolveError(f"{out / 'winner.json'} does not say the winner's fitness and generation")
    gen = int(meta["generation"])
    stats = _read(out / "stats.json", "json")
    w = {"net": net, "fitness": float(meta["fitness"]), "generation": gen}
    if spec.train_mazes or spec.episodes_per_generation > 1:  # its K episodes' mazes, phases
        by_name = {m.name: m for m in train_set(out)} if spec.train_mazes else {maze.name: maze}
        if spec.curriculum_mazes:  # the winner may come from a curriculum generation
            by_name |= {m.name: m for m in train_set(out, "curriculum.json")}
        st = stats[gen] if gen < len(stats) else {}
        if "mazes" not in st or any(n not in by_name for n in st["mazes"]):
            raise EvolveError(f"{out / 'stats.json'} does not say the winner's mazes")
        w["mazes"] = [by_name[n] for n in st["mazes"]]
        w["phases"] = [np.asarray(ph, dtype=np.float64) for ph in st["phases"]]
        w["perturb_seeds"] = _perturb_seeds(out, spec, st, len(w["mazes"]))
        return w
    w["perturb_seeds"] = _perturb_seeds(out, spec, stats[gen] if gen < len(stats) else {}, 1)
    if gen < len(stats) and "phases" in stats[gen]:
        w["phases"] = np.asarray(stats[gen]["phases"], dtype=np.float64)
    else:  # a run from before the phases were recorded: drawn again from the seed
        w["phases"] = generation_phases(spec.seed, len(maze.movers), gen)
    return w


def _perturb_seeds(out: Path, spec: RunSpec, st: dict[str, Any], n: int) -> list[int | None]:
    """The perturbation seeds of a perturbed run's generation (``[None] * n`` for a nominal
    run), checked to be ``n`` whole numbers."""
    if not spec.perturb:
        return [None] * n
    seeds = st.get("perturb_seeds")
    if (
        not isinstance(seeds, list)
        or len(seeds) != n
        or not all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x < 2**63 for x in seeds)
    ):
        raise EvolveError(f"{out / 'stats.json'} does not say the winner's perturbation seeds")
    return seeds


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


def replay(run: str | Path) -> dict[str, Any]:
    """Re-run a finished run's winner in its world, with the movers it was scored with."""
    out = Path(run)
    if not (out / "winner.json").is_file() or not (out / "run.json").is_file():
        raise EvolveError(f"{out} is not a finished run (no winner.json / run.json)")
    spec, maze = _read_run(out)
    w = load_winner(out)
    if "mazes" not in w:
        opts = with_perturb_seed(spec.options, w["perturb_seeds"][0])
        res = evaluate_nets(maze, spec.algo, [w["net"]], w["phases"], options=opts)
        return _checked(out, w, {"generation": w["generation"], **res.summary(0)})
    per_maze = []
    for m, ph, ps in zip(w["mazes"], w["phases"], w["perturb_seeds"], strict=True):
        net = load_winner(out)["net"]  # a fresh network for each episode
        opts = with_perturb_seed(spec.options, ps)
        per_maze.append(evaluate_nets(m, spec.algo, [net], ph, options=opts))
    r = {
        "generation": w["generation"],
        **mean_result(per_maze).summary(0),
        "mazes": [m.name for m in w["mazes"]],
        "per_maze": [r.summary(0) for r in per_maze],
    }
    return _checked(out, w, r)


REPLAY_TOL = 1e-6
"""How far a replayed fitness may be from the stored one and still reproduce it (paper units)."""


def _checked(out: Path, w: dict[str, Any], r: dict[str, Any]) -> dict[str, Any]:
    """``r`` with the stored fitness and whether the replay reproduces it, and the version note."""
    stored = w["fitness"]
    ok = bool(abs(r["fitness"] - stored) <= REPLAY_TOL)
    return {**r, "stored_fitness": stored, "reproduces": ok, "version_note": version_note(out)}
