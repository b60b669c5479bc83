"""The Gymnasium envs' steps per second as a fraction of their own physics, in one process.

Physics is ``substeps`` x ``mj_step`` of the same world driving the same random-action
episodes (replayed from their states, nothing else computed). An env at ratio 1.0 costs
nothing but its physics; issue 27's targets are 0.67 for one env (``gym.make``) and 0.9 for the
vector envs (``gym.make_vec``, SB3's ``MazeVecEnv``); a bare ``Simulator`` of as many robots
(the vector envs' own, no reward or info) shows their floor. Every case is built once and driven in
short blocks, one block of each case in turn (so that a change of the machine's speed, which
a shared VM shows from second to second, falls on every case of a round alike); times are the
process's CPU time, and each ratio is the median over the rounds of the case's rate against
the physics' rate in the same round:

    python scripts/bench_env.py --maze smaze --steps 30000 --block 480 [--record]

``--record`` writes ``docs/performance/records/env-MAZE.json`` (``scripts/bench_record.py``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import mujoco
import numpy as np
from bench_record import Recorder, add_flags

import neatnc_mj  # noqa: F401  (registers the ids)
from neatnc_mj.envs import MazeEnv
from neatnc_mj.envs.registration import ENV_IDS, MAX_EPISODE_STEPS
from neatnc_mj.envs.vec_env import MazeVecEnv
from neatnc_mj.physics.simulator import STATE_SPEC as STATE
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.world.mazegen import resolve_maze
from neatnc_mj.world.mjcf import MOVER_HEIGHT
from neatnc_mj.world.robot import commands, wheel_speeds

VEC_ENVS = 8


def physics_replay(maze: str, steps: int, seed: int) -> Callable[[int], float]:
    """A function that replays the next ``block`` control steps of bare ``mj_step``
    (``substeps`` each) on ``maze``'s world and returns their CPU time: the random-action
    episodes the envs drive, from each step's start state, its wheel speeds and the movers'
    end positions, with no sensing and no bookkeeping (cycling through ``steps`` of them)."""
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
    m, d, k = sim.model, mujoco.MjData(sim.model), sim.substeps
    env.close()
    at = [0]

    def run(block: int) -> float:
        i0 = at[0]
        t0 = time.process_time()
        for j in range(i0, i0 + block):
            st, (wl, wr), mo = starts[j % steps], ctrls[j % steps], mocaps[j % steps]
            mujoco.mj_setState(m, d, st, STATE)
            d.ctrl[:] = wl[0], wr[0]
            if len(mo):
                d.mocap_pos[:] = mo
            mujoco.mj_step(m, d, nstep=k)
        at[0] = i0 + block
        return time.process_time() - t0

    return run


def single_env(
    env_id: str,
    observation: str,
    seed: int,
    perturb: str | None = None,
    split: dict[str, float] | None = None,
) -> Callable[[int], float]:
    """A function that drives one ``gym.make`` env ``block`` random-action steps further
    (resets included) and returns their CPU time; with ``split``, the simulator's own timings
    (``Simulator(profile=True)``: its physics calls and its sensing) and the steps' CPU time are
    added to it, in seconds."""
    env = gym.make(env_id, observation=observation, perturb=perturb)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)

    def run(block: int) -> float:
        acts = rng.uniform(-1, 1, (block, 2)).astype(np.float32)
        sim = env.unwrapped.sim
        sim.profile = split is not None
        sim.timings.update(physics_s=0.0, sensing_s=0.0)
        t0 = time.process_time()
        for a in acts:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        took = time.process_time() - t0
        if split is not None:
            for key in ("physics_s", "sensing_s"):
                split[key] = split.get(key, 0.0) + sim.timings[key]
            split["step_s"] = split.get("step_s", 0.0) + took
            split["steps"] = split.get("steps", 0) + block
        return took

    return run


def vector_env(
    env_id: str, maze: str, observation: str, seed: int, sb3: bool, perturb: str | None = None
) -> Callable[[int], float]:
    """A function that drives ``gym.make_vec`` (the native vector env) or SB3's ``MazeVecEnv``
    of ``VEC_ENVS`` robots ``block`` robot-steps further and returns their CPU time."""
    if sb3:
        envs = MazeVecEnv(maze, VEC_ENVS, observation=observation, perturb=perturb)
        envs.seed(seed)
        envs.reset()
    else:
        envs = gym.make_vec(env_id, num_envs=VEC_ENVS, observation=observation, perturb=perturb)
        envs.reset(seed=seed)
    rng = np.random.default_rng(seed)

    def run(block: int) -> float:
        acts = rng.uniform(-1, 1, (block // VEC_ENVS, VEC_ENVS, 2)).astype(np.float32)
        t0 = time.process_time()
        for a in acts:
            envs.step(a)
        return time.process_time() - t0

    return run


def simulator_alone(maze: str, observation: str, seed: int) -> Callable[[int], float]:
    """A function that drives a bare ``Simulator`` of ``VEC_ENVS`` robots (the vector envs'
    own, without their Gymnasium or SB3 layer: no reward, no info) ``block`` robot-steps of
    random actions further, each robot starting again when its episode ends, and returns their
    CPU time: the floor under the vector envs' ratio."""
    sim = Simulator(resolve_maze(maze), VEC_ENVS, observe=(observation,))
    sim.reset(seed=seed)
    rng = np.random.default_rng(seed)
    live, nm = sim.live, len(sim.maze.movers)
    steps = np.zeros(VEC_ENVS, dtype=np.int64)

    def run(block: int) -> float:
        acts = rng.uniform(-1, 1, (block // VEC_ENVS, VEC_ENVS, 2))
        t0 = time.process_time()
        for a in acts:
            sim.advance(a)
            steps[:] += 1
            done = np.flatnonzero(live.collided | live.arrived | (steps >= MAX_EPISODE_STEPS))
            if len(done):
                sim.reset_agents(done, rng.uniform(0, 2 * np.pi, (len(done), nm)))
                steps[done] = 0
        return time.process_time() - t0

    return run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ids = {maze: env_id for env_id, maze in ENV_IDS.items()}
    p.add_argument("--maze", default="smaze", choices=sorted(ids))
    p.add_argument("--steps", type=int, default=30000, help="robot-steps to time per case")
    p.add_argument("--block", type=int, default=480, help="robot-steps of a case per round")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--observations",
        nargs="+",
        choices=("cells", "radar"),
        default=["cells", "radar"],
        help="the observations whose cases to time (default both)",
    )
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
    add_flags(p, "env-MAZE")
    a = p.parse_args()
    rec = Recorder(a, "bench_env.py", f"env-{a.maze}")
    if a.block < VEC_ENVS or a.block % VEC_ENVS or a.steps < a.block:
        p.error(f"--block must be a multiple of {VEC_ENVS} and at most --steps")
    env_id = ids[a.maze]
    rounds = a.steps // a.block
    split: dict[str, float] = {}
    cases: dict[str, Callable[[int], float]] = {
        "physics": physics_replay(a.maze, min(a.steps, 20000), a.seed)
    }
    for obs in a.observations:
        cases[f"gym.make, {obs}"] = single_env(env_id, obs, a.seed)
        cases[f"gym.make_vec({VEC_ENVS}), {obs}"] = vector_env(env_id, a.maze, obs, a.seed, False)
        cases[f"MazeVecEnv({VEC_ENVS}), {obs}"] = vector_env(env_id, a.maze, obs, a.seed, True)
        cases[f"Simulator({VEC_ENVS}) alone, {obs}"] = simulator_alone(a.maze, obs, a.seed)
    if a.perturb:
        cases[f"gym.make, cells, {a.perturb}"] = single_env(env_id, "cells", a.seed, a.perturb)
        cases[f"gym.make_vec({VEC_ENVS}), cells, {a.perturb}"] = vector_env(
            env_id, a.maze, "cells", a.seed, False, a.perturb
        )
    if a.breakdown:
        cases["breakdown"] = single_env(env_id, "cells", a.seed, split=split)
    for run in cases.values():  # warm up: compiled kernels, caches
        run(a.block)
    split.clear()
    took: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(rounds):
        for k, run in cases.items():
            took[k].append(run(a.block))
    phys = took.pop("physics")
    took.pop("breakdown", None)
    print(
        f"maze {a.maze} ({env_id}), {rounds} rounds of {a.block} robot-steps a case, CPU time; "
        "each ratio the median over the rounds against the physics of its own round"
    )
    rate = a.block / statistics.median(phys)
    print(f"{'physics (bare mj_step)':28s} {rate:9,.0f} control steps/s")
    out: dict = {"maze": a.maze, "rounds": rounds, "block": a.block, "physics_steps_per_s": rate}
    out["cases"] = []
    for k, v in took.items():
        ratio = statistics.median(p / t for t, p in zip(v, phys, strict=True))
        q1, _, q3 = statistics.quantiles([p / t for t, p in zip(v, phys, strict=True)], n=4)
        target = 0.67 if k.startswith("gym.make,") else 0.9
        mark = "ok" if ratio >= target else f"below {target}"
        if k.startswith("Simulator"):
            mark = "no env layer: the vector envs' floor"
        out["cases"].append(
            {
                "case": k,
                "steps_per_s": a.block / statistics.median(v),
                "ratio": ratio,
                "quartiles": [q1, q3],
                "target": None if k.startswith("Simulator") else target,
            }
        )
        print(
            f"{k:28s} {a.block / statistics.median(v):9,.0f} steps/s = {ratio:4.2f} x physics "
            f"(quartiles {q1:.2f}-{q3:.2f}; {mark})"
        )
    if a.breakdown:
        n = split["steps"]
        us = {k: v / n * 1e6 for k, v in split.items() if k != "steps"}
        bare = statistics.median(phys) / a.block * 1e6
        rest = us["step_s"] - us["physics_s"] - us["sensing_s"]
        out["breakdown_us"] = {
            "step": us["step_s"],
            "physics": us["physics_s"],
            "sensing": us["sensing_s"],
            "rest": rest,
            "bare": bare,
        }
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
    rec.write(out)


if __name__ == "__main__":
    main()
