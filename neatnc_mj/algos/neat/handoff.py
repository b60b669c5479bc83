"""Work sharing between evolution's local workers, mid-episode.

A generation's population is split in one chunk per worker, each chunk one simulator; the
chunks' episodes end when their longest does, so the worker whose chunk holds more long
episodes keeps the other waiting (6% of a two-worker run in the zigzag, ``scripts/
bench_evolve.py``). Here a worker that has run out of chunks says so, and the next control step
of a slower worker hands it half of that worker's running agents (``Episode.export``): their
physics, networks and fitness sums go on in a simulator of the idle worker (``Episode.resume``),
the same numbers bit for bit, and each comes back from where it ended. Repeatedly: whoever runs
out takes half of what the other still runs.

Counters in shared memory (made before the pool forks, under one lock) know how many of the
batch's chunks have started, how many chunks or handed-on parts are running, and how many
workers wait; a waiting worker blocks on one queue for a part, or for None once nothing runs.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.task.episode import SIM_OPTIONS, Episode, EpisodeResult, concat, senses
from neatnc_mj.world.maze import Maze

STARTED, ACTIVE, IDLE, TASKS = range(4)
MIN_STEPS_LEFT = 20
"""A part is handed on only while its episode has at least this many control steps to go."""

NetsOf = Callable[[str, str, Sequence[Any]], tuple[list[Any], str]]
"""(algo, config path, genomes) -> (networks, observation): how a worker makes the policies."""


@dataclass(frozen=True)
class TaskTime:
    """When a worker evaluated one chunk (``time.perf_counter``, the same clock in every
    process of one machine), how many genomes and agent-steps it held: the profile of a
    generation's evaluation (``Progress.timing``, ``scripts/bench_evolve.py``). With work
    sharing, ``agent_steps`` are those it stepped itself (of its chunk and of the parts it
    took), ``idle`` the seconds it waited for a part, ``handed``/``taken`` the agents it gave
    away and took."""

    pid: int
    start: float
    end: float
    genomes: int
    agent_steps: int
    idle: float = 0.0
    handed: int = 0
    taken: int = 0


Piece = tuple[int, np.ndarray, EpisodeResult]
"""(task, positions of the agents in the task's chunk, their results)."""


class Coordination:
    """The shared counters and the queue of handed-on parts (made in the main process before
    the workers start; ``start`` before each batch of tasks)."""

    def __init__(self, ctx: Any) -> None:
        self.lock = ctx.Lock()
        self.counts = ctx.RawArray("i", 4)
        self.queue = ctx.SimpleQueue()

    def start(self, tasks: int) -> None:
        while not self.queue.empty():  # what a failed batch left
            self.queue.get()
        with self.lock:
            self.counts[:] = [0, 0, 0, tasks]

    def fail(self, promised: bool) -> None:
        """A worker's chunk or part raised: nobody waits any more (the batch fails in the main
        process), including a worker this one had promised a part (``promised``)."""
        with self.lock:
            self.counts[TASKS] = 1 << 30  # as if chunks were left: finishers return at once
            waiting = self.counts[IDLE] + promised
            self.counts[IDLE] = 0
        for _ in range(waiting):
            self.queue.put(None)


_COORD: Coordination | None = None


def attach(coord: Coordination) -> None:
    """Join the pool's coordination (a worker's initializer)."""
    global _COORD
    _COORD = coord


def current() -> Coordination | None:
    """This process's coordination: None outside a local pool's worker."""
    return _COORD


@dataclass
class _Part:
    """Agents of one task's chunk, with what it takes to run them anywhere."""

    task: int
    origin: np.ndarray
    maze: Maze
    algo: str
    config_path: str
    genomes: list[Any]
    options: dict[str, Any]


def work(
    task: int,
    maze: Maze,
    algo: str,
    config_path: str,
    genomes: Sequence[Any],
    phases: np.ndarray,
    options: dict[str, Any],
    nets_of: NetsOf,
) -> tuple[list[Piece], TaskTime]:
    """One chunk's episode in a pool worker, handing half its running agents to a worker that
    waits; then, while other chunks still run and none is left to start, the parts they hand
    on. Returns every piece this worker finished and its timing."""
    c = _COORD
    if c is None:
        raise RuntimeError("handoff.work runs in a worker of a pool made with a Coordination")
    t0 = time.perf_counter()
    with c.lock:
        c.counts[STARTED] += 1
        c.counts[ACTIVE] += 1
    stats = {"steps": 0, "handed": 0, "taken": 0, "promised": 0}
    try:
        part = _Part(task, np.arange(len(genomes)), maze, algo, config_path, list(genomes), options)
        pieces = [_run(c, part, phases, None, nets_of, stats)]
        idle = 0.0
        while True:
            with c.lock:
                c.counts[ACTIVE] -= 1
                if c.counts[STARTED] < c.counts[TASKS]:
                    break  # chunks are left to start: the pool gives this worker the next
                if c.counts[ACTIVE] == 0:
                    for _ in range(c.counts[IDLE]):
                        c.queue.put(None)  # nothing runs any more: wake whoever waits
                    c.counts[IDLE] = 0
                    break
                c.counts[IDLE] += 1
            w = time.perf_counter()
            msg = c.queue.get()
            idle += time.perf_counter() - w
            if msg is None:
                break
            got, exported = msg  # the sender counted this worker active again
            stats["taken"] += len(got.origin)
            pieces.append(_run(c, got, None, exported, nets_of, stats))
    except BaseException:
        c.fail(bool(stats["promised"]))
        raise
    timing = TaskTime(
        os.getpid(), t0, time.perf_counter(), len(genomes), stats["steps"], idle,
        stats["handed"], stats["taken"],
    )  # fmt: skip
    return pieces, timing


def _run(
    c: Coordination,
    part: _Part,
    phases: np.ndarray | None,
    exported: dict[str, Any] | None,
    nets_of: NetsOf,
    stats: dict[str, int],
) -> Piece:
    """Run ``part`` (from its start, or going on from ``exported``) to its end, handing half
    its running agents on whenever a worker waits; the piece of the agents it kept."""
    nets, obs = nets_of(part.algo, part.config_path, part.genomes)
    opts = part.options
    sim = Simulator(
        part.maze, len(nets), observe=senses(obs), **{k: opts[k] for k in SIM_OPTIONS if k in opts}
    )
    kw = {k: opts[k] for k in ("fitness", "passed_cells", "max_steps") if k in opts}
    with sim:
        if exported is None:
            ep = Episode(sim, nets, obs, phases, **kw)
        else:
            ep = Episode.resume(sim, nets, obs, exported, **kw)
        counts = c.counts

        def offer(ep: Episode) -> None:
            if counts[IDLE] <= 0 or ep.max_steps - ep.t < MIN_STEPS_LEFT:
                return
            running = ep.running()
            if len(running) < 2:
                return
            with c.lock:
                if counts[IDLE] <= 0:
                    return
                counts[IDLE] -= 1
                counts[ACTIVE] += 1  # for the worker that takes the part
            stats["promised"] = 1
            give = running[1::2]
            taken = _Part(
                part.task, part.origin[give], part.maze, part.algo, part.config_path,
                [part.genomes[i] for i in give], part.options,
            )  # fmt: skip
            c.queue.put((taken, ep.export(give)))
            stats["promised"] = 0
            stats["handed"] += len(give)

        r = ep.run(offer if ep.can_export else None)
        stats["steps"] += ep.simulated
    keep = np.flatnonzero(~ep.left)
    return part.task, part.origin[keep], r.take(keep)


def assemble(pieces: Sequence[Piece], tasks: int) -> list[EpisodeResult]:
    """Each task's result, its agents in their chunk's order, from the pieces wherever they
    ended (every agent of every task in exactly one piece)."""
    out = []
    for k in range(tasks):
        mine = [(pos, r) for t, pos, r in pieces if t == k]
        pos = np.concatenate([p for p, _ in mine])
        if not (np.sort(pos) == np.arange(len(pos))).all():
            raise RuntimeError(f"task {k}'s agents came back incomplete or twice: {pos.tolist()}")
        out.append(concat([r for _, r in mine]).take(np.argsort(pos, kind="stable")))
    return out
