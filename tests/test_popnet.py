"""PopulationNet: a population's networks stepped together equal neat-python's, bit for bit."""

from __future__ import annotations

import random

import neat
import numpy as np
import pytest
from neat.activations import tanh_activation
from neat.aggregations import sum_aggregation
from neat.nn import FeedForwardNetwork

from neatnc_mj.algos.neat.config import load_config, make_net
from neatnc_mj.task.episode import evaluate
from neatnc_mj.task.popnet import PopulationNet, supported
from neatnc_mj.world.mazegen import resolve_maze


def evolved(algo: str, seed: int, acts: list[str], aggs: list[str]) -> tuple[neat.Config, list]:
    """A population after 12 generations of fast, random-fitness mutation: hidden nodes,
    recurrent links, every activation and aggregation of ``acts`` and ``aggs``."""
    cfg = load_config(algo)
    g = cfg.genome_config
    g.node_add_prob = g.conn_add_prob = 0.5
    g.activation_mutate_rate = g.aggregation_mutate_rate = 0.3
    g.activation_options, g.aggregation_options = acts, aggs
    pop = neat.Population(cfg, seed=seed)
    rng = random.Random(seed)
    for _ in range(12):
        for genome in pop.population.values():
            genome.fitness = rng.random()
        pop.population = pop.reproduction.reproduce(cfg, pop.species, cfg.pop_size, pop.generation)
        pop.species.speciate(cfg, pop.population, pop.generation)
        pop.generation += 1
    return cfg, list(pop.population.values())


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.astype(np.float64).tobytes() == b.tobytes()


def step_both(nets: list, batch: PopulationNet, obs: np.ndarray) -> None:
    want = np.array([n.activate(o.tolist()) for n, o in zip(nets, obs, strict=True)])
    assert same_bits(want, batch.activate(obs))


@pytest.mark.parametrize("algo", ["neat-nc", "neat"])
@pytest.mark.parametrize(
    ("acts", "aggs"),
    [
        (["tanh", "relu", "sigmoid"], ["sum", "product"]),  # the shipped options
        (["identity", "clamped", "gauss", "tanh"], ["max", "mean", "sum", "maxabs"]),
    ],
)
def test_equals_neat_python_bit_for_bit(algo: str, acts: list[str], aggs: list[str]) -> None:
    cfg, genomes = evolved(algo, 7, acts, aggs)
    nets = [make_net(g, cfg) for g in genomes]
    batch = PopulationNet([make_net(g, cfg) for g in genomes])
    assert sum(len(n.node_evals) for n in nets) > 3 * len(nets)  # hidden nodes, not a toy
    used = {e[1].__name__.split("_")[0] for n in nets for e in n.node_evals}
    assert used >= set(acts) - {"gauss"}
    rng = np.random.default_rng(0)
    n_in = cfg.genome_config.num_inputs
    for t in range(150):
        obs = rng.normal(0.0, 3.0, (len(nets), n_in)) * (rng.random((len(nets), n_in)) < 0.7)
        if t % 50 == 7:  # huge inputs overflow products to inf and inf * 0 to NaN
            obs[:, 0] = 1e200
        step_both(nets, batch, obs)


def test_feed_forward_link_to_a_later_node_reads_the_previous_step() -> None:
    """neat-python evaluates node_evals in order: a node reading one evaluated after it sees the
    value that node had at the end of the previous step (here an output, so that it has one)."""
    s, t = sum_aggregation, tanh_activation
    evals = [
        (1, t, s, 0.1, 1.0, [(-1, 0.7), (2, 0.5)]),
        (2, t, s, -0.2, 1.0, [(-2, 1.3), (1, 0.9)]),
    ]
    nets = [FeedForwardNetwork([-1, -2], [1, 2], evals) for _ in range(2)]
    batch = PopulationNet([FeedForwardNetwork([-1, -2], [1, 2], evals) for _ in range(2)])
    assert batch._snapshot
    rng = np.random.default_rng(1)
    for _ in range(20):
        step_both(nets, batch, rng.normal(size=(2, 2)))


def test_episode_is_the_same_stepped_together_or_one_by_one() -> None:
    """The simulator's episode with nets batched equals the one-call-per-agent path."""

    class OneByOne:
        def __init__(self, net: object) -> None:
            self.net = net

        def activate(self, inputs: list[float]) -> list[float]:
            return self.net.activate(inputs)

    cfg, genomes = evolved("neat-nc", 3, ["tanh", "relu", "sigmoid"], ["sum", "product"])
    maze = resolve_maze("dynamic")
    phases = np.linspace(0.0, 3.0, len(maze.movers))
    nets = [make_net(g, cfg) for g in genomes[:12]]
    assert supported(nets) and not supported([OneByOne(n) for n in nets])
    a = evaluate(maze, nets, "cells", phases, max_steps=150)
    b = evaluate(
        maze, [OneByOne(make_net(g, cfg)) for g in genomes[:12]], "cells", phases, max_steps=150
    )
    assert a.agent_steps == b.agent_steps > 12 * 20
    assert same_bits(a.fitness, b.fitness) and same_bits(a.path_length, b.path_length)


def test_refuses_what_it_cannot_run() -> None:
    with pytest.raises(TypeError):
        PopulationNet([object()])
    with pytest.raises(TypeError):
        PopulationNet([])
