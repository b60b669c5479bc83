"""Agent-steps per second of a paper-budget evolution run and the share of its time in mj_step.

One process (workers=1) so that the time inside MuJoCo's rollout (which runs nothing but
mj_step substeps) can be summed next to the run's wall time:

    python scripts/bench_evolve.py --maze smaze --algo neat-nc --generations 10 --pop 50
"""

from __future__ import annotations

import argparse
import tempfile
import time

from mujoco import rollout

from neatnc_mj.evolve import RunSpec, evolve


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="smaze")
    p.add_argument("--algo", default="neat-nc")
    p.add_argument("--generations", type=int, default=10)
    p.add_argument("--pop", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    spent = [0.0]
    inner = rollout.Rollout.rollout

    def timed(self, *args, **kwargs):  # noqa: ANN001, ANN202
        t0 = time.perf_counter()
        try:
            return inner(self, *args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0

    rollout.Rollout.rollout = timed
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = evolve(RunSpec(a.maze, a.algo, a.generations, a.pop, a.seed), tmp, workers=1)
        wall = time.perf_counter() - t0
    print(
        f"{a.algo} on {a.maze}, pop {a.pop}, {r['generations']} generations, seed {a.seed}: "
        f"best fitness {r['best_fitness']:.0f}, success {r['success']}"
    )
    print(
        f"agent-steps      : {r['agent_steps']:,} in {wall:.1f} s = "
        f"{r['agent_steps'] / wall:,.0f} agent-steps/s (one core)"
    )
    print(
        f"time in mj_step  : {spent[0]:.1f} s = {spent[0] / wall:.0%} of the run "
        "(mujoco.rollout, which only runs mj_step substeps)"
    )


if __name__ == "__main__":
    main()
