"""Generated worlds compile, match the committed assets, and hold what the maze says."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from neatnc_mj.physics.simulator import settled_state
from neatnc_mj.studies.dynamics import from_rest
from neatnc_mj.world.maze import PAPER_MAZES, paper_maze
from neatnc_mj.world.mjcf import (
    GROUP_MARKER,
    GROUP_OBSTACLE,
    TIMESTEP,
    build_model,
    model_differences,
    world_xml,
)
from neatnc_mj.world.robot import (
    OMEGA_MAX,
    RADIUS,
    ROLLING_RADIUS,
    V_MAX,
    WHEEL_BASE,
    WHEEL_RADIUS,
    asset_dir,
    commands,
    wheel_speeds,
)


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
    # one sensor, computed at every substep: the chassis contact (radar is cast per control step)
    assert m.nsensor == 1 and m.sensor("robot/hit").type[0] == mujoco.mjtSensor.mjSENS_CONTACT


@pytest.mark.parametrize("name", PAPER_MAZES)
def test_committed_world_files_match_the_generator(name: str) -> None:
    # compared as compiled models, not as text: each MuJoCo release writes its own XML
    path = asset_dir() / f"{name}.xml"
    committed = mujoco.MjModel.from_xml_path(str(path))
    generated = build_model(paper_maze(name))
    assert model_differences(committed, generated) == [], (
        f"{path} is stale: run python scripts/generate_worlds.py"
    )


def test_the_model_comparison_sees_a_moved_wall_a_mass_and_a_timestep() -> None:
    maze = paper_maze("dynamic")
    base = build_model(maze)
    assert model_differences(mujoco.MjModel.from_xml_string(world_xml(maze)), base) == []
    moved = build_model(
        replace(maze, walls=(replace(maze.walls[0], x1=maze.walls[0].x1 + 0.01), *maze.walls[1:]))
    )
    assert {"geom_size", "geom_pos"} <= set(model_differences(moved, base))
    assert "opt" in model_differences(build_model(maze, timestep=0.005), base)
    heavy = build_model(maze)
    heavy.body_mass[1] += 1e-3
    assert model_differences(heavy, base) == ["body_mass"]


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
    # w_l = (v - omega b / 2) / r, w_r = (v + omega b / 2) / r, b = 0.13, r = 0.03285
    assert wl[0] == pytest.approx((0.3 - 1.2 * 0.065) / 0.03285)
    assert wr[0] == pytest.approx((0.3 + 1.2 * 0.065) / 0.03285)


def _settled(maze_name: str = "dynamic") -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = build_model(paper_maze(maze_name))
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, settled_state(m, d), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_forward(m, d)
    return m, d


def test_robot_dimensions_are_the_models() -> None:
    """The figures the code uses (robot.py) are those of the compiled robot, from first principles:
    the axle is the distance between the wheel centres, the rolling radius is the height of the
    wheel centre above the MuJoCo contact point of the resting robot."""
    m, d = _settled()
    lw, rw = m.body("robot/left_wheel").id, m.body("robot/right_wheel").id
    assert np.linalg.norm(d.xpos[lw] - d.xpos[rw]) == pytest.approx(WHEEL_BASE, abs=1e-9)
    assert m.geom("robot/left_wheel").size[0] == pytest.approx(WHEEL_RADIUS)
    assert m.geom("robot/chassis").size[0] == pytest.approx(RADIUS)
    wheel = {m.geom("robot/left_wheel").id, m.geom("robot/right_wheel").id}
    heights = [
        d.xpos[lw][2] - d.contact[i].pos[2]
        for i in range(d.ncon)
        if {d.contact[i].geom1, d.contact[i].geom2} & wheel
    ]
    assert len(heights) == 2
    assert heights[0] == pytest.approx(ROLLING_RADIUS, abs=2e-6)


def test_whole_footprint_is_inside_the_body_radius() -> None:
    """Every geom of the robot lies within the 0.10 m body radius of its centre axis (so the
    chassis, the only geom that collides with walls, covers the footprint: no wheel can sink into
    a wall unnoticed), and only the chassis can touch walls and movers."""
    m = mujoco.MjModel.from_xml_path(str(asset_dir() / "robot.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # the robot upright at the origin: body frame = world frame
    base = m.body("base").id
    for g in range(m.ngeom):
        name = m.geom(g).name
        assert m.body_rootid[m.geom_bodyid[g]] == base
        size, kind = m.geom_size[g], m.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE or kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            reach = np.linalg.norm(d.geom_xpos[g][:2]) + size[0]
        else:  # a box: its farthest corner
            corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3) * size
            world = d.geom_xpos[g] + corners @ d.geom_xmat[g].reshape(3, 3).T
            reach = np.hypot(*world[:, :2].T).max()
        assert reach <= RADIUS + 1e-9, f"{name} reaches {reach:.4f} m from the centre"
        walls_bit = 2  # the world's walls and movers have contype 2 (neatnc_mj.world.mjcf)
        assert bool(m.geom_conaffinity[g] & walls_bit) == (name == "chassis"), name


def test_full_command_from_rest_reaches_v_max_without_slip_or_overshoot() -> None:
    r = from_rest(V_MAX, 0.0)
    assert r.speed.max() <= 1.02 * V_MAX, f"overshoot to {r.speed.max():.4f} m/s"
    assert r.speed[-1] == pytest.approx(V_MAX, rel=2e-3)
    rise = r.rise(r.speed, V_MAX)
    assert 0.1 < rise < 0.8, f"90% of v_max after {rise:.2f} s"
    # MuJoCo's soft friction lets a driven contact creep; a slipping wheel (kv 0.05, no torque
    # limit) reached 240 mm/s here
    assert r.slip < 0.015 * V_MAX, f"contact points slip at {1000 * r.slip:.1f} mm/s"


def test_full_turn_from_rest_reaches_omega_max_without_slip_or_overshoot() -> None:
    r = from_rest(0.0, OMEGA_MAX)
    assert r.yaw_rate.max() <= 1.02 * OMEGA_MAX
    assert r.yaw_rate[-1] == pytest.approx(OMEGA_MAX, rel=1e-2)
    assert r.slip < 0.015 * V_MAX
