"""``--curriculum-mazes``: the first generations draw their mazes from the curriculum set, the
rest from the training set; the winner replays wherever it came from; its mazes count as
trained in; bad requests get one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.replay import replay
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.cli.main import main
from neatnc_mj.world.mazegen import set_names

SPEC = RunSpec(
    "random:3@40",
    "neat-nc",
    3,
    12,
    5,
    train_mazes="random:3@40:movers=1",
    mazes_per_generation=2,
    curriculum_mazes="random:3@70:cols=2:rows=2",
    curriculum_generations=2,
)


def test_a_curriculum_comes_first_then_the_training_set(tmp_path: Path) -> None:
    run = tmp_path / "run"
    r = evolve(SPEC, run, workers=1)
    stats = json.loads((run / "stats.json").read_text())
    cur, train = set(set_names(SPEC.curriculum_mazes)), set(set_names(SPEC.train_mazes))
    assert [set(g["mazes"]) <= cur for g in stats] == [True, True, False]
    assert set(stats[2]["mazes"]) <= train
    assert r["curriculum_generations"] == 2
    assert replay(run)["fitness"] == pytest.approx(r["best_fitness"], abs=1e-9)
    rec = tmp_path / "e.json"
    argv = ["evaluate", str(run), "--mazes", "random@71:cols=2:rows=2", "--out", str(rec)]
    assert main(argv) == 2  # a curriculum maze was trained in: refused
    assert not rec.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--curriculum-mazes", "random:2@70"], "must be between 1 and --generations - 1"),
        (["--curriculum-generations", "1"], "--curriculum-mazes needs --train-mazes"),
        (
            ["--curriculum-mazes", "random:1@70", "--curriculum-generations", "1"],
            "more than the 1 mazes of --curriculum-mazes",
        ),
    ],
)
def test_bad_curricula_get_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    base = ["evolve", "--train-mazes", "random:3@40", "--mazes-per-generation", "2"]
    base += ["--generations", "2", "--pop", "4", "--out", str(tmp_path / "r"), "--quiet"]
    assert main([*base, *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()
