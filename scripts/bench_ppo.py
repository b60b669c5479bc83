"""Env steps per second alone, and PPO training steps per second, in one run.

The paper needed 1,489 s for 500,000 PPO steps on a laptop CPU (336 steps/s). ``--envs 1,8,16``
trains with 1 env (the paper's) and with 8 and 16 robots stepped together in one simulator
(``MazeVecEnv``; the same 4096-step rollout per update):

    python scripts/bench_ppo.py --maze smaze --env-steps 3000 --train-steps 16384 --envs 1,8,16

``--threads 1,2`` instead times PPO training (8 envs) with each torch thread count for the update.
``--record`` writes ``docs/performance/records/ppo-MAZE.json`` (``ppo-threads-MAZE.json`` with
``--threads``; ``scripts/bench_record.py``).
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
from bench_record import Recorder, add_flags

from neatnc_mj.algos.ppo.spec import PPOSpec
from neatnc_mj.algos.ppo.train import train_ppo
from neatnc_mj.envs import MazeEnv
from neatnc_mj.envs.vec_env import MazeVecEnv

PAPER_STEPS_PER_S = 500_000 / 1489.49


def env_rate(maze: str, steps: int, seed: int) -> float:
    """Random-action steps per second of one ``MazeEnv``."""
    env = MazeEnv(maze)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if term or trunc:
            env.reset()
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def vec_env_rate(
    maze: str, n: int, steps: int, seed: int, observation: str = "radar", clock=time.perf_counter
) -> float:
    """Random-action env steps per second of a ``MazeVecEnv`` of ``n`` robots (``clock``: wall
    time by default, or ``time.process_time`` for the process's CPU time)."""
    venv = MazeVecEnv(maze, n, observation=observation)
    venv.seed(seed)
    venv.reset()
    acts = np.random.default_rng(seed).uniform(-1, 1, (steps // n, n, 2))
    t0 = clock()
    for a in acts:
        venv.step(a)
    rate = len(acts) * n / (clock() - t0)
    venv.close()
    return rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="smaze")
    p.add_argument("--env-steps", type=int, default=3000)
    p.add_argument("--train-steps", type=int, default=16384)
    p.add_argument("--envs", default="1,8,16", help="comma-separated env counts to train with")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--threads", help="comma-separated torch thread counts for the update: time each (8 envs)"
    )
    add_flags(p, "ppo-MAZE")
    a = p.parse_args()
    rec = Recorder(a, "bench_ppo.py", f"ppo-{'threads-' if a.threads else ''}{a.maze}")
    counts = [int(x) for x in a.envs.split(",")]
    if a.threads:
        from neatnc_mj.algos.ppo import spec as ppo

        runs = []
        for th in [int(x) for x in a.threads.split(",")]:
            ppo.TRAIN_THREADS = th
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                train_ppo(PPOSpec(a.maze, a.train_steps, a.seed, envs=8), tmp)
            took = time.perf_counter() - t0
            print(f"update threads {th}: {took:6.1f} s for {a.train_steps:,} steps (8 envs)")
            runs.append({"threads": th, "seconds": took})
        rec.write({"maze": a.maze, "train_steps": a.train_steps, "envs": 8, "runs": runs})
        return

    one = env_rate(a.maze, a.env_steps, a.seed)
    print(f"env alone        : {one:8,.0f} steps/s (MazeEnv)")
    out: dict = {"maze": a.maze, "env_steps": a.env_steps, "train_steps": a.train_steps}
    out["env_steps_per_s"] = {"1": one}
    for n in counts:
        if n > 1:
            rate = vec_env_rate(a.maze, n, a.env_steps, a.seed)
            print(f"vec env, {n:2d} envs : {rate:8,.0f} steps/s (MazeVecEnv)")
            out["env_steps_per_s"][str(n)] = rate
    out["training"], out["paper_steps_per_s"] = [], PAPER_STEPS_PER_S
    for n in counts:
        with tempfile.TemporaryDirectory() as tmp:
            r = train_ppo(PPOSpec(a.maze, a.train_steps, a.seed, envs=n), tmp)
        rate = r["agent_steps"] / r["wall_time_s"]
        out["training"].append(
            {
                "envs": n,
                "agent_steps": r["agent_steps"],
                "wall_time_s": r["wall_time_s"],
                "steps_per_s": rate,
            }
        )
        print(
            f"PPO, {n:2d} env(s)   : {rate:8,.0f} steps/s -> 500,000 steps in "
            f"{500_000 / rate:5,.0f} s vs 1,489 s in the paper ({rate / PAPER_STEPS_PER_S:.1f} x)"
        )

    rec.write(out)


if __name__ == "__main__":
    main()
