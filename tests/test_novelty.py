"""Novelty search's parts against hand-computed cases."""

from __future__ import annotations

import numpy as np

from neatnc_mj.algos.neat import novelty as nv
from neatnc_mj.task import arena


def test_cells_cover_the_arena_and_clip_at_its_edges() -> None:
    assert arena.grid_shape((8.0, 6.0)) == (8, 6)
    assert arena.grid_shape((8.5, 6.0)) == (9, 6)
    xy = np.array([[0.1, 0.1], [7.99, 5.99], [3.5, 2.2], [-0.3, 9.0]])
    np.testing.assert_array_equal(arena.cell_index(xy, (8.0, 6.0)), [0, 47, 19, 40])


def test_novelty_is_the_mean_distance_to_the_nearest_others() -> None:
    b = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    # k = 1: the nearest other; k = 2: both others
    np.testing.assert_allclose(nv.novelty(b, np.zeros((0, 2)), k=1), [3.0, 3.0, 4.0])
    np.testing.assert_allclose(nv.novelty(b, np.zeros((0, 2)), k=2), [3.5, 4.0, 4.5])
    archive = np.array([[0.0, 1.0]])  # a past behaviour next to the first
    np.testing.assert_allclose(nv.novelty(b, archive, k=1), [1.0, 3.0, 3.0])
    assert nv.novelty(b[:1], np.zeros((0, 2))).tolist() == [0.0]  # alone: nothing to differ from


def test_behaviour_joins_ends_and_passed_cells_and_the_archive_keeps_the_most_novel() -> None:
    ends = [np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[5.0, 6.0], [7.0, 8.0]])]
    passed = [np.array([[1, 0], [0, 1]], dtype=bool), np.array([[1, 1], [0, 0]], dtype=bool)]
    b = nv.behaviour(ends, passed)
    np.testing.assert_array_equal(b[0], [1, 2, 1, 0, 5, 6, 1, 1])
    np.testing.assert_array_equal(b[1], [3, 4, 0, 1, 7, 8, 0, 0])
    scores = np.array([0.5, 2.0, 2.0, 0.1])
    four = np.arange(8.0).reshape(4, 2)
    grown = nv.grow_archive(np.zeros((0, 2)), four, scores)
    np.testing.assert_array_equal(grown, four[[1, 2]])  # the two most novel, the first of equals
    np.testing.assert_array_equal(nv.grow_archive(grown, four, scores)[2:], four[[1, 2]])


def test_a_novelty_run_breeds_for_novelty_keeps_the_fitness_winner_and_resumes_exactly(
    tmp_path,  # noqa: ANN001
) -> None:
    """``evolve --novelty``: each generation's novelty is recorded and its archive grows by
    ``ARCHIVE_PER_GENERATION``; the winner is the best by fitness (its replay reproduces it);
    an interrupted run resumed equals one run through; without it the run is unchanged."""
    import json

    import pytest

    from neatnc_mj.algos.neat.evolve import evolve
    from neatnc_mj.algos.neat.replay import replay
    from neatnc_mj.algos.neat.spec import RunSpec

    spec = RunSpec(
        "random:2@40", "neat-nc", 3, 8, 1, train_mazes="random:2@40:movers=1", novelty=True
    )
    ref = evolve(spec, tmp_path / "ref", workers=1)
    stats = json.loads((tmp_path / "ref" / "stats.json").read_text())
    assert [g["novelty"]["archive"] for g in stats] == [2, 4, 6]
    assert all(g["novelty"]["max"] >= g["novelty"]["mean"] > 0 for g in stats)
    assert ref["best_fitness"] == max(g["best_fitness"] for g in stats)
    assert replay(tmp_path / "ref")["reproduces"]

    def stop(p) -> None:  # noqa: ANN001
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(spec, tmp_path / "cut", workers=1, on_generation=stop)
    again = evolve(None, tmp_path / "cut", workers=1, resume=True)
    for k in ("best_fitness", "winner", "agent_steps"):
        assert again[k] == ref[k]
    cut = json.loads((tmp_path / "cut" / "stats.json").read_text())
    assert [g["novelty"] for g in cut] == [g["novelty"] for g in stats]

    plain = evolve(RunSpec("random:2@40", "neat-nc", 3, 8, 1, train_mazes=spec.train_mazes),
                   tmp_path / "plain", workers=1)  # fmt: skip
    assert plain["best_fitness"] != ref["best_fitness"] or plain["winner"] != ref["winner"]
