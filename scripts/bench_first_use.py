"""Seconds a fresh checkout spends compiling the kernels on first use (numba's on-disk cache empty).

Runs, in a child process with an empty ``NUMBA_CACHE_DIR``, what a new user's first session
touches: the one-robot env and SB3's vector env of 4 robots, cells and radar, in the S maze and
the dynamic maze, and a 5-agent simulator; then the same again with the cache now filled:

    python scripts/bench_first_use.py [--record]

``--record`` writes ``docs/performance/records/first-use.json`` (``scripts/bench_record.py``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

from bench_record import Recorder, add_flags

CHILD = """
import time
t0 = time.perf_counter()
import gymnasium as gym
import numpy as np
import neatnc_mj  # noqa: F401
from neatnc_mj.envs.vec_env import MazeVecEnv
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.physics.simulator import Simulator
t1 = time.perf_counter()
for maze, env_id in (("smaze", "NeatNC/SMaze-v0"), ("dynamic", "NeatNC/Dynamic-v0")):
    for obs in ("cells", "radar"):
        vec = MazeVecEnv(maze, 4, observation=obs)
        vec.seed(0)
        vec.reset()
        for _ in range(5):
            vec.step(np.zeros((4, 2), np.float32))
        one = gym.make(env_id, observation=obs)
        one.reset(seed=0)
        for _ in range(5):
            one.step(np.zeros(2, np.float32))
    sim = Simulator(resolve_maze(maze), 5)
    sim.reset(seed=0)
    for _ in range(5):
        sim.step(np.zeros((5, 2)))
print(f"{t1 - t0:.1f} {time.perf_counter() - t1:.1f}")
"""


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_flags(p, "first-use")
    rec = Recorder(p.parse_args(), "bench_first_use.py", "first-use")
    got = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for key, label in (
            ("empty", "empty cache (a fresh checkout)"),
            ("filled", "filled cache (every later run)"),
        ):
            out = subprocess.run(
                [sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True
            )
            imp, use = out.stdout.split()
            print(f"{label:32s} import {imp} s, first steps {use} s")
            got[key] = {"import_s": float(imp), "first_steps_s": float(use)}
    rec.write(got)


if __name__ == "__main__":
    main()
