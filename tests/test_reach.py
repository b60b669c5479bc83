"""Border cells whose reach scales with the nearest wall (``--cells spine:reach=auto``)."""

from __future__ import annotations

import numpy as np
import pytest

from neatnc_mj.physics.sensing import cells as cells_mod
from neatnc_mj.physics.sensing.border import canonical_cells, parse_cells
from neatnc_mj.physics.sensing.occupancy import Occupancy
from neatnc_mj.physics.sensing.reach import auto_reach
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.task.episode import evaluate
from neatnc_mj.world.maze import reset_phases
from neatnc_mj.world.mazegen import generated


def test_reach_follows_the_nearest_wall_clipped_and_rounded() -> None:
    assert auto_reach(np.array([0.1, 0.5, 0.55, 0.9, 3.0])).tolist() == [0.5, 1.0, 1.0, 1.75, 2.0]


def test_auto_cells_are_the_spine_cells_at_each_agents_reach() -> None:
    maze = generated("random@1000:cols=2:rows=2:movers=1")  # wide halls: walls 1.9 m away
    with Simulator(maze, 1, cells="spine") as sim:
        model = sim.border
    with Simulator(maze, 1, cells="spine:reach=auto") as sim:
        auto = sim.border
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(0.5, 7.5, 200), rng.uniform(0.5, 5.5, 200),
                             rng.uniform(-np.pi, np.pi, 200)])  # fmt: skip
    movers = np.array([[4.0, 3.0]])
    got = auto.border(poses, movers)
    from neatnc_mj.physics.sensing.occupancy import box_distance

    reach = auto_reach(box_distance(poses[:, :2], model._occ.boxes).min(1))
    for r in np.unique(reach):
        g = reach == r
        want = Occupancy(model._occ.boxes, float(r)).points_border(poses[g], movers)
        assert np.array_equal(got[g], want)
    fixed = model.border(poses, movers)
    far = reach > 1.0
    assert got[far].sum() > fixed[far].sum()  # farther walls now fill cells
    assert not np.array_equal(got, fixed)


def test_the_default_cells_are_unchanged_and_auto_drives_an_episode() -> None:
    assert canonical_cells("spine:reach=fixed") == "spine"
    assert parse_cells("spine").reach == "fixed"
    maze = generated("random@1000:cols=2:rows=3:movers=1")
    ph = reset_phases(maze, 0)

    class Turn:
        def __init__(self) -> None:
            self.seen: list[list[float]] = []

        def activate(self, inputs):  # noqa: ANN001, ANN201
            self.seen.append(list(inputs))
            return [0.2, 0.6]

    a, b = Turn(), Turn()
    evaluate(maze, [a], "cells", ph, max_steps=60, cells="spine")
    evaluate(maze, [b], "cells", ph, max_steps=60, cells="spine:reach=auto")
    sa, sb = np.array(a.seen), np.array(b.seen)
    assert sa.shape == sb.shape == (60, 21)
    border = cells_mod.BORDER
    assert np.array_equal(np.delete(sa[:1], range(9), 1), np.delete(sb[:1], range(9), 1))
    assert sb[0, border].sum() > sa[0, border].sum()  # the start's hall: far walls now seen


@pytest.mark.parametrize("bad", ["geometry:reach=auto", "spine:reach=2"])
def test_bad_reach_is_refused(bad: str) -> None:
    with pytest.raises(ValueError, match="reach"):
        parse_cells(bad)
