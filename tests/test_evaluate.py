"""neatnc evaluate: held-out mazes only, the same episodes as a direct replay, honest totals."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos.neat.evaluator import evaluate_nets
from neatnc_mj.algos.neat.replay import load_winner
from neatnc_mj.cli.main import main
from neatnc_mj.envs import MazeEnv
from neatnc_mj.studies.evaluate import episode_phases, success_interval
from neatnc_mj.world.mazegen import Knobs, generate, maze_set

RUN = Path(__file__).parent.parent / "docs/experiment/results/runs/neat-nc-smaze-s0"


def test_episode_phases_are_the_envs() -> None:
    maze = generate(3, Knobs(movers=2))
    env = MazeEnv(maze)
    for s in (0, 7, 123):
        env.reset(seed=s)
        np.testing.assert_array_equal(env.phases, episode_phases(maze, s))
    env.close()


def test_evaluate_a_neat_winner(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, png = tmp_path / "eval.json", tmp_path / "eval.png"
    args = ["evaluate", str(RUN), "--mazes", "random:2@1000,dynamic", "--phases", "2"]
    assert main([*args, "--seed", "5", "--out", str(out), "--png", str(png), "--quiet"]) == 0
    rec = json.loads(out.read_text())
    assert [m["maze"] for m in rec["per_maze"]] == ["random@1000", "random@1001", "dynamic"]
    # every episode is what a direct replay of the winner with those movers gives
    w = load_winner(RUN)
    spec = json.loads((RUN / "run.json").read_text())["spec"]
    options = {"cells": spec["cells"], "radar_range": spec["radar_range"]}
    for maze, m in zip(maze_set("random:2@1000,dynamic"), rec["per_maze"], strict=True):
        for ep in m["runs"]:
            ph = episode_phases(maze, ep["seed"])
            got = evaluate_nets(maze, "neat-nc", [w["net"]], ph, options=options).summary(0)
            w = load_winner(RUN)  # a fresh network for the next episode
            assert (got["fitness"], got["success"]) == (ep["fitness"], ep["success"])
        assert [e["seed"] for e in m["runs"]] == [5, 6]
    o = rec["overall"]
    assert o["episodes"] == 6 and o["successes"] == sum(m["successes"] for m in rec["per_maze"])
    assert o["ci95"][0] <= o["success_rate"] <= o["ci95"][1]
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "overall" in capsys.readouterr().out


def test_training_mazes_and_bad_options_are_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "e.json"
    assert main(["evaluate", str(RUN), "--mazes", "zigzag,smaze", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "smaze: in the run's training set" in err and len(err.splitlines()) == 1
    assert (
        main(["evaluate", str(RUN), "--mazes", "random@1", "--phases", "0", "--out", str(out)]) == 2
    )
    assert main(["evaluate", str(RUN), "--mazes", "random:x@1", "--out", str(out)]) == 2
    assert main(["evaluate", str(tmp_path), "--mazes", "random@1", "--out", str(out)]) == 2
    assert not out.exists()


def test_clopper_pearson() -> None:
    lo, hi = success_interval(8, 10)  # textbook values
    assert (round(lo, 4), round(hi, 4)) == (0.4439, 0.9748)
    assert success_interval(0, 5)[0] == 0.0 and success_interval(5, 5)[1] == 1.0


def test_evaluate_a_ppo_policy(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from neatnc_mj.algos.ppo.policy import load_model, run_policy
    from neatnc_mj.algos.ppo.spec import PPOSpec
    from neatnc_mj.algos.ppo.train import train_ppo

    train_ppo(PPOSpec("smaze", steps=256, n_steps=256, seed=2), tmp_path / "ppo")
    out = tmp_path / "e.json"
    assert (
        main(
            [
                "evaluate",
                str(tmp_path / "ppo"),
                "--mazes",
                "random@9:movers=1",
                "--phases",
                "2",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    rec = json.loads(out.read_text())
    model = load_model(tmp_path / "ppo")
    for ep in rec["per_maze"][0]["runs"]:
        direct = run_policy(
            model,
            generate(9, Knobs(movers=1)),
            "radar",
            ep["seed"],
            sensing={"cells": "spine", "radar_range": 1.0},
        )
        assert direct["fitness"] == ep["fitness"]
