"""The live viewer's step, headless: it is the simulator's own step (an evaluation episode, bit
for bit) with the movers the user drags pinned where they are left."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos import load_run
from neatnc_mj.algos.classical.baseline import run_classical
from neatnc_mj.studies.traces import winner_trace
from neatnc_mj.studies.viewer import _policy, live_sim, live_step


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("live") / "wall-follower"
    run_classical("wall-follower", "dynamic", 1, out)
    return out


def test_the_live_step_is_an_evaluation_episode_bit_for_bit(run: Path) -> None:
    info = load_run(run)
    want = winner_trace(info)
    sim, act = live_sim(info), _policy(info)
    poses = [sim.state().pose[0]]
    while not sim.state().done[0]:
        poses.append(live_step(sim, act, "cells", {}).pose[0])
    assert len(poses) == len(want.poses) > 100
    assert (np.array(poses) == np.asarray(want.poses)).all()
    np.testing.assert_array_equal(sim.data.mocap_pos[:, :2], sim.state().movers)  # as drawn


def test_a_dragged_mover_stays_pinned_for_physics_and_sensing(run: Path) -> None:
    info = load_run(run)
    sim, act = live_sim(info), _policy(info)
    spot = np.array([1.5, 1.0])
    for _ in range(5):
        state = live_step(sim, act, "cells", {0: spot})
        assert (state.movers[0] == spot).all()
    free = sim.mover_positions()[1:]
    assert not (free == spot).all(-1).any()  # the others follow their law
    sim.pin_mover(0, None)
    state = live_step(sim, act, "cells", {})
    assert not (state.movers[0] == spot).all()
    with pytest.raises(ValueError, match="mover 9 does not exist"):
        sim.pin_mover(9, spot)
