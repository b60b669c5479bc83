"""Control steps per second of the Simulator next to bare mj_step on the same world, one run.

The two are timed in alternating blocks; the ratio is CPU time's (the cost of an agent's step
against bare physics'), the rates the wall clock's.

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


def bench(maze, agents: int, steps: int, seed: int, threads: int, rounds: int) -> dict:
    """The Simulator with ``threads`` rollout threads against bare ``mj_step`` of the same world
    (one robot, ``substeps`` of them a control step), in ``rounds`` alternating blocks: the
    ratio is the median over the rounds of the CPU time an agent control step takes against a
    bare control step's in the same round (CPU time counts every thread: with several it is
    the cost, and the wall clock the speed)."""
    rng = np.random.default_rng(seed)
    block = max(1, steps // rounds)
    with Simulator(maze, agents, seed=seed, threads=threads) as sim:
        sim.reset()
        # turning on the spot with a slow drift keeps every agent running: all pay physics
        actions = np.column_stack([np.full(agents, 0.8), np.full(agents, -1.0)])
        actions[:, 0] += rng.uniform(-0.1, 0.1, agents)
        for _ in range(5):  # warm up: the compiled kernels load from numba's cache
            sim.step(actions)
        sim.reset()
        m = sim.model
        d = mujoco.MjData(m)
        d.ctrl[:] = [3.0, -3.0]
        bare_steps = block * 10  # control steps of one robot
        cpu: dict[str, list[float]] = {"sim": [], "bare": []}
        wall: dict[str, list[float]] = {"sim": [], "bare": []}
        for _ in range(rounds):
            c0, w0 = time.process_time(), time.perf_counter()
            for _ in range(block):
                s = sim.step(actions)
            cpu["sim"].append(time.process_time() - c0)
            wall["sim"].append(time.perf_counter() - w0)
            c0, w0 = time.process_time(), time.perf_counter()
            mujoco.mj_step(m, d, nstep=bare_steps * sim.substeps)
            cpu["bare"].append(time.process_time() - c0)
            wall["bare"].append(time.perf_counter() - w0)
    agent_steps = block * agents
    ratios = [(c / agent_steps) / (b / bare_steps) for c, b in zip(*cpu.values(), strict=True)]
    q1, q3 = np.percentile(ratios, [25, 75])
    return {
        "threads": threads,
        "rounds": rounds,
        "block": block,
        "running": int((~s.done).sum()),
        "timestep": m.opt.timestep,
        "substeps": sim.substeps,
        "simulator_steps_per_s": agent_steps * rounds / sum(wall["sim"]),
        "bare_steps_per_s": bare_steps * rounds / sum(wall["bare"]),
        "simulator_cpu_us": 1e6 * sum(cpu["sim"]) / (agent_steps * rounds),
        "bare_cpu_us": 1e6 * sum(cpu["bare"]) / (bare_steps * rounds),
        "ratio": float(np.median(ratios)),
        "quartiles": [float(q1), float(q3)],
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="dynamic")
    p.add_argument("--agents", type=int, default=50)
    p.add_argument("--steps", type=int, default=200, help="control steps to time")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", default="1", help="comma-separated rollout thread counts")
    p.add_argument("--rounds", type=int, default=10, help="alternating blocks of the two")
    add_flags(p, "sim-MAZE")
    a = p.parse_args()
    rec = Recorder(a, "bench_sim.py", f"sim-{a.maze}")
    maze = resolve_maze(a.maze)
    runs = [bench(maze, a.agents, a.steps, a.seed, int(t), a.rounds) for t in a.threads.split(",")]
    for r in runs:
        print(
            f"maze {maze.name}, {a.agents} agents ({r['running']} still running), {a.steps} "
            f"control steps in {r['rounds']} rounds, dt {r['timestep']} s x {r['substeps']} "
            f"substeps, threads {r['threads']}"
        )
        print(
            f"simulator : {r['simulator_steps_per_s']:10,.0f} agent control steps/s "
            f"(wall clock; CPU {r['simulator_cpu_us']:6.1f} us each, sensing and cells included)"
        )
        print(
            f"bare step : {r['bare_steps_per_s']:10,.0f} control steps/s "
            f"(wall clock; CPU {r['bare_cpu_us']:6.1f} us = {r['substeps']} x mj_step)"
        )
        print(
            f"ratio     : simulator costs {r['ratio']:.2f} x bare mj_step physics in CPU time "
            f"(median over rounds; quartiles {r['quartiles'][0]:.2f}-{r['quartiles'][1]:.2f})"
        )
    rec.write({"maze": maze.name, "agents": a.agents, "steps": a.steps, "runs": runs})


if __name__ == "__main__":
    main()
