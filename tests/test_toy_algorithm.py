"""A toy algorithm registered from here, with a family and a driver of its own, works with
``evaluate``, ``benchmark``, ``experiment``, ``report`` and ``render`` without touching another
module: the commands ask the registry's drivers, never a family's name."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos import registry
from neatnc_mj.algos.classical.driver import ClassicalDriver
from neatnc_mj.cli.main import main
from neatnc_mj.task.episode import evaluate
from neatnc_mj.world.maze import reset_phases
from neatnc_mj.world.mazegen import maze_set

NAME = "toy-circler"


class Circler:
    """Drives a wide left-hand circle, whatever it senses."""

    def activate(self, inputs: list[float]) -> tuple[float, float]:
        return 0.3, 0.5


class ToyDriver(ClassicalDriver):
    """A family of its own that needs no training (it keeps the classical folder layout)."""

    family = "toy"
    how = "no training (a test's toy)"


@pytest.fixture
def toy() -> Iterator[registry.Algorithm]:
    algo = registry.register(
        registry.Algorithm(
            NAME, "Toy circler", "toy", "cells", "a left-hand circle, blind",
            controller=Circler, custom_driver=ToyDriver(),
        )
    )  # fmt: skip
    yield algo
    registry.unregister(NAME)


def test_the_toy_is_one_entry_and_leaves_again(toy: registry.Algorithm) -> None:
    assert registry.get(NAME).driver.family == "toy"
    assert NAME in registry.names(trains=False) and "toy" in registry.families()
    with pytest.raises(registry.AlgorithmError, match="registered already"):
        registry.register(toy)
    with pytest.raises(registry.AlgorithmError, match="has no driver"):
        registry.register(registry.Algorithm("x", "x", "nobody", "cells", "no driver"))
    registry.unregister(NAME)
    assert NAME not in registry.names()
    registry.register(toy)


def test_evaluate_drives_the_toys_own_controller(toy: registry.Algorithm, tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    args = ["evaluate", "--algo", NAME, "--mazes", "random:2@1000", "--phases", "1"]
    assert main([*args, "--out", str(out), "--quiet"]) == 0
    record = json.loads(out.read_text())
    assert record["algo"] == NAME and record["overall"]["episodes"] == 2
    for maze, row in zip(maze_set("random:2@1000"), record["per_maze"], strict=True):
        direct = evaluate(maze, [Circler()], "cells", reset_phases(maze, 0))
        assert row["runs"][0]["fitness"] == pytest.approx(float(direct.fitness[0]), abs=0)
        assert row["runs"][0]["steps"] == int(direct.steps[0])


def test_a_sweep_of_the_toy_reports_and_renders(toy: registry.Algorithm, tmp_path: Path) -> None:
    res = tmp_path / "res"
    args = ["experiment", "--mazes", "smaze", "--algos", NAME, "--runs", "2", "--quiet"]
    assert main([*args, "--out", str(res)]) == 0
    rows = sorted((res / "rows").glob("*.json"))
    assert len(rows) == 2
    row = json.loads(rows[0].read_text())
    assert row["algo"] == NAME and np.isfinite(row["fitness"])
    assert main(["report", str(res), "--quiet"]) == 0
    assert "Toy circler" in (res / "report.md").read_text()
    run = res / "runs" / row["key"]
    png = tmp_path / "map.png"
    assert main(["render", str(run), "--out", str(png), "--quiet"]) == 0
    assert png.stat().st_size > 1000


def test_the_benchmark_runs_the_toy_beside_a_built_in(
    toy: registry.Algorithm, tmp_path: Path
) -> None:
    out = tmp_path / "bench.json"
    args = ["benchmark", "--algo", NAME, "--algo", "wall-follower", "--suite", "quick"]
    assert main([*args, "--families", "default", "--out", str(out), "--quiet"]) == 0
    record = json.loads(out.read_text())
    text = json.dumps(record)
    assert NAME in text and "wall-follower" in text
    assert NAME in (tmp_path / "bench.md").read_text() and (tmp_path / "bench.png").is_file()
