"""The training stream (``evolve --train-stream``): fresh mazes every generation, drawn from a
distribution over families, reproducible and exactly resumable; and the route step limit."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos.neat.config import EvolveError
from neatnc_mj.algos.neat.evaluator import Evaluator
from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.replay import replay
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.task import limits
from neatnc_mj.world.maze import MazeError
from neatnc_mj.world.mazegen import generated, resolve_maze
from neatnc_mj.world.stream import DEFAULT, SEED_BASE, check_disjoint, parse_stream


def test_default_stream_draws_every_family_it_names_and_never_repeats() -> None:
    s = parse_stream("default")
    assert s.spec == parse_stream(DEFAULT).spec
    names, knobs = [], []
    for g in range(60):
        mazes = s.draw(7, g, 3)
        names += [m.name for m in mazes]
        for m in mazes:
            head, *parts = m.name.split(":")
            assert int(head.partition("@")[2]) >= SEED_BASE
            knobs.append(dict(p.split("=") for p in parts))
    assert len(set(names)) == len(names)  # never the same maze twice
    cols = {int(k.get("cols", 4)) for k in knobs}
    rows = {int(k.get("rows", 3)) for k in knobs}
    movers = {int(k.get("movers", 0)) for k in knobs}
    assert cols == {2, 3, 4, 5, 6} and rows == {2, 3, 4} and movers == {0, 1, 2, 3}
    speeds = [float(k["mover_speed"]) for k in knobs if "mover_speed" in k]
    assert min(speeds) >= 0.7 and max(speeds) <= 2.0 and len(set(speeds)) > 20
    assert {k.get("loops", "0") for k in knobs} == {"0", "0.15", "0.3"}
    # the same seed and generation draw the same mazes; another seed other knobs
    assert [m.name for m in s.draw(7, 5, 3)] == names[15:18]
    assert [m.name for m in s.draw(8, 5, 3)] != names[15:18]


def test_stream_spec_forms_and_movers_clipped_to_the_grid() -> None:
    s = parse_stream("cols=2:rows=2:movers=5|5:mover_speed=1")
    assert s.spec == "cols=2:rows=2:movers=5|5:mover_speed=1.0"
    m = s.draw(0, 0, 1)[0]
    assert len(m.movers) == 2  # a 2 x 2 grid holds 2 movers besides the start's and goal's cells
    assert parse_stream("default:movers=1").spec.endswith("movers=1:mover_speed=0.7-2.0")


@pytest.mark.parametrize(
    ("spec", "says"),
    [
        ("cols=2-7", "cols=7"),
        ("rows=5", "rows=5"),
        ("walls=3", "bad stream part"),
        ("cols=4-2", "low end"),
        ("cols=2.5", "whole number"),
        ("loops=0-1.5", "loops"),
        ("mover_speed=0|1", "mover_speed"),
    ],
)
def test_bad_stream_specs_are_refused(spec: str, says: str) -> None:
    with pytest.raises(MazeError, match=says):
        parse_stream(spec)


def test_a_validation_set_in_the_streams_seeds_is_refused() -> None:
    check_disjoint("random:20@500:movers=1,smaze")
    with pytest.raises(MazeError, match="1000000"):
        check_disjoint("random:2@999999")


STREAM = RunSpec(
    "stream", "neat-nc", 3, 6, 1, fitness="geodesic", mazes_per_generation=2,
    train_stream="cols=2:rows=2:movers=0-1",
)  # fmt: skip


def test_stream_run_resumes_exactly_and_replays(tmp_path: Path) -> None:
    ref = evolve(STREAM, tmp_path / "ref", workers=1)

    def stop(p) -> None:  # noqa: ANN001
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(STREAM, tmp_path / "cut", workers=2, on_generation=stop)
    r = evolve(None, tmp_path / "cut", workers=1, resume=True)
    keep = ("best_fitness", "path_length", "success", "agent_steps", "winner_mazes")
    assert {k: r[k] for k in keep} == {k: ref[k] for k in keep}
    stats = json.loads((tmp_path / "ref" / "stats.json").read_text())
    drawn = [n for s in stats for n in s["mazes"]]
    assert len(set(drawn)) == len(drawn) == 6  # 3 generations of 2 fresh mazes
    assert drawn == [
        m.name for g in range(3) for m in parse_stream(STREAM.train_stream).draw(1, g, 2)
    ]
    assert ref["train_stream"] == "cols=2:rows=2:movers=0-1"
    assert replay(tmp_path / "ref")["reproduces"]
    spec = json.loads((tmp_path / "ref" / "run.json").read_text())["spec"]
    assert spec["train_stream"] == "cols=2:rows=2:movers=0-1" and "step_limit" not in spec


@pytest.mark.parametrize(
    ("kw", "says"),
    [
        ({"train_mazes": "random:3@0"}, "replaces --train-mazes"),
        ({"train_stream": "cols=9"}, "--train-stream"),
        ({"validation_mazes": "random:2@1000005"}, "stream's range"),
        ({"step_limit": "fast"}, "--step-limit"),
        ({"curriculum_mazes": "random:3@0", "curriculum_generations": 1}, "curriculum"),
    ],
)
def test_bad_stream_runs_are_refused(tmp_path: Path, kw: dict, says: str) -> None:
    from dataclasses import replace

    with pytest.raises(EvolveError, match=says):
        evolve(replace(STREAM, **kw), tmp_path / "r")


def test_route_step_limit() -> None:
    """``--step-limit``: ``route`` (the default) is every episode's own limit, ``paper`` makes
    it 1,000 in every maze."""
    for name in ("smaze", "dynamic", "zigzag", "random@1000"):
        assert limits.max_steps_for(resolve_maze(name), "route") == 1000  # the paper's
    m = generated("random@5000:cols=6:rows=4:movers=1")
    assert limits.max_steps_for(m, None) == limits.step_limit(m)
    assert limits.max_steps_for(m, "paper") == 1000
    with pytest.raises(ValueError, match="--step-limit"):
        limits.max_steps_for(m, "forever")
    ev = Evaluator(m, "neat-nc", "unused.ini", 1, RunSpec("x", step_limit="paper").options)
    opts = ev._options((m, np.zeros(1)))
    assert opts["max_steps"] == 1000 and "step_limit" not in opts
    assert "max_steps" not in Evaluator(m, "neat-nc", "unused.ini")._options((m, None))
    assert "step_limit" not in RunSpec("x").stored()  # the default, as before the option
