"""Cost of sensing vs physics per agent-step in the three paper mazes.

For each maze, a ``--agents`` Simulator is driven for ``--steps`` control steps with smooth random
commands (all agents are reset when every one has stopped). ``Simulator.step`` is timed as a
whole, and inside it the two calls that do the work are timed by wrapping them on the instance:

* physics: ``sim._rollout.rollout`` (the 10 substeps of every running agent, in C);
* sensing: ``sim._sense`` (pose, contact check, radar, ray fan, cells of every running agent).

Both are divided by the number of running agents, so the figures are per agent-step. The parts of
sensing are timed by a mirror of ``Simulator._sense``'s loop run on the same states afterwards:
state load (``mj_setState`` + ``mj_kinematics``), contact check (``mj_collision``), rangefinders
(``mj_sensorPos`` + read + normalise), the fan (``RayFan.prepare`` + ``cast_one`` + ``points``)
and ``cells.encode_batch``.

    .venv/bin/python scripts/bench_sensing.py --agents 50 --steps 200 --seed 0
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from neatnc_mj import cells
from neatnc_mj.maze import PAPER_MAZES, paper_maze
from neatnc_mj.sensors import N_RAYS, radar_from_sensordata
from neatnc_mj.sim import _STATE, Simulator, headings

PARTS = ("load", "contact", "radar", "fan_prep", "fan_cast", "fan_points", "encode")


class _Timed:
    """Calls ``fn`` and adds its wall time to ``total``; counts running agents via ``count``."""

    def __init__(self, fn, count):
        self.fn, self.count, self.total, self.agents = fn, count, 0.0, 0

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        out = self.fn(*args, **kwargs)
        self.total += time.perf_counter() - t0
        self.agents += self.count(*args, **kwargs)
        return out


class _TimedRollout:
    """A stand-in for ``sim._rollout`` whose ``rollout`` method is timed."""

    def __init__(self, inner):
        self._inner = inner
        self.rollout = _Timed(
            inner.rollout, lambda model, data, initial_state, *a, **k: len(initial_state)
        )

    def close(self):
        self._inner.close()


def sense_parts(sim: Simulator, idx: np.ndarray, t: dict[str, float]) -> None:
    """A timed mirror of ``Simulator._sense`` for agents ``idx`` (writes nothing to ``sim``)."""
    pc = time.perf_counter
    st = sim._state[idx]
    q = sim._qpos
    poses = np.stack([st[:, q], st[:, q + 1], headings(st[:, q + 3 : q + 7])], -1)
    m, d, a0 = sim.model, sim._scratch, sim._radar_adr[0]
    movers = sim.mover_positions()
    if len(movers):
        d.mocap_pos[:, :2] = movers
    mujoco.mj_kinematics(m, d)
    raw = np.empty((len(idx), 8))
    t0 = pc()
    vec, pnt, dist = sim.fan.prepare(poses)
    t["fan_prep"] += pc() - t0
    for j in range(len(idx)):
        t0 = pc()
        mujoco.mj_setState(m, d, st[j], _STATE)
        mujoco.mj_kinematics(m, d)
        t1 = pc()
        mujoco.mj_collision(m, d)
        t2 = pc()
        mujoco.mj_sensorPos(m, d)
        raw[j] = d.sensordata[a0 : a0 + 8]
        t3 = pc()
        sim.fan.cast_one(d, pnt[j], vec[j], dist[j])
        t4 = pc()
        t["load"] += t1 - t0
        t["contact"] += t2 - t1
        t["radar"] += t3 - t2
        t["fan_cast"] += t4 - t3
    t0 = pc()
    radar_from_sensordata(raw)
    t1 = pc()
    pts = sim.fan.points(poses, vec, dist)
    t2 = pc()
    cells.encode_batch(poses, sim._speed[idx], sim._goal, pts, radius=sim.sensor_radius)
    t3 = pc()
    t["radar"] += t1 - t0
    t["fan_points"] += t2 - t1
    t["encode"] += t3 - t2


def bench(
    name: str, agents: int, steps: int, seed: int, n_rays: int, observe: tuple[str, ...]
) -> dict[str, float]:
    """Per agent-step times (microseconds) for one maze."""
    sim = Simulator(paper_maze(name), agents, seed=seed, n_rays=n_rays, observe=observe)
    rng = np.random.default_rng(seed)
    sim.reset()
    sim._rollout = _TimedRollout(sim._rollout)
    sim._sense = _Timed(sim._sense, lambda idx, known: len(idx))
    parts = dict.fromkeys(PARTS, 0.0)
    step_time, running_total, part_agents = 0.0, 0, 0
    act = rng.uniform(-1, 1, (agents, 2))
    for _ in range(steps):
        act = np.clip(act + rng.normal(0, 0.3, act.shape), -1, 1)
        act[:, 1] = np.maximum(act[:, 1], 0.0)  # mostly driving forward
        running = np.flatnonzero(~(sim._collided | sim._arrived))
        if not len(running):
            timed, sim._sense = sim._sense, sim._sense.fn  # keep reset()'s sensing out
            sim.reset()
            sim._sense = timed
            running = np.arange(agents)
        t0 = time.perf_counter()
        sim.step(act)
        step_time += time.perf_counter() - t0
        running_total += len(running)
        sense_parts(sim, running, parts)
        part_agents += len(running)
    sim.close()
    phys = sim._rollout.rollout.total / sim._rollout.rollout.agents
    sense = sim._sense.total / sim._sense.agents
    out = {"step": step_time / running_total, "physics": phys, "sensing": sense}
    out.update({k: v / part_agents for k, v in parts.items()})
    out = {k: 1e6 * v for k, v in out.items()}
    out["agent_steps"] = running_total
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=50)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-rays", type=int, default=N_RAYS, help="rays in the fan")
    ap.add_argument(
        "--observe",
        default="cells,radar",
        help="what the simulator senses: cells (NEAT-NC), radar (NEAT, PPO) or cells,radar",
    )
    args = ap.parse_args()
    observe = tuple(args.observe.split(","))
    rows = {
        name: bench(name, args.agents, args.steps, args.seed, args.n_rays, observe)
        for name in PAPER_MAZES
    }
    cols = ("step", "physics", "sensing", *PARTS)
    print(
        f"us per agent-step ({args.agents} agents, {args.steps} steps, seed {args.seed}, "
        f"{args.n_rays} rays, observe {args.observe}; the parts are all measured, whatever "
        "is observed)"
    )
    print(
        f"{'maze':8s} {'agent-steps':>11s} " + " ".join(f"{c:>10s}" for c in cols) + "  sense/phys"
    )
    for name, r in rows.items():
        vals = " ".join(f"{r[c]:10.1f}" for c in cols)
        print(f"{name:8s} {r['agent_steps']:11d} {vals}  {r['sensing'] / r['physics']:10.2f}")


if __name__ == "__main__":
    main()
