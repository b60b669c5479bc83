"""The compiled kernels (``neatnc_mj.physics.kernels``) give the plain numpy code's numbers, bit
for bit.

Episodes: 30 evolved networks per case, 400 steps, in the dynamic maze and the zigzag, with
cells and with radar, run twice in this process, with this MuJoCo: once compiled and once on the
numpy twin of every kernel (``plain_path``); the two must agree bit for bit. Recorded episodes
guard the trajectories themselves: ``locked_trajectories.json`` (the lock's versions on this
project's machine, with their fingerprint) bit for bit where the fingerprint matches, and
``plain_trajectories.json`` (the numpy-only code before the kernels, commit f4efdd4, MuJoCo
4.0.1 on a machine whose CPU was not recorded). Where bits cannot be expected, every agent's
outcome must be the same and fitness and path within ``TOLERANCE``, and a warning says the bits
were not checked. Pieces: each kernel against the numpy function it
replaced, which stays as the reference.
"""

from __future__ import annotations

import inspect
import json
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from plain_path import TWINS, plain_path
from test_popnet import evolved

from neatnc_mj.algos.neat.config import make_net
from neatnc_mj.physics import kernels
from neatnc_mj.physics import simulator as sim_mod
from neatnc_mj.physics.sensing import cells
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.task import fitness as fit
from neatnc_mj.task.episode import evaluate
from neatnc_mj.task.popnet import PopulationNet
from neatnc_mj.world.mazegen import resolve_maze

PLAIN = json.loads((Path(__file__).parent / "data" / "plain_trajectories.json").read_text())
CASES = [
    ("neat-nc", "cells", "dynamic"),
    ("neat-nc", "cells", "zigzag"),
    ("neat", "radar", "dynamic"),
]


SHIPPED = (["tanh", "relu", "sigmoid"], ["sum", "product"])
"""The activations and aggregations of the shipped configs."""


def population(algo: str, seed: int, n: int) -> list:
    """``n`` networks of an evolved population (``test_popnet.evolved``: hidden nodes, loops,
    every shipped activation and aggregation)."""
    cfg, genomes = evolved(algo, seed, *SHIPPED)
    return [make_net(g, cfg) for g in genomes[:n]]


def plain_trajectories(algo: str, obs: str, maze: str) -> dict:
    nets = population(algo, 3, 30)
    m = resolve_maze(maze)
    phases = np.array([0.3, 1.1, 2.0, 4.0, 5.5])[: len(m.movers)]
    r = evaluate(m, nets, obs, phases, max_steps=400)
    return {
        "fitness": [float(x).hex() for x in r.fitness],
        "path": [float(x).hex() for x in r.path_length],
        "steps": r.steps.tolist(),
        "arrived": r.arrived.tolist(),
        "collided": r.collided.tolist(),
    }


TOLERANCE = (1e-4, 1e-6)
"""Absolute (cm) and relative tolerance on fitness and path where recorded episodes came from
another machine or MuJoCo (the f4efdd4 episodes here: 1.7e-7 cm at most under the same MuJoCo
4.0.1 and numpy, 4e-8 relative under 4.1.0; every outcome the same)."""

LOCKED = Path(__file__).parent / "data" / "locked_trajectories.json"
"""The same episodes recorded with the lock (``constraints.txt``) on this project's machine, with
that environment's fingerprint: bit for bit where the fingerprint matches."""


def fingerprint() -> dict[str, str]:
    """What the bits of an episode depend on: the numeric libraries and the CPU's features."""
    import hashlib
    import platform
    from importlib import metadata

    try:
        text = Path("/proc/cpuinfo").read_text()
        flags = next(ln for ln in text.splitlines() if ln.startswith("flags"))
        model = next(ln for ln in text.splitlines() if ln.startswith("model name"))
        cpu = model.split(":", 1)[1].strip() + " " + hashlib.sha1(flags.encode()).hexdigest()[:8]
    except (OSError, StopIteration):
        cpu = platform.processor() or platform.machine()
    libs = {k: metadata.version(k) for k in ("mujoco", "numpy", "numba", "llvmlite")}
    return {**libs, "machine": platform.machine(), "cpu": cpu}


def check_recorded(got: dict, want: dict, exact: bool, why: str) -> None:
    """Bit for bit if ``exact``; else every outcome and fitness and path within ``TOLERANCE``,
    with a warning that says the bits were not checked, and why."""
    assert sum(want["collided"]) > 3 and len(set(want["fitness"])) > 25  # not all alike
    if exact:
        assert got == want
        return
    warnings.warn(f"{why}: outcomes and fitness within tolerance checked, not bits", stacklevel=2)
    for key in ("steps", "arrived", "collided"):
        assert got[key] == want[key], key
    atol, rtol = TOLERANCE
    for key in ("fitness", "path"):
        g, w = (np.array([float.fromhex(x) for x in v[key]]) for v in (got, want))
        np.testing.assert_allclose(g, w, rtol=rtol, atol=atol, err_msg=key)


@pytest.mark.parametrize(("algo", "obs", "maze"), CASES)
def test_compiled_episodes_equal_the_numpy_path(
    algo: str, obs: str, maze: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiled = plain_trajectories(algo, obs, maze)
    with monkeypatch.context() as m:
        plain_path(m)
        assert all(getattr(kernels, k) is f for k, f in TWINS.items())
        plain = plain_trajectories(algo, obs, maze)
    assert compiled == plain
    assert sum(plain["collided"]) > 3 and len(set(plain["fitness"])) > 25  # not all alike


def test_every_kernel_the_simulator_calls_has_a_numpy_twin() -> None:
    # a kernel without a twin would run compiled in the "numpy" episodes, and the comparison
    # above would compare it with itself; the simulator calls them in its parts' modules
    sim = Simulator(resolve_maze("dynamic"), 2)
    kinds = {type(v).__module__ for v in vars(sim).values()}
    parts = {sim_mod} | {sys.modules[m] for m in kinds if m.startswith("neatnc_mj.physics.")}
    assert {"stepping", "movers", "senses"} <= {p.__name__.rsplit(".", 1)[1] for p in parts}
    called = {k for p in parts for k in re.findall(r"kernels\.(\w+)\(", inspect.getsource(p))}
    assert {"running_agents", "wheel_controls", "finish_sensing"} <= called
    assert called <= set(TWINS), sorted(called - set(TWINS))


def test_the_numpy_path_is_the_one_that_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    compiled = plain_trajectories("neat-nc", "cells", "dynamic")
    plain_path(monkeypatch)
    twin = kernels.finish_step

    def off(running, pose, prev, path, *rest):  # a twin one ulp away: the episode must show it
        twin(running, pose, prev, path, *rest)
        path[running] = np.nextafter(path[running], np.inf)

    monkeypatch.setattr(kernels, "finish_step", off)
    assert plain_trajectories("neat-nc", "cells", "dynamic")["path"] != compiled["path"]


@pytest.mark.parametrize(("algo", "obs", "maze"), CASES)
def test_episodes_equal_the_recorded_numpy_episodes(algo: str, obs: str, maze: str) -> None:
    # the numpy-only code's own episodes: its machine's CPU is not recorded, so never bits
    got, want = plain_trajectories(algo, obs, maze), PLAIN[f"{algo}-{maze}"]
    why = f"episodes recorded by the numpy-only code (MuJoCo {PLAIN['mujoco']}, another machine)"
    check_recorded(got, want, False, why)


@pytest.mark.parametrize(("algo", "obs", "maze"), CASES)
def test_episodes_equal_the_locked_episodes(algo: str, obs: str, maze: str) -> None:
    locked = json.loads(LOCKED.read_text())
    got, want = plain_trajectories(algo, obs, maze), locked[f"{algo}-{maze}"]
    now = fingerprint()
    diff = {k: f"{k} {v} here, {locked['fingerprint'].get(k)} recorded" for k, v in now.items()}
    diff = {k: v for k, v in diff.items() if now[k] != locked["fingerprint"].get(k)}
    check_recorded(got, want, not diff, f"another environment ({'; '.join(diff.values())})")


def record_locked() -> None:
    """Write ``LOCKED`` (``python tests/test_kernels.py``, in a venv made with the lock)."""
    out = {"made_by": "tests/test_kernels.py::record_locked", "fingerprint": fingerprint()}
    out |= {f"{a}-{m}": plain_trajectories(a, o, m) for a, o, m in CASES}
    LOCKED.write_text(json.dumps(out, indent=1) + "\n")


@pytest.mark.parametrize("maze", ["smaze", "dynamic", "zigzag"])
def test_spine_border_equals_the_numpy_occupancy(maze: str) -> None:
    sim = Simulator(resolve_maze(maze), 1)
    occ = sim.border._occ
    rng = np.random.default_rng(0)
    n, nm = 20000, len(sim.maze.movers)
    w, h = sim.maze.size
    poses = np.column_stack([rng.uniform(0, w, n), rng.uniform(0, h, n), rng.uniform(-4, 4, n)])
    shared = np.column_stack([rng.uniform(0, w, nm), rng.uniform(0, h, nm)])
    own = np.stack([rng.uniform(0, w, (n, nm)), rng.uniform(0, h, (n, nm))], -1)
    for movers in (shared, own):
        fast = occ.points_border(poses, movers)
        plain = occ.points_border(poses, movers, compiled=False)
        assert fast.tobytes() == plain.tobytes()
        assert 0.05 < fast.mean() < 0.95


@pytest.mark.parametrize("algo", ["neat-nc", "neat"])
def test_population_kernel_equals_the_numpy_waves(algo: str) -> None:
    nets = population(algo, 5, 50)
    fast, plain = PopulationNet(nets), PopulationNet(nets)
    assert fast._flat is not None
    evals = [e for n in nets for e in n.node_evals]
    assert len({e[1] for e in evals}) == 3 and len({e[2] for e in evals}) == 2  # all kinds
    rng = np.random.default_rng(2)
    for _ in range(40):
        obs = rng.normal(0, 2, (50, len(nets[0].input_nodes)))
        assert fast._activate(obs).tobytes() == plain._activate(obs, compiled=False).tobytes()


def test_fitness_kernel_equals_the_numpy_terms() -> None:
    rng = np.random.default_rng(3)
    n, zone, goal = 400, (3.0, 2.0, 4.0, 3.0), np.array([3.5, 2.5])
    fast, plain = fit.Fitness(n), fit.Fitness(n)
    for t in range(1, 60):
        prev = rng.uniform(2.5, 4.5, (n, 3))
        prev[:5, :2] = goal  # on the goal centre: no displacement
        cur = prev + rng.normal(0, 0.03, (n, 3))
        out0 = rng.normal(0, 1, n)
        collided, arrived = rng.random(n) < 0.1, rng.random(n) < 0.1
        idx = np.flatnonzero(rng.random(n) < 0.8)
        terms = fit.step_terms(
            prev[idx, :2], cur[idx, :2], out0[idx], t, collided[idx], arrived[idx], goal, zone
        )
        plain.add(idx, terms)
        fast.add_step(idx, prev, cur, out0, t, collided, arrived, goal, zone)
    for k in fit.TERMS:
        assert fast.sums[k].tobytes() == plain.sums[k].tobytes(), k
        assert np.count_nonzero(plain.sums[k]) > n // 2, k


def test_goal_cells_equal_the_numpy_encoding() -> None:
    rng = np.random.default_rng(4)
    goal = np.array([6.9, 1.1])
    for spread in (8.0, 1.2):
        n = 50000
        poses = np.column_stack(
            [
                goal[0] + rng.uniform(-spread, spread, n),
                goal[1] + rng.uniform(-spread, spread, n),
                rng.uniform(-7, 7, n),
            ]
        )
        speeds = rng.uniform(-0.1, 0.5, n)
        for k in (1, 7, n):
            fast = cells.encode_trusted(poses[:k], speeds[:k], goal, 1.0)
            plain = cells.encode_batch(poses[:k], speeds[:k], goal, np.zeros((k, 0, 2)))
            assert fast.tobytes() == plain.tobytes()


if __name__ == "__main__":
    record_locked()


def test_the_clear_models_reach_test_equals_the_numpy_one() -> None:
    import plain_path

    sim = Simulator(resolve_maze("dynamic"), 1)
    st, nm, k = sim._stepper, len(sim.maze.movers), sim.substeps
    rng = np.random.default_rng(6)
    n = 300
    states = np.tile(sim.physics_state()[0], (n, k, 1))
    w, h = sim.maze.size
    states[..., 1] = rng.uniform(0, w, (n, k))  # x, y
    states[..., 2] = rng.uniform(0, h, (n, k))
    tilt, axis = rng.uniform(0, 0.6, (n, k)), rng.uniform(0, 2 * np.pi, (n, k))
    states[..., 4:8] = np.stack(
        [
            np.cos(tilt / 2),
            np.sin(tilt / 2) * np.cos(axis),
            np.sin(tilt / 2) * np.sin(axis),
            0 * tilt,
        ],
        -1,
    )
    start = states[:, 0] + 0.0
    ctrl = np.zeros((n, k, 2 + 3 * nm))
    ctrl[:, :, 2::3] = rng.uniform(0, w, (n, k, nm))
    ctrl[:, :, 3::3] = rng.uniform(0, h, (n, k, nm))
    rows = np.flatnonzero(rng.random(n) < 0.7)
    args = (states, start, ctrl, rows, 1, st.walls, sim._movers.radii, st.reach, st.lever)
    fast, plain = np.empty(len(rows), dtype=bool), np.empty(len(rows), dtype=bool)
    assert kernels.stayed_clear(*args, fast) == plain_path.stayed_clear(*args, plain)
    assert (fast == plain).all() and 0 < fast.sum() < len(rows)
    movers = ctrl[0, 0, 2:].reshape(nm, 3)
    for s in states[:, 3]:
        a = (s, 1, st.walls, movers, sim._movers.radii, st.reach, st.lever)
        assert kernels.out_of_reach(*a) == plain_path.out_of_reach(*a)


def test_the_chassis_reach_holds_mujocos_margins() -> None:
    from neatnc_mj.physics.state import TOUCH_SLACK
    from neatnc_mj.physics.stepping import chassis_reach
    from neatnc_mj.world.mjcf import build_model

    m = build_model(resolve_maze("dynamic"))
    reach, lever = chassis_reach(m)
    assert reach == pytest.approx(0.10 + TOUCH_SLACK) and lever == pytest.approx(0.10)
    m.geom_margin[m.geom("robot/chassis").id] = 0.01
    m.geom_margin[m.geom("wall0").id] = 0.02
    assert chassis_reach(m)[0] == pytest.approx(reach + 0.03)
