"""The committed run folders still replay and evaluate as they did when they were made, in the
package's new layout: the grid's runs (``docs/experiment``) re-simulate to their stored fitness,
and the generalisation runs (``docs/generalization``) score their recorded held-out episodes.

Two runs per algorithm and maze by default (the first and the last that keep their winner's
files); every other grid run with ``-m slow``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from neatnc_mj.algos import get, load_run
from neatnc_mj.algos.neat.netjson import load_net
from neatnc_mj.runs.folder import RunInfo
from neatnc_mj.runs.runjson import read_run_json
from neatnc_mj.studies.evaluate import evaluate_run
from neatnc_mj.world.mazegen import maze_set

DOCS = Path(__file__).resolve().parent.parent / "docs"
GRID = sorted(
    r
    for r in (DOCS / "experiment/results/runs").iterdir()
    if not r.name.startswith("ppo") or (r / "model.zip").is_file()  # a few PPO runs keep one
)
GROUPS = sorted({r.name.rsplit("-s", 1)[0] for r in GRID})
SAMPLE = [[r for r in GRID if r.name.rsplit("-s", 1)[0] == g][i] for g in GROUPS for i in (0, -1)]
GENERAL = [DOCS / "generalization/results" / n for n in ("neat-nc-geo-a1-s0", "neat-nc-geo-k6-s3")]


CROSS_CPU_RTOL = 2e-3
"""How far a grid winner's re-simulated fitness may move on another CPU: the grid was run on a
machine with AVX-512, where numpy picks other SIMD code; on this project's machine 174 of 180
winners reproduce within 1e-6 and the other 6 move by at most 0.12% (``neat-nc-dynamic-s9``),
with the same success (``scripts/replay_check.py --seeds all``)."""


def replays(run: Path) -> None:
    info = load_run(run)
    r = get(info.spec["algo"]).driver.replay(info)
    assert abs(r.got - r.want) <= max(1e-6, CROSS_CPU_RTOL * abs(r.want)), (r.got, r.want)


@pytest.mark.parametrize("run", SAMPLE, ids=lambda p: p.name)
def test_a_grid_run_replays_its_stored_fitness(run: Path) -> None:
    replays(run)


@pytest.mark.slow
@pytest.mark.parametrize("run", [r for r in GRID if r not in SAMPLE], ids=lambda p: p.name)
def test_every_grid_run_replays_its_stored_fitness(run: Path) -> None:
    replays(run)


@pytest.mark.parametrize("run", GENERAL, ids=lambda p: p.name)
def test_a_generalisation_run_scores_its_recorded_held_out_episodes(run: Path) -> None:
    """Its winner (from winner.json) in the first held-out mazes of its record, episode for
    episode (these folders hold the records, not the training files a replay needs)."""
    recorded = json.loads((run / "eval-held.json").read_text())
    algo, spec, _ = read_run_json(run)
    net, _ = load_net(run / "winner.json")
    info = RunInfo(run, {**spec, "algo": algo}, None, {"net": net})
    mazes = maze_set("random:100@1000:movers=1")[:3]
    assert [m.name for m in mazes] == [r["maze"] for r in recorded["per_maze"][:3]]
    got = evaluate_run(info, mazes, phases=recorded["phases"], seed=recorded["seed"])
    for g, want in zip(got["per_maze"], recorded["per_maze"][:3], strict=True):
        assert [e["fitness"] for e in g["runs"]] == [e["fitness"] for e in want["runs"]]
        assert [e["success"] for e in g["runs"]] == [e["success"] for e in want["runs"]]
