"""Generated worlds compile, match the committed assets, and hold what the maze says."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from neatnc_mj.maze import PAPER_MAZES, paper_maze
from neatnc_mj.robot import asset_dir, commands, wheel_speeds
from neatnc_mj.world import GROUP_MARKER, GROUP_OBSTACLE, TIMESTEP, build_model, world_xml


@pytest.mark.parametrize("name", PAPER_MAZES)
def test_world_compiles_and_holds_the_maze(name: str) -> None:
    maze = paper_maze(name)
    m = build_model(maze)
    assert m.opt.timestep == TIMESTEP
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.nmocap == len(maze.movers)
    for i, w in enumerate(maze.walls):
        g = m.geom(f"wall{i}")
        assert g.group[0] == GROUP_OBSTACLE
        np.testing.assert_allclose(g.pos[:2], [(w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2])
        np.testing.assert_allclose(g.size[:2], [(w.x1 - w.x0) / 2, (w.y1 - w.y0) / 2])
    goal = m.geom("goal")
    assert goal.group[0] == GROUP_MARKER and goal.contype[0] == goal.conaffinity[0] == 0
    for i, mv in enumerate(maze.movers):
        g = m.geom(f"mover{i}")
        assert g.size[0] == pytest.approx(mv.radius) and g.group[0] == GROUP_OBSTACLE
    for cam in ("top", "robot/follow"):
        m.camera(cam)
    assert [m.sensor(f"robot/ray{k}").type[0] for k in range(8)] == [
        mujoco.mjtSensor.mjSENS_RANGEFINDER
    ] * 8


@pytest.mark.parametrize("name", PAPER_MAZES)
def test_committed_world_files_match_the_generator(name: str) -> None:
    path = asset_dir() / f"{name}.xml"
    assert path.read_text() == world_xml(paper_maze(name)), (
        f"{path} is stale: run python scripts/generate_worlds.py"
    )
    m = mujoco.MjModel.from_xml_path(str(path))
    ref = build_model(paper_maze(name))
    for attr in ("geom_size", "geom_pos", "body_mass", "actuator_gainprm", "sensor_type"):
        np.testing.assert_allclose(getattr(m, attr), getattr(ref, attr), err_msg=attr)


def test_robot_asset() -> None:
    m = mujoco.MjModel.from_xml_path(str(asset_dir() / "robot.xml"))
    assert m.geom("chassis").size[0] == pytest.approx(0.10)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    # ray k points along heading + k * 45 degrees, counter-clockwise, at 0.13 m
    for k in range(8):
        s = m.site(f"ray{k}").id
        z = d.site_xmat[s].reshape(3, 3)[:, 2]
        a = np.radians(45 * k)
        np.testing.assert_allclose(z, [np.cos(a), np.sin(a), 0], atol=1e-12)
        assert d.site_xpos[s][2] == pytest.approx(0.13)
        # above the wheels (top at 2 x 0.033 m), so a ray never sees its own robot
        assert d.site_xpos[s][2] > 0.066 + 0.03


def test_command_mapping_matches_reference() -> None:
    v, w = commands(np.array([[0.0, -1.0], [1.0, 1.0], [-1.0, 0.0], [2.0, 3.0], [-0.5, -2.0]]))
    np.testing.assert_allclose(v, [0.0, 0.30, 0.15, 0.30, 0.0])
    np.testing.assert_allclose(w, [0.0, 1.2, -1.2, 1.2, -0.6])
    wl, wr = wheel_speeds(np.array([0.3]), np.array([1.2]))
    # w_l = (v - omega b / 2) / r, w_r = (v + omega b / 2) / r with b = 0.16, r = 0.033
    assert wl[0] == pytest.approx((0.3 - 1.2 * 0.08) / 0.033)
    assert wr[0] == pytest.approx((0.3 + 1.2 * 0.08) / 0.033)
