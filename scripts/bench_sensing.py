"""Cost of sensing vs physics per agent-step in the three paper mazes, per border-cell model.

For each maze and each ``--cells`` model, a ``--agents`` Simulator is driven for ``--steps``
control steps with smooth random commands (all agents are reset when every one has stopped).
The simulator's own profile (``Simulator(..., profile=True)``, ``sim.timings``) times the two
parts of every step:

* physics: ``mujoco.rollout`` (the 10 substeps of every running agent, in C), or a one-robot
  simulator's ``mj_step`` calls;
* sensing: pose, final-state contact check, radar and/or cells.

Both are divided by the number of running agents, so the figures are per agent-step, and their
ratio is measured in the same process. ``--observe`` chooses what is sensed: ``cells`` (NEAT-NC,
where the model matters), ``radar`` (NEAT, PPO) or both.

    .venv/bin/python scripts/bench_sensing.py --agents 50 --steps 200 --seed 0 [--record]

``--record`` writes ``docs/performance/records/sensing-OBSERVE.json`` (``scripts/bench_record.py``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_record import Recorder, add_flags

from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.world.maze import PAPER_MAZES, paper_maze


def bench(
    name: str, agents: int, steps: int, seed: int, cells: str, observe: tuple[str, ...]
) -> dict[str, float]:
    """Per agent-step times (microseconds) for one maze and border-cell model."""
    sim = Simulator(paper_maze(name), agents, seed=seed, cells=cells, observe=observe, profile=True)
    rng = np.random.default_rng(seed)
    state = sim.reset()
    step_time, running_total = 0.0, 0
    act = rng.uniform(-1, 1, (agents, 2))
    for _ in range(steps):
        act = np.clip(act + rng.normal(0, 0.3, act.shape), -1, 1)
        act[:, 1] = np.maximum(act[:, 1], 0.0)  # mostly driving forward
        running = int((~state.done).sum())
        if not running:
            state, running = sim.reset(), agents  # the profile times steps only
        t0 = time.perf_counter()
        state = sim.step(act)
        step_time += time.perf_counter() - t0
        running_total += running
    sim.close()
    t = sim.timings
    out = {
        "step": step_time / running_total,
        "physics": t["physics_s"] / t["physics_agents"],
        "sensing": t["sensing_s"] / t["sensed"],
    }
    out = {k: 1e6 * v for k, v in out.items()}
    out["agent_steps"] = running_total
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=50)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--cells", default="spine,geometry,paper,rays", help="comma-separated border-cell models"
    )
    ap.add_argument(
        "--observe",
        default="cells",
        help="what the simulator senses: cells (NEAT-NC), radar (NEAT, PPO) or cells,radar",
    )
    add_flags(ap, "sensing-OBSERVE")
    args = ap.parse_args()
    observe = tuple(args.observe.split(","))
    rec = Recorder(args, "bench_sensing.py", f"sensing-{'-'.join(observe)}")
    models = args.cells.split(",") if "cells" in observe else ["-"]
    print(
        f"us per agent-step ({args.agents} agents, {args.steps} steps, seed {args.seed}, "
        f"observe {args.observe})"
    )
    cols = ("step", "physics", "sensing")
    print(
        f"{'maze':8s} {'cells':22s} {'agent-steps':>11s} "
        + " ".join(f"{c:>9s}" for c in cols)
        + "  sense/phys"
    )
    rows = []
    for name in PAPER_MAZES:
        for model in models:
            cells = "spine" if model == "-" else model
            bench(name, 2, 3, args.seed, cells, observe)  # warm up: kernels from numba's cache
            r = bench(name, args.agents, args.steps, args.seed, cells, observe)
            rows.append(
                {
                    "maze": name,
                    "cells": model,
                    **{f"{k}_us": r[k] for k in cols},
                    "agent_steps": r["agent_steps"],
                    "ratio": r["sensing"] / r["physics"],
                }
            )
            vals = " ".join(f"{r[c]:9.1f}" for c in cols)
            print(
                f"{name:8s} {model:22s} {r['agent_steps']:11d} {vals}  "
                f"{r['sensing'] / r['physics']:10.2f}"
            )
    rec.write({"agents": args.agents, "steps": args.steps, "observe": list(observe), "rows": rows})


if __name__ == "__main__":
    main()
