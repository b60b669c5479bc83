"""Evolution throughput: one worker (and its share in mj_step), two workers, their efficiency.

The paper's budget (pop 50, 10 generations) on the S maze, seed 0, run three times in this
process: with one worker, timing MuJoCo's rollout (which runs nothing but mj_step substeps)
beside the run's wall time; with one worker again and with two, one after the other, for the
parallel efficiency (agent-steps/s of two workers over twice that of one). Results of all runs
must be equal (the evaluation does not depend on the number of workers):

    python scripts/bench_evolve.py [--maze smaze] [--algo neat-nc] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from typing import Any

from mujoco import rollout

from neatnc_mj.evolve import RunSpec, evolve


def run(spec: RunSpec, workers: int) -> tuple[dict[str, Any], float]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = evolve(spec, tmp, workers=workers)
        return r, time.perf_counter() - t0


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
    print(
        f"{a.workers} workers        : {raten:,.0f} agent-steps/s ({walln:.1f} s); efficiency "
        f"{raten / (a.workers * rate1):.0%} of {a.workers} x one worker"
    )
    print(f"paper budget     : {walln:.1f} s wall with {a.workers} workers (neatnc evolve)")
    if not same:
        raise SystemExit("results differ between runs: the evaluation must not depend on workers")


if __name__ == "__main__":
    main()
