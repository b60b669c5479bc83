"""The Gymnasium envs' steps per second as a fraction of their own physics, in one process.

Physics is ``substeps`` x ``mj_step`` of the same world driving the same random-action
episodes (replayed from their states, nothing else computed). An env at ratio 1.0 costs
nothing but its physics; issue 27's targets are 0.67 for one env (``gym.make``) and 0.9 for the
vector envs (``gym.make_vec``, SB3's ``MazeVecEnv``). Times are the process's CPU time
(steadier than the wall clock on a shared machine); repeats are interleaved and the median
ratio is printed:

    python scripts/bench_env.py --maze smaze --steps 3000 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import mujoco
import numpy as np
from bench_ppo import vec_env_rate  # scripts/ is on the path of a script run from it

import neatnc_mj  # noqa: F401  (registers the ids)
from neatnc_mj.envs import MazeEnv
from neatnc_mj.envs.registration import ENV_IDS, MAX_EPISODE_STEPS
from neatnc_mj.robot import commands, wheel_speeds
from neatnc_mj.sim import STATE_SPEC as STATE
from neatnc_mj.world import MOVER_HEIGHT

VEC_ENVS = 8


def physics_rate(maze: str, steps: int, seed: int) -> float:
    """Control steps per second of bare ``mj_step`` (``substeps`` each) on ``maze``'s world,
    replaying the random-action episodes the envs drive: from each step's start state, its
    wheel speeds and the movers' end positions, with no sensing and no bookkeeping."""
    env = MazeEnv(maze)
    sim = env.sim
    acts = np.random.default_rng(seed).uniform(-1, 1, (steps, 2))
    starts, ctrls, mocaps = [], [], []
    env.reset(seed=seed)
    t = 0
    for a in acts:
        starts.append(sim.physics_state()[0])
        ctrls.append(wheel_speeds(*commands(a[None])))
        _, _, term, _, _ = env.step(a)
        movers = env.state.movers
        mocaps.append(np.column_stack([movers, np.full(len(movers), MOVER_HEIGHT / 2)]))
        t += 1
        if term or t >= MAX_EPISODE_STEPS:
            env.reset()
            t = 0
    m, d = sim.model, mujoco.MjData(sim.model)
    env.close()
    t0 = time.process_time()
    for st, (wl, wr), mo in zip(starts, ctrls, mocaps, strict=True):
        mujoco.mj_setState(m, d, st, STATE)
        d.ctrl[:] = wl[0], wr[0]
        if len(mo):
            d.mocap_pos[:] = mo
        mujoco.mj_step(m, d, nstep=sim.substeps)
    return steps / (time.process_time() - t0)


def single_rate(
    env_id: str,
    observation: str,
    steps: int,
    seed: int,
    perturb: str | None = None,
    split: dict[str, float] | None = None,
) -> float:
    """Random-action steps per second of one ``gym.make`` env (resets included); with
    ``split``, the simulator's own timings (``Simulator(profile=True)``: its physics calls and
    its sensing) are added to it, in seconds per step."""
    env = gym.make(env_id, observation=observation, perturb=perturb)
    sim = env.unwrapped.sim
    sim.profile = split is not None
    acts = np.random.default_rng(seed).uniform(-1, 1, (steps, 2)).astype(np.float32)
    env.reset(seed=seed)
    sim.timings.update(physics_s=0.0, sensing_s=0.0)
    t0 = time.process_time()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    took = time.process_time() - t0
    if split is not None:
        for k in ("physics_s", "sensing_s"):
            split[k] = split.get(k, 0.0) + sim.timings[k] / steps
        split["step_s"] = split.get("step_s", 0.0) + took / steps
    env.close()
    return steps / took


def make_vec_rate(
    env_id: str, observation: str, steps: int, seed: int, perturb: str | None = None
) -> float:
    """Random-action env steps per second of ``gym.make_vec`` (the native vector env)."""
    envs = gym.make_vec(env_id, num_envs=VEC_ENVS, observation=observation, perturb=perturb)
    acts = np.random.default_rng(seed).uniform(-1, 1, (steps // VEC_ENVS, VEC_ENVS, 2))
    envs.reset(seed=seed)
    t0 = time.process_time()
    for a in acts.astype(np.float32):
        envs.step(a)
    rate = len(acts) * VEC_ENVS / (time.process_time() - t0)
    envs.close()
    return rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ids = {maze: env_id for env_id, maze in ENV_IDS.items()}
    p.add_argument("--maze", default="smaze", choices=sorted(ids))
    p.add_argument("--steps", type=int, default=3000, help="env steps to time per case")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--breakdown",
        action="store_true",
        help="also time where one cells env's step goes (its physics calls, sensing, the rest)",
    )
    p.add_argument(
        "--perturb",
        metavar="SPEC",
        help="also time the cells envs under these perturbations (e.g. default): their cost",
    )
    a = p.parse_args()
    env_id = ids[a.maze]
    cases: dict[str, Callable[[], float]] = {
        "physics": lambda: physics_rate(a.maze, a.steps, a.seed)
    }
    for obs in ("cells", "radar"):
        cases[f"gym.make, {obs}"] = lambda o=obs: single_rate(env_id, o, a.steps, a.seed)
        cases[f"gym.make_vec({VEC_ENVS}), {obs}"] = lambda o=obs: make_vec_rate(
            env_id, o, a.steps, a.seed
        )
        cases[f"MazeVecEnv({VEC_ENVS}), {obs}"] = lambda o=obs: vec_env_rate(
            a.maze, VEC_ENVS, a.steps, a.seed, o, time.process_time
        )
    if a.perturb:
        cases[f"gym.make, cells, {a.perturb}"] = lambda: single_rate(
            env_id, "cells", a.steps, a.seed, a.perturb
        )
        cases[f"gym.make_vec({VEC_ENVS}), cells, {a.perturb}"] = lambda: make_vec_rate(
            env_id, "cells", a.steps, a.seed, a.perturb
        )
    for f in cases.values():  # warm up: compiled kernels, first model builds
        f()
    rates: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(a.repeats):
        for k, f in cases.items():
            rates[k].append(f())
    phys = rates.pop("physics")
    print(
        f"maze {a.maze} ({env_id}), {a.steps} steps a case, CPU time, median of {a.repeats} "
        "interleaved repeats (each ratio against the physics of its own repeat)"
    )
    print(f"{'physics (bare mj_step)':28s} {statistics.median(phys):9,.0f} control steps/s")
    for k, v in rates.items():
        ratio = statistics.median(r / p for r, p in zip(v, phys, strict=True))
        target = 0.67 if k.startswith("gym.make,") else 0.9
        mark = "ok" if ratio >= target else f"below {target}"
        print(f"{k:28s} {statistics.median(v):9,.0f} steps/s = {ratio:4.2f} x physics ({mark})")
    if a.breakdown:
        split: dict[str, float] = {}
        for _ in range(a.repeats):
            single_rate(env_id, "cells", a.steps, a.seed, split=split)
        us = {k: v / a.repeats * 1e6 for k, v in split.items()}
        bare = 1e6 / statistics.median(phys)
        rest = us["step_s"] - us["physics_s"] - us["sensing_s"]
        print(
            f"one cells env's step, {us['step_s']:.0f} us (wall clock inside, CPU time around): "
            f"its physics calls {us['physics_s']:.0f} us (bare mj_step replaying the same "
            f"steps: {bare:.0f} us), sensing {us['sensing_s']:.0f} us, the rest (the env's "
            f"reward, observation and info, the step's own bookkeeping, Gymnasium's wrappers) "
            f"{rest:.0f} us"
        )
    if a.perturb:
        print("perturbed rows: against the nominal physics, so their ratio counts the noise, the")
        print("delay and the episode's model as well as the sensing")


if __name__ == "__main__":
    main()
