"""Evolution in many mazes: fitness is the mean of single-maze episodes; exact resume; workers;
replay, render and evaluate of such a run; bad requests get one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos.neat.config import EvolveError
from neatnc_mj.algos.neat.evaluator import evaluate_genomes
from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.replay import replay
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.algos.neat.state import train_set
from neatnc_mj.cli.main import main
from neatnc_mj.core.io import read_signed_pickle

MULTI = RunSpec(
    "random:5@40", "neat-nc", 1, 6, 2, train_mazes="random:5@40:movers=1", mazes_per_generation=2
)


def test_fitness_is_the_mean_of_single_maze_episodes(tmp_path: Path) -> None:
    r = evolve(MULTI, tmp_path / "run", workers=1)
    stats = json.loads((tmp_path / "run" / "stats.json").read_text())
    assert len(stats[0]["mazes"]) == 2 and len(set(stats[0]["mazes"])) == 2
    by_name = {m.name: m for m in train_set(tmp_path / "run")}
    ckpt = read_signed_pickle(tmp_path / "run" / "checkpoint.pkl")
    genomes = list(ckpt["population"].population.values())  # the one generation, scored
    single = [
        evaluate_genomes(
            by_name[n],
            "neat-nc",
            str(tmp_path / "run" / "config.ini"),
            genomes,
            np.array(ph),
            options=MULTI.options,
        ).fitness
        for n, ph in zip(stats[0]["mazes"], stats[0]["phases"], strict=True)
    ]
    want = np.mean(single, axis=0)
    np.testing.assert_allclose([g.fitness for g in genomes], want, rtol=0, atol=1e-9)
    assert r["best_fitness"] == pytest.approx(max(want), abs=1e-9)
    assert r["winner_mazes"] == stats[0]["mazes"]
    again = replay(tmp_path / "run")
    assert again["fitness"] == pytest.approx(r["best_fitness"], abs=1e-9)
    assert [m["fitness"] for m in again["per_maze"]] == pytest.approx(
        [m["fitness"] for m in r["winner_per_maze"]], abs=1e-9
    )


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_resume_and_workers_change_nothing(tmp_path: Path) -> None:
    spec = RunSpec("set", "neat", 3, 6, 1, train_mazes="random:4@7,dynamic", mazes_per_generation=2)
    ref = evolve(spec, tmp_path / "ref", workers=2)

    def stop(p) -> None:  # noqa: ANN001
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(spec, tmp_path / "cut", workers=1, on_generation=stop)
    r = evolve(None, tmp_path / "cut", workers=1, resume=True)
    keep = ("best_fitness", "path_length", "success", "agent_steps", "winner_mazes")
    assert {k: r[k] for k in keep} == {k: ref[k] for k in keep}
    a, b = (json.loads((tmp_path / d / "stats.json").read_text()) for d in ("ref", "cut"))
    assert [(s["mazes"], s["best_fitness"]) for s in a] == [
        (s["mazes"], s["best_fitness"]) for s in b
    ]
    assert len({tuple(s["mazes"]) for s in a}) > 1  # the draw changes with the generation


def test_render_and_evaluate_a_multi_maze_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("mujoco")
    args = [
        "evolve",
        "--train-mazes",
        "random:3@60",
        "--mazes-per-generation",
        "2",
        "--generations",
        "1",
    ]
    assert (
        main([*args, "--pop", "4", "--workers", "1", "--out", str(tmp_path / "run"), "--quiet"])
        == 0
    )
    out = tmp_path / "e.json"
    assert main(["evaluate", str(tmp_path / "run"), "--mazes", "random@61", "--out", str(out)]) == 2
    assert "training set" in capsys.readouterr().err
    assert (
        main(
            [
                "evaluate",
                str(tmp_path / "run"),
                "--mazes",
                "random@63",
                "--phases",
                "1",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert json.loads(out.read_text())["overall"]["episodes"] == 1
    assert (
        main(["render", str(tmp_path / "run"), "--png", str(tmp_path / "map.png"), "--quiet"]) == 0
    )
    assert (tmp_path / "map-0.png").is_file() and (tmp_path / "map-1.png").is_file()


@pytest.mark.parametrize(
    ("extra", "says"),
    [
        (
            ["--train-mazes", "random:2@0", "--mazes-per-generation", "3"],
            "between 1 and the 2 mazes",
        ),
        (["--train-mazes", "random:2@0", "--mazes-per-generation", "0"], "between 1 and"),
        (["--mazes-per-generation", "2"], "needs --train-mazes"),
        (["--train-mazes", "random:2@0,moon"], "unknown maze 'moon'"),
    ],
)
def test_bad_multi_maze_requests(tmp_path: Path, capsys, extra: list[str], says: str) -> None:
    assert main(["evolve", *extra, "--out", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1 and not (tmp_path / "r").exists()
    with pytest.raises((EvolveError, ValueError)):
        evolve(RunSpec("x", mazes_per_generation=2), tmp_path / "r2")


@pytest.mark.slow  # starts a Ray instance (about 10 s here); CI runs the slow tests
def test_a_generation_over_ray_equals_the_local_run(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="the ray extra")
    spec = RunSpec(
        "set", "neat-nc", 2, 8, 4, train_mazes="random:3@7:movers=1", mazes_per_generation=2
    )
    local = evolve(spec, tmp_path / "local", workers=2)
    ray = evolve(spec, tmp_path / "ray", workers=3, backend="ray")
    for k in ("best_fitness", "winner", "final_best", "agent_steps"):
        assert ray[k] == local[k], k
    stats = [json.loads((tmp_path / d / "stats.json").read_text()) for d in ("local", "ray")]
    assert [g["best"] for g in stats[0]] == [g["best"] for g in stats[1]]
    with pytest.raises(EvolveError, match="--address is for --backend ray"):
        evolve(spec, tmp_path / "x", address="auto")
