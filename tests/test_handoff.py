"""Agents handed on mid-episode to another simulator go on bit for bit as if they had stayed:
what lets an idle evolution worker take half of a slower one's running agents."""

from __future__ import annotations

import numpy as np
import pytest
from test_popnet import evolved

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.algos.neat.config import make_net
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.task.episode import Episode, EpisodeResult
from neatnc_mj.world.maze import reset_phases
from neatnc_mj.world.mazegen import resolve_maze

FIELDS = ("fitness", "path_length", "arrived", "collided", "steps", "end", "passed")


def rows(r: EpisodeResult, idx: np.ndarray) -> dict[str, np.ndarray]:
    out = {k: getattr(r, k)[idx] for k in FIELDS if getattr(r, k) is not None}
    out.update({f"term {k}": v[idx] for k, v in r.terms.items()})
    return out


def handed_on(
    maze_name: str, algo: str, fitness: str, steps: int, cuts: tuple[int, ...], motion: str
):
    """The whole episode in one simulator, and the same episode with half the running agents
    handed on at each of ``cuts`` (the second from the first receiver, and so on)."""
    cfg, genomes = evolved(algo, 3, ["tanh", "relu", "sigmoid"], ["sum", "product"])
    genomes = genomes[:16]
    maze = resolve_maze(maze_name)
    obs = algorithms.REGISTRY[algo].observation
    phases = reset_phases(maze, 5)
    opts = {"max_steps": steps, "fitness": fitness, "passed_cells": True}

    def episode(idx: np.ndarray, exported=None) -> Episode:
        sim = Simulator(maze, len(idx), observe=(obs,), motion=motion)
        nets = [make_net(genomes[i], cfg) for i in idx]
        if exported is None:
            return Episode(sim, nets, obs, phases, **opts)
        return Episode.resume(sim, nets, obs, exported, **opts)

    everyone = np.arange(len(genomes))
    whole = episode(everyone)
    whole.run()
    first = episode(everyone)
    pieces, owner, moved = [(first, everyone)], first, 0
    for cut in cuts:
        while owner.t < cut and owner.step():
            pass
        running = owner.running()
        assert len(running) >= 2, "the test needs agents still running at the cut"
        give = running[1::2]
        ex = owner.export(give)
        origin = next(o for p, o in pieces if p is owner)
        owner = episode(origin[give], ex)
        pieces.append((owner, origin[give]))
        moved += len(give)
    results = [(p.run(), p, origin) for p, origin in pieces]
    return whole, results, moved


@pytest.mark.parametrize(
    ("maze", "algo", "fitness", "steps", "cuts", "motion"),
    [
        ("dynamic", "neat-nc", "paper", 300, (25, 120), "physics"),  # movers, recurrent, twice
        ("smaze", "neat", "geodesic", 200, (40,), "physics"),  # radar, feed-forward, geodesic
        ("dynamic", "neat-nc", "paper", 200, (30,), "kinematic"),  # the paper's 2D motion
    ],
)
def test_agents_handed_on_go_on_bit_for_bit(maze, algo, fitness, steps, cuts, motion) -> None:
    whole, results, moved = handed_on(maze, algo, fitness, steps, cuts, motion)
    assert moved >= len(cuts)
    r_whole = whole.result()
    want = rows(r_whole, np.arange(len(r_whole.fitness)))
    seen = np.zeros(len(r_whole.fitness), dtype=bool)
    simulated = 0
    for r, ep, origin in results:
        mine = np.flatnonzero(~ep.left)
        got, exp = rows(r, mine), {k: v[origin[mine]] for k, v in want.items()}
        for k in exp:
            assert got[k].tobytes() == exp[k].tobytes(), k
        # the whole state at the end: physics, networks, movers, time
        assert (
            ep.sim.physics_state()[mine].tobytes()
            == whole.sim.physics_state()[origin[mine]].tobytes()
        )
        for j in mine:
            assert ep.batch.export(j).tobytes() == whole.batch.export(origin[j]).tobytes()
        assert ep.sim._phase.tobytes() == whole.sim._phase.tobytes()
        assert ep.t == whole.t
        seen[origin[mine]] = True
        simulated += ep.simulated
    assert seen.all()  # every agent ends in exactly one place
    assert simulated == r_whole.agent_steps  # and no step is simulated twice
    assert int(r_whole.steps.max()) > cuts[-1]  # the receivers ran on after the last cut


def test_only_running_agents_of_an_untraced_episode_leave() -> None:
    cfg, genomes = evolved("neat-nc", 3, ["tanh"], ["sum"])
    maze = resolve_maze("smaze")
    nets = [make_net(g, cfg) for g in genomes[:4]]
    ep = Episode(Simulator(maze, 4, observe=("cells",)), nets, "cells", max_steps=5)
    ep.export(np.array([1]))
    with pytest.raises(ValueError, match="only running agents"):
        ep.export(np.array([1]))
    traced = Episode(Simulator(maze, 4, observe=("cells",)), nets, "cells", record=[0])
    assert not traced.can_export
    with pytest.raises(ValueError, match="untraced"):
        traced.export(np.array([0]))


def test_an_idle_worker_takes_running_robots_and_every_result_stays() -> None:
    """Two workers, one given robots that crash at once and one robots that drive the whole
    episode: the first takes half of the second's running robots (and the second, later, some
    back), and every genome's result is the one-worker result bit for bit."""
    from importlib import resources

    from neatnc_mj.algos.neat.evaluator import Evaluator

    _, genomes = evolved("neat-nc", 3, ["tanh", "relu", "sigmoid"], ["sum", "product"])
    path = str(resources.files("neatnc_mj") / "configs" / "neat-nc.ini")
    maze = resolve_maze("zigzag")
    phases = reset_phases(maze, 1)
    serial = Evaluator(maze, "neat-nc", path)(genomes, phases)
    by_length = np.argsort(serial.steps, kind="stable")
    short, long = by_length[:10], by_length[-10:]
    assert serial.steps[long].min() > 20 * serial.steps[short].max()  # the test's premise
    order = np.ravel(np.column_stack([short, long]))  # round robin: worker 0 short, 1 long
    ev = Evaluator(maze, "neat-nc", path, workers=2)
    try:
        got = ev([genomes[i] for i in order], phases)
    finally:
        ev.close(wait=True)
    want = rows(serial, order)
    mine = rows(got, np.arange(len(order)))
    for k in want:
        assert mine[k].tobytes() == want[k].tobytes(), k
    assert got.agent_steps == int(serial.steps[order].sum())
    (batch,) = ev.timeline
    assert sum(t.handed for t in batch.tasks) == sum(t.taken for t in batch.tasks) > 0
    assert sum(t.agent_steps for t in batch.tasks) == got.agent_steps  # each step stepped once


@pytest.mark.slow  # forks two workers and runs a population twice
def test_a_worker_that_fails_while_another_waits_fails_the_batch_at_once(monkeypatch) -> None:
    """The worker with the long episodes hands robots to the other, then raises; the other
    finishes them and would wait for more: the evaluation raises the error instead of waiting
    for ever (an alarm guards the test)."""
    import signal
    from importlib import resources

    from neatnc_mj.algos.neat.evaluator import Evaluator
    from neatnc_mj.physics.simulator import SimulationError

    _, genomes = evolved("neat-nc", 3, ["tanh", "relu", "sigmoid"], ["sum", "product"])
    path = str(resources.files("neatnc_mj") / "configs" / "neat-nc.ini")
    maze = resolve_maze("zigzag")
    phases = reset_phases(maze, 1)
    lengths = Evaluator(maze, "neat-nc", path)(genomes, phases).steps
    by_length = np.argsort(lengths, kind="stable")
    order = np.ravel(np.column_stack([by_length[:10], by_length[-10:]]))
    step = Simulator.step

    def failing(self, actions):  # forked into the workers: the long chunk (10 robots, not the
        if self.t == 300 and self.n_agents == 10:  # part it handed on) fails at step 300
            raise SimulationError("a test's divergence")
        return step(self, actions)

    monkeypatch.setattr(Simulator, "step", failing)

    def hung(signum: int, frame: object) -> None:
        raise TimeoutError("the evaluation waited for ever")

    alarm = signal.signal(signal.SIGALRM, hung)
    signal.alarm(60)
    ev = Evaluator(maze, "neat-nc", path, workers=2)
    try:
        with pytest.raises(SimulationError, match="a test's divergence"):
            ev([genomes[i] for i in order], phases)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, alarm)
        ev.close()
