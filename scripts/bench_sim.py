"""Control steps per second of the Simulator next to bare mj_step on the same world, one run.

python scripts/bench_sim.py --maze dynamic --agents 50 --steps 200 --threads 1,2 [--record]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from bench_record import Recorder, add_flags

from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.world.mazegen import resolve_maze


def bench(maze, agents: int, steps: int, seed: int, threads: int) -> dict:
    """The Simulator's agent control steps per second with ``threads`` rollout threads, then
    bare ``mj_step`` of the same world, one control step (``substeps`` of them) at a time."""
    rng = np.random.default_rng(seed)
    with Simulator(maze, agents, seed=seed, threads=threads) as sim:
        sim.reset()
        # turning on the spot with a slow drift keeps every agent running: all pay physics
        actions = np.column_stack([np.full(agents, 0.8), np.full(agents, -1.0)])
        actions[:, 0] += rng.uniform(-0.1, 0.1, agents)
        for _ in range(5):  # warm up: the compiled kernels load from numba's cache
            sim.step(actions)
        sim.reset()
        t0 = time.perf_counter()
        for _ in range(steps):
            s = sim.step(actions)
        t_sim = time.perf_counter() - t0
        m = sim.model
        d = mujoco.MjData(m)
        d.ctrl[:] = [3.0, -3.0]
        n = steps * sim.substeps * 10
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=n)
        t_bare = (time.perf_counter() - t0) / n * sim.substeps  # one control step of physics
    agent_steps = steps * agents
    return {
        "threads": threads,
        "running": int((~s.done).sum()),
        "timestep": m.opt.timestep,
        "substeps": sim.substeps,
        "simulator_steps_per_s": agent_steps / t_sim,
        "bare_steps_per_s": 1 / t_bare,
        "ratio": t_sim / agent_steps / t_bare,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="dynamic")
    p.add_argument("--agents", type=int, default=50)
    p.add_argument("--steps", type=int, default=200, help="control steps to time")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", default="1", help="comma-separated rollout thread counts")
    add_flags(p, "sim-MAZE")
    a = p.parse_args()
    rec = Recorder(a, "bench_sim.py", f"sim-{a.maze}")
    maze = resolve_maze(a.maze)
    runs = [bench(maze, a.agents, a.steps, a.seed, int(t)) for t in a.threads.split(",")]
    for r in runs:
        print(
            f"maze {maze.name}, {a.agents} agents ({r['running']} still running), {a.steps} "
            f"control steps, dt {r['timestep']} s x {r['substeps']} substeps, "
            f"threads {r['threads']}"
        )
        print(
            f"simulator : {r['simulator_steps_per_s']:10,.0f} agent control steps/s "
            f"({1e6 / r['simulator_steps_per_s']:6.1f} us each, sensing and cells included)"
        )
        print(
            f"bare step : {r['bare_steps_per_s']:10,.0f} control steps/s "
            f"({1e6 / r['bare_steps_per_s']:6.1f} us = {r['substeps']} x mj_step, no sensing)"
        )
        print(f"ratio     : simulator costs {r['ratio']:.2f} x bare mj_step physics")
    rec.write({"maze": maze.name, "agents": a.agents, "steps": a.steps, "runs": runs})


if __name__ == "__main__":
    main()
