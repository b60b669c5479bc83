"""Control steps per second of the Simulator next to bare mj_step on the same world, one run.

python scripts/bench_sim.py --maze dynamic --agents 50 --steps 200
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.world.mazegen import resolve_maze


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="dynamic")
    p.add_argument("--agents", type=int, default=50)
    p.add_argument("--steps", type=int, default=200, help="control steps to time")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    maze = resolve_maze(a.maze)
    rng = np.random.default_rng(a.seed)
    with Simulator(maze, a.agents, seed=a.seed, threads=a.threads) as sim:
        sim.reset()
        # turning on the spot with a slow drift keeps every agent running: all pay physics
        actions = np.column_stack([np.full(a.agents, 0.8), np.full(a.agents, -1.0)])
        actions[:, 0] += rng.uniform(-0.1, 0.1, a.agents)
        t0 = time.perf_counter()
        for _ in range(a.steps):
            s = sim.step(actions)
        t_sim = time.perf_counter() - t0
        running = int((~s.done).sum())
        m = sim.model
        d = mujoco.MjData(m)
        d.ctrl[:] = [3.0, -3.0]
        n = a.steps * sim.substeps * 10
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=n)
        t_bare = (time.perf_counter() - t0) / n * sim.substeps  # one control step of physics
    agent_steps = a.steps * a.agents
    print(
        f"maze {maze.name}, {a.agents} agents ({running} still running), {a.steps} control "
        f"steps, dt {m.opt.timestep} s x {sim.substeps} substeps, threads {a.threads}"
    )
    print(
        f"simulator : {agent_steps / t_sim:10,.0f} agent control steps/s "
        f"({t_sim / agent_steps * 1e6:6.1f} us each, sensing and cells included)"
    )
    print(
        f"bare step : {1 / t_bare:10,.0f} control steps/s "
        f"({t_bare * 1e6:6.1f} us = {sim.substeps} x mj_step, no sensing)"
    )
    print(f"ratio     : simulator costs {t_sim / agent_steps / t_bare:.2f} x bare mj_step physics")


if __name__ == "__main__":
    main()
