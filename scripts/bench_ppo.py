"""Env steps per second alone, and PPO training steps per second, in one run.

The paper needed 1,489 s for 500,000 PPO steps on a laptop CPU (336 steps/s):

    python scripts/bench_ppo.py --maze smaze --env-steps 3000 --train-steps 8192
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from neatnc_mj.envs import MazeEnv
from neatnc_mj.ppo import PPOSpec, train_ppo

PAPER_STEPS_PER_S = 500_000 / 1489.49


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maze", default="smaze")
    p.add_argument("--env-steps", type=int, default=3000)
    p.add_argument("--train-steps", type=int, default=8192)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    env = MazeEnv(a.maze)
    rng = np.random.default_rng(a.seed)
    env.reset(seed=a.seed)
    t0 = time.perf_counter()
    for _ in range(a.env_steps):
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if term or trunc:
            env.reset()
    env_rate = a.env_steps / (time.perf_counter() - t0)
    env.close()

    with tempfile.TemporaryDirectory() as tmp:
        r = train_ppo(PPOSpec(a.maze, a.train_steps, a.seed), tmp)
    ppo_rate = r["agent_steps"] / r["wall_time_s"]
    print(f"env alone      : {env_rate:8,.0f} steps/s (random actions, {a.maze})")
    print(f"PPO training   : {ppo_rate:8,.0f} steps/s ({r['agent_steps']:,} steps, paper settings)")
    print(
        f"500,000 steps  : {500_000 / ppo_rate:8,.0f} s here vs 1,489 s in the paper "
        f"({ppo_rate / PAPER_STEPS_PER_S:.1f} x faster)"
    )


if __name__ == "__main__":
    main()
