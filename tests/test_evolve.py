"""Evolution in physics: reproducible, worker-independent, resumable, improving, and strict."""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path

import mujoco
import pytest

from neatnc_mj.algos.neat.config import EvolveError, load_config, make_net
from neatnc_mj.algos.neat.evolve import Progress, evolve
from neatnc_mj.algos.neat.replay import replay
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.cli.main import main

TINY = RunSpec(maze="smaze", algo="neat-nc", generations=2, pop=6, seed=3)


def comparable(run: Path) -> dict:
    result = json.loads((run / "result.json").read_text())
    result.pop("wall_time_s")
    stats = json.loads((run / "stats.json").read_text())
    for s in stats:
        s.pop("wall_time_s")
    winner = pickle.loads((run / "winner.pkl").read_bytes())
    genome = winner.pop("genome")
    conns = sorted((k, c.weight, c.enabled) for k, c in genome.connections.items())
    nodes = sorted((k, n.bias, n.activation) for k, n in genome.nodes.items())
    return {"result": result, "stats": stats, "winner": winner, "genome": (conns, nodes)}


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_same_seed_same_run_with_1_or_2_workers(tmp_path: Path) -> None:
    a = evolve(TINY, tmp_path / "a", workers=1)
    evolve(TINY, tmp_path / "b", workers=1)
    seen: list[Progress] = []
    evolve(TINY, tmp_path / "c", workers=2, on_generation=seen.append)
    assert comparable(tmp_path / "a") == comparable(tmp_path / "b") == comparable(tmp_path / "c")
    # the evaluator's timeline: each generation's chunks, in two worker processes, hold the
    # whole population and its agent-steps, inside the main process's wait, inside the generation
    timed = [p for p in seen if p.timing is not None]
    assert [p.generation for p in timed] == [1, 2]
    for p in timed:
        (ev,) = p.timing.evaluations
        assert p.timing.start <= ev.start <= ev.end <= p.timing.end
        assert len({t.pid for t in ev.tasks}) == 2 and os.getpid() not in {t.pid for t in ev.tasks}
        assert sum(t.genomes for t in ev.tasks) == TINY.pop
        assert sum(t.agent_steps for t in ev.tasks) == p.stats["agent_steps"]
        assert all(ev.start <= t.start <= t.end <= ev.end for t in ev.tasks)
    assert a["generations"] == 2 and a["agent_steps"] > 0
    for key in ("best_fitness", "path_length", "success", "wall_time_s", "seed", "versions"):
        assert key in a
    other = evolve(RunSpec("smaze", "neat-nc", 2, 6, seed=4), tmp_path / "d", workers=1)
    assert other["best_fitness"] != a["best_fitness"]
    # the winner replays to the same fitness in the same world
    assert replay(tmp_path / "a")["fitness"] == pytest.approx(a["best_fitness"], abs=1e-9)
    assert (tmp_path / "a" / "winner.json").is_file()
    assert (tmp_path / "a" / "config.ini").read_text().startswith("# NEAT-NC")


def test_interrupted_and_resumed_run_ends_identical(tmp_path: Path) -> None:
    spec = RunSpec(maze="dynamic", algo="neat", generations=3, pop=6, seed=5)
    evolve(spec, tmp_path / "whole", workers=1)

    def stop_after_first(p: Progress) -> None:
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(spec, tmp_path / "cut", workers=1, on_generation=stop_after_first)
    assert not (tmp_path / "cut" / "result.json").exists()
    assert len(json.loads((tmp_path / "cut" / "stats.json").read_text())) == 1
    evolve(None, tmp_path / "cut", workers=1, resume=True)
    assert comparable(tmp_path / "whole") == comparable(tmp_path / "cut")


def test_a_short_evolution_improves_fitness(tmp_path: Path) -> None:
    evolve(RunSpec("smaze", "neat-nc", generations=4, pop=12, seed=1), tmp_path / "r", workers=2)
    stats = json.loads((tmp_path / "r" / "stats.json").read_text())
    best = [s["best_fitness"] for s in stats]
    # no movers in the S maze, so an elite scores the same again: best never drops
    assert all(b >= a for a, b in zip(best, best[1:], strict=False))
    assert best[-1] > best[0]


def test_shipped_configs_hold_the_paper_values() -> None:
    nc = load_config("neat-nc")
    g = nc.genome_config
    assert (nc.pop_size, nc.fitness_threshold) == (50, 10000)
    assert (g.num_inputs, g.num_outputs, g.num_hidden, g.feed_forward) == (21, 2, 0, False)
    assert g.initial_connection == "partial_direct" and g.connection_fraction == 0.5
    assert (g.conn_add_prob, g.conn_delete_prob, g.node_add_prob, g.node_delete_prob) == (
        0.5,
        0.2,
        0.2,
        0.2,
    )
    assert nc.reproduction_config.elitism == 4
    assert nc.stagnation_config.max_stagnation == 20
    assert nc.stagnation_config.species_elitism == 2
    assert nc.species_set_config.compatibility_threshold == 3.0
    v = load_config("neat")
    assert (v.genome_config.num_inputs, v.genome_config.feed_forward) == (8, True)
    assert v.reproduction_config.elitism == 3
    assert (v.genome_config.conn_delete_prob, v.genome_config.node_delete_prob) == (0.3, 0.1)


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(args)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err[-1] if err else ""


def test_bad_inputs_get_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "run")
    code, msg = run_cli(["evolve", "--maze", "moon", "--out", out], capsys)
    assert code == 2 and "unknown maze 'moon'" in msg
    code, msg = run_cli(["evolve", "--algo", "ppo", "--out", out], capsys)
    assert code == 2 and "'ppo' does not work here (neatnc train-ppo is its way)" in msg
    bad = tmp_path / "bad.ini"
    bad.write_text("[NEAT]\npop_size = lots\n")
    code, msg = run_cli(["evolve", "--config", str(bad), "--out", out], capsys)
    assert code == 2 and "rejected by neat-python" in msg
    code, msg = run_cli(["evolve", "--config", str(tmp_path / "none.ini"), "--out", out], capsys)
    assert code == 2 and "does not exist" in msg
    eight = tmp_path / "eight.ini"
    eight.write_text(load_config_text("neat"))
    code, msg = run_cli(
        ["evolve", "--algo", "neat-nc", "--config", str(eight), "--out", out], capsys
    )
    assert code == 2 and "num_inputs = 8" in msg and "set num_inputs = 21" in msg
    code, msg = run_cli(["evolve", "--pop", "1", "--out", out], capsys)
    assert code == 2 and "--pop" in msg
    assert not Path(out).exists()  # nothing half-written
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    code, msg = run_cli(["evolve", "--out", str(tmp_path / "other")], capsys)
    assert code == 2 and "already holds files" in msg
    code, msg = run_cli(["evolve", "--resume", str(tmp_path / "other")], capsys)
    assert code == 2 and "no run to resume" in msg
    code, msg = run_cli(["replay", str(tmp_path / "nothing")], capsys)
    assert code == 2 and "not a finished run" in msg
    with pytest.raises(EvolveError, match="--workers must be at least 1"):
        evolve(RunSpec("smaze"), tmp_path / "w0", workers=0)
    assert not (tmp_path / "w0").exists()
    with pytest.raises(EvolveError, match="--generations"):
        evolve(RunSpec("smaze", generations=0), tmp_path / "g0")


def load_config_text(algo: str) -> str:
    from neatnc_mj.algos.neat.config import default_config_path

    return default_config_path(algo).read_text()


def test_cli_evolve_and_replay(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    code = main(
        ["evolve", "--generations", "1", "--pop", "4", "--seed", "2", "--out", str(out), "--quiet"]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "best      fitness" in text and str(out) in text
    assert main(["replay", str(out)]) == 0
    text = capsys.readouterr().out
    assert "winner of generation 0" in text and "reproduces the stored fitness" in text
    # a tampered winner.json, and a run recorded with another MuJoCo: replay says both
    w = json.loads((out / "winner.json").read_text())
    w["metadata"]["fitness"] += 1.0
    (out / "winner.json").write_text(json.dumps(w))
    run = json.loads((out / "run.json").read_text())
    run["versions"]["mujoco"] = "0.9.9"
    (out / "run.json").write_text(json.dumps(run))
    assert main(["replay", str(out)]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert last.startswith("does not reproduce the stored fitness")
    assert f"mujoco 0.9.9 -> {mujoco.__version__}" in last


def test_recorded_phases_are_the_seeded_ones(tmp_path: Path) -> None:
    from neatnc_mj.algos.neat.state import generation_phases

    evolve(RunSpec("zigzag", "neat", generations=2, pop=4, seed=9), tmp_path / "r", workers=1)
    stats = json.loads((tmp_path / "r" / "stats.json").read_text())
    for s in stats:
        assert s["phases"] == generation_phases(9, 2, s["generation"]).tolist()


def _config_with(tmp_path: Path, **values: str) -> Path:
    """The shipped NEAT-NC config with some [NEAT] / [DefaultStagnation] values replaced."""
    import re

    from neatnc_mj.algos.neat.config import default_config_path

    text = default_config_path("neat-nc").read_text()
    for key, value in values.items():
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        assert n == 1, key
    path = tmp_path / "cfg.ini"
    path.write_text(text)
    return path


def test_fitness_criterion_and_no_fitness_termination_mean_what_neat_python_says(tmp_path):
    spec = RunSpec("smaze", "neat-nc", generations=3, pop=6, seed=1)
    # no_fitness_termination: a threshold every genome passes, and the run goes to its budget
    cfg = _config_with(tmp_path, fitness_threshold="-1000", no_fitness_termination="True")
    r = evolve(spec, tmp_path / "none", config=cfg, workers=1)
    assert r["generations"] == 3 and not r["solved"]
    g0 = json.loads((tmp_path / "none" / "stats.json").read_text())[0]
    assert g0["best_fitness"] > g0["mean_fitness"]
    # a threshold between generation 0's mean and best: max stops there, mean does not (the
    # same seed evolves the same generation 0 whatever the criterion)
    between = str((g0["best_fitness"] + g0["mean_fitness"]) / 2)
    cfg = _config_with(tmp_path, fitness_threshold=between, fitness_criterion="max")
    r = evolve(spec, tmp_path / "max", config=cfg, workers=1)
    assert r["generations"] == 1 and r["solved"]
    cfg = _config_with(tmp_path, fitness_threshold=between, fitness_criterion="mean")
    r = evolve(spec, tmp_path / "mean", config=cfg, workers=1)
    m0 = json.loads((tmp_path / "mean" / "stats.json").read_text())[0]
    assert (m0["best_fitness"], m0["mean_fitness"]) == (g0["best_fitness"], g0["mean_fitness"])
    assert r["generations"] > 1


def test_reset_on_extinction_means_what_neat_python_says(tmp_path):
    spec = RunSpec("smaze", "neat-nc", generations=4, pop=6, seed=2)
    # every species stagnant after one generation and none protected: complete extinction
    extinct = {"max_stagnation": "1", "species_elitism": "0"}
    cfg = _config_with(tmp_path, reset_on_extinction="False", **extinct)
    with pytest.raises(EvolveError, match="complete extinction"):
        evolve(spec, tmp_path / "dies", config=cfg, workers=1)
    cfg = _config_with(tmp_path, reset_on_extinction="True", **extinct)
    r = evolve(spec, tmp_path / "reset", config=cfg, workers=1)
    assert r["generations"] == 4


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("checkpoint.pkl", b"\x80\x04garbage", "checkpoint.pkl is not signed"),
        ("checkpoint.pkl", None, "checkpoint.pkl does not match its signature"),  # truncated
        ("run.json", b'{"spec": {"maze": "smaze", ', "run.json is unreadable"),
        ("run.json", b'{"nothing": 1}', "run.json does not describe a run"),
        ("maze.json", b"", "maze.json is unreadable"),
    ],
)
def test_a_corrupt_run_file_is_one_clear_line(tmp_path, capsys, name, content, message):
    from neatnc_mj.cli.main import main

    out = tmp_path / "r"

    def stop(p: Progress) -> None:
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(RunSpec("smaze", "neat-nc", 3, 4, seed=0), out, workers=1, on_generation=stop)
    f = out / name
    f.write_bytes(content if content is not None else f.read_bytes()[: f.stat().st_size // 2])
    assert main(["evolve", "--resume", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and str(f) in err[0]


def test_networks_from_winner_json_compute_exactly_what_neat_python_built() -> None:
    """The JSON export rebuilt (no unpickling) gives bit-identical outputs, feed-forward and
    recurrent, over many mutated genomes and input sequences."""
    import neat
    import numpy as np
    from neat.export import export_network_json

    from neatnc_mj.algos.neat.netjson import net_from_json

    rng = np.random.default_rng(0)
    for algo in ("neat-nc", "neat"):
        cfg = load_config(algo, pop=12)
        pop = neat.Population(cfg, seed=3)
        for g in pop.population.values():
            for _ in range(rng.integers(1, 8)):
                g.mutate(cfg.genome_config)
            net = make_net(g, cfg)
            twin = net_from_json(json.loads(export_network_json(net)))
            for _ in range(15):  # a sequence: recurrent state must stay equal too
                x = rng.uniform(-1, 1, cfg.genome_config.num_inputs).tolist()
                assert net.activate(x) == twin.activate(x)


def test_replay_needs_no_pickle(tmp_path: Path) -> None:
    out = tmp_path / "r"
    r = evolve(RunSpec("zigzag", "neat-nc", 2, 6, seed=4), out, workers=1)
    for p in out.glob("*.pkl"):
        p.unlink()
    again = replay(out)
    assert again["fitness"] == r["best_fitness"] and again["success"] == r["success"]


@pytest.mark.slow  # forks 302 workers
def test_workers_end_under_the_cli_sigterm_handler() -> None:
    """Forked under ``neatnc``'s SIGTERM handler, the workers still end when the pool is
    terminated at once (an error right after the start) or closed after work; a hang here
    fails by the alarm instead of blocking the suite. (Before the pool forked its workers with
    SIGTERM at its default, about 1 pool in 60-90 made and terminated at once hung.)"""
    import signal
    from importlib import resources

    from neatnc_mj.algos.neat.evaluator import Evaluator
    from neatnc_mj.core import signals
    from neatnc_mj.world.mazegen import resolve_maze

    cfg = str(resources.files("neatnc_mj") / "configs" / "neat-nc.ini")

    def hung(signum: int, frame: object) -> None:  # not an OSError: Popen.poll swallows those
        raise AssertionError("a worker pool did not end")

    before = signal.signal(signal.SIGTERM, signals.interrupt)
    alarm = signal.signal(signal.SIGALRM, hung)
    signal.alarm(120)
    try:
        for _ in range(150):
            Evaluator(resolve_maze("smaze"), "neat-nc", cfg, workers=2).close()
        ev = Evaluator(resolve_maze("smaze"), "neat-nc", cfg, workers=2)
        assert ev._pool.map(abs, [1, -2]) == [1, 2]  # the pool works
        ev.close(wait=True)
        assert ev._pool is None
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, alarm)
        signal.signal(signal.SIGTERM, before)
