"""Experiment sweeps: the paper's grid of independent seeded runs, on local cores or on Ray.

A sweep is a list of jobs keyed (algorithm, maze, seed). Each job is one evolution or PPO run in
``OUT/runs/KEY/`` (checkpointed as usual) and ends as one row, ``OUT/rows/KEY.json``, written
atomically by the coordinating process; ``OUT/results.csv`` is rebuilt from the rows after every
finished job. A sweep started again skips every job that has a row and resumes the others from
their checkpoints, so a killed sweep never loses or duplicates a row. A job that raises is recorded
in ``OUT/failed/KEY.txt`` (and retried the next time the sweep is started); a job whose worker
process dies is retried up to ``retries`` times.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import multiprocessing as mp
import os
import shutil
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.core.io import write_atomic, write_json
from neatnc_mj.physics.sensing.border import DEFAULT_CELLS
from neatnc_mj.task.spec import TaskSpec
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.robot import RADAR_RANGE

ALGO_NAMES = algorithms.names()
BACKENDS = ("local", "ray")
CSV_FIELDS = (
    "key",
    "algo",
    "maze",
    "seed",
    "fitness",
    "path_length",
    "success",
    "final_best_fitness",
    "final_best_path_length",
    "final_best_success",
    "wall_time_s",
    "generations",
    "agent_steps",
)


class ExperimentError(NeatncError, ValueError):
    """A bad sweep request: unknown algorithm or maze, bad budget, a folder in use."""


@dataclass(frozen=True)
class Budget:
    """The per-run budget: generations and population for NEAT, training steps for PPO."""

    generations: int = 10
    pop: int = 50
    steps: int = 500_000
    envs: int = 1
    """PPO robots per rollout (see ``PPOSpec.envs``)."""
    cells: str = DEFAULT_CELLS
    """NEAT-NC's border-cell model (``neatnc_mj.physics.sensing.border``)."""
    radar_range: float = RADAR_RANGE
    """The radar's range (m), the input of NEAT and PPO."""
    motion: str = "physics"
    """How NEAT robots move (``physics`` or the paper's ``kinematic``, a study factor)."""
    perturb: str | None = None
    """Perturbations every run trains under (``neatnc_mj.physics.perturb``; domain
    randomisation)."""

    def task(self) -> TaskSpec:
        """The task options every run of the sweep shares (``neatnc_mj.task.spec``)."""
        return TaskSpec(self.cells, self.radar_range, perturb=self.perturb, motion=self.motion)

    def of(self, algo: str) -> dict[str, Any]:
        """The part of the budget that ``algo`` uses (its sensing model included)."""
        a = algorithms.get(algo)
        return a.driver.budget(a, self)


@dataclass(frozen=True)
class Job:
    """One independent run of the grid."""

    algo: str
    maze: str
    seed: int
    budget: Budget = field(default_factory=Budget)
    tensorboard: str | None = None
    """A folder for TensorBoard event files: the run logs to its subfolder ``KEY``."""
    trust_checkpoint: bool = False
    """Resume from checkpoints this user's key did not sign (``--trust-checkpoint``)."""

    @property
    def key(self) -> str:
        return f"{self.algo}-{maze_label(self.maze)}-s{self.seed}"


def maze_label(maze: str) -> str:
    """The name a maze goes by in keys and reports: a paper maze's name or a file's stem."""
    from neatnc_mj.world.maze import ALIASES

    name = ALIASES.get(str(maze), str(maze))
    return Path(name).stem if ("/" in name or "." in name) else name


def plan(
    mazes: Sequence[str],
    algos: Sequence[str],
    runs: int,
    budget: Budget = Budget(),
    first_seed: int = 0,
    tensorboard: str | None = None,
    trust_checkpoint: bool = False,
) -> list[Job]:
    """The grid, seed-major (every algorithm and maze of seed 0, then of seed 1, ...), so that a
    sweep stopped early still holds balanced results. Checks everything before anything runs."""
    if runs < 1:
        raise ExperimentError(f"--runs must be at least 1, got {runs}")
    if first_seed < 0:
        raise ExperimentError(f"--first-seed must be >= 0, got {first_seed}")
    for name, value, low in (
        ("--generations", budget.generations, 1),
        ("--pop", budget.pop, 2),
        ("--steps", budget.steps, 1),
        ("--envs", budget.envs, 1),
    ):
        if value < low:
            raise ExperimentError(f"{name} must be at least {low}, got {value}")
    if not algos or not mazes:
        raise ExperimentError("give at least one algorithm (--algos) and one maze (--mazes)")
    for algo in algos:
        algorithms.get(algo)  # AlgorithmError names the choices
    labels: dict[str, str] = {}
    for maze in mazes:
        resolve_maze(maze)  # MazeError names the problem
        label = maze_label(maze)
        if label in labels and labels[label] != maze:
            raise ExperimentError(
                f"mazes {labels[label]!r} and {maze!r} share the name {label!r}: rename one file"
            )
        labels[label] = maze
    if len(set(algos)) != len(algos) or len(labels) != len(mazes):
        raise ExperimentError("--algos and --mazes must not repeat an entry")
    seeds = range(first_seed, first_seed + runs)
    tb = str(tensorboard) if tensorboard is not None else None
    trust = trust_checkpoint
    return [Job(a, m, s, budget, tb, trust) for s in seeds for m in mazes for a in algos]


# ---------------------------------------------------------------- one job


def run_job(job: Job, root: str) -> dict[str, Any]:
    """Run (or resume) one job in ``root/runs/KEY`` and return its row. Runs in a worker."""
    folder = Path(root) / "runs" / job.key
    tb = str(Path(job.tensorboard) / job.key) if job.tensorboard else None
    driver = algorithms.get(job.algo).driver
    if driver.resumable(folder):
        _check_stored(folder, job)
        result = driver.resume(folder, tb, job.trust_checkpoint)
    else:
        shutil.rmtree(folder, ignore_errors=True)  # a start killed before it could be resumed
        result = driver.start(job.algo, job.maze, job.seed, job.budget, folder, tb)
    return make_row(job, result)


def _check_stored(folder: Path, job: Job) -> None:
    """A resumed run must be the job's run (same budget), not a leftover of another sweep."""
    from neatnc_mj.runs.runjson import read_run_json

    spec = read_run_json(folder)[2]["spec"]  # as stored: a budget is compared as it was written
    want = {"seed": job.seed, **job.budget.of(job.algo)}
    have = {k: spec.get(k) for k in want}
    if have != want:
        raise ExperimentError(f"{folder} holds a run with {have}, but the job asks {want}")


def make_row(job: Job, result: dict[str, Any]) -> dict[str, Any]:
    """The row of a finished job: the figures of the paper's table, in paper units.

    ``fitness``, ``path_length`` and ``success`` are the winner's (the best genome ever, in its
    own episode); ``final_best_*`` are the paper's convention (the final generation's best
    agent), where the run recorded it."""
    final = result.get("final_best") or {}
    return {
        "key": job.key,
        "algo": job.algo,
        "maze": maze_label(job.maze),
        "seed": job.seed,
        "fitness": float(result["best_fitness"]),
        "path_length": float(result["path_length"]),
        "success": bool(result["success"]),
        "final_best_fitness": final.get("fitness"),
        "final_best_path_length": final.get("path_length"),
        "final_best_success": final.get("success"),
        "wall_time_s": float(result["wall_time_s"]),
        "generations": result.get("generations"),
        "agent_steps": int(result["agent_steps"]),
        "budget": job.budget.of(job.algo),
        "run": f"runs/{job.key}",
    }


# ---------------------------------------------------------------- the results folder


class Results:
    """The results folder of a sweep: rows, failures, the CSV and the sweep's budgets."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.rows_dir = self.root / "rows"
        self.failed_dir = self.root / "failed"

    def done(self) -> set[str]:
        """Keys of the jobs that have a row."""
        if not self.rows_dir.is_dir():
            return set()
        return {p.stem for p in self.rows_dir.glob("*.json")}

    def rows(self) -> list[dict[str, Any]]:
        if not self.rows_dir.is_dir():
            return []
        return [json.loads(p.read_text()) for p in sorted(self.rows_dir.glob("*.json"))]

    def record(self, row: dict[str, Any]) -> None:
        write_json(self.rows_dir / f"{row['key']}.json", row)
        (self.failed_dir / f"{row['key']}.txt").unlink(missing_ok=True)
        self.write_csv()

    def record_failure(self, job: Job, error: str) -> None:
        write_atomic(self.failed_dir / f"{job.key}.txt", error.rstrip() + "\n")

    def write_csv(self) -> None:
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        for row in self.rows():
            w.writerow(row)
        write_atomic(self.root / "results.csv", buf.getvalue())

    def register(self, jobs: Sequence[Job]) -> None:
        """Record the sweep's budgets in ``experiment.json``; refuse a budget that differs from
        the one this folder's earlier runs of an algorithm had."""
        from neatnc_mj.runs.provenance import versions

        meta = self._meta()
        for job in jobs:
            want = job.budget.of(job.algo)
            have = meta["budget"].setdefault(job.algo, want)
            if have != want:
                opts = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in have.items())
                raise ExperimentError(
                    f"{self.root} holds {job.algo} runs with budget {have}: pass {opts} to "
                    f"continue them, or choose another --out"
                )
        meta["versions"] = versions()
        write_json(self.root / "experiment.json", meta)

    def log_sweep(self, sweep: dict[str, Any]) -> None:
        """Append one sweep's wall-clock record to ``experiment.json`` (its ``sweeps`` list), so
        the time the whole grid took is kept beside the per-run times."""
        meta = self._meta()
        meta.setdefault("sweeps", []).append(sweep)
        write_json(self.root / "experiment.json", meta)

    def _meta(self) -> dict[str, Any]:
        path = self.root / "experiment.json"
        if not path.is_file():
            return {"budget": {}}
        try:
            meta = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            why = f"{path} is unreadable ({e}): move it away to start anew"
            raise ExperimentError(why) from None
        if not isinstance(meta, dict) or not isinstance(meta.get("budget", {}), dict):
            raise ExperimentError(
                f"{path} is not an experiment record (an object with a budget): move it away "
                "to start anew"
            )
        return meta

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Only one sweep at a time in a folder (released even if the process is killed)."""
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / ".lock", "w") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ExperimentError(
                    f"another sweep is running in {self.root}: wait for it or choose another --out"
                ) from None
            yield


# ---------------------------------------------------------------- the sweep


@dataclass
class Progress:
    """What a progress display gets after every finished, failed or skipped job."""

    total: int
    done: int = 0
    failed: int = 0
    skipped: int = 0
    running: int = 0
    last: str = ""
    """One line about the job that just ended."""
    t0: float = field(default_factory=time.perf_counter)

    @property
    def left(self) -> int:
        return self.total - self.done - self.failed - self.skipped

    @property
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.t0

    def eta_s(self) -> float | None:
        """Seconds left at the rate jobs finished so far (None before the first)."""
        if self.done == 0:
            return None
        return (time.perf_counter() - self.t0) / self.done * self.left


Runner = Callable[[Job, str], dict[str, Any]]


def run_experiment(
    jobs: Sequence[Job],
    root: str | Path,
    *,
    backend: str = "local",
    n_jobs: int | None = None,
    address: str | None = None,
    retries: int = 2,
    on_progress: Callable[[Progress], None] | None = None,
    runner: Runner = run_job,
) -> Progress:
    """Run every job of ``jobs`` that has no row yet in ``root``; return the final counts."""
    if backend not in BACKENDS:
        raise ExperimentError(f"unknown backend {backend!r}: choose {' or '.join(BACKENDS)}")
    if n_jobs is not None and n_jobs < 1:
        raise ExperimentError(f"--jobs must be at least 1, got {n_jobs}")
    if retries < 0:
        raise ExperimentError(f"--retries must be >= 0, got {retries}")
    if backend == "local" and address is not None:
        raise ExperimentError("--address is for --backend ray")
    res = Results(root)
    with res.lock():
        res.register(jobs)
        done = res.done()
        todo = [j for j in jobs if j.key not in done]
        prog = Progress(total=len(jobs), skipped=len(jobs) - len(todo))
        notify = on_progress or (lambda p: None)
        notify(prog)
        if todo:
            n = n_jobs or os.cpu_count() or 1
            run = _run_local if backend == "local" else _run_ray
            started = datetime.now(timezone.utc).isoformat(timespec="seconds")
            try:
                run(todo, res, n, address, retries, prog, notify, runner)
            finally:  # also when interrupted: the time spent on finished runs is kept
                res.log_sweep(
                    {
                        "started": started,
                        "wall_s": round(prog.elapsed_s, 1),
                        # rows on disk: exact even if interrupted between a row and its count
                        "finished": len(res.done() - done),
                        "failed": prog.failed,
                        "jobs": min(n, len(todo)),
                        "backend": backend,
                        "interrupted": prog.left > 0,
                    }
                )
        res.write_csv()
    return prog


def _finished(res: Results, prog: Progress, job: Job, row: dict[str, Any]) -> None:
    res.record(row)
    prog.done += 1
    ok = "reached the goal" if row["success"] else "no goal"
    prog.last = (
        f"{job.key}: fitness {row['fitness']:.1f}, {ok}, path {row['path_length']:.0f} cm, "
        f"{row['wall_time_s']:.0f} s"
    )


def _failed(res: Results, prog: Progress, job: Job, error: str) -> None:
    res.record_failure(job, error)
    prog.failed += 1
    first = error.strip().splitlines()[-1] if error.strip() else "failed"
    prog.last = f"{job.key}: FAILED ({first}); see {res.failed_dir / (job.key + '.txt')}"


def _describe(e: BaseException) -> str:
    import traceback

    return "".join(traceback.format_exception(type(e), e, e.__traceback__))


def _kill(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: its workers are terminated (their runs resume from their checkpoints),
    so nothing is left running and the process does not wait for them at exit."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        p.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.join(10)


def _run_local(
    todo: list[Job],
    res: Results,
    n: int,
    address: str | None,
    retries: int,
    prog: Progress,
    notify: Callable[[Progress], None],
    runner: Runner,
) -> None:
    """Jobs on a pool of ``n`` processes, at most ``n`` in flight, so that when a worker dies
    (the pool breaks) the jobs it may have been running are known. A job alone in flight when
    its pool broke is charged a retry; of several in flight together, each is run again alone
    first, so that one job that keeps crashing uses up only its own retries."""
    attempts: dict[str, int] = {}
    queue = list(todo)
    suspects: list[Job] = []
    while queue or suspects:
        batch, queue = ([suspects.pop(0)], queue) if suspects else (queue, [])
        broken, unstarted = _pool_run(batch, min(n, len(batch)), res, prog, notify, runner)
        queue = unstarted + queue  # never started: back in line, uncharged
        if len(broken) > 1:
            suspects += broken
            continue
        for job in broken:
            attempts[job.key] = attempts.get(job.key, 0) + 1
            if attempts[job.key] <= retries:
                suspects.insert(0, job)
            else:
                _failed(res, prog, job, f"the worker process died {attempts[job.key]} times")
                notify(prog)


def _pool_run(
    batch: list[Job],
    width: int,
    res: Results,
    prog: Progress,
    notify: Callable[[Progress], None],
    runner: Runner,
) -> tuple[list[Job], list[Job]]:
    """Run ``batch`` on one pool of ``width`` workers, ``width`` jobs at a time, until it is done
    or the pool breaks; the jobs in flight when it broke, and those never started."""
    pool = ProcessPoolExecutor(
        width,
        mp_context=mp.get_context("spawn"),
        initializer=algorithms.adopt,
        initargs=(algorithms.added(),),  # algorithms registered at run time reach the workers
    )
    left = list(reversed(batch))
    in_flight: dict[Any, Job] = {}
    broken: list[Job] = []
    stop = False  # the pool broke: submit nothing more
    try:
        while left and len(in_flight) < width:
            job = left.pop()
            in_flight[pool.submit(runner, job, str(res.root))] = job
        prog.running = len(in_flight)
        notify(prog)
        while in_flight:
            finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for f in finished:
                job = in_flight.pop(f)
                try:
                    row = f.result()
                except BrokenProcessPool:
                    broken.append(job)
                    stop = True
                    continue
                except Exception as e:
                    _failed(res, prog, job, _describe(e))
                else:
                    _finished(res, prog, job, row)
                if left and not stop:
                    nxt = left.pop()
                    try:
                        in_flight[pool.submit(runner, nxt, str(res.root))] = nxt
                    except BrokenProcessPool:  # broken by a job whose future is not in yet
                        left.append(nxt)
                        stop = True
                prog.running = len(in_flight)
                notify(prog)
    except BaseException:
        _kill(pool)
        raise
    pool.shutdown(wait=True)
    return broken, list(reversed(left))


def _run_ray(
    todo: list[Job],
    res: Results,
    n: int,
    address: str | None,
    retries: int,
    prog: Progress,
    notify: Callable[[Progress], None],
    runner: Runner,
) -> None:
    from neatnc_mj.core.raysetup import ray_session

    with ray_session(address, n) as ray:  # a local instance has --jobs CPUs
        cpus = int(ray.cluster_resources().get("CPU", n))
        remote = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=False)(runner)
        root = str(res.root.resolve())
        refs = {remote.remote(job, root): job for job in todo}
        prog.running = min(cpus, len(refs))
        notify(prog)
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            for ref in ready:
                job = refs.pop(ref)
                try:
                    row = ray.get(ref)
                except ray.exceptions.RayTaskError as e:
                    _failed(res, prog, job, str(e))
                except ray.exceptions.RayError as e:  # worker or node died, retries used up
                    _failed(res, prog, job, f"{type(e).__name__} after {retries} retries: {e}")
                else:
                    _finished(res, prog, job, row)
                prog.running = min(cpus, len(refs))
                notify(prog)
