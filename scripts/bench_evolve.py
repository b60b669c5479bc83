"""Evolution throughput: one worker (and its share in mj_step), two workers, their efficiency.

The paper's budget (pop 50, 10 generations) on the S maze, seed 0, run three times in this
process after a warm-up (the compiled kernels load from numba's cache once per process; that
first use is timed on its own): with one worker, timing MuJoCo's rollout (which runs nothing
but mj_step substeps) beside the run's wall time; with one worker again and with two, one after
the other, for the parallel efficiency (agent-steps/s of two workers over twice that of one).
Results of all runs must be equal (the evaluation does not depend on the number of workers).
Beside them, what the machine itself allows: two processes running bare ``mj_step`` at once
against one alone (the ceiling of any two-worker efficiency here), and the start of the worker
processes, which a two-worker run pays and a one-worker run does not:

    python scripts/bench_evolve.py [--maze smaze] [--algo neat-nc] [--workers 2]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any

from mujoco import rollout

from neatnc_mj.evolve import RunSpec, evolve

_FIRST_USE = """
import time
t0 = time.perf_counter()
import numpy as np
from neatnc_mj.maze import resolve_maze
from neatnc_mj.sim import Simulator
t1 = time.perf_counter()
with Simulator(resolve_maze("smaze"), 2) as sim:
    sim.reset()
    t2 = time.perf_counter()
    sim.step(np.zeros((2, 2)))
    t3 = time.perf_counter()
    sim.step(np.zeros((2, 2)))
    t4 = time.perf_counter()
print(t1 - t0, (t3 - t2) - (t4 - t3))
"""


def run(spec: RunSpec, workers: int) -> tuple[dict[str, Any], float]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = evolve(spec, tmp, workers=workers)
        return r, time.perf_counter() - t0


def bare_physics(steps: int) -> float:
    """Seconds for ``steps`` bare ``mj_step`` of the robot in the S maze (in a worker)."""
    import mujoco

    from neatnc_mj.maze import resolve_maze
    from neatnc_mj.world import build_model

    m = build_model(resolve_maze("smaze"))
    d = mujoco.MjData(m)
    d.ctrl[:] = 5.0
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    return time.perf_counter() - t0


def ceiling(workers: int, steps: int = 200_000, repeats: int = 5) -> float:
    """Median over ``repeats`` of: ``workers`` processes of bare physics at once, as a
    fraction of ``workers`` times one process alone."""
    ratios = []
    with mp.get_context("spawn").Pool(workers) as pool:
        pool.map(bare_physics, [1000] * workers)
        for _ in range(repeats):
            alone = pool.apply(bare_physics, (steps,))
            t0 = time.perf_counter()
            pool.map(bare_physics, [steps] * workers, chunksize=1)
            ratios.append(alone / (time.perf_counter() - t0))
    return statistics.median(ratios)


def _ready(_: int) -> int:
    import neatnc_mj.evolve  # noqa: F401  (what a worker imports for its first task)

    return os.getpid()


def worker_start(workers: int) -> float:
    """Seconds from creating the pool until every worker has imported the package."""
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(workers) as pool:
        pool.map(_ready, range(workers), chunksize=1)
        return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="smaze")
    p.add_argument("--algo", default="neat-nc")
    p.add_argument("--generations", type=int, default=10)
    p.add_argument("--pop", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    a = p.parse_args()
    spec = RunSpec(a.maze, a.algo, a.generations, a.pop, a.seed)

    out = subprocess.run([sys.executable, "-c", _FIRST_USE], capture_output=True, text=True)
    imports, first = (float(x) for x in out.stdout.split())
    run(RunSpec(a.maze, a.algo, 1, 4, a.seed), 1)  # warm-up: the kernels' first use

    spent = [0.0]
    inner = rollout.Rollout.rollout

    def timed(self, *args, **kwargs):  # noqa: ANN001, ANN202
        t0 = time.perf_counter()
        try:
            return inner(self, *args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0

    rollout.Rollout.rollout = timed
    r1, wall_timed = run(spec, 1)
    rollout.Rollout.rollout = inner
    r1b, wall1 = run(spec, 1)
    rn, walln = run(spec, a.workers)
    keys = ("best_fitness", "agent_steps", "path_length", "final_best_fitness", "generations")
    same = all(r1[k] == r1b[k] == rn[k] for k in keys)
    steps = r1["agent_steps"]
    rate1, raten = steps / wall1, steps / walln
    start = worker_start(a.workers)
    top = ceiling(a.workers)
    print(
        f"{a.algo} on {a.maze}, pop {a.pop}, {r1['generations']} of {a.generations} generations, "
        f"seed {a.seed}: best fitness {r1['best_fitness']:.0f}, success {r1['success']}, "
        f"{steps:,} agent-steps; equal results with 1 and {a.workers} workers: {same}"
    )
    print(
        f"1 worker         : {rate1:,.0f} agent-steps/s ({wall1:.1f} s); in mj_step "
        f"{spent[0] / wall_timed:.0%}, outside {1 - spent[0] / wall_timed:.0%} "
        f"(timed run: {spent[0]:.1f} of {wall_timed:.1f} s in mujoco.rollout)"
    )
    eff = raten / (a.workers * rate1)
    busy = steps / max(walln - start, 1e-9) / (a.workers * rate1)
    print(
        f"{a.workers} workers        : {raten:,.0f} agent-steps/s ({walln:.1f} s); efficiency "
        f"{eff:.0%} of {a.workers} x one worker; {busy:.0%} without the {start:.1f} s the "
        f"workers take to start"
    )
    print(
        f"machine ceiling  : {a.workers} processes of bare mj_step at once run at {top:.0%} of "
        f"{a.workers} x one alone (median of 5)"
    )
    print(
        f"start-up         : importing the package {imports:.2f} s; the compiled kernels' first "
        f"use {first:.2f} s (once per process, from numba's cache)"
    )
    print(f"paper budget     : {walln:.1f} s wall with {a.workers} workers (neatnc evolve)")
    if not same:
        raise SystemExit("results differ between runs: the evaluation must not depend on workers")


if __name__ == "__main__":
    main()
