"""The compiled kernels (``neatnc_mj.kernels``) give the plain numpy code's numbers, bit for bit.

Episodes: 30 evolved networks per case, 400 steps, in the dynamic maze and the zigzag, with
cells and with radar, against ``tests/data/plain_trajectories.json``, recorded by the numpy-only
code before the kernels (commit f4efdd4; ``plain_trajectories`` below made it). Pieces: each
kernel against the numpy function it replaced, which stays as the reference.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_popnet import evolved

from neatnc_mj import cells
from neatnc_mj import fitness as fit
from neatnc_mj.episode import evaluate
from neatnc_mj.evolve import make_net
from neatnc_mj.maze import resolve_maze
from neatnc_mj.popnet import PopulationNet
from neatnc_mj.sim import Simulator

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


@pytest.mark.parametrize(("algo", "obs", "maze"), CASES)
def test_episodes_equal_the_plain_numpy_code(algo: str, obs: str, maze: str) -> None:
    got, want = plain_trajectories(algo, obs, maze), PLAIN[f"{algo}-{maze}"]
    assert got == want
    assert sum(want["collided"]) > 3 and len(set(want["fitness"])) > 25  # not all alike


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
